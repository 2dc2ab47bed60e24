"""The grasp sweep: every object x pose, in chunks, on any ``concurrent.futures.Executor``.

Each finished chunk is saved at once (atomically) under ``<out>.parts/``, so an
interrupted sweep resumes without redoing finished grasps, and the final file appears
only complete. Work goes to local spawned processes, to this process, or to any executor
(a Dask ``Client.get_executor()``); workers only compute, this process writes every file.

Everything a user can get wrong (objects, pose set, config, grasp function, output path,
the state of an earlier sweep) is checked before the first grasp runs.
"""

from __future__ import annotations

import functools
import inspect
import os
import shutil
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from haptic_drake.catalog import catalog_record, resolve_objects
from haptic_drake.contact_types import (
    GRASP_STATUSES,
    FingerContacts,
    GraspOutcome,
    GraspPose,
)
from haptic_drake.data import provenance
from haptic_drake.data.database import (
    FORMAT_NAME,
    FORMAT_VERSION,
    METADATA_KEYS,
    GraspDatabase,
    GraspDatabaseError,
    check_output_file,
    load,
)
from haptic_drake.data.poses import PoseSet, parse_pose_set
from haptic_drake.errors import HapticDrakeError, UsageError
from haptic_drake.executors import executor_for

DEFAULT_CHUNK_SIZE = 20
"""Grasps per chunk: small enough that a crash loses little, large enough to amortise
scheduling (a physics grasp takes ~1 s)."""
MAX_REASON_CHARS = 300
"""Reasons are truncated: fixed-width unicode arrays cost 4 bytes x longest x rows."""

GraspFn = Callable[[str, GraspPose, "str | None"], GraspOutcome]
"""``grasp_fn(object_id, pose, config_yaml) -> GraspOutcome``; top-level, so it pickles."""

RESUME_KEYS = tuple(k for k in METADATA_KEYS if k not in ("format", "package_version", "git_revision"))
"""Metadata that must agree between saved chunks and a resumed sweep (the package version
and git revision may move on: they do not change the numbers)."""


class SweepError(RuntimeError):
    """A sweep that could not finish; finished chunks are kept for ``resume=True``."""


class ResumeError(SweepError, HapticDrakeError):
    """What an earlier sweep left behind does not fit this one; nothing was run (bad input)."""


class GraspSetupError(RuntimeError):
    """The grasp scene could not be built: aborts the sweep instead of failing every grasp."""


class GraspFunctionError(HapticDrakeError, TypeError):
    """A grasp function that does not fit ``(object_id, pose, config_yaml) -> GraspOutcome``.

    Raised before the sweep for a function that cannot take those arguments, and during
    it (stopping the sweep, not recording a failed grasp) for one that returns anything
    but a GraspOutcome: that is a bug in the function, not a failed simulation.
    """


# --------------------------------------------------------------------------- grasp functions

_RUNNERS: dict[tuple[str, str | None], Callable[[GraspPose], GraspOutcome]] = {}
"""One GraspRunner's run per (object, config yaml) per process: building the diagram is slow."""


def drake_grasp(object_id: str, pose: GraspPose, config_yaml: str | None) -> GraspOutcome:
    """The physics grasp: a cached ``haptic_drake.sim.grasp.GraspRunner`` per object and config."""
    key = (object_id, config_yaml)
    runner = _RUNNERS.get(key)
    if runner is None:
        try:
            from haptic_drake.config import GraspConfig, load_config
            from haptic_drake.sim.grasp import GraspRunner

            config = None if config_yaml is None else load_config(GraspConfig, text=config_yaml)
            grasp_runner = GraspRunner(object_id, config)
        except Exception as e:
            raise GraspSetupError(
                f"cannot build the grasp scene for {object_id}: {type(e).__name__}: {e}"
            ) from e
        # Every grasp restarts from the default state and the contacts are read before
        # the release: skipping release and retreat changes no number and saves time.
        runner = functools.partial(grasp_runner.run, full_cycle=False)
        _RUNNERS[key] = runner
    return runner(pose)


def default_config_yaml(objects: Sequence[str] | None = None) -> str:
    """YAML of the physics grasp's default config (what a sweep without a config records),
    with the approaches of ``objects`` only (None: all)."""
    from haptic_drake.config import GraspConfig

    return physics_config_yaml(GraspConfig(), objects)


def physics_config_yaml(config: Any, objects: Sequence[str] | None) -> str:
    """A GraspConfig as the YAML a database records: its approaches cut down to the
    objects collected, so that tuning another object's approach leaves the database
    valid (what it records is exactly what its grasps used)."""
    from haptic_drake.config import dump_config

    if objects is not None:
        wanted = set(objects)
        keep = {k: v for k, v in config.scene.approaches.items() if k in wanted}
        config = replace(config, scene=replace(config.scene, approaches=keep))
    return dump_config(config)


