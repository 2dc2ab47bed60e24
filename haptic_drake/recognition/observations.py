"""What a grasp database row holds beyond its contacts: its action and its hand reading.

The fields are optional in a database (``action_index``, ``palm_height``,
``finger_joints``, ``palm_contact``; see ``docs/database.md``): a file without
``action_index`` has every row at action 0, and a file without the hand-state fields
cannot train or test a method that needs them (:func:`require_fields` says which field of
which database is missing). Pure numpy; works on any object with those attributes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from haptic_drake.contact_types import HandReading
from haptic_drake.errors import HapticDrakeError
from haptic_drake.recognition.config import HAND_FAMILIES, method_families

HAND_FIELDS: dict[str, str] = {"height": "palm_height", "joints": "finger_joints",
                               "palm": "palm_contact"}
"""The database field each hand-state family reads."""


class MissingHandStateError(HapticDrakeError):
    """A method needs a hand-state field that a database does not have."""


def hand_families(method: str) -> tuple[str, ...]:
    """The hand-state families of a method (``PN+height`` -> ``("height",)``)."""
    return tuple(f for f in method_families(method) if f in HAND_FAMILIES)


def contact_families(method: str) -> tuple[str, ...]:
    """The contact families of a method (``PN+height`` -> ``("PN",)``)."""
    return tuple(f for f in method_families(method) if f not in HAND_FAMILIES)


def missing_fields(db: Any, method: str) -> list[str]:
    """The hand-state fields ``method`` needs that ``db`` lacks (None: an older file)."""
    return [HAND_FIELDS[f] for f in hand_families(method)
            if getattr(db, HAND_FIELDS[f], None) is None]


def database_label(db: Any) -> str:
    """How an error names a database: its file when known, else its pose set."""
    path = getattr(db, "path", None) or db.metadata.get("path")
    return str(path) if path else f"the database of pose set {db.metadata.get('pose_set', '?')!r}"


def require_fields(db: Any, method: str, name: str | None = None) -> None:
    """Refuse a database that lacks a field ``method`` needs, naming both."""
    missing = missing_fields(db, method)
    if missing:
        raise MissingHandStateError(
            f"{name or database_label(db)} has no {', '.join(missing)} (recorded before the "
            f"hand-state fields existed): method {method} needs it; re-collect the database "
            "with `haptic-drake collect`, or choose a method of contact families only "
            "(PN, P, triangle)")


def row_actions(db: Any) -> np.ndarray:
    """``(n,)`` int64 action index of every row (all 0 without ``action_index``)."""
    actions = getattr(db, "action_index", None)
    n = int(np.asarray(db.object_index).shape[0])
    return np.zeros(n, dtype=np.int64) if actions is None else np.asarray(actions, np.int64)


def action_names(db: Any) -> list[str]:
    """The action names of a database in index order (metadata ``actions``; absent: one
    action, named by the pose set)."""
    names = db.metadata.get("actions")
    if names:
        return [str(a) for a in names]
    count = int(row_actions(db).max()) + 1 if len(row_actions(db)) else 1
    base = str(db.metadata.get("pose_set", "default"))
    return [base] if count == 1 else [f"action {a}" for a in range(count)]


def hand_arrays(db: Any, rows: np.ndarray | slice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(palm_height (r,), finger_joints (r, 3, 2), palm_contact (r,))`` of some rows;
    an absent field reads as unknown (NaN, NaN, False)."""
    n = np.asarray(db.object_index)[rows].shape[0]
    h, j, c = (getattr(db, f, None) for f in HAND_FIELDS.values())
    return (np.full(n, np.nan) if h is None else np.asarray(h, dtype=float)[rows],
            np.full((n, 3, 2), np.nan) if j is None else np.asarray(j, dtype=float)[rows],
            np.zeros(n, dtype=bool) if c is None else np.asarray(c, dtype=bool)[rows])


def reading_of_row(db: Any, row: int) -> HandReading:
    """Row ``row``'s hand reading (unknown where the database has no such field)."""
    h, j, c = hand_arrays(db, np.array([row]))
    return HandReading(float(h[0]), j[0].copy(), bool(c[0]))
