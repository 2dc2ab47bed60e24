"""Active strategies on a pose belief instead of a yaw (the pose from touch).

With a pose sensor the hand yaw of trained pose phi is phi + theta. With only a belief
over (object h, object yaw theta) (the PoseBeliefClassifier's ``pose_belief``), a hand
yaw psi lands at relative yaw psi - theta with the belief's probability, so each
candidate psi is scored by the strategy's score expected over that belief:

- ``active`` (the paper's rule: confirm the leading hypothesis o'):
  ``E(psi) = sum_t q_o'(theta_t) [P(Z_o'(psi - theta_t)|o') - P(Z_o'(psi - theta_t)|o'')]``
  with q_o' the yaw belief of o';
- ``infogain``: the expected entropy of the object posterior after the grasp, over every
  hypothesis and its own yaw belief: ``sum_h b_h sum_t q_h(theta_t) H_h(psi - theta_t)``,
  H_h(phi) the entropy after h's predicted grasp at phi.

Each relative yaw is taken at the nearest ring pose. The candidates are the ring poses
laid on o''s most likely yaw (psi_j = theta_MAP + phi_j), so that the no-pose-twice guard
keeps counting ring poses; with a sharp belief this is the rule on the MAP yaw exactly.
"""

from __future__ import annotations

import numpy as np

from haptic_drake.exploration.strategies import PosePredictions, _best, candidates

MIN_WEIGHT = 1e-6
"""Hypotheses and yaws below this share of the largest are left out of the expectation."""


def nearest_pose(yaws: np.ndarray, relative: np.ndarray) -> np.ndarray:
    """Index of the ring pose nearest each relative yaw (rad), round the circle."""
    order = np.argsort(yaws)
    ring = yaws[order]
    r = np.mod(relative, 2.0 * np.pi)
    hi = np.searchsorted(ring, r) % ring.size
    lo = (hi - 1) % ring.size
    d_hi = np.abs(np.mod(ring[hi] - r + np.pi, 2.0 * np.pi) - np.pi)
    d_lo = np.abs(np.mod(ring[lo] - r + np.pi, 2.0 * np.pi) - np.pi)
    return order[np.where(d_hi <= d_lo, hi, lo)]


def entropy_after(belief: np.ndarray, likelihood: np.ndarray) -> np.ndarray:
    """(L, M) entropy of the object posterior after hypothesis h's grasp at pose phi."""
    posterior = belief[None, None, :] * likelihood  # (L, h, o)
    posterior /= posterior.sum(axis=2, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        return -np.nansum(np.where(posterior > 0, posterior * np.log(posterior), 0.0), axis=2)


def _expected(score: np.ndarray, yaws: np.ndarray, theta: np.ndarray, theta_map: float,
              q: np.ndarray) -> np.ndarray:
    """(L,) sum_t q_t score(nearest(psi_j - theta_t)) for psi_j = theta_map + phi_j."""
    q = q / q.sum()
    keep = q > MIN_WEIGHT * q.max()
    rel = yaws[:, None] + theta_map - theta[None, keep]
    return score[nearest_pose(yaws, rel)] @ (q[keep] / q[keep].sum())


def choose_under_pose_belief(
    strategy: str, belief: np.ndarray, predictions: PosePredictions, visits: np.ndarray,
    rng: np.random.Generator, pose_belief: np.ndarray,
) -> tuple[int, float]:
    """``(ring pose index, hand yaw rad)`` of the next grasp: the allowed candidate with
    the best score expected over ``pose_belief`` (M, Y over yaws 2 pi t / Y); ``belief``
    (M) is the classifier's, which names o', o'' and weighs the hypotheses."""
    belief = np.asarray(belief, dtype=float)
    joint = np.asarray(pose_belief, dtype=float)
    Y = joint.shape[1]
    theta = 2.0 * np.pi * np.arange(Y) / Y
    conditional = joint / np.maximum(joint.sum(axis=1, keepdims=True), 1e-300)
    top, second = np.argsort(-belief, kind="stable")[:2]
    theta_map = theta[int(np.argmax(conditional[top]))]
    yaws, L = predictions.yaws, predictions.likelihood
    if strategy == "active":
        expected = _expected(L[:, top, top] - L[:, top, second], yaws, theta, theta_map,
                             conditional[top])
    else:
        entropy = entropy_after(belief, L)
        expected = np.zeros(yaws.size)
        weights = belief / belief.sum()
        for h in np.flatnonzero(weights > MIN_WEIGHT * weights.max()):
            expected -= weights[h] * _expected(entropy[:, h], yaws, theta, theta_map,
                                               conditional[h])
    k = _best(expected, candidates(visits), rng)
    return k, float(np.mod(theta_map + yaws[k], 2.0 * np.pi))