def check_grasp_function(fn: Any) -> None:
    """Refuse, before any grasp, a function that cannot be called as a grasp function."""
    name = provenance.function_name(fn)
    if not callable(fn):
        raise GraspFunctionError(f"grasp function {name} is not callable")
    try:
        signature = inspect.signature(fn)
    except (TypeError, ValueError):  # no signature to check: its first result is checked
        return
    try:
        signature.bind("025_mug", GraspPose(0.0), None)
    except TypeError as e:
        raise GraspFunctionError(
            f"grasp function {name}{signature} cannot be called as "
            f"(object_id, pose, config_yaml) -> GraspOutcome: {e}"
        ) from None


def _config_to_yaml(config: Any, physics: bool, objects: Sequence[str]) -> str | None:
    """The config as the YAML to record; for the physics, validated (and canonical) first,
    with the approaches of ``objects`` only."""
    if config is None:
        return default_config_yaml(objects) if physics else None
    if not physics:
        if isinstance(config, str):
            return config  # a custom grasp function reads its own keys
        from haptic_drake.config import dump_config

        return dump_config(config)
    from haptic_drake.config import GraspConfig, load_config

    if isinstance(config, str):
        config = load_config(GraspConfig, text=config)
    return physics_config_yaml(config, objects)


# --------------------------------------------------------------------------- worker


@dataclass(frozen=True)
class ChunkResult:
    """What a worker sends back: the outcomes and what it ran with (to catch odd hosts)."""

    outcomes: list[GraspOutcome]
    drake_version: str | None
    models_digest: str


def _checked_outcome(object_id: str, pose: GraspPose, outcome: Any) -> GraspOutcome:
    where = f"for {object_id} at yaw {pose.yaw_deg:g} deg"
    if not isinstance(outcome, GraspOutcome):
        raise GraspFunctionError(
            f"the grasp function returned {type(outcome).__name__} {where}, not a GraspOutcome"
        )
    if outcome.status not in GRASP_STATUSES:
        raise GraspFunctionError(
            f"the grasp function returned unknown status {outcome.status!r} {where}"
        )
    c = outcome.contacts
    arrays = {
        "position": (np.asarray(c.position, dtype=float), (3, 3)),
        "normal": (np.asarray(c.normal, dtype=float), (3, 3)),
        "force": (np.asarray(c.force, dtype=float), (3,)),
        "valid": (np.asarray(c.valid, dtype=bool), (3,)),
        "X_PO": (np.asarray(outcome.X_PO, dtype=float), (4, 4)),
    }
    for name, (a, shape) in arrays.items():
        if a.shape != shape:
            raise GraspFunctionError(
                f"the grasp function returned {name} of shape {a.shape} {where}, expected {shape}"
            )
    contacts = FingerContacts(*(arrays[k][0] for k in ("position", "normal", "force", "valid")))
    # The row records the requested pose; the object's actual pose is in X_PO.
    reason = str(outcome.reason)[:MAX_REASON_CHARS]
    return GraspOutcome(object_id, pose, contacts, outcome.status, reason, arrays["X_PO"][0])


def _failure(object_id: str, pose: GraspPose, error: BaseException) -> GraspOutcome:
    reason = f"{type(error).__name__}: {error}"[:MAX_REASON_CHARS]
    return GraspOutcome(object_id, pose, FingerContacts(), "sim_failure", reason)


def run_chunk(
    object_id: str,
    poses: list[GraspPose],
    config_yaml: str | None,
    grasp_fn: GraspFn = drake_grasp,
) -> ChunkResult:
    """Run one chunk of grasps in this process (the unit of work sent to executors).

    A grasp that raises is recorded as ``sim_failure`` with the exception text; only a
    :class:`GraspSetupError` (nothing could run), a :class:`GraspFunctionError` (the
    function broke its contract) or a BaseException such as KeyboardInterrupt escapes.
    """
    outcomes = []
    for pose in poses:
        try:
            result = grasp_fn(object_id, pose, config_yaml)
        except GraspSetupError:
            raise
        except Exception as e:
            outcomes.append(_failure(object_id, pose, e))
            continue
        outcomes.append(_checked_outcome(object_id, pose, result))
    # The files this chunk's grasps depend on (the hand's and its object's), as a database
    # is checked: regenerating another object's model does not stop a sweep.
    hashes = provenance.hashes_digest(
        provenance.object_model_hashes(provenance.installed_model_hashes(), [object_id]))
    return ChunkResult(outcomes, provenance.drake_version(), hashes)


# --------------------------------------------------------------------------- plan and resume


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

    @property
    def part_metadata(self) -> dict[str, Any]:
        return {
            "object": self.object_id,
            "chunk": self.chunk_index,
            "start": self.start,
            "stop": self.stop,
            "chunk_size": self.chunk_size,
        }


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


