"""The grasp database file: per-finger contacts of every (object, pose) grasp of a sweep.

File format (``format = "haptic_drake.grasp_database"``, ``format_version = 2``)
================================================================================

One ``.npz`` archive (``np.savez_compressed``), readable with ``np.load(path,
allow_pickle=False)``: every string is a numpy unicode array, nothing is pickled. Rows
are grasps, in object-major order (all poses of ``objects[0]``, then of ``objects[1]``,
...), poses in pose-set order. n = number of grasps, m = number of objects.

==================  ==========  =========  ==============================================
field               shape       dtype      meaning
==================  ==========  =========  ==============================================
``objects``         (m,)        unicode    YCB ids, e.g. ``025_mug``
``object_index``    (n,)        int32      row -> index into ``objects``
``pose_index``      (n,)        int32      row -> index into the pose set
``yaw_deg``         (n,)        float64    hand yaw about the vertical axis, degrees
``object_dx``       (n,)        float64    object's planar offset before the grasp, metres
``object_dy``       (n,)        float64    (world x, y; 0 on the ring)
``object_yaw_deg``  (n,)        float64    object's turn about its vertical axis, degrees
``position``        (n, 3, 3)   float64    contact point of finger F1, F2, F3 (rows) in the
                                           palm frame P, metres; NaN if not valid
``normal``          (n, 3, 3)   float64    unit outward object normal at the contact, in P;
                                           NaN if not valid
``force``           (n, 3)      float64    normal force object -> finger, newtons (>= 0);
                                           0 if not valid
``valid``           (n, 3)      bool       finger touches the object
``status``          (n,)        unicode    ``ok`` | ``no_contact`` | ``sim_failure``
``reason``          (n,)        unicode    why, when not ``ok`` (exception text for
                                           ``sim_failure``); may be empty
``X_PO``            (n, 4, 4)   float64    pose of the object frame O in the palm frame P
                                           when the contacts were read (metres); NaN on
                                           ``sim_failure``
``metadata``        ()          unicode    JSON object, see below
``read_time``       (n,)        float64    optional: when the contacts were read, s into
                                           the cycle, for a settled read (``cycle.settle``);
                                           NaN where unknown. Absent: the fixed read time
                                           of ``config_yaml`` (older files, the default)
``palm_height``     (n,)        float64    optional (v2): palm surface centre above the
                                           support at the read, metres; NaN unknown
``finger_joints``   (n, 3, 2)   float64    optional (v2): joint angles at the read, rad,
                                           F1, F2, F3 (rows) x proximal, distal; NaN unknown
``palm_contact``    (n,)        bool       optional (v2): the palm's face touched the object
``action_index``    (n,)        int32      optional (v2): row -> index into the metadata's
                                           ``actions``; absent: every row is action 0
==================  ==========  =========  ==============================================

The three hand-state fields come together (all or none): a sweep with the physics grasp
records them for every grasp (NaN and False on ``sim_failure``); files without them
(format version 1, every file made before them, or a grasp function that does not
measure them) load with the attributes None. Version 1 and 2 files both load; version 2
only adds optional fields and the optional metadata key ``actions``.

Metadata keys (:data:`METADATA_TYPES`): ``format``, ``format_version``, ``objects`` (same
as the field), ``pose_set`` (spec, see :mod:`haptic_drake.data.poses`), and the provenance
of :mod:`haptic_drake.data.provenance`: ``config_yaml``, ``grasp_function``,
``drake_version``, ``model_hashes``, ``package_version``, ``git_revision``; optionally
``actions`` (the action names, in index order: only with ``action_index``; absent: one
action, named by the pose set).

Frames: P is the Barrett palm frame (``models/barrett/README.md``); O is the object's model
frame (origin at the bottom centre of its footprint, +z up).

:func:`load` checks the structure and says clearly what is wrong (not a file, corrupt or
truncated archive, missing field, wrong metadata, other format version) and, with
``check=True``, that the file was made with the installed model files and the expected
config. The sweep that writes databases is :mod:`haptic_drake.data.sweep`. See
``docs/database.md``.
"""

from __future__ import annotations

import csv
import errno
import io
import json
import math
import os
import shutil
import warnings
import zipfile
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from haptic_drake import __version__
from haptic_drake.catalog import resolve_object
from haptic_drake.contact_types import (
    FINGER_NAMES,
    GRASP_STATUSES,
    FingerContacts,
    GraspOutcome,
    GraspPose,
    HandReading,
)
from haptic_drake.data import action_summary, provenance
from haptic_drake.errors import HapticDrakeError, OutputPathError
from haptic_drake.fileio import atomic_write

