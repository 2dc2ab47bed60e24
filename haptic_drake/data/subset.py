"""A grasp database without some of its objects: the training of a leave-one-out run.

Why: to present an object as unknown, the recognizer must be trained without it (the
open-set protocol, ``identify --leave-out``). Taking the object's rows out of the training
databases gives exactly the table a database without the object would have given: each
object's noise stream depends on its own name and database only
(:func:`~haptic_drake.recognition.tables.object_rng`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from haptic_drake.catalog import resolve_object
from haptic_drake.errors import UnknownObjectError, UsageError


def without_objects(db: Any, objects: Sequence[str]) -> Any:
    """``db`` with every row of ``objects`` (YCB ids or aliases) taken out, the rest
    renumbered; ``db`` itself when it holds none of them. Every per-row field is cut,
    whatever fields the database format has (optional ones included)."""
    drop = {_ycb_id(o) for o in objects}
    if not drop & set(db.objects):
        return db
    keep_objects = tuple(o for o in db.objects if o not in drop)
    new_index = np.full(len(db.objects), -1, dtype=np.int64)
    for i, name in enumerate(db.objects):
        if name in keep_objects:
            new_index[i] = keep_objects.index(name)
    rows = new_index[np.asarray(db.object_index)] >= 0
    n = np.asarray(db.object_index).shape[0]
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(db):
        value = getattr(db, f.name)
        if f.name in ("objects", "metadata") or not isinstance(value, np.ndarray):
            continue
        if value.ndim >= 1 and value.shape[0] == n:
            changes[f.name] = value[rows]
    changes["object_index"] = new_index[np.asarray(db.object_index)[rows]].astype(
        db.object_index.dtype)
    return dataclasses.replace(db, objects=keep_objects, metadata=dict(db.metadata), **changes)


def only_objects(db: Any, objects: Sequence[str]) -> Any:
    """``db`` with the rows of ``objects`` (YCB ids or aliases) only, in the database's own
    object order: the grasps a ``collect`` of just those objects would have written (each
    grasp depends on its object, pose and config alone), without collecting them again."""
    keep = {_ycb_id(o) for o in objects}
    if not keep:
        raise UsageError("objects is empty: name at least one object to keep")
    missing = sorted(keep - set(db.objects))
    if missing:
        raise UnknownObjectError(
            f"the database has no grasps of {', '.join(missing)} (it holds {', '.join(db.objects)})")
    return without_objects(db, [o for o in db.objects if o not in keep])


def _ycb_id(name: str) -> str:
    try:
        return resolve_object(name).ycb_id
    except UnknownObjectError:
        return name
