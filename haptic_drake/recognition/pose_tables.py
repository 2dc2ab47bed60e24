"""Key tables by (object, training pose): what each object's grasps at each hand yaw
relative to the object produced, for the pose belief (:mod:`.pose_belief`).

Every training row carries the hand's yaw relative to the object (``yaw_deg -
object_yaw_deg``); its noisy samples are keyed as for the object table
(:func:`~haptic_drake.recognition.tables.build_table`, the same noise streams) and
counted per *yaw class*: the relative yaw rounded to a grid of ``bin_deg`` (default:
the ring's own step). The counts are sparse (a few hundred distinct keys per cell), so
they are stored by key (CSR: for key k the cells ``o * Y + b`` that saw it).

What a table is for is one number per (key, object, yaw class), the log-ratio

    w = log(1 + (1 - lam) P(k | o, b) / (lam P(k | o)))

of a mixture of the yaw class's key frequency (counts smoothed over neighbouring yaw
classes) and the object's own (Laplace-smoothed, as the naive-Bayes likelihood): a
grasp's keys score every (object, relative yaw) by summing ``w`` over the entries they
hit (one ``bincount``), and a yaw class whose keys a grasp never hits scores 0.

Rotational symmetry is found from the data, never from the object's name: per object,
the cosine similarity S(d) of the key histograms at yaw class b and at b + d, averaged
over b, is compared with its value at the nearest shift, one class (the ceiling: the
nearest other grasps, with their own noise, placement and drift). An object whose S at
every shift k * Y/n (k = 1..n-1) reaches ``symmetry_ratio`` of the ceiling has n-fold
symmetry; at every shift, it has one yaw class (a ball, a can, a bowl): its counts are
pooled over the symmetric yaws, and its yaw is only defined modulo ``360 / n`` degrees
(not at all when n = Y). (Measured on the committed ycb20 ring: every ball, can, bowl
and cup at >= 0.96 of the ceiling at every shift; the boxes at 0.00-0.15 except at 180
deg, >= 1.03; the foam brick, the cube and the wood block also at 90 deg; the mug
0.53-0.58 at every shift.)
"""

# No ``from __future__ import annotations``: pydrake's YAML reads PoseTableConfig's real field types.

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from haptic_drake.errors import HapticDrakeError
from haptic_drake.recognition.config import FeatureConfig, NoiseConfig
from haptic_drake.recognition.features import contact_family_keys, sample_noisy_contacts
from haptic_drake.recognition.tables import object_rng


class PoseTableError(HapticDrakeError):
    """Training data that cannot give a pose table (no relative yaws, a bad grid)."""


@dataclass
class PoseTableConfig:
    """How the pose table is binned and smoothed (plain fields, YAML-loadable)."""

    bin_deg: float = 0.0
    """Width of a yaw class (deg); 0: the step of the training rings' yaws (1 deg for
    ring:360; 1 deg when no training database is a ring). Must divide 360 into whole
    classes."""
    smooth_deg: float = 2.0
    """Counts are spread over the neighbouring yaw classes with a triangular kernel of
    this half-width (deg): a grasp 1 deg off a training yaw keys almost alike."""
    background: float = 0.3
    """lam: weight of the object's own key frequency in the mixture (keeps a yaw class
    that never saw a key from ruling itself out on one key)."""
    smoothing: float = 0.01
    """Laplace smoothing of the object's own key frequency (as the naive-Bayes likelihood)."""
    symmetry_ratio: float = 0.9
    """A shift counts as a symmetry when the histograms' similarity reaches this share
    of the noise ceiling."""


def ring_step_deg(relative_deg: np.ndarray) -> float:
    """The grid step of the relative yaws (deg): the most common gap between distinct
    yaws, rounded to 1e-6 (1 deg for ring:360)."""
    yaws = np.unique(np.round(np.mod(relative_deg, 360.0), 6))
    if yaws.size < 2:
        return 360.0
    gaps = np.round(np.diff(np.append(yaws, yaws[0] + 360.0)), 6)
    values, counts = np.unique(gaps, return_counts=True)
    return float(values[np.argmax(counts)])


def _check_bins(bin_deg: float) -> int:
    num = 360.0 / bin_deg
    if not (bin_deg > 0 and abs(num - round(num)) < 1e-6 and round(num) >= 1):
        raise PoseTableError(f"pose table: bin_deg {bin_deg:g} must divide 360 deg into whole "
                             "yaw classes")
    return int(round(num))


