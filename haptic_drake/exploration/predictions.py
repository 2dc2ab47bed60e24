"""What each trained pose would show: the active strategies' look-up table.

For every object h of a ring database and every ring pose phi (a yaw with an action),
h's recorded grasp at phi is sampled with fresh noise exactly as a live grasp would be, and turned into P(Z | o)
over the recognizer's objects. Built once per (recognizer, ring, seed) and shared by
every trial.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from haptic_drake.errors import HapticDrakeError
from haptic_drake.exploration.strategies import GraspCandidates, PosePredictions
from haptic_drake.recognition.observations import reading_of_row, require_fields, row_actions
from haptic_drake.recognition.recognizer import Recognizer


def ring_rows(db: Any, objects: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """``(yaws_rad (L,), rows (M, L))``: each object's grasps on one common grid of
    candidates (with several actions: every action's yaws in turn, action-major; see
    :func:`ring_candidates` for the candidates' actions)."""
    candidates, rows = ring_candidates(db, objects)
    return candidates.yaws, rows


def ring_candidates(db: Any, objects: tuple[str, ...]) -> tuple[GraspCandidates, np.ndarray]:
    """``(candidates (C,), rows (M, C))``: for every action of the database (0, 1, ...)
    each object's grasps of that action sorted by yaw relative to the object, on one
    grid common to all objects."""
    actions = row_actions(db)
    grids, grid_actions = [], []
    for a in np.unique(actions) if actions.size else [0]:
        per_object = []
        for name in objects:
            if name not in db.objects:
                raise HapticDrakeError(f"the pose database has no grasps of {name}")
            rows = np.flatnonzero((db.object_index == db.objects.index(name)) & (actions == a))
            rows = rows[np.argsort(db.yaw_deg[rows] - db.object_yaw_deg[rows], kind="stable")]
            per_object.append(rows)
        grids.append(per_object)
        grid_actions.append(int(a))
    rows = None
    if all(len({len(g) for g in per_object}) == 1 for per_object in grids):
        rows = np.concatenate([np.array(per_object) for per_object in grids], axis=1)
    relative = None if rows is None else db.yaw_deg[rows] - db.object_yaw_deg[rows]
    if rows is None or rows.shape[1] == 0 or not np.allclose(relative, relative[0]):
        raise HapticDrakeError("active exploration needs a ring database: every object "
                               "grasped at the same hand yaws (with each action)")
    cand_actions = np.concatenate([np.full(len(per_object[0]), a, dtype=np.int64)
                                   for per_object, a in zip(grids, grid_actions)])
    return GraspCandidates(np.radians(relative[0]), cand_actions), rows


def ring_misses(db: Any, objects: tuple[str, ...]) -> np.ndarray:
    """``(C, M)``: whether each object's recorded grasp at each ring candidate (the order
    of :func:`ring_candidates`) had fewer than two valid fingers: a grasp that misses it
    (the tripod closes past the golf ball and the racquetball at every yaw)."""
    _, rows = ring_candidates(db, objects)
    return (np.asarray(db.valid)[rows].sum(axis=-1) < 2).T


def predict_pose_likelihoods(recognizer: Recognizer, db: Any, seed: int) -> PosePredictions:
    """P(Z(phi) | o) for every ring candidate phi (a yaw, with an action) and hypothesis
    h, with fresh noise (the hand reading's from a stream of its own)."""
    candidates, rows = ring_candidates(db, recognizer.objects)
    if recognizer.needs_hand:
        require_fields(db, recognizer.config.features.method, "the pose ring database")
    M, L = rows.shape
    rng = np.random.default_rng([int(seed), 7])
    hand_rng = np.random.default_rng([int(seed), 7, 1])
    uniform = np.full(M, 1.0 / M)
    out = np.empty((L, M, M))
    for h in range(M):
        for phi, r in enumerate(rows[h]):
            hand = reading_of_row(db, r) if recognizer.needs_hand else None
            lik = recognizer.grasp_likelihood(db.position[r], db.normal[r], db.valid[r], rng,
                                              hand, int(candidates.actions[phi]), hand_rng)
            out[phi, h] = uniform if lik is None else lik
    actions = candidates.actions if candidates.actions.any() else None
    return PosePredictions(candidates.yaws, out, actions)
