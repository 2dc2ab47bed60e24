"""The committed default databases, found from the installed package (never the working
directory): in a source checkout the top-level ``data/`` folder, in a wheel the package
``haptic_drake_data``.

Two settings (``SETTINGS``):

``policy`` (the default): grasped by the one approach policy every object shares (the palm
a fixed clearance above the measured top, ``haptic_drake.config.ApproachPolicy``) with
the three grasp actions (``spread0``, ``spread30``, ``tripod``):

- ``grasps_ycb20_ring120x3.npz``: the twenty objects of ``ycb20``, 120 hand yaws (3 deg)
  x 3 actions; the training ring and the active strategies' pose table.
- ``grasps_ycb20_heldout20x3.npz``: held-out test grasps (``heldout:20:0`` x 3 actions),
  off the yaw grid and with the object moved; never trained on.
- ``grasps_paper5_ring120x3.npz`` and ``grasps_paper5_heldout20x3.npz``: the paper's five
  objects' rows of those two (``haptic-drake db subset``), the databases of ``paper5``.

``paper``: the databases collected before the policy, each object grasped by its own
tuned approach (the hand told which object it holds), kept so that the paper's setting
and the results committed with it stay reproducible:

- ``grasps_ring360.npz``: the paper's training ring (``ring:360``); with
  ``grasps_jitter360.npz`` (the ring's yaws with the object moved and turned) the
  training; ``grasps_heldout100.npz`` the held-out test grasps.
- ``grasps_ycb20_ring360.npz`` and ``grasps_ycb20_heldout30.npz``: the same ring and
  held-out kinds of grasp for every object of ``ycb20``.

Either setting uses its ``ycb20`` databases whenever the objects asked for are not all in
``paper5``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import haptic_drake_data

from haptic_drake.catalog import OBJECT_SETS, resolve_objects

SETTINGS = ("policy", "paper")
"""policy: the shared approach policy over three actions (the default); paper: the
per-object approaches of the databases committed before it (see the module doc)."""
# The paper setting (per-object approaches).
RING = "grasps_ring360.npz"
JITTER = "grasps_jitter360.npz"
HELDOUT = "grasps_heldout100.npz"
PAPER_TRAIN = (RING, JITTER)
YCB20_RING = "grasps_ycb20_ring360.npz"
YCB20_HELDOUT = "grasps_ycb20_heldout30.npz"
# The policy setting (the default).
PAPER5_RING = "grasps_paper5_ring120x3.npz"
PAPER5_HELDOUT = "grasps_paper5_heldout20x3.npz"
YCB20_POLICY_RING = "grasps_ycb20_ring120x3.npz"
YCB20_POLICY_HELDOUT = "grasps_ycb20_heldout20x3.npz"
DEFAULT_TRAIN = (PAPER5_RING,)


def data_dir() -> Path:
    """The folder holding the committed databases."""
    return Path(haptic_drake_data.__file__).resolve().parent


def default_path(name: str) -> Path:
    """Path of one committed database."""
    return data_dir() / name


def _check_setting(setting: str) -> None:
    if setting not in SETTINGS:
        raise ValueError(f"unknown database setting {setting!r}; choose one of {', '.join(SETTINGS)}")


def default_train_paths(setting: str = "policy") -> list[Path]:
    """The default training databases of ``paper5``: the policy ring (``paper``: the
    paper's ring and jittered ring)."""
    _check_setting(setting)
    return [default_path(n) for n in (DEFAULT_TRAIN if setting == "policy" else PAPER_TRAIN)]


def needs_ycb20(objects: Sequence[str] | None) -> bool:
    """Whether the objects asked for (names or set names; none: the default set) reach
    beyond ``paper5``, so that only the ``ycb20`` databases hold them."""
    if not objects:
        return False
    return any(o.ycb_id not in OBJECT_SETS["paper5"] for o in resolve_objects(list(objects)))


def train_paths_for(objects: Sequence[str] | None, setting: str = "policy") -> list[Path]:
    """Default training databases for these objects: those of ``paper5``
    (:func:`default_train_paths`) when they are all among the paper's five, the ``ycb20``
    ring otherwise."""
    _check_setting(setting)
    if not needs_ycb20(objects):
        return default_train_paths(setting)
    return [default_path(YCB20_POLICY_RING if setting == "policy" else YCB20_RING)]


def test_paths_for(objects: Sequence[str] | None, setting: str = "policy") -> dict[str, Path]:
    """The named test sets (``ring``, ``heldout``) for these objects."""
    _check_setting(setting)
    ycb20 = needs_ycb20(objects)
    if setting == "policy":
        ring, heldout = ((YCB20_POLICY_RING, YCB20_POLICY_HELDOUT) if ycb20
                         else (PAPER5_RING, PAPER5_HELDOUT))
    else:
        ring, heldout = (YCB20_RING, YCB20_HELDOUT) if ycb20 else (RING, HELDOUT)
    return {"ring": default_path(ring), "heldout": default_path(heldout)}