FORMAT_NAME = "haptic_drake.grasp_database"
FORMAT_VERSION = 2
"""The version written. Version 2 adds the optional hand-state and action fields."""
READABLE_VERSIONS = (1, 2)

_STATUS_DTYPE = f"<U{max(len(s) for s in GRASP_STATUSES)}"
_N = "n"
_M = "m"
FIELDS: dict[str, tuple[str, tuple[Any, ...]]] = {
    "objects": ("U", (_M,)),
    "object_index": ("i", (_N,)),
    "pose_index": ("i", (_N,)),
    "yaw_deg": ("f", (_N,)),
    "object_dx": ("f", (_N,)),
    "object_dy": ("f", (_N,)),
    "object_yaw_deg": ("f", (_N,)),
    "position": ("f", (_N, 3, 3)),
    "normal": ("f", (_N, 3, 3)),
    "force": ("f", (_N, 3)),
    "valid": ("b", (_N, 3)),
    "status": ("U", (_N,)),
    "reason": ("U", (_N,)),
    "X_PO": ("f", (_N, 4, 4)),
    "metadata": ("U", ()),
}
"""Every field of the file: dtype kind and shape (n grasps, m objects)."""
ARRAY_FIELDS = tuple(k for k in FIELDS if k not in ("objects", "metadata"))
"""The per-row fields (everything but ``objects`` and ``metadata``)."""
OPTIONAL_FIELDS: dict[str, tuple[str, tuple[Any, ...]]] = {
    "read_time": ("f", (_N,)),
    "palm_height": ("f", (_N,)),
    "finger_joints": ("f", (_N, 3, 2)),
    "palm_contact": ("b", (_N,)),
    "action_index": ("i", (_N,)),
}
"""Per-row fields a file may lack (it then loads with the attribute None)."""
HAND_FIELDS = ("palm_height", "finger_joints", "palm_contact")
"""The hand's reading at the read (:class:`~haptic_drake.contact_types.HandReading`):
present together or not at all."""
_UNKNOWN: dict[str, Any] = {"read_time": np.nan, "palm_height": np.nan,
                            "finger_joints": np.nan, "palm_contact": False, "action_index": 0}
"""What an optional field holds for a row that lacks it, when other rows have it."""
_OPTIONAL_DTYPES = {"read_time": float, "palm_height": float, "finger_joints": float,
                    "palm_contact": bool, "action_index": np.int32}

_STR, _OPT_STR = (str,), (str, type(None))
METADATA_TYPES: dict[str, tuple[type, ...]] = {
    "format": _STR,
    "format_version": (int,),
    "objects": (list,),
    "pose_set": _STR,
    "config_yaml": _OPT_STR,
    "grasp_function": _STR,
    "drake_version": _OPT_STR,
    "model_hashes": (dict,),
    "package_version": _STR,
    "git_revision": _OPT_STR,
}
"""Every metadata key and the JSON types its value may have."""
METADATA_KEYS = tuple(METADATA_TYPES)

CSV_COLUMNS: tuple[str, ...] = (
    "object", "pose_index", "yaw_deg", "object_dx", "object_dy", "object_yaw_deg",
    "finger", "valid", "px", "py", "pz", "nx", "ny", "nz", "force", "status", "reason",
)  # fmt: skip
CSV_ACTION_COLUMNS: tuple[str, ...] = ("action_index",)
"""Appended to the CSV when the database has ``action_index``."""
CSV_HAND_COLUMNS: tuple[str, ...] = ("palm_height", "proximal_joint", "distal_joint",
                                     "palm_contact")
"""Appended (after the action's) when it has the hand state: the grasp's palm height
(m), this finger's joint angles (rad) and whether the palm touched (1 or 0)."""


class GraspDatabaseError(HapticDrakeError):
    """A database file that cannot be used, with a message naming the file and the problem."""


def _disk_full(path: Path, needed: int) -> OSError:
    """One ENOSPC error naming the file, the space it needs at most and the space free."""
    def size(n: float) -> str:
        return f"{n / 1e3:.1f} kB" if n < 1e6 else f"{n / 1e6:.1f} MB"

    try:
        free = f"{size(shutil.disk_usage(path.parent).free)} free"
    except OSError:
        free = "free space unknown"
    message = (
        f"no space left on the device to write {path}: it needs up to {size(needed)} "
        f"(uncompressed), {free}"
    )
    return OSError(errno.ENOSPC, message, str(path))


DATABASE_SUFFIX = ".npz"


