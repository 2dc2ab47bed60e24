"""Provenance: what a grasp database records about how it was made, and how two differ.

A database is only comparable with another (or resumable) if the same Drake ran the same
model files with the same config and grasp function. This module gathers those facts
(Drake version, model-file hashes, config YAML, git revision) and turns a disagreement
into a phrase a user can act on. It knows nothing about the file format.
"""

from __future__ import annotations

import difflib
import functools
import hashlib
import importlib.metadata
import json
import subprocess
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from haptic_drake import __version__

MISMATCH_LABELS = {"pose_set": "pose set", "grasp_function": "grasp function"}


def drake_version() -> str | None:
    """Version of the Drake that runs the physics."""
    try:
        import pydrake

        version = getattr(pydrake, "__version__", None)
        if version:
            return str(version)
    except ImportError:
        pass
    try:
        return importlib.metadata.version("drake")
    except importlib.metadata.PackageNotFoundError:
        return None


@functools.lru_cache(maxsize=1)
def git_revision() -> str | None:
    """HEAD of the source checkout this package runs from, or None (e.g. an installed wheel)."""
    try:
        result = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    rev = result.stdout.strip()
    return rev if result.returncode == 0 and len(rev) == 40 else None


def installed_model_hashes() -> dict[str, str]:
    """SHA-256 of every installed model file (see :func:`haptic_drake.assets.locate.model_hashes`)."""
    from haptic_drake.assets.locate import model_hashes  # imports pydrake; keep lazy
    from haptic_drake.catalog import user_model_hashes

    return model_hashes() | user_model_hashes()  # a user catalogue's objects too


def hashes_digest(hashes: dict[str, str]) -> str:
    """One SHA-256 over a set of file hashes: cheap to send back from every worker."""
    return hashlib.sha256(json.dumps(hashes, sort_keys=True).encode()).hexdigest()


def function_name(fn: Callable[..., Any]) -> str:
    """``module:qualname``, the name a grasp function is recorded (and re-imported) by."""
    return f"{getattr(fn, '__module__', '?')}:{getattr(fn, '__qualname__', repr(fn))}"


def provenance(config_yaml: str | None, grasp_fn: Callable[..., Any]) -> dict[str, Any]:
    """The metadata that says how grasps were made (everything but the format and objects)."""
    return {
        "config_yaml": config_yaml,
        "grasp_function": function_name(grasp_fn),
        "drake_version": drake_version(),
        "model_hashes": installed_model_hashes(),
        "package_version": __version__,
        "git_revision": git_revision(),
    }


EARLIER_MODELS: dict[str, frozenset[str]] = {
    "ycb/054_softball/054_softball.sdf": frozenset(
        {"3771007f9d4aabd97a130fe6d1d5874b1a04db12283dc63933b8ba99dc3573c6"}),
    "ycb/055_baseball/055_baseball.sdf": frozenset(
        {"724fb7d0f41ab9e18a73296bc65bd679d9efbf5e8893390c3e2fc30c3a00efd9"}),
    "ycb/056_tennis_ball/056_tennis_ball.sdf": frozenset(
        {"f8aa05d39ce61b6aee82e34cf7f410839552c5d0575ddb5ea52bd24e83249c51"}),
}
"""Earlier versions of model files that databases recorded with them may still be used
with: the softball, baseball and tennis ball before their hydroelastic moduli were
sourced (1e7, 1e7 and 1e6 Pa; docs/physics.md, "Contact materials"). The paper setting's
databases (collected before, and not re-collected: their grasps of these three balls were
made with the earlier, softer moduli; docs/database.md) load without a mismatch; a grasp
of such a ball regenerated today differs from its row."""


def accepted_earlier(found: dict[str, str], expected: dict[str, str]) -> dict[str, str]:
    """``found`` with each accepted earlier hash (:data:`EARLIER_MODELS`) read as the
    ``expected`` one."""
    return {k: expected.get(k, v) if v in EARLIER_MODELS.get(k, ()) else v
            for k, v in found.items()}


