"""Reading a grasp database file: :func:`load` refuses any file that is not one (a
missing file, another archive, a damaged or older format, fields of the wrong shape,
metadata of the wrong type, model files other than the installed ones) with one clear
reason naming the file. The format is :mod:`haptic_drake.data.database`'s."""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from haptic_drake import __version__
from haptic_drake.catalog import resolve_object
from haptic_drake.contact_types import GRASP_STATUSES
from haptic_drake.data import provenance
from haptic_drake.data.database import (
    ARRAY_FIELDS,
    FIELDS,
    FORMAT_NAME,
    HAND_FIELDS,
    METADATA_KEYS,
    METADATA_TYPES,
    OPTIONAL_FIELDS,
    READABLE_VERSIONS,
    _M,
    _N,
    GraspDatabase,
    GraspDatabaseError,
)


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