def check_output_file(path: str | os.PathLike) -> Path:
    """Refuse, before any work, a path that cannot become a file (a folder, a missing folder).

    Checking first means a long sweep never ends in a write that was bound to fail.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputPathError(f"{path} is a directory; give a file name to write")
    parent = path.parent
    if not parent.is_dir():
        existing = next((p for p in (parent, *parent.parents) if p.exists()), None)
        if existing is not None and not existing.is_dir():
            raise OutputPathError(f"cannot write {path}: {existing} is a file, not a directory")
        raise OutputPathError(f"cannot write {path}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputPathError(f"cannot write {path}: directory {parent} is not writable")
    return path


def check_database_file(path: str | os.PathLike) -> Path:
    """:func:`check_output_file` for a grasp database, whose name must end in ``.npz``:
    what it is (a numpy zip), what ``collect`` and ``db subset`` are documented to write
    and what a sweep's parts folder holds; ``y.txt`` would be a zip named as text."""
    path = check_output_file(path)  # a folder is named as one first
    if path.suffix != DATABASE_SUFFIX:
        raise OutputPathError(f"{path}: a grasp database is an {DATABASE_SUFFIX} file; "
                              f"give a file name ending in {DATABASE_SUFFIX}")
    return path


def _hand_fields(outcomes: Sequence[GraspOutcome]) -> dict[str, np.ndarray | None]:
    """The hand-state fields of these outcomes: None if none has a reading, else every
    row's (unknown where an outcome has none)."""
    if all(o.hand_reading is None for o in outcomes):
        return {k: None for k in HAND_FIELDS}
    n = len(outcomes)
    readings = [HandReading() if o.hand_reading is None else o.hand_reading for o in outcomes]
    return {
        "palm_height": np.array([r.palm_height for r in readings], dtype=float).reshape(n),
        "finger_joints": np.array([r.finger_joints for r in readings],
                                  dtype=float).reshape(n, 3, 2),
        "palm_contact": np.array([r.palm_contact for r in readings], dtype=bool).reshape(n),
    }


