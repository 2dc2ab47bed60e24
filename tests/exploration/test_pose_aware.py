"""Active strategies on a pose belief: a sharp belief is the rule on its yaw; a spread
one scores each hand yaw over every yaw it might land at."""

from __future__ import annotations

import numpy as np
import pytest

from haptic_drake.exploration.pose_aware import choose_under_pose_belief, nearest_pose
from haptic_drake.exploration.strategies import PosePredictions, choose_pose
from tests.exploration.test_strategies import constructed

Y = 8  # yaw classes every 45 deg, as the constructed ring


def _sharp(t: int, objects: int = 2) -> np.ndarray:
    joint = np.full((objects, Y), 1e-12)
    joint[:, t] = 1.0
    return joint / joint.sum()


@pytest.mark.parametrize("strategy", ["active", "infogain"])
def test_a_sharp_belief_is_the_rule_on_its_yaw(strategy):
    predictions = constructed()  # pose 5 (225 deg) separates the two objects
    visits = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])
    for belief in ([0.6, 0.4], [0.3, 0.7]):
        k, yaw = choose_under_pose_belief(strategy, np.array(belief), predictions, visits,
                                          np.random.default_rng(0), _sharp(2))
        assert k == choose_pose(strategy, np.array(belief), predictions, visits,
                                np.random.default_rng(0)) == 5
        assert np.degrees(yaw) == pytest.approx((225.0 + 90.0) % 360.0)


def test_a_spread_belief_picks_the_yaw_that_separates_at_most_of_its_yaws():
    """Poses 2 and 3 separate; the object lies at class 0 or 1 (equally likely): laid on
    class 0, candidate 3 lands on 3 or 2 (separating either way), candidate 2 on 2 or 1."""
    lik = np.full((Y, 2, 2), 0.5)
    lik[2] = lik[3] = [[0.95, 0.05], [0.05, 0.95]]
    predictions = PosePredictions(np.radians(np.arange(Y) * 45.0), lik)
    joint = np.full((2, Y), 1e-12)
    joint[:, 0], joint[:, 1] = 0.5, 0.5 - 1e-9
    k, yaw = choose_under_pose_belief("active", np.array([0.6, 0.4]), predictions,
                                      np.zeros(Y), np.random.default_rng(0), joint)
    assert k == 3 and np.degrees(yaw) == pytest.approx(135.0)


def test_nearest_pose_wraps_round_the_circle():
    yaws = np.radians([0.0, 90.0, 180.0, 270.0])
    assert nearest_pose(yaws, np.radians([359.0, 44.0, 46.0, -100.0])).tolist() == [0, 0, 1, 3]


def test_with_two_actions_each_actions_ring_is_scored_and_the_best_of_any_chosen():
    """(yaw, action) candidates, action-major: only action 1 at 90 deg separates; under
    a sharp belief at class 2 the choice is that candidate, laid on the object's yaw."""
    lik = np.full((2 * Y, 2, 2), 0.5)
    lik[Y + 2] = [[0.95, 0.05], [0.05, 0.95]]
    yaws = np.radians(np.tile(np.arange(Y) * 45.0, 2))
    predictions = PosePredictions(yaws, lik, np.repeat([0, 1], Y))
    for strategy in ("active", "infogain"):
        k, yaw = choose_under_pose_belief(strategy, np.array([0.6, 0.4]), predictions,
                                          np.zeros(2 * Y), np.random.default_rng(0), _sharp(2))
        assert k == Y + 2 and np.degrees(yaw) == pytest.approx(180.0)
