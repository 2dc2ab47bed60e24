"""The belief over (object, object yaw) from touch alone (pure numpy).

A grasp at hand yaw psi (the wrist's, known) on object o lying at yaw theta is a grasp
at relative yaw psi - theta, so the pose table's score of (o, relative class r) is the
likelihood of (o, theta) at r = psi - theta: one gather per grasp. Between grasps the
hand turns by a known amount and the object stays where it was (up to ``drift_deg``, or
put down anew with probability ``moved``), so only hypotheses consistent over the whole
sequence keep their weight (Drost-style voting for pose, over a grasp sequence).

The belief is a (M, Y) array over the pose table's yaw classes; the object's marginal,
and per object the yaw estimate (modulo the object's symmetry period) and its spread
(circular standard deviation), are read off it.

No ``from __future__ import annotations`` here: pydrake's YAML reads
:class:`PoseBeliefConfig`'s real field types (a scenario's ``pose`` section).
"""

from dataclasses import dataclass, field

import numpy as np

from haptic_drake.config_checks import check_fields
from haptic_drake.errors import ConfigError
from haptic_drake.recognition.pose_tables import PoseTable, PoseTableConfig


@dataclass
class PoseBeliefConfig:
    """How the pose belief is trained and updated."""

    table: PoseTableConfig = field(default_factory=PoseTableConfig)
    evidence: float = 0.02
    """Each grasp's log-likelihood is scaled by this (its noisy samples are copies of one
    measurement, as ``LikelihoodConfig.evidence_per_grasp`` / samples)."""
    drift_deg: float = 1.0
    """Standard deviation of the object's yaw change from one grasp to the next (deg):
    a grasp lifts and drops it a little."""
    moved: float = 0.0
    """Probability that the object was put down anew (any yaw) between two grasps: 1 when
    a person shuffles it before every grasp."""
    expected: bool = True
    """With the pose from touch, active and infogain score each hand yaw expected over
    the most likely object's yaw belief (``exploration/pose_aware.py``); False: at its
    most likely yaw only."""

    def validate(self) -> None:
        check_fields(self, "pose")
        if not (self.evidence > 0 and self.drift_deg >= 0 and 0.0 <= self.moved <= 1.0):
            raise ConfigError("pose: evidence must be > 0, drift_deg >= 0, moved in [0, 1], "
                              f"got {self.evidence}, {self.drift_deg}, {self.moved}")


LOG_FLOOR = -300.0
BELIEF_FLOOR = 1e-150
"""Floors of a grasp's relative log-likelihood and of every belief entry: far below
anything that matters, and they keep the products off subnormal doubles (which cost 100x
per operation and made one update in ten take 15 ms)."""


def wrap_pi(a: np.ndarray | float) -> np.ndarray:
    """Angles to [-pi, pi)."""
    return np.mod(np.asarray(a, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def uniform_belief(table: PoseTable) -> np.ndarray:
    M, Y = len(table.objects), table.num_bins
    return np.full((M, Y), 1.0 / (M * Y))


def drift_kernel(table: PoseTable, drift_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (bins) and weights of the wrapped Gaussian of the yaw drift."""
    sigma = drift_deg / table.bin_deg
    if sigma < 1e-9:
        return np.zeros(1, dtype=np.int64), np.ones(1)
    w = int(min(np.ceil(3 * sigma), table.num_bins // 2))
    offsets = np.arange(-w, w + 1)
    weights = np.exp(-0.5 * (offsets / sigma) ** 2)
    return offsets, weights / weights.sum()


def predict(belief: np.ndarray, table: PoseTable, config: PoseBeliefConfig) -> np.ndarray:
    """The belief before the next grasp: each object's yaw spread by the drift, and mixed
    with uniform yaw by ``moved``; the object marginal is unchanged."""
    offsets, weights = drift_kernel(table, config.drift_deg)
    if offsets.size > 1:
        belief = sum(w * np.roll(belief, int(d), axis=1) for d, w in zip(offsets, weights))
    if config.moved > 0:
        marginal = belief.sum(axis=1, keepdims=True)
        belief = (1.0 - config.moved) * belief + config.moved * marginal / belief.shape[1]
    return belief


def grasp_log_likelihood(table: PoseTable, keys: np.ndarray, hand_yaw: float) -> np.ndarray:
    """(M, Y) log P(keys | o, object yaw class t) for a grasp at world hand yaw
    ``hand_yaw`` (rad): the relative class psi - theta_t, linearly interpolated between
    the two classes round it."""
    object_part, rel = table.log_likelihood(keys)
    Y = table.num_bins
    s = np.degrees(hand_yaw) / table.bin_deg
    s0 = int(np.floor(s))
    f = s - s0
    t = np.arange(Y)
    lo = rel[:, (s0 - t) % Y]
    if f > 1e-9:
        lo = (1.0 - f) * lo + f * rel[:, (s0 + 1 - t) % Y]
    return object_part[:, None] + lo


def update(belief: np.ndarray, table: PoseTable, keys: np.ndarray, hand_yaw: float,
           config: PoseBeliefConfig, first: bool) -> np.ndarray:
    """One grasp: predict (unless ``first``), weigh by the grasp's tempered likelihood,
    normalise. A grasp without keys only predicts."""
    if not first:
        belief = predict(belief, table, config)
    keys = np.asarray(keys, dtype=np.int64).ravel()
    if keys.size == 0:
        return belief
    log_l = config.evidence * grasp_log_likelihood(table, keys, hand_yaw)
    posterior = belief * np.exp(np.maximum(log_l - log_l.max(), LOG_FLOOR))
    total = posterior.sum()
    if not np.isfinite(total) or total <= 0:
        return belief
    return np.maximum(posterior / total, BELIEF_FLOOR)


def yaw_estimates(belief: np.ndarray, table: PoseTable) -> tuple[np.ndarray, np.ndarray]:
    """``(estimate (M,), spread (M,))`` in rad: per object, the yaw round the most likely
    class (the circular mean of the half-period round it, in [0, period)) and the
    circular standard deviation of the whole conditional; both modulo the object's
    symmetry period. NaN for an object with one yaw class (its yaw means nothing)."""
    M, Y = belief.shape
    n = table.symmetry.astype(float)[:, None]
    theta = np.radians(table.bin_deg) * np.arange(Y)[None, :]
    q = belief / np.maximum(belief.sum(axis=1, keepdims=True), 1e-300)
    phase = n * theta
    z = (q * np.exp(1j * phase)).sum(axis=1)
    spread = np.sqrt(-2.0 * np.log(np.clip(np.abs(z), 1e-300, 1.0))) / n[:, 0]
    best = phase[np.arange(M), np.argmax(q, axis=1)][:, None]
    near = np.abs(wrap_pi(phase - best)) < np.pi / 2
    z_near = (np.where(near, q, 0.0) * np.exp(1j * phase)).sum(axis=1)
    estimate = np.mod(np.angle(z_near), 2.0 * np.pi) / n[:, 0]
    collapsed = table.collapsed
    estimate[collapsed] = np.nan
    spread[collapsed] = np.nan
    return estimate, spread


def yaw_error(estimate: float, truth: float, period: float) -> float:
    """|estimate - truth| modulo ``period`` (all rad), in [0, period / 2]."""
    d = np.mod(estimate - truth, period)
    return float(min(d, period - d))