@dataclass(eq=False)
class GraspDatabase:
    """Every grasp of a sweep as flat arrays (see the module docstring for the format)."""

    objects: tuple[str, ...]
    object_index: np.ndarray
    pose_index: np.ndarray
    yaw_deg: np.ndarray
    object_dx: np.ndarray
    object_dy: np.ndarray
    object_yaw_deg: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    valid: np.ndarray
    status: np.ndarray
    reason: np.ndarray
    X_PO: np.ndarray
    metadata: dict[str, Any]
    read_time: np.ndarray | None = None
    """Optional (see the format): None when every grasp was read at the fixed time."""
    palm_height: np.ndarray | None = None
    """Optional (v2): (n,) palm surface centre above the support at the read, m."""
    finger_joints: np.ndarray | None = None
    """Optional (v2): (n, 3, 2) finger joint angles at the read, rad."""
    palm_contact: np.ndarray | None = None
    """Optional (v2): (n,) the palm touched the object."""
    action_index: np.ndarray | None = None
    """Optional (v2): (n,) the grasp action of each row (None: every row action 0)."""

    def __post_init__(self) -> None:
        self.objects = tuple(str(o) for o in self.objects)
        self.metadata = {**self.metadata, "objects": list(self.objects)}

    def __len__(self) -> int:
        return int(self.object_index.shape[0])

    # -- construction

    @classmethod
    def from_outcomes(
        cls,
        objects: Sequence[str],
        rows: Iterable[tuple[int, int, GraspOutcome]],
        metadata: dict[str, Any],
    ) -> GraspDatabase:
        """Pack ``(object_index, pose_index, outcome)`` rows, in the order given."""
        rows = list(rows)
        n = len(rows)
        out = [o for _, _, o in rows]
        return cls(
            objects=tuple(objects),
            object_index=np.array([r[0] for r in rows], dtype=np.int32).reshape(n),
            pose_index=np.array([r[1] for r in rows], dtype=np.int32).reshape(n),
            yaw_deg=np.array([o.pose.yaw_deg for o in out], dtype=float).reshape(n),
            object_dx=np.array([o.pose.object_dx for o in out], dtype=float).reshape(n),
            object_dy=np.array([o.pose.object_dy for o in out], dtype=float).reshape(n),
            object_yaw_deg=np.array([o.pose.object_yaw_deg for o in out], dtype=float).reshape(n),
            position=np.array([o.contacts.position for o in out], dtype=float).reshape(n, 3, 3),
            normal=np.array([o.contacts.normal for o in out], dtype=float).reshape(n, 3, 3),
            force=np.array([o.contacts.force for o in out], dtype=float).reshape(n, 3),
            valid=np.array([o.contacts.valid for o in out], dtype=bool).reshape(n, 3),
            status=np.array([o.status for o in out], dtype=_STATUS_DTYPE).reshape(n),
            reason=np.array([o.reason for o in out], dtype=str).reshape(n),
            X_PO=np.array([o.X_PO for o in out], dtype=float).reshape(n, 4, 4),
            metadata=dict(metadata),
            read_time=None if all(o.read_time is None for o in out) else np.array(
                [np.nan if o.read_time is None else o.read_time for o in out], dtype=float
            ).reshape(n),
            **_hand_fields(out),
            action_index=None if "actions" not in metadata else np.array(
                [o.pose.action_index for o in out], dtype=np.int32).reshape(n),
        )

    @classmethod
    def concatenate(
        cls, objects: Sequence[str], parts: Iterable[GraspDatabase], metadata: dict[str, Any]
    ) -> GraspDatabase:
        """Join parts (e.g. a sweep's chunks) in (object, pose) order, whatever their order."""
        parts = list(parts)
        fields = {k: np.concatenate([getattr(p, k) for p in parts]) for k in ARRAY_FIELDS}
        for name, (_, shape) in OPTIONAL_FIELDS.items():
            if any(getattr(p, name) is not None for p in parts):
                fields[name] = np.concatenate([
                    np.full((len(p), *shape[1:]), _UNKNOWN[name], dtype=_OPTIONAL_DTYPES[name])
                    if getattr(p, name) is None else getattr(p, name) for p in parts])
        order = np.lexsort((fields["pose_index"], fields["object_index"]))
        fields = {k: v[order] for k, v in fields.items()}
        fields["status"] = fields["status"].astype(_STATUS_DTYPE)
        return cls(objects=tuple(objects), metadata=dict(metadata), **fields)

    # -- access

    @property
    def model_hashes(self) -> dict[str, str]:
        return dict(self.metadata.get("model_hashes", {}))

    @property
    def pose_set_spec(self) -> str:
        return str(self.metadata.get("pose_set", ""))

    def pose(self, i: int) -> GraspPose:
        """The pose of row ``i``."""
        return GraspPose(
            float(self.yaw_deg[i]),
            float(self.object_dx[i]),
            float(self.object_dy[i]),
            float(self.object_yaw_deg[i]),
            int(self.action_index[i]) if self.action_index is not None else 0,
        )

    @property
    def actions(self) -> list[str]:
        """The action names in index order (metadata ``actions``; absent: one action,
        named by the pose set)."""
        return list(self.metadata.get("actions") or [self.pose_set_spec])

    def action_of(self) -> np.ndarray:
        """Every row's action index (zeros for a file without ``action_index``)."""
        if self.action_index is None:
            return np.zeros(len(self), dtype=np.int32)
        return np.asarray(self.action_index)

    def outcome(self, i: int) -> GraspOutcome:
        """Row ``i`` as the GraspOutcome the grasp produced."""
        contacts = FingerContacts(
            self.position[i].copy(),
            self.normal[i].copy(),
            self.force[i].copy(),
            self.valid[i].copy(),
        )
        return GraspOutcome(
            self.objects[int(self.object_index[i])],
            self.pose(i),
            contacts,
            str(self.status[i]),
            str(self.reason[i]),
            self.X_PO[i].copy(),
            None if self.read_time is None or np.isnan(self.read_time[i])
            else float(self.read_time[i]),
            self.hand_reading(i),
            None if self.action_index is None else int(self.action_index[i]),
        )

    @property
    def has_hand_state(self) -> bool:
        """Whether the rows carry the hand's reading (format version 2 fields)."""
        return self.palm_height is not None

    def hand_reading(self, i: int) -> HandReading | None:
        """The hand's reading of row ``i`` (None if the database has none)."""
        if not self.has_hand_state:
            return None
        return HandReading(float(self.palm_height[i]), self.finger_joints[i].copy(),
                           bool(self.palm_contact[i]))

    def rows_of(self, object_id: str) -> np.ndarray:
        """Row indices of one object (YCB id or alias), in pose order."""
        ycb_id = resolve_object(object_id).ycb_id if object_id not in self.objects else object_id
        if ycb_id not in self.objects:
            raise KeyError(f"{object_id!r} is not in this database ({', '.join(self.objects)})")
        return np.flatnonzero(self.object_index == self.objects.index(ycb_id))

    def equals(self, other: GraspDatabase, *, metadata: bool = True) -> bool:
        """Same objects, same numbers (NaN == NaN) and, optionally, same metadata."""
        if not isinstance(other, GraspDatabase) or self.objects != other.objects:
            return False
        for name in ARRAY_FIELDS:
            a, b = getattr(self, name), getattr(other, name)
            if a.shape != b.shape or a.dtype.kind != b.dtype.kind:
                return False
            if not np.array_equal(a, b, equal_nan=a.dtype.kind == "f"):
                return False
        for name in OPTIONAL_FIELDS:
            a, b = getattr(self, name), getattr(other, name)
            if (a is None) != (b is None) or (a is not None and not np.array_equal(
                    a, b, equal_nan=np.asarray(a).dtype.kind == "f")):
                return False
        return not metadata or self.metadata == other.metadata

    def model_mismatch(self, expected: dict[str, str]) -> str | None:
        """Which of the model files this database's grasps depend on (the hand's and its
        objects') differ from ``expected`` (None if none do)."""
        return provenance.describe_model_mismatch(self.model_hashes, expected, self.objects)

    # -- files

    def save(self, path: str | os.PathLike) -> Path:
        """Write the ``.npz`` atomically: readers see the old file or the whole new one."""
        self._check_shapes()
        path = check_database_file(path)
        version = self.metadata.get("format_version", FORMAT_VERSION)
        if any(getattr(self, k) is not None for k in OPTIONAL_FIELDS if k != "read_time"):
            version = max(version, 2) if isinstance(version, int) else FORMAT_VERSION
        meta = {
            **self.metadata,
            "format": FORMAT_NAME,
            "format_version": version,
            "objects": list(self.objects),
        }
        arrays: dict[str, np.ndarray] = {
            "objects": np.array(self.objects, dtype=str).reshape(len(self.objects)),
            "metadata": np.array(json.dumps(meta, sort_keys=True)),
        }
        for name in ARRAY_FIELDS:
            arrays[name] = np.asarray(getattr(self, name))
        for name in OPTIONAL_FIELDS:
            if getattr(self, name) is not None:
                arrays[name] = np.asarray(getattr(self, name), dtype=_OPTIONAL_DTYPES[name])
        arrays["reason"] = arrays["reason"].astype(str)
        arrays["status"] = arrays["status"].astype(str)
        try:
            return atomic_write(path, lambda f: np.savez_compressed(f, **arrays))
        except OSError as e:
            if e.errno != errno.ENOSPC:
                raise
            raise _disk_full(path, sum(a.nbytes for a in arrays.values())) from None

    def _check_shapes(self) -> None:
        n = len(self)
        present = [k for k in HAND_FIELDS if getattr(self, k) is not None]
        if present and len(present) != len(HAND_FIELDS):
            raise ValueError(f"hand-state fields come together: {', '.join(HAND_FIELDS)}; "
                             f"only {', '.join(present)} given")
        for name in (*ARRAY_FIELDS, *OPTIONAL_FIELDS):
            if getattr(self, name) is None:  # only an optional field may be None
                continue
            kind, shape = {**FIELDS, **OPTIONAL_FIELDS}[name]
            want = tuple(n if s == _N else s for s in shape)
            a = np.asarray(getattr(self, name))
            if a.shape != want or a.dtype.kind != kind:
                raise ValueError(
                    f"field {name}: shape {a.shape} dtype {a.dtype}, expected {want} {kind}"
                )

    def csv_columns(self) -> tuple[str, ...]:
        """The CSV header of this database: :data:`CSV_COLUMNS`, then the action's and the
        hand state's columns where it has them."""
        return (CSV_COLUMNS + (CSV_ACTION_COLUMNS if self.action_index is not None else ())
                + (CSV_HAND_COLUMNS if self.has_hand_state else ()))

    def to_csv(self, path: str | os.PathLike) -> Path:
        """One row per finger contact (metres, newtons, palm frame P), for other tools.

        NaN (invalid finger, unknown hand state) is written as an empty cell; ``valid``
        and ``palm_contact`` are 1 or 0; floats are written in full (shortest round-trip
        repr). The columns: :meth:`csv_columns`.
        """
        path = check_output_file(path)

        def num(v: float) -> str:
            return "" if math.isnan(v) else repr(float(v))

        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(self.csv_columns())
        actions, hand = self.action_index is not None, self.has_hand_state
        for i in range(len(self)):
            head = [
                self.objects[int(self.object_index[i])],
                int(self.pose_index[i]),
                num(self.yaw_deg[i]),
                num(self.object_dx[i]),
                num(self.object_dy[i]),
                num(self.object_yaw_deg[i]),
            ]
            for f, finger in enumerate(FINGER_NAMES):
                writer.writerow(
                    head
                    + [finger, int(bool(self.valid[i, f]))]
                    + [num(v) for v in self.position[i, f]]
                    + [num(v) for v in self.normal[i, f]]
                    + [num(self.force[i, f]), str(self.status[i]), str(self.reason[i])]
                    + ([int(self.action_index[i])] if actions else [])
                    + ([num(self.palm_height[i]), num(self.finger_joints[i, f, 0]),
                        num(self.finger_joints[i, f, 1]), int(bool(self.palm_contact[i]))]
                       if hand else [])
                )
        data = buf.getvalue().encode()
        return atomic_write(path, lambda fh: fh.write(data))

    # -- summary

    def info(self) -> dict[str, Any]:
        """Per object: grasps, fraction with all three fingers valid, and a count per status;
        with ``action_index``, the grasps and that fraction per action, also over all
        objects (``per_action``)."""
        per_object = []
        for k, name in enumerate(self.objects):
            rows = self.object_index == k
            count = int(np.count_nonzero(rows))
            statuses = self.status[rows].tolist()
            all_valid = np.all(self.valid[rows], axis=1)
            entry = {
                "object": name,
                "grasps": count,
                "all_valid_fraction": float(all_valid.mean()) if count else None,
                **{s: statuses.count(s) for s in GRASP_STATUSES},
            }
            if self.has_hand_state:
                entry.update(self._hand_summary(rows))
            if self.action_index is not None:
                counts = np.bincount(self.action_index[rows], minlength=len(self.actions))
                entry["grasps_per_action"] = [int(c) for c in counts]
                entry["all_valid_fraction_per_action"] = action_summary.fractions_per_action(
                    self, rows)
            per_object.append(entry)
        info = {"grasps": len(self), "objects": per_object, "metadata": dict(self.metadata)}
        if self.action_index is not None:
            info["per_action"] = action_summary.per_action(self)
        return info

    def _hand_summary(self, rows: np.ndarray) -> dict[str, Any]:
        """Per object: the palm height's range (m), the mean proximal angle per finger
        (rad) and the fraction of grasps with the palm touching, over the read grasps."""
        height = self.palm_height[rows]
        known = ~np.isnan(height)
        proximal = self.finger_joints[rows][known, :, 0]

        def value(a: np.ndarray) -> float | None:
            return float(a) if np.isfinite(a) else None

        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an object with no read grasp
            return {
                "palm_height_min": value(np.min(height[known])) if known.any() else None,
                "palm_height_max": value(np.max(height[known])) if known.any() else None,
                "proximal_mean": [value(v) for v in np.nanmean(proximal, axis=0)]
                if known.any() else [None, None, None],
                "palm_contact_fraction": float(self.palm_contact[rows][known].mean())
                if known.any() else None,
            }

    def format_info(
        self, installed_model_hashes: dict[str, str] | None = None, *, show_config: bool = True
    ) -> str:
        """:meth:`info` as text for a terminal; optionally compared to the installed models."""
        info = self.info()
        meta = info["metadata"]
        header = ("object", "grasps", "all 3 valid", "no_contact", "sim_failure")
        actions = self.metadata.get("actions")
        with_actions = f" x {len(actions)} actions ({', '.join(actions)})" if actions else ""
        lines = [
            f"grasps: {len(self)} ({len(self.objects)} objects, pose set {self.pose_set_spec}"
            f"{with_actions})",
            "{:<20} {:>6} {:>11} {:>10} {:>11}".format(*header),
        ]
        for o in info["objects"]:
            frac = (
                "-" if o["all_valid_fraction"] is None else f"{100 * o['all_valid_fraction']:.1f} %"
            )
            lines.append(
                f"{o['object']:<20} {o['grasps']:>6} {frac:>11} {o['no_contact']:>10} "
                f"{o['sim_failure']:>11}"
            )
        if self.has_hand_state:
            lines += ["hand state at the read (grasps read):",
                      "{:<20} {:>17} {:>28} {:>12}".format(
                          "object", "palm height (mm)", "mean proximal F1/F2/F3 (deg)",
                          "palm contact")]
            for o in info["objects"]:
                lo, hi = o["palm_height_min"], o["palm_height_max"]
                height = "-" if lo is None else f"{1e3 * lo:.1f}-{1e3 * hi:.1f}"
                proximal = " / ".join("-" if v is None else f"{math.degrees(v):.1f}"
                                      for v in o["proximal_mean"])
                touch = ("-" if o["palm_contact_fraction"] is None
                         else f"{100 * o['palm_contact_fraction']:.1f} %")
                lines.append(f"{o['object']:<20} {height:>17} {proximal:>28} {touch:>12}")
        if self.action_index is not None:
            lines.append(f"actions: {', '.join(self.actions)}")
            lines += action_summary.format_per_action(info, self.actions)
        hashes = self.model_hashes
        models = f"{len(hashes)} files, digest {provenance.hashes_digest(hashes)[:12]}"
        if installed_model_hashes is not None:
            diff = self.model_mismatch(installed_model_hashes)
            models += (
                "; match the installed models" if diff is None else f"; DIFFER from installed: {diff}"
            )
        lines += [
            f"format: {meta.get('format')} version {meta.get('format_version')}",
            f"drake: {meta.get('drake_version')}   package: {meta.get('package_version')}"
            f"   git: {meta.get('git_revision')}",
            f"grasp function: {meta.get('grasp_function')}",
            f"models: {models}",
        ]
        catalog = meta.get("catalog")  # a user catalogue's entries
        if isinstance(catalog, dict) and catalog.get("entries"):
            lines.append(f"catalogue: {catalog.get('file')} (entries of "
                         f"{', '.join(catalog['entries'])})")
        config = meta.get("config_yaml")
        if show_config and config is None:
            lines.append("config: none")
        elif show_config:
            lines.append("config:")
            lines += ["  " + line for line in str(config).rstrip().splitlines()]
        return "\n".join(lines)


