"""Active strategies on a yaw belief instead of a yaw (the pose from touch).

With a pose sensor the hand yaw of trained pose phi is phi + theta. With only a belief
q(theta) over the object's yaw (the PoseBeliefClassifier's ``object_yaw_belief`` of the
most likely object), a hand yaw psi lands at relative yaw psi - theta with probability
q(theta), so each candidate psi is scored by the strategy's score expected over q:

    E(psi) = sum_t q(theta_t) score(psi - theta_t)

(score: the active rule's P(Z|o') - P(Z|o''), or infogain's negative expected entropy,
at the ring pose nearest psi - theta_t). The candidates are the ring poses laid on the
most likely yaw (psi_j = theta_MAP + phi_j), so that the no-pose-twice guard keeps
counting ring poses; with a sharp belief this is the MAP rule exactly.
"""

from __future__ import annotations

import numpy as np

from haptic_drake.exploration.strategies import (
    PosePredictions,
    _best,
    candidates,
    expected_entropy,
)


def pose_scores(strategy: str, belief: np.ndarray, predictions: PosePredictions) -> np.ndarray:
    """(L,) the strategy's score of each ring pose (higher is better), as its rule has it."""
    belief = np.asarray(belief, dtype=float)
    L = predictions.likelihood
    if strategy == "active":
        top, second = np.argsort(-belief, kind="stable")[:2]
        return L[:, top, top] - L[:, top, second]
    return -expected_entropy(belief, L)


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


def choose_under_yaw_belief(
    strategy: str, belief: np.ndarray, predictions: PosePredictions, visits: np.ndarray,
    rng: np.random.Generator, yaw_belief: np.ndarray,
) -> tuple[int, float]:
    """``(ring pose index, hand yaw rad)`` of the next grasp: the allowed candidate with
    the largest score expected over ``yaw_belief`` (Y, over yaws 2 pi t / Y)."""
    q = np.asarray(yaw_belief, dtype=float)
    q = q / q.sum() if q.sum() > 0 else np.full(q.size, 1.0 / q.size)
    theta = 2.0 * np.pi * np.arange(q.size) / q.size
    theta_map = theta[int(np.argmax(q))]
    yaws = predictions.yaws
    score = pose_scores(strategy, belief, predictions)
    keep = q > 1e-6 * q.max()  # the yaws that matter
    rel = yaws[:, None] + theta_map - theta[None, keep]
    expected = score[nearest_pose(yaws, rel)] @ (q[keep] / q[keep].sum())
    k = _best(expected, candidates(visits), rng)
    return k, float(np.mod(theta_map + yaws[k], 2.0 * np.pi))
