"""Several grasp databases as one training set: their objects, their order, their models.

Why this module: the loops once trained on the first database's objects only, so that
``--train ring360 --train ycb20_ring360`` dropped fifteen objects without a word and the
result depended on the order of ``--train``; and they used databases made with other model
files than the installed ones without saying so. Here a training set is the union of its
databases' objects (each object's table built from every database that holds it), taken
in one canonical order, and its recorded model hashes are compared with the installed
files (:func:`model_mismatch`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from haptic_drake.data import provenance
from haptic_drake.data.digest import database_digest
from haptic_drake.errors import HapticDrakeError


class ModelMismatchError(HapticDrakeError):
    """A physics run whose installed model files differ from its training databases'."""


def is_ring(db: Any) -> bool:
    """Whether a database is a ring sweep (the active strategies' pose table)."""
    return str(db.metadata.get("pose_set", "")).startswith("ring")


def training_order(dbs: Sequence[Any]) -> list[Any]:
    """The databases in the order training takes them, whatever order they were given in:
    most objects first, then rings before other pose sets, then by content. The order
    fixes each database's noise stream and the objects' order, so ``--train A --train B``
    and ``--train B --train A`` train the same tables (and the committed ring + jittered
    ring keep their order: ring first)."""
    keyed = [((-len(db.objects), not is_ring(db), database_digest([db])), i, db)
             for i, db in enumerate(dbs)]
    return [db for _, _, db in sorted(keyed, key=lambda k: (k[0], k[1]))]


def training_objects(dbs: Sequence[Any]) -> tuple[str, ...]:
    """Every object any of the databases holds, once, in :func:`training_order`."""
    return tuple(dict.fromkeys(o for db in training_order(dbs) for o in db.objects))


def model_mismatch(named_dbs: Iterable[tuple[str, Any]],
                   installed: dict[str, str] | None = None) -> str | None:
    """One line saying which databases were made with other model files than the
    installed ones (``installed``; default: the installed models' hashes), naming the
    objects and the files; None when every file matches. Only the files a database's
    grasps depend on count (the hand's and its own objects'); a database that records no
    model hashes (an in-memory test double) is skipped."""
    if installed is None:
        installed = provenance.installed_model_hashes()
    parts, seen = [], set()
    for name, db in named_dbs:
        recorded = db.metadata.get("model_hashes")
        if name in seen or recorded is None:
            continue
        seen.add(name)
        files = provenance.mismatched_model_files(recorded, installed, db.objects)
        if files:
            diff = provenance.describe_model_mismatch(recorded, installed, db.objects)
            owners = ", ".join(provenance.model_file_owners(files))
            parts.append(f"{name}: {owners} ({diff})")
    if not parts:
        return None
    return ("the installed model files differ from those the recorded grasps were made with: "
            + "; ".join(parts))