def load(
    path: str | os.PathLike,
    *,
    expect_config_yaml: str | None = None,
    expect_model_hashes: dict[str, str] | None = None,
    check: bool = True,
) -> GraspDatabase:
    """Read a database, refusing any file that is not one, with a clear reason.

    Structure (fields, shapes, metadata, format version) is always checked. With
    ``check``, the model hashes must equal ``expect_model_hashes`` (default: the installed
    models) and, when ``expect_config_yaml`` is given, the config must equal it.
    """
    path = Path(path)
    arrays = _read_npz(path)
    meta = _parse_metadata(path, arrays["metadata"])
    db = _from_arrays(path, arrays, meta)
    if check:
        if expect_model_hashes is None:
            expect_model_hashes = provenance.installed_model_hashes()
        expected = {"model_hashes": expect_model_hashes, "config_yaml": expect_config_yaml}
        keys = ["model_hashes"] + (["config_yaml"] if expect_config_yaml is not None else [])
        problems = provenance.describe_mismatch(meta, expected, keys)
        if problems:
            raise GraspDatabaseError(
                f"{path}: made with "
                + "; ".join(problems)
                + _unknown_objects_hint(db.objects)
                + " (regenerate it with `haptic-drake collect`, or load with check=False)"
            )
    return db


def _installed_copy_hint(path: Path) -> str:
    """For a missing relative ``data/NAME`` that names a committed database (the README's
    paths, relative to the checkout's root): where the installed copy is."""
    from haptic_drake.data.defaults import default_path

    if path.is_absolute() or path.parts[:1] != ("data",) or len(path.parts) != 2:
        return ""
    installed = default_path(path.name)
    if not installed.is_file():
        return ""
    return (f" in {Path.cwd()} (data/ paths are relative to the repository's root); "
            f"the committed database is installed at {installed}")


