"""Pose sets: which grasps a sweep runs, named by a short spec string.

A pose set is config, not data: the spec (``ring:360``, ``heldout:100:0``) is stored in
every grasp database, and :func:`parse_pose_set` rebuilds the same poses from it.

``ring:L``
    The paper's training ring: L hand yaws ``360 * k / L`` degrees, k = 0..L-1 (default
    L = 360, a 1 degree grid). The object sits at its nominal pose.
``heldout:N[:seed]``
    The pose-free test set: N grasps (default 100, seed 0) whose hand yaws lie off the
    1 degree training grid (at least :data:`HELDOUT_MIN_GRID_GAP_DEG` from any whole
    degree), with the object moved before each grasp by a random planar offset (uniform
    on a disc of radius :data:`HELDOUT_MAX_OFFSET` metres) and turned by a random angle
    about its vertical axis. Drawn with ``np.random.default_rng(seed)``, so a spec always
    means the same poses.
``jitter:L[:seed]``
    The ring with the object displaced: the L hand yaws of ``ring:L``, each with the
    object moved by a random planar offset (uniform on the same disc as the held-out set)
    and turned by a random angle (default L = 360, seed 1). Training on it as well as on
    the ring teaches the tables what a moved object feels like; its seed differs from the
    held-out set's so that no test grasp is also a training grasp.

Actions: a sweep grasps every pose of a set with every action of its action set
(:func:`with_actions`): A actions make ``A * len(set)`` grasps, pose ``k`` of the set
with action ``a`` at pose index ``k * A + a``, so the held-out set covers every action
at the same random yaws and placements. The spec names the set alone; the database's
metadata ``actions`` names the actions.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

import numpy as np

from haptic_drake.contact_types import GraspPose
from haptic_drake.errors import HapticDrakeError

DEFAULT_RING_SIZE = 360
DEFAULT_HELDOUT_SIZE = 100
DEFAULT_HELDOUT_SEED = 0
DEFAULT_JITTER_SEED = 1
HELDOUT_MAX_OFFSET = 0.005
"""Largest planar displacement of the object in the held-out set, metres (5 mm)."""
HELDOUT_MIN_GRID_GAP_DEG = 0.1
"""Held-out hand yaws stay at least this far (degrees) from every whole degree."""

_USAGE = (
    "expected 'ring[:L]' (L >= 1), 'heldout[:N[:seed]]' (N >= 1, seed >= 0) or "
    "'jitter[:L[:seed]]' (L >= 1, seed >= 0)"
)


class PoseSetError(HapticDrakeError, ValueError):
    """A pose set spec that cannot be parsed."""


@dataclass(frozen=True)
class PoseSet:
    """A named, reproducible list of grasp poses."""

    name: str
    """The kind: ``ring``, ``heldout`` or ``jitter``."""
    spec: str
    """Canonical spec with every default spelled out, e.g. ``ring:360``, ``heldout:100:0``."""
    poses: list[GraspPose]

    def __len__(self) -> int:
        return len(self.poses)


def ring_poses(num_yaws: int = DEFAULT_RING_SIZE) -> PoseSet:
    """The paper's ring: ``num_yaws`` hand yaws evenly spaced over a full turn."""
    if num_yaws < 1:
        raise PoseSetError(f"ring size must be >= 1, got {num_yaws}")
    poses = [GraspPose(yaw_deg=360.0 * k / num_yaws) for k in range(num_yaws)]
    return PoseSet("ring", f"ring:{num_yaws}", poses)