def _load_finished(
    parts: Path, plan: list[_Chunk], meta: dict[str, Any]
) -> dict[_Chunk, GraspDatabase]:
    """Finished chunks of an earlier run, refusing any made with other settings."""
    for stale in parts.glob(".*.tmp"):  # a write that was interrupted: never a finished chunk
        stale.unlink(missing_ok=True)
    by_name = {c.filename: c for c in plan}
    done: dict[_Chunk, GraspDatabase] = {}
    for path in sorted(parts.glob("*.npz")):
        try:
            part = load(path, check=False)
        except GraspDatabaseError as e:
            warnings.warn(f"redoing unreadable chunk {path}: {e}", stacklevel=3)
            path.unlink(missing_ok=True)
            continue
        problems = provenance.describe_mismatch(part.metadata, meta, RESUME_KEYS)
        chunk = by_name.get(path.name)
        found = part.metadata.get("part") or {}
        if chunk is None or found != chunk.part_metadata:
            problems.append(
                f"other chunking (chunk size {found.get('chunk_size')}, now {plan[0].chunk_size})"
            )
        if problems:
            raise ResumeError(
                f"cannot resume: {path} was collected with "
                + "; ".join(problems)
                + f". Resume with the original settings, or delete {parts} to start over."
            )
        done[chunk] = part
    return done


def _resume_finished(out: Path, meta: dict[str, Any]) -> GraspDatabase:
    """``resume`` of a sweep that already completed: check it fits, run nothing."""
    db = load(out, check=False)
    problems = provenance.describe_mismatch(db.metadata, meta, RESUME_KEYS)
    if problems:
        raise ResumeError(
            f"{out} is complete but was collected with "
            + "; ".join(problems)
            + "; drop --resume to collect it again"
        )
    return db


# --------------------------------------------------------------------------- sweep


def collect(
    objects: str | Sequence[str],
    poses: str | PoseSet,
    out: str | os.PathLike,
    *,
    executor: Executor | None = None,
    workers: int = 1,
    resume: bool = False,
    grasp_fn: GraspFn | None = None,
    config: Any = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    progress: bool = True,
) -> GraspDatabase:
    """Run every grasp of ``objects`` x ``poses`` and write the database to ``out``.

    ``objects``: object and set names (``paper5``, ``ycb20``; see :func:`resolve_objects`);
    ``poses``: a spec or a PoseSet. Work goes to ``executor`` if given (any ``concurrent.futures.Executor``, e.g.
    a dask ``Client.get_executor()``), else to ``workers`` spawned local processes
    (``workers=1`` runs in this process). ``grasp_fn`` defaults to the Drake physics
    (:func:`drake_grasp`); ``config`` is YAML text or a GraspConfig (default: the physics
    grasp's default; None for a custom ``grasp_fn``). Each finished chunk is saved under
    :func:`parts_dir` at once; after an interruption, ``resume=True`` redoes only the
    missing chunks.

    Bad input raises a :class:`~haptic_drake.errors.HapticDrakeError` (among them
    :class:`ResumeError`) before any grasp runs; :class:`SweepError` (chunks kept) means
    chunks failed to run.
    """
    if chunk_size < 1:
        raise UsageError(f"chunk size must be >= 1, got {chunk_size}")
    if workers < 1:
        raise UsageError(f"workers must be >= 1, got {workers}")
    names = objects if isinstance(objects, str) else list(objects)
    object_ids = [o.ycb_id for o in resolve_objects(names)]
    if not object_ids or len(set(object_ids)) != len(object_ids):
        raise UsageError(f"need one or more distinct objects, got {object_ids}")
    pose_set = poses if isinstance(poses, PoseSet) else parse_pose_set(poses)
    fn: GraspFn = grasp_fn if grasp_fn is not None else drake_grasp
    check_grasp_function(fn)
    config_yaml = _config_to_yaml(config, physics=grasp_fn is None, objects=object_ids)
    out = check_output_file(out)
    meta = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "objects": object_ids,
        "pose_set": pose_set.spec,
        **provenance.provenance(config_yaml, fn),
        **catalog_record(object_ids),  # a user catalogue's entries (issue 16)
    }
    parts = parts_dir(out)

    if resume and out.is_file() and not parts.exists():
        return _resume_finished(out, meta)
    if parts.exists() and not parts.is_dir():
        raise ResumeError(f"{parts} is in the way: the sweep keeps its chunks in that folder")
    if parts.exists() and not resume and any(parts.glob("*.npz")):
        raise ResumeError(
            f"{parts} holds an unfinished sweep; pass resume=True (--resume) to finish it, "
            "or delete the folder to start over"
        )
    plan = _plan(object_ids, len(pose_set), chunk_size)
    parts.mkdir(exist_ok=True)
    try:
        done = _load_finished(parts, plan, meta)
        _run(plan, done, parts, meta, pose_set, config_yaml, fn, executor, workers, progress)
    except BaseException:
        if not any(parts.glob("*.npz")):  # nothing worth resuming: leave nothing behind
            shutil.rmtree(parts, ignore_errors=True)
        raise
    db = GraspDatabase.concatenate(object_ids, [done[c] for c in plan], meta)
    db.save(out)
    shutil.rmtree(parts, ignore_errors=True)
    return db