def object_model_hashes(hashes: dict[str, str], objects: Iterable[str]) -> dict[str, str]:
    """The hashes of the files grasps of ``objects`` (YCB ids) depend on: the hand's and
    those objects' models (``ycb/<id>/...``). Another object's model is no concern of a
    database that does not hold it, so adding objects to the catalogue leaves every
    database made before valid."""
    keep = set(objects)
    return {k: v for k, v in hashes.items() if not k.startswith("ycb/") or k.split("/")[1] in keep}


def mismatched_model_files(
    found: dict[str, str], expected: dict[str, str], objects: Iterable[str] | None = None
) -> list[str]:
    """The model files (sorted) whose hashes differ or that only one side has; with
    ``objects``, only the files those objects' grasps depend on count."""
    found = accepted_earlier(found, expected)
    if objects is not None:
        objects = list(objects)
        found, expected = object_model_hashes(found, objects), object_model_hashes(expected, objects)
    return sorted(k for k in found.keys() | expected.keys() if found.get(k) != expected.get(k))


def model_file_owners(files: Iterable[str]) -> list[str]:
    """Whose model each file is: the YCB id (``ycb/<id>/...``) or ``the hand``, once each."""
    owners = (f.split("/")[1] if f.startswith("ycb/") and f.count("/") >= 2 else "the hand"
              for f in files)
    return list(dict.fromkeys(owners))


def describe_model_mismatch(
    found: dict[str, str], expected: dict[str, str], objects: Iterable[str] | None = None
) -> str | None:
    """Which model files changed, are not installed, or are missing (None if the same);
    with ``objects``, only the files those objects' grasps depend on count."""
    found = accepted_earlier(found, expected)
    if objects is not None:
        objects = list(objects)
        found, expected = object_model_hashes(found, objects), object_model_hashes(expected, objects)
    if found == expected:
        return None
    changed = sorted(k for k in found.keys() & expected.keys() if found[k] != expected[k])
    only_file = sorted(found.keys() - expected.keys())
    only_expected = sorted(expected.keys() - found.keys())

    def names(files: list[str]) -> str:
        return ", ".join(files[:8]) + (f" and {len(files) - 8} more" if len(files) > 8 else "")

    parts = []
    if changed:
        parts.append(f"changed: {names(changed)}")
    if only_file:
        parts.append(f"not installed: {names(only_file)}")
    if only_expected:
        parts.append(f"not in the file: {names(only_expected)}")
    return "; ".join(parts)


def describe_config_mismatch(found: str | None, expected: str | None) -> str:
    """The first differing lines of two config YAML texts, on one line."""
    diff = difflib.unified_diff(
        str(expected or "").splitlines(),
        str(found or "").splitlines(),
        "expected",
        "file",
        lineterm="",
        n=0,
    )
    shown = [line for line in diff if not line.startswith(("---", "+++", "@@"))][:12]
    return " | ".join(shown) or f"{found!r} vs {expected!r}"


def describe_mismatch(
    found: dict[str, Any], expected: dict[str, Any], keys: Iterable[str]
) -> list[str]:
    """One phrase per differing metadata key ("other models (changed: ...)", ...)."""
    problems = []
    for key in keys:
        a, b = found.get(key), expected.get(key)
        if key == "model_hashes":
            # Only the hand's and the found file's own objects' models count.
            diff = describe_model_mismatch(a or {}, b or {}, found.get("objects"))
            if diff is not None:
                problems.append(f"other models ({diff})")
            continue
        if a == b:
            continue
        if key == "config_yaml":
            problems.append(f"other config ({describe_config_mismatch(a, b)})")
        else:
            problems.append(f"other {MISMATCH_LABELS.get(key, key)} ({a!r}, expected {b!r})")
    return problems
