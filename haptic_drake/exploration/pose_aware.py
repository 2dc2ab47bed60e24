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

Each relative yaw is taken at the nearest ring pose of the candidate's action (with
several actions, each action's (yaw, action) candidates are a ring of their own, scored
alike, and the best candidate of any action is chosen). The candidates are the ring poses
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


def _on_one_grid(yaws: np.ndarray, classes: int) -> bool:
    """Whether the ring's poses are the belief's yaw classes (a whole turn in equal steps,
    as many): then every relative yaw falls on a ring pose and the expectation is a
    circular convolution."""
    L = yaws.size
    steps = np.mod(yaws - yaws[0], 2.0 * np.pi)
    return L == classes and np.allclose(steps, 2.0 * np.pi * np.arange(L) / L, atol=1e-9)


def _expected(scores: np.ndarray, yaws: np.ndarray, theta: np.ndarray, t_map: int,
              q: np.ndarray) -> np.ndarray:
    """(H, L): per row h, sum_t q[h, t] scores[h](nearest(psi_j - theta_t)) for the
    candidates psi_j = theta_t_map + phi_j. On one grid a convolution by FFT (0.1 ms for
    20 hypotheses x 360 poses); else a gather over the yaws that matter."""
    q = q / q.sum(axis=1, keepdims=True)
    L = yaws.size
    if _on_one_grid(yaws, theta.size):
        conv = np.fft.irfft(np.fft.rfft(scores, axis=1) * np.fft.rfft(q, axis=1), n=L, axis=1)
        return conv[:, (np.arange(L) + t_map) % L]
    out = np.empty(scores.shape)
    for h in range(scores.shape[0]):
        keep = q[h] > MIN_WEIGHT * q[h].max()
        rel = yaws[:, None] + theta[t_map] - theta[None, keep]
        out[h] = scores[h][nearest_pose(yaws, rel)] @ (q[h, keep] / q[h, keep].sum())
    return out


def choose_under_pose_belief(
    strategy: str, belief: np.ndarray, predictions: PosePredictions, visits: np.ndarray,
    rng: np.random.Generator, pose_belief: np.ndarray, allowed: np.ndarray | None = None,
) -> tuple[int, float]:
    """``(ring pose index, hand yaw rad)`` of the next grasp: the allowed candidate with
    the best score expected over ``pose_belief`` (M, Y over yaws 2 pi t / Y); ``belief``
    (M) is the classifier's, which names o', o'' and weighs the hypotheses; ``allowed``
    (a mask over the candidates, None: all) as :func:`~.strategies.candidates`."""
    belief = np.asarray(belief, dtype=float)
    joint = np.asarray(pose_belief, dtype=float)
    Y = joint.shape[1]
    theta = 2.0 * np.pi * np.arange(Y) / Y
    conditional = joint / np.maximum(joint.sum(axis=1, keepdims=True), 1e-300)
    top, second = np.argsort(-belief, kind="stable")[:2]
    t_map = int(np.argmax(conditional[top]))
    yaws, L = predictions.yaws, predictions.likelihood
    actions = predictions.candidates.actions
    if strategy == "active":
        score = (L[:, top, top] - L[:, top, second])[None, :]
        q = conditional[top][None, :]
    else:
        weights = belief / belief.sum()
        used = np.flatnonzero(weights > MIN_WEIGHT * weights.max())
        score = entropy_after(belief, L)[:, used].T  # (H, L)
        q = conditional[used]
    # Each action's candidates are a ring of their own: a hand yaw psi with action a lands
    # on a's nearest ring pose; the (yaw, action) candidates then compete on one score.
    expected = np.empty(yaws.size)
    for a in np.unique(actions):
        idx = np.flatnonzero(actions == a)
        e = _expected(score[:, idx], yaws[idx], theta, t_map, q)
        expected[idx] = e[0] if strategy == "active" else -weights[used] @ e
    k = _best(expected, candidates(visits, allowed), rng)
    return k, float(np.mod(theta[t_map] + yaws[k], 2.0 * np.pi))
