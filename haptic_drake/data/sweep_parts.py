"""A sweep's parts on disk: the chunks it is planned in, the finished grasps and chunks
under ``<out>.parts/``, and what ``--resume`` takes from them (refusing parts of another
sweep, with the reason)."""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from haptic_drake.data import provenance
from haptic_drake.data.database import METADATA_KEYS, GraspDatabase, GraspDatabaseError
from haptic_drake.data.database_load import load
from haptic_drake.errors import HapticDrakeError, OutputPathError, option

RESUME_KEYS = (*(k for k in METADATA_KEYS if k not in ("format", "package_version", "git_revision")),
               "actions")
"""Metadata that must agree between saved chunks and a resumed sweep (the package version
and git revision may move on: they do not change the numbers)."""


class SweepError(RuntimeError):
    """A sweep that could not finish; finished grasps are kept for ``resume=True``."""


class ResumeError(SweepError, HapticDrakeError):
    """What an earlier sweep left behind does not fit this one; nothing was run (bad input)."""



@dataclass(frozen=True)
class _Chunk:
    object_index: int
    object_id: str
    chunk_index: int
    start: int
    stop: int
    chunk_size: int

    @property
    def filename(self) -> str:
        return f"{self.object_index:03d}-{self.object_id}-{self.chunk_index:05d}.npz"

    def grasp_filename(self, pose_index: int) -> str:
        """The file of one finished grasp of this chunk, kept until the chunk is whole."""
        return f"{self.filename[:-4]}.{pose_index:06d}.npz"

    @property
    def part_metadata(self) -> dict[str, Any]:
        return {
            "object": self.object_id,
            "chunk": self.chunk_index,
            "start": self.start,
            "stop": self.stop,
            "chunk_size": self.chunk_size,
        }


GRASPS_DIR = "grasps"
"""Subfolder of the parts folder holding the finished grasps of chunks not yet whole."""


def parts_dir(out: str | os.PathLike) -> Path:
    """Where a sweep writing ``out`` keeps its finished chunks until it completes."""
    out = Path(out)
    return out.with_name(out.name + ".parts")


def _plan(objects: Sequence[str], num_poses: int, chunk_size: int) -> list[_Chunk]:
    return [
        _Chunk(k, obj, c, start, min(start + chunk_size, num_poses), chunk_size)
        for k, obj in enumerate(objects)
        for c, start in enumerate(range(0, num_poses, chunk_size))
    ]


def _describe_part(part: dict[str, Any]) -> str:
    start, stop = part.get("start"), part.get("stop")
    known = isinstance(start, int) and isinstance(stop, int)
    poses = f"poses {start}-{stop - 1}" if known else "poses ?"
    return (f"{part.get('object')} chunk {part.get('chunk')}, {poses}, "
            f"chunk size {part.get('chunk_size')}")


def _chunking_mismatch(
    path: Path, found: dict[str, Any], chunk: _Chunk | None, plan: list[_Chunk]
) -> str | None:
    """What differs between a saved part's chunk and this sweep's plan (None: nothing)."""
    expected = None if chunk is None else chunk.part_metadata
    if expected is not None and {k: found.get(k) for k in expected} == expected:
        return None
    size = plan[0].chunk_size
    if found.get("chunk_size") != size:
        return f"other chunking (chunk size {found.get('chunk_size')}, now {size})"
    if expected is None:
        return (
            f"other chunking ({path.name} holds {_describe_part(found)}, which is no chunk of "
            f"this sweep; its chunks are {plan[0].filename} to {plan[-1].filename})"
        )
    return (
        f"other chunking ({path.name} holds {_describe_part(found)}; "
        f"this sweep's chunk of that name is {_describe_part(expected)})"
    )


def _load_finished(
    parts: Path, plan: list[_Chunk], meta: dict[str, Any]
) -> tuple[dict[_Chunk, GraspDatabase], dict[_Chunk, dict[int, GraspDatabase]]]:
    """Finished chunks and the finished grasps of unfinished chunks of an earlier run,
    refusing any made with other settings."""
    grasps_dir = parts / GRASPS_DIR
    for folder in (parts, grasps_dir):  # an interrupted write: never a finished part
        for stale in folder.glob(".*.tmp"):
            stale.unlink(missing_ok=True)
    by_name = {c.filename: c for c in plan}
    done: dict[_Chunk, GraspDatabase] = {}
    partial: dict[_Chunk, dict[int, GraspDatabase]] = {}

    def read(path: Path) -> tuple[GraspDatabase, dict[str, Any]] | None:
        try:
            part = load(path, check=False)
        except GraspDatabaseError as e:
            warnings.warn(f"redoing unreadable chunk {path}: {e}", stacklevel=4)
            path.unlink(missing_ok=True)
            return None
        return part, (part.metadata.get("part") or {})

    def refuse_if_other(path: Path, part: GraspDatabase, found: dict[str, Any],
                        chunk: _Chunk | None) -> None:
        problems = provenance.describe_mismatch(part.metadata, meta, RESUME_KEYS)
        chunking = _chunking_mismatch(path, found, chunk, plan)
        # With the same chunk size, a chunk that is not this sweep's follows from the
        # objects or poses named above: say it only when nothing else explains it.
        other_size = found.get("chunk_size") != plan[0].chunk_size
        if chunking is not None and (not problems or other_size):
            problems.append(chunking)
        if problems:
            raise ResumeError(
                f"cannot resume: {path} was collected with "
                + "; ".join(problems)
                + f". Resume with the original settings, or delete {parts} to start over."
            )

    for path in sorted(parts.glob("*.npz")):
        got = read(path)
        if got is None:
            continue
        part, found = got
        chunk = by_name.get(path.name)
        refuse_if_other(path, part, found, chunk)
        assert chunk is not None
        done[chunk] = part
    for path in sorted(grasps_dir.glob("*.npz")):
        got = read(path)
        if got is None:
            continue
        part, found = got
        chunk = by_name.get(path.name.split(".")[0] + ".npz")
        refuse_if_other(path, part, found, chunk)
        assert chunk is not None
        pose_index = found.get("grasp")
        if chunk in done:  # the chunk was saved whole just before an interruption
            path.unlink(missing_ok=True)
        elif (len(part) != 1 or not isinstance(pose_index, int)
              or path.name != chunk.grasp_filename(pose_index)
              or not chunk.start <= pose_index < chunk.stop):
            warnings.warn(f"redoing unreadable grasp {path}: not one grasp of its chunk",
                          stacklevel=3)
            path.unlink(missing_ok=True)
        else:
            partial.setdefault(chunk, {})[pose_index] = part
    return done, partial


def _resume_finished(out: Path, meta: dict[str, Any]) -> GraspDatabase:
    """``resume`` of a sweep that already completed: check it fits, run nothing."""
    db = load(out, check=False)
    problems = provenance.describe_mismatch(db.metadata, meta, RESUME_KEYS)
    if problems:
        raise ResumeError(
            f"{out} is complete but was collected with "
            + "; ".join(problems)
            + f"; drop {option('resume')} to collect it again"
        )
    return db


def _refuse_overwrite(out: Path) -> None:
    """An existing output is replaced only when asked: a sweep is no way to lose a file."""
    try:
        what = f"a grasp database of {len(load(out, check=False))} grasps"
    except GraspDatabaseError:
        what = "a file that is not a grasp database"
    raise OutputPathError(
        f"{out} already exists ({what}); pass {option('force')} to replace it, "
        f"or choose another {option('out', None)}"
    )


def _has_saved_work(parts: Path) -> bool:
    return any(parts.glob("*.npz")) or any((parts / GRASPS_DIR).glob("*.npz"))