def _unknown_objects_hint(objects: tuple[str, ...]) -> str:
    """Name the objects no catalogue in use knows (a user catalogue's, not given now)."""
    from haptic_drake.errors import HapticDrakeError

    unknown = []
    for name in objects:
        try:
            resolve_object(name)
        except HapticDrakeError:
            unknown.append(name)
    if not unknown:
        return ""
    return (f"; {', '.join(unknown)} not in any catalogue in use: give the catalogue file "
            "it was made with (--catalog FILE or HAPTIC_DRAKE_CATALOG)")


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    if not path.exists():
        raise GraspDatabaseError(f"{path}: no such file{_installed_copy_hint(path)}")
    if not path.is_file():
        raise GraspDatabaseError(f"{path}: not a file")
    try:
        with open(path, "rb") as f:
            magic = f.read(6)
        if magic.startswith(b"\x93NUMPY"):
            raise GraspDatabaseError(f"{path}: a single .npy array, not a grasp database (.npz)")
        if not magic.startswith((b"PK\x03\x04", b"PK\x05\x06")):
            what = "an empty file" if not magic else "not a .npz (zip) archive"
            raise GraspDatabaseError(f"{path}: not a grasp database: {what}")
        with np.load(path, allow_pickle=False) as npz:
            missing = [k for k in FIELDS if k not in npz.files]
            if missing:
                raise GraspDatabaseError(
                    f"{path}: not a grasp database, or damaged: "
                    f"missing field(s) {', '.join(missing)}"
                )
            return {k: npz[k] for k in (*FIELDS, *OPTIONAL_FIELDS) if k in npz.files}
    except GraspDatabaseError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError) as e:
        raise GraspDatabaseError(
            f"{path}: not a readable grasp database (corrupt or truncated .npz?): "
            f"{type(e).__name__}: {e}"
        ) from e