def _run(
    plan: list[_Chunk],
    done: dict[_Chunk, GraspDatabase],
    parts: Path,
    meta: dict[str, Any],
    pose_set: PoseSet,
    config_yaml: str | None,
    fn: GraspFn,
    executor: Executor | None,
    workers: int,
    progress: bool,
) -> None:
    """Run the chunks not in ``done``, saving each (and adding it to ``done``) as it ends."""
    from tqdm.auto import tqdm

    todo = [c for c in plan if c not in done]
    def expected_env(object_id: str) -> tuple[str | None, str]:
        hashes = provenance.object_model_hashes(meta["model_hashes"], [object_id])
        return meta["drake_version"], provenance.hashes_digest(hashes)

    bar = tqdm(
        total=sum(c.stop - c.start for c in plan),
        initial=sum(len(p) for p in done.values()),
        unit="grasp",
        desc="collect",
        disable=not progress,
        dynamic_ncols=True,
    )
    failed = sum(int(np.count_nonzero(p.status == "sim_failure")) for p in done.values())

    def accept(chunk: _Chunk, result: ChunkResult) -> None:
        nonlocal failed
        expected = expected_env(chunk.object_id)
        if (result.drake_version, result.models_digest) != expected:
            what = (
                f"Drake {result.drake_version} instead of {expected[0]}"
                if result.drake_version != expected[0]
                else "other model files (were they regenerated during the sweep?)"
            )
            raise SweepError(
                f"chunk {chunk.filename} ran with {what}; every worker needs the same "
                "installation as the process that started the sweep"
            )
        if len(result.outcomes) != chunk.stop - chunk.start:
            raise SweepError(
                f"a worker returned {len(result.outcomes)} grasps for {chunk.filename}"
            )
        rows = [(chunk.object_index, chunk.start + i, o) for i, o in enumerate(result.outcomes)]
        objects = meta["objects"]
        part = GraspDatabase.from_outcomes(objects, rows, {**meta, "part": chunk.part_metadata})
        part.save(parts / chunk.filename)
        done[chunk] = part
        failed += sum(o.status == "sim_failure" for o in result.outcomes)
        bar.set_postfix(failed=failed, refresh=False)
        bar.update(len(rows))

    def args(chunk: _Chunk) -> tuple[Any, ...]:
        return (chunk.object_id, pose_set.poses[chunk.start : chunk.stop], config_yaml, fn)

    try:
        if executor is None and workers == 1:
            for chunk in todo:
                try:
                    result = run_chunk(*args(chunk))
                except Exception as e:
                    raise SweepError(_unfinished_message(e, len(done), len(plan), parts)) from e
                accept(chunk, result)
        else:
            _run_on_executor(executor, workers, todo, args, accept, len(plan), done, parts)
    finally:
        bar.close()


def _unfinished_message(error: BaseException, saved: int, total: int, parts: Path) -> str:
    what = f"{type(error).__name__}: {error}"
    if type(error).__name__ == "BrokenProcessPool":
        what = f"a worker process died unexpectedly ({what})"
    return (
        f"sweep stopped: {what}. {saved} of {total} chunks are saved in {parts}; "
        "fix the cause and rerun with resume=True (--resume) to finish the rest"
    )


def _run_on_executor(
    executor: Executor | None,
    workers: int,
    todo: list[_Chunk],
    args: Callable[[_Chunk], tuple[Any, ...]],
    accept: Callable[[_Chunk, ChunkResult], None],
    total: int,
    done: dict[_Chunk, GraspDatabase],
    parts: Path,
) -> None:
    """Submit every chunk, save each as it finishes, and report failures at the end."""
    with executor_for(executor, workers) as (pool, submitted):
        futures = {pool.submit(run_chunk, *args(c)): c for c in todo}
        submitted += futures
        errors: list[BaseException] = []
        for future in as_completed(futures):
            # exception(), not result(): re-raising one shared BrokenProcessPool per future
            # would pile up tracebacks. Keep going: every finished chunk is worth saving.
            error = future.exception()
            if error is None:
                try:
                    accept(futures[future], future.result())
                except Exception as e:
                    error = e
            if error is not None:
                if not isinstance(error, Exception):
                    raise error  # KeyboardInterrupt or SystemExit inside a worker
                errors.append(error)
        if errors:
            raise SweepError(_unfinished_message(errors[0], len(done), total, parts)) from errors[0]