def heldout_poses(
    num_poses: int = DEFAULT_HELDOUT_SIZE,
    seed: int = DEFAULT_HELDOUT_SEED,
) -> PoseSet:
    """Held-out grasps: off-grid hand yaws and a randomly displaced, turned object.

    The draw order (yaws, offset radii, offset angles, object yaws) is part of the
    definition: changing it would silently change every held-out database.
    """
    if num_poses < 1:
        raise PoseSetError(f"held-out set size must be >= 1, got {num_poses}")
    if seed < 0:
        raise PoseSetError(f"held-out seed must be >= 0, got {seed}")
    rng = np.random.default_rng(seed)
    raw = rng.uniform(0.0, 360.0, num_poses)
    # Squeeze each draw's fraction into [gap, 1 - gap]: uniform over the allowed yaws.
    gap = HELDOUT_MIN_GRID_GAP_DEG
    whole = np.floor(raw)
    yaws = whole + gap + (1.0 - 2.0 * gap) * (raw - whole)
    poses = [
        GraspPose(yaw_deg=float(yaw), object_dx=dx, object_dy=dy, object_yaw_deg=oyaw)
        for yaw, (dx, dy, oyaw) in zip(yaws, _random_placements(rng, num_poses))
    ]
    return PoseSet("heldout", f"heldout:{num_poses}:{seed}", poses)


def _random_placements(rng: np.random.Generator, num_poses: int) -> list[tuple[float, float, float]]:
    """(dx, dy, object yaw deg) per pose: offsets uniform on the disc, yaws uniform."""
    radii = HELDOUT_MAX_OFFSET * np.sqrt(rng.uniform(0.0, 1.0, num_poses))  # uniform on the disc
    angles = rng.uniform(0.0, 2.0 * np.pi, num_poses)
    object_yaws = rng.uniform(0.0, 360.0, num_poses)
    return [
        (float(radii[i] * np.cos(angles[i])), float(radii[i] * np.sin(angles[i])),
         float(object_yaws[i]))
        for i in range(num_poses)
    ]


def jitter_poses(num_yaws: int = DEFAULT_RING_SIZE, seed: int = DEFAULT_JITTER_SEED) -> PoseSet:
    """The ring's hand yaws with the object randomly moved and turned before each grasp."""
    if num_yaws < 1:
        raise PoseSetError(f"jitter size must be >= 1, got {num_yaws}")
    if seed < 0:
        raise PoseSetError(f"jitter seed must be >= 0, got {seed}")
    placements = _random_placements(np.random.default_rng(seed), num_yaws)
    poses = [
        GraspPose(yaw_deg=360.0 * k / num_yaws, object_dx=dx, object_dy=dy, object_yaw_deg=oyaw)
        for k, (dx, dy, oyaw) in enumerate(placements)
    ]
    return PoseSet("jitter", f"jitter:{num_yaws}:{seed}", poses)


def with_actions(pose_set: PoseSet, num_actions: int) -> PoseSet:
    """Every pose of ``pose_set`` with each of ``num_actions`` actions (pose ``k``, action
    ``a`` at index ``k * num_actions + a``); the spec stays the set's."""
    if num_actions < 1:
        raise PoseSetError(f"need at least one action, got {num_actions}")
    if num_actions == 1:
        return pose_set
    poses = [replace(p, action_index=a) for p in pose_set.poses for a in range(num_actions)]
    return PoseSet(pose_set.name, pose_set.spec, poses)


def parse_pose_set(spec: str) -> PoseSet:
    """Build the pose set a spec names; raises :class:`PoseSetError` with the grammar."""
    text = spec.strip().lower() if isinstance(spec, str) else ""
    parts = text.split(":")
    if not all(re.fullmatch(r"\d+", p) for p in parts[1:]):
        raise PoseSetError(f"malformed pose set {spec!r}: {_USAGE}")
    args = [int(p) for p in parts[1:]]
    if parts[0] == "ring" and len(args) <= 1 and all(a >= 1 for a in args):
        return ring_poses(*args)
    if parts[0] == "heldout" and len(args) <= 2 and all(a >= 1 for a in args[:1]):
        return heldout_poses(*args)
    if parts[0] == "jitter" and len(args) <= 2 and all(a >= 1 for a in args[:1]):
        return jitter_poses(*args)
    raise PoseSetError(f"malformed pose set {spec!r}: {_USAGE}")