def _parse_metadata(path: Path, raw: np.ndarray) -> dict[str, Any]:
    try:
        meta = json.loads(str(raw[()]))
    except (ValueError, IndexError) as e:
        raise GraspDatabaseError(f"{path}: metadata is not valid JSON: {e}") from e
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
        got = meta.get("format") if isinstance(meta, dict) else type(meta).__name__
        raise GraspDatabaseError(
            f"{path}: not a grasp database (format {got!r}, expected {FORMAT_NAME!r})"
        )
    version = meta.get("format_version")
    if isinstance(version, bool) or version not in READABLE_VERSIONS:
        readable = " or ".join(str(v) for v in READABLE_VERSIONS)
        raise GraspDatabaseError(
            f"{path}: written in format version {version!r}; this "
            f"haptic_drake {__version__} reads version {readable} (regenerate it with "
            "`haptic-drake collect`, or use a matching haptic_drake)"
        )
    missing = [k for k in METADATA_KEYS if k not in meta]
    if missing:
        raise GraspDatabaseError(f"{path}: metadata lacks {', '.join(missing)}")
    for key, types in METADATA_TYPES.items():
        if not isinstance(meta[key], types) or isinstance(meta[key], bool):
            want = " or ".join("null" if t is type(None) else _JSON_NAMES[t] for t in types)
            raise GraspDatabaseError(
                f"{path}: metadata {key!r} is {_json_type(meta[key])}, expected {want}"
            )
    actions = meta.get("actions")
    if actions is not None and not (
            isinstance(actions, list) and actions and all(isinstance(a, str) for a in actions)):
        raise GraspDatabaseError(
            f"{path}: metadata 'actions' is {_json_type(actions)}, expected a non-empty "
            "list of action names (strings)")
    bad_hashes = [k for k, v in meta["model_hashes"].items() if not isinstance(v, str)]
    if bad_hashes:
        raise GraspDatabaseError(
            f"{path}: metadata 'model_hashes' must map file names to hash strings "
            f"(not for {', '.join(sorted(bad_hashes)[:3])})"
        )
    return meta


