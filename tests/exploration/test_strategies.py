"""Exploration strategies: passive covers the poses, active and infogain find the pose
that separates two objects, and the guard stops a greedy rule from repeating a pose."""

from __future__ import annotations

import numpy as np
import pytest

from haptic_drake.errors import ConfigError
from haptic_drake.exploration.predictions import predict_pose_likelihoods
from haptic_drake.exploration.strategies import (
    PosePredictions,
    active,
    choose_pose,
    expected_entropy,
    infogain,
    passive,
    validate_strategy,
)
from haptic_drake.recognition.config import LikelihoodConfig, NoiseConfig, RecognitionConfig
from haptic_drake.recognition.recognizer import Recognizer


def test_passive_draws_cover_the_poses_uniformly():
    rng = np.random.default_rng(0)
    visits = np.zeros(12)
    draws = np.bincount([passive(visits, rng) for _ in range(12000)], minlength=12)
    assert draws.min() > 0
    # chi-square against uniform, 11 degrees of freedom: 99.9 % quantile is 31.3
    chi2 = ((draws - 1000.0) ** 2 / 1000.0).sum()
    assert chi2 < 31.3


def constructed(L: int = 8, separating: int = 5) -> PosePredictions:
    """Two objects whose grasps look alike except at one pose."""
    lik = np.full((L, 2, 2), 0.5)
    lik[separating] = [[0.95, 0.05], [0.05, 0.95]]
    return PosePredictions(np.radians(np.arange(L) * 45.0), lik)


@pytest.mark.parametrize("rule", [active, infogain])
def test_active_rules_pick_the_separating_pose(rule):
    predictions = constructed()
    rng = np.random.default_rng(0)
    for belief in ([0.6, 0.4], [0.3, 0.7]):
        assert rule(np.array(belief), predictions, np.zeros(8), rng) == 5


def pairwise(objects: int = 3) -> tuple[PosePredictions, dict[tuple[int, int], int]]:
    """One pose per ordered pair (a, b): there a's own grasp tells a from b, and only
    from b (the third object looks like a there); elsewhere every grasp is ambiguous."""
    pairs = [(a, b) for a in range(objects) for b in range(objects) if a != b]
    lik = np.full((len(pairs), objects, objects), 1.0 / objects)
    for phi, (a, b) in enumerate(pairs):
        lik[phi, a] = 0.9 / (objects - 1)
        lik[phi, a, b] = 0.1
    return PosePredictions(np.radians(np.arange(len(pairs)) * 60.0), lik), {
        pair: phi for phi, pair in enumerate(pairs)}


@pytest.mark.parametrize("belief", [[0.5, 0.3, 0.2], [0.5, 0.2, 0.3], [0.2, 0.5, 0.3],
                                    [0.3, 0.5, 0.2], [0.2, 0.3, 0.5], [0.3, 0.2, 0.5]])
def test_active_separates_the_two_most_likely_of_three(belief):
    """Paper Eq. 7: o'' is the second most likely object, not any other; with two
    objects the runner-up is also the least likely, so only three tell them apart."""
    predictions, pose_of = pairwise()
    ranked = np.argsort(belief)[::-1]
    chosen = active(np.array(belief), predictions, np.zeros(6), np.random.default_rng(0))
    assert chosen == pose_of[int(ranked[0]), int(ranked[1])], (belief, chosen)


def test_expected_entropy_is_lowest_at_the_separating_pose():
    h = expected_entropy(np.array([0.5, 0.5]), constructed().likelihood)
    assert np.argmin(h) == 5 and h[5] < h[0] - 0.3
    np.testing.assert_allclose(np.delete(h, 5), np.log(2))


def test_the_guard_never_repeats_a_pose_before_all_are_visited():
    """A greedy rule would choose the misleading pose for ever; the guard moves on."""
    predictions = constructed(L=6, separating=2)
    rng = np.random.default_rng(1)
    visits = np.zeros(6)
    chosen = []
    for _ in range(6):
        k = active(np.array([0.9, 0.1]), predictions, visits, rng)
        chosen.append(k)
        visits[k] += 1
    assert chosen[0] == 2 and sorted(chosen) == list(range(6))


def test_first_grasp_is_random_and_unknown_strategy_is_named():
    predictions = constructed()
    rng = np.random.default_rng(3)
    firsts = {choose_pose("active", np.array([0.5, 0.5]), predictions, np.zeros(8), rng)
              for _ in range(50)}
    assert len(firsts) > 4
    with pytest.raises(ConfigError, match="unknown exploration 'greedy'.*passive, active, infogain"):
        validate_strategy("greedy")


def test_predictions_from_a_ring_find_the_separating_yaw(two_objects):
    config = RecognitionConfig(noise=NoiseConfig(position_mm=1.0, normal_deg=3.0),
                               likelihood=LikelihoodConfig(name="naive_bayes"))
    recognizer = Recognizer.train(two_objects, config, seed=0)
    predictions = predict_pose_likelihoods(recognizer, two_objects, seed=0)
    assert predictions.likelihood.shape == (36, 2, 2)
    np.testing.assert_allclose(predictions.likelihood.sum(axis=2), 1.0)
    rng = np.random.default_rng(0)
    visits = np.ones(36)
    for rule in (active, infogain):
        k = rule(np.array([0.3, 0.7]), predictions, visits, rng)  # 'oval' leads
        assert abs(np.degrees(predictions.yaws[k]) - 90.0) < 20.0, rule.__name__