@dataclass(frozen=True)
class PoseTable:
    """Sparse log-ratio weights by key and (object, yaw class), and each object's own
    key log-frequencies; see the module doc."""

    objects: tuple[str, ...]
    bin_deg: float
    keys: np.ndarray
    """(K,) sorted distinct int64 keys."""
    indptr: np.ndarray
    """(K + 1,) CSR row pointers into ``cells`` / ``weights``."""
    cells: np.ndarray
    """(nnz,) int32 cell ``o * Y + b``."""
    weights: np.ndarray
    """(nnz,) float64 log-ratio w of the entry (> 0)."""
    object_log_p: np.ndarray
    """(K + 1, M) log P(k | o) of each key, the last row for a key never seen."""
    symmetry: np.ndarray
    """(M,) n of each object's n-fold symmetry (1: none; Y: one yaw class)."""
    similarity: np.ndarray
    """(M, Y) the histograms' similarity at each shift over the noise ceiling (the
    evidence for ``symmetry``)."""

    @property
    def num_bins(self) -> int:
        return int(round(360.0 / self.bin_deg))

    @property
    def period_deg(self) -> np.ndarray:
        """(M,) the yaw period of each object (360 / n; 360 / Y for one yaw class)."""
        return 360.0 / self.symmetry

    @property
    def collapsed(self) -> np.ndarray:
        """(M,) objects with one yaw class (their yaw means nothing)."""
        return self.symmetry >= self.num_bins

    def key_index(self, keys: np.ndarray) -> np.ndarray:
        """Index of each key in ``keys`` (K for a key never seen)."""
        keys = np.asarray(keys, dtype=np.int64).ravel()
        idx = np.minimum(np.searchsorted(self.keys, keys), self.keys.size - 1)
        return np.where(self.keys[idx] == keys, idx, self.keys.size)

    def log_likelihood(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(object_part (M,), relative_part (M, Y))`` of log P(keys | o, relative yaw
        class): the sum over the keys of log(lam P(k|o)), and of the entries' w."""
        idx, mult = np.unique(self.key_index(keys), return_counts=True)
        object_part = mult.astype(float) @ self.object_log_p[idx]
        seen = idx < self.keys.size
        idx, mult = idx[seen], mult[seen]
        start, stop = self.indptr[idx], self.indptr[idx + 1]
        lengths = stop - start
        total = int(lengths.sum())
        M, Y = len(self.objects), self.num_bins
        if total == 0:
            return object_part, np.zeros((M, Y))
        offsets = np.repeat(start - np.cumsum(lengths) + lengths, lengths) + np.arange(total)
        w = self.weights[offsets] * np.repeat(mult, lengths)
        rel = np.bincount(self.cells[offsets], weights=w, minlength=M * Y)
        return object_part, rel.reshape(M, Y)


def row_keys(db: Any, rows: np.ndarray, features: FeatureConfig, noise: NoiseConfig,
             rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``(keys (R, S, K), usable (R, S, K))`` of fresh noisy samples of ``rows``, drawn
    exactly as the object table draws them (one stream per object and database), keyed
    as a live grasp is (:func:`~haptic_drake.recognition.features.contact_family_keys`:
    every contact family of the method, K the sum of theirs, each key tagged with its
    row's action, so that the keys of a multi-action ring's actions never mix)."""
    from haptic_drake.recognition.observations import row_actions

    p, n = sample_noisy_contacts(db.position[rows], db.normal[rows], noise, rng)
    valid = np.broadcast_to(db.valid[rows][:, None, :], p.shape[:-1])
    actions = row_actions(db)[rows][:, None, None]
    found = contact_family_keys(p, n, valid, features, actions)
    if not found:
        raise PoseTableError(f"method {features.method!r} has no contact family: the pose "
                             "table keys contacts")
    if len(found) == 1:
        return found[0]
    return (np.concatenate([k for k, _ in found], axis=-1),
            np.concatenate([u for _, u in found], axis=-1))


def _circular_kernel(half_width_bins: float) -> tuple[np.ndarray, np.ndarray]:
    """Offsets and weights of a triangular kernel (summing to 1)."""
    w = int(np.floor(half_width_bins))
    offsets = np.arange(-w, w + 1)
    weights = 1.0 - np.abs(offsets) / (half_width_bins + 1.0)
    return offsets, weights / weights.sum()


def _symmetry(counts: np.ndarray, ratio: float) -> tuple[int, np.ndarray]:
    """n-fold symmetry from an object's key histograms (K_o, Y), and S(d) / ceiling."""
    a = counts / np.maximum(np.linalg.norm(counts, axis=0, keepdims=True), 1e-12)
    Y = a.shape[1]
    if Y < 3:
        return 1, np.ones(Y)
    # sim[d] = mean_b <a[:, b], a[:, b + d]>: an autocorrelation along the yaws.
    f = np.fft.rfft(a, axis=1)
    sim = np.fft.irfft((np.conj(f) * f).sum(axis=0), n=Y) / Y
    ceiling = 0.5 * (sim[1] + sim[-1])
    rel = sim / ceiling if ceiling > 0 else np.ones(Y)
    best = 1
    for n in range(2, Y + 1):
        if Y % n == 0 and np.all(rel[(Y // n) * np.arange(1, n)] >= ratio):
            best = n
    return best, rel


def build_pose_table(
    dbs: Sequence[Any], objects: Sequence[str], features: FeatureConfig, noise: NoiseConfig,
    seed: int = 0, config: PoseTableConfig | None = None,
) -> PoseTable:
    """Count every training row's keys by (object, relative yaw class), over every
    database (in :func:`~haptic_drake.data.training.training_order`, with the object
    table's noise streams), find each object's symmetry and weigh the entries."""
    from haptic_drake.data.training import is_ring, training_order

    config = config or PoseTableConfig()
    dbs = training_order(list(dbs))
    objects = tuple(objects)
    per_object: list[tuple[np.ndarray, np.ndarray]] = []  # keys, relative yaw deg
    ring_relative = []
    for name in objects:
        found_k, found_r = [], []
        for part, db in enumerate(dbs):
            if name not in db.objects:
                continue
            rows = np.flatnonzero(db.object_index == db.objects.index(name))
            if rows.size == 0:
                continue
            keys, usable = row_keys(db, rows, features, noise, object_rng(seed, name, part))
            rel = np.mod(db.yaw_deg[rows] - db.object_yaw_deg[rows], 360.0)
            if is_ring(db):
                ring_relative.append(rel)
            found_k.append(keys[usable])
            found_r.append(np.broadcast_to(rel[:, None, None], keys.shape)[usable])
        if not found_k:
            raise PoseTableError(f"the training databases have no grasps of {name}")
        per_object.append((np.concatenate(found_k), np.concatenate(found_r)))
    bin_deg = config.bin_deg or (ring_step_deg(np.concatenate(ring_relative))
                                 if ring_relative else 1.0)
    Y = _check_bins(bin_deg)
    M = len(objects)
    all_keys = np.unique(np.concatenate([k for k, _ in per_object]))
    K = all_keys.size
    if K == 0:
        raise PoseTableError("pose table: no training grasp produced a key")
    offsets, kernel = _circular_kernel(config.smooth_deg / bin_deg)
    symmetry = np.ones(M, dtype=np.int64)
    similarity = np.ones((M, Y))
    object_log_p = np.zeros((K + 1, M))
    entry_keys, entry_cells, entry_w = [], [], []
    for o, (keys, rel) in enumerate(per_object):
        kidx = np.searchsorted(all_keys, keys)
        b = np.mod(np.round(rel / bin_deg).astype(np.int64), Y)
        local, inv = np.unique(kidx, return_inverse=True)
        counts = np.zeros((local.size, Y))
        np.add.at(counts, (inv, b), 1.0)
        n, similarity[o] = _symmetry(counts, config.symmetry_ratio)
        symmetry[o] = n
        # The object's own frequency (Laplace-smoothed, as the naive-Bayes likelihood).
        per_key = counts.sum(axis=1)
        denom = per_key.sum() + config.smoothing * (K + 1)
        object_log_p[:, o] = np.log(config.background * config.smoothing / denom)
        object_log_p[local, o] = np.log(config.background * (per_key + config.smoothing) / denom)
        if n >= Y:
            continue  # one yaw class: nothing but the object's own frequency
        if n > 1:  # pool the symmetric yaws
            counts = sum(np.roll(counts, (Y // n) * k, axis=1) for k in range(n)) / n
        counts = sum(wk * np.roll(counts, int(dk), axis=1) for dk, wk in zip(offsets, kernel))
        totals = counts.sum(axis=0)
        p_cell = counts / np.maximum(totals, 1e-12)
        p_obj = (per_key + config.smoothing) / denom
        ratio = (1.0 - config.background) * p_cell / (config.background * p_obj[:, None])
        r, c = np.nonzero(counts > 1e-12)
        entry_keys.append(local[r])
        entry_cells.append((o * Y + c).astype(np.int32))
        entry_w.append(np.log1p(ratio[r, c]))
    if entry_keys:
        ek, ec, ew = (np.concatenate(x) for x in (entry_keys, entry_cells, entry_w))
    else:
        ek, ec, ew = (np.zeros(0, np.int64), np.zeros(0, np.int32), np.zeros(0))
    order = np.argsort(ek, kind="stable")
    indptr = np.zeros(K + 1, dtype=np.int64)
    np.cumsum(np.bincount(ek, minlength=K), out=indptr[1:])
    return PoseTable(objects, float(bin_deg), all_keys, indptr, ec[order], ew[order],
                     object_log_p, symmetry, similarity)