_JSON_NAMES = {str: "a string", int: "an integer", list: "a list", dict: "an object"}


def _json_type(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, float):
        return "a number"
    return _JSON_NAMES.get(type(value), type(value).__name__)


def _from_arrays(path: Path, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> GraspDatabase:
    n = int(arrays["object_index"].shape[0]) if arrays["object_index"].ndim == 1 else -1
    m = int(arrays["objects"].shape[0]) if arrays["objects"].ndim == 1 else -1
    for name, (kind, shape) in {**FIELDS, **OPTIONAL_FIELDS}.items():
        want = tuple(n if s == _N else m if s == _M else s for s in shape)
        if name not in arrays:  # an optional field (the required ones were checked)
            continue
        a = arrays[name]
        if a.dtype.kind != kind or a.shape != want:
            raise GraspDatabaseError(
                f"{path}: field {name!r} has dtype {a.dtype} and shape {a.shape}; "
                f"expected kind {kind!r} and shape {want}"
            )
    objects = tuple(str(o) for o in arrays["objects"])
    if list(objects) != list(meta["objects"]):
        raise GraspDatabaseError(f"{path}: metadata objects disagree with field 'objects'")
    if n and (arrays["object_index"].min() < 0 or arrays["object_index"].max() >= m):
        raise GraspDatabaseError(f"{path}: object_index out of range 0..{m - 1}")
    bad = sorted(set(arrays["status"].tolist()) - set(GRASP_STATUSES))
    if bad:
        raise GraspDatabaseError(f"{path}: unknown status values {bad}; known: {GRASP_STATUSES}")
    present = [k for k in HAND_FIELDS if k in arrays]
    if present and len(present) != len(HAND_FIELDS):
        missing = [k for k in HAND_FIELDS if k not in arrays]
        raise GraspDatabaseError(
            f"{path}: field(s) {', '.join(present)} without {', '.join(missing)}: the "
            "hand-state fields come together")
    if "action_index" in arrays and n:
        count = len(meta["actions"]) if isinstance(meta.get("actions"), list) else 1
        lo, hi = int(arrays["action_index"].min()), int(arrays["action_index"].max())
        if lo < 0 or hi >= count:
            raise GraspDatabaseError(
                f"{path}: field 'action_index' out of range 0..{count - 1} "
                f"(the metadata's actions), got {lo}..{hi}")
    return GraspDatabase(objects=objects, metadata=meta, **{k: arrays[k] for k in ARRAY_FIELDS},
                         **{k: arrays.get(k) for k in OPTIONAL_FIELDS})
