"""The grasp sweep: every object x pose, in chunks, on any ``concurrent.futures.Executor``.

Each finished grasp is saved at once (atomically) under ``<out>.parts/grasps/``, and
gathered into one file per chunk under ``<out>.parts/`` when its chunk is whole, so an
interrupted or killed sweep resumes without redoing finished grasps, and the final file
appears only complete. Work goes to local spawned processes, to this process, or to any
executor (a Dask ``Client.get_executor()``), one grasp per task; workers only compute,
this process writes every file. One sweep at a time may write an output: the parts
folder is locked (:mod:`haptic_drake.data.lock`).

Everything a user can get wrong (objects, pose set, config, grasp function, output path,
an existing output, a sweep already running on it, the state of an earlier sweep) is
checked before the first grasp runs. A grasp whose simulation fails is data
(``sim_failure``); any other exception in a grasp is a bug and stops the sweep with its
traceback (:mod:`haptic_drake.failures`).
"""

from __future__ import annotations

import errno
import functools
import inspect
import os
import shutil
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from haptic_drake.catalog import catalog_record, resolve_objects
from haptic_drake.contact_types import GraspOutcome, GraspPose
from haptic_drake.data import provenance
from haptic_drake.data.database import (
    FORMAT_NAME,
    FORMAT_VERSION,
    GraspDatabase,
    check_database_file,
)
from haptic_drake.data.lock import folder_lock
from haptic_drake.data.poses import PoseSet, parse_pose_set, with_actions
from haptic_drake.errors import HapticDrakeError, UsageError, option
from haptic_drake.executors import executor_for
from haptic_drake.data.sweep_checks import (  # noqa: F401
    GraspFunctionError,
    _checked_outcome,
    _failure,
)
from haptic_drake.data.sweep_config import (  # noqa: F401 (the sweep's names, as before)
    APPROACH_CHOICES,
    _config_to_yaml,
    _physics_config,
    default_config_yaml,
    physics_config_yaml,
    sweep_actions,
    sweep_default_config,
    with_approach,
)
from haptic_drake.data.sweep_parts import (  # noqa: F401
    GRASPS_DIR,
    RESUME_KEYS,
    ResumeError,
    SweepError,
    _Chunk,
    _has_saved_work,
    _load_finished,
    _plan,
    _refuse_overwrite,
    _resume_finished,
    parts_dir,
)
from haptic_drake.failures import is_simulation_failure

DEFAULT_CHUNK_SIZE = 20
"""Grasps per chunk file: the unit of files in the parts folder (and of ``--resume``'s
settings check). Grasps are sent and saved one by one, so a crash loses only the grasps
in progress whatever the chunk size."""

GraspFn = Callable[[str, GraspPose, "str | None"], GraspOutcome]
"""``grasp_fn(object_id, pose, config_yaml) -> GraspOutcome``; top-level, so it pickles."""

class GraspSetupError(RuntimeError):
    """The grasp scene could not be built: aborts the sweep instead of failing every grasp."""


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
        except (HapticDrakeError, OSError, ImportError) as e:  # a model, config or install
            # that cannot be used; any other error building the scene is a bug: traceback
            raise GraspSetupError(
                f"cannot build the grasp scene for {object_id}: {type(e).__name__}: {e}"
            ) from e
        # Every grasp restarts from the default state and the contacts are read before
        # the release: skipping release and retreat changes no number and saves time.
        runner = functools.partial(grasp_runner.run, full_cycle=False)
        _RUNNERS[key] = runner
    return runner(pose)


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


# --------------------------------------------------------------------------- worker


@dataclass(frozen=True)
class ChunkResult:
    """What a worker sends back: the outcomes and what it ran with (to catch odd hosts)."""

    outcomes: list[GraspOutcome]
    drake_version: str | None
    models_digest: str


GRASP_BUG_NOTE = "haptic-drake: raised by the grasp function"
"""How an exception that a grasp function raised (a bug, not data) is marked, in a note
that survives the trip back from a worker process; the sweep re-raises it as it is."""


def run_chunk(
    object_id: str,
    poses: list[GraspPose],
    config_yaml: str | None,
    grasp_fn: GraspFn = drake_grasp,
) -> ChunkResult:
    """Run grasps of one object in this process (the unit of work sent to executors).

    A grasp whose simulation fails (Drake's solver gives up, or the function raises
    :class:`~haptic_drake.failures.SimulationFailure`) is recorded as ``sim_failure`` with
    the exception text. Any other exception is a bug and escapes with its traceback (a
    note names the grasp), as do a :class:`GraspSetupError` (nothing could run), a
    :class:`GraspFunctionError` (the function broke its contract) and a BaseException
    such as KeyboardInterrupt.
    """
    outcomes = []
    for pose in poses:
        try:
            result = grasp_fn(object_id, pose, config_yaml)
        except GraspSetupError:
            raise
        except Exception as e:
            if not is_simulation_failure(e):
                e.add_note(
                    f"{GRASP_BUG_NOTE} {provenance.function_name(grasp_fn)} for {object_id} "
                    f"at yaw {pose.yaw_deg:g} deg (only the simulator's own failures are "
                    "recorded as sim_failure; anything else is a bug and stops the sweep)"
                )
                raise
            outcomes.append(_failure(object_id, pose, e))
            continue
        outcomes.append(_checked_outcome(object_id, pose, result))
    # The files this chunk's grasps depend on (the hand's and its object's), as a database
    # is checked: regenerating another object's model does not stop a sweep.
    hashes = provenance.hashes_digest(
        provenance.object_model_hashes(provenance.installed_model_hashes(), [object_id]))
    return ChunkResult(outcomes, provenance.drake_version(), hashes)


def _is_grasp_bug(error: BaseException) -> bool:
    return any(str(n).startswith(GRASP_BUG_NOTE) for n in getattr(error, "__notes__", ()))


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
    force: bool = False,
    actions: Sequence[str] | None = None,
    approach: str | None = None,
) -> GraspDatabase:
    """Run every grasp of ``objects`` x ``poses`` x actions and write the database to ``out``.

    ``objects``: object and set names (``paper5``, ``ycb20``; see :func:`resolve_objects`);
    ``poses``: a spec or a PoseSet. Work goes to ``executor`` if given (any ``concurrent.futures.Executor``, e.g.
    a dask ``Client.get_executor()``), else to ``workers`` spawned local processes
    (``workers=1`` runs in this process). ``grasp_fn`` defaults to the Drake physics
    (:func:`drake_grasp`); ``config`` is YAML text or a GraspConfig (default: the physics
    grasp's default; None for a custom ``grasp_fn``). Each finished grasp is saved under
    :func:`parts_dir` at once (gathered into a file per chunk of ``chunk_size`` grasps);
    after an interruption, ``resume=True`` redoes only the missing grasps. An existing
    ``out`` is replaced only with ``force=True``; one sweep at a time may write ``out``
    (its parts folder is locked: see :mod:`haptic_drake.data.lock`).

    ``actions``: names of the config's actions (``scene.actions``) to grasp with at every
    pose, in that order (None: all; the physics' default has three); each pose is grasped
    with each action (pose index ``k * A + a`` for pose k of the set and action a of A),
    recorded in the rows' ``action_index`` and the metadata ``actions``. For a custom
    ``grasp_fn``, the names are recorded as they are (None: one action, no field).
    ``approach``: ``policy`` (the measured approach, the default) or ``per-object``
    (every object's own approach, for database studies); None: the config's.

    Bad input raises a :class:`~haptic_drake.errors.HapticDrakeError` (among them
    :class:`ResumeError`, :class:`~haptic_drake.data.lock.FolderLockedError`) before any
    grasp runs; :class:`SweepError` (finished grasps kept) means grasps failed to run; an
    exception the grasp function raised that is not a simulation failure (a bug) stops
    the sweep as it is, with its traceback (finished grasps kept).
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
    physics = grasp_fn is None
    if approach is not None:
        if not physics:
            raise UsageError("approach is for the physics grasp, not a custom grasp function")
        config = with_approach(config if config is not None and not isinstance(config, str)
                               else _physics_config(config), approach)
    config_yaml = _config_to_yaml(config, physics=physics, objects=object_ids)
    action_names = None if actions is None else [str(a) for a in actions]
    if physics:
        config_yaml, action_names = sweep_actions(config_yaml, object_ids, action_names)
    elif action_names is not None and (not action_names or len(set(action_names)) != len(action_names)):
        raise UsageError(f"actions must be one or more distinct names, got {action_names}")
    out = check_database_file(out)
    meta = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "objects": object_ids,
        "pose_set": pose_set.spec,
        **provenance.provenance(config_yaml, fn),
        **catalog_record(object_ids),  # a user catalogue's entries
    }
    if action_names is not None:
        meta["actions"] = action_names
        pose_set = with_actions(pose_set, len(action_names))
    parts = parts_dir(out)

    if resume and out.is_file() and not parts.exists():
        return _resume_finished(out, meta)
    if parts.exists() and not parts.is_dir():
        raise ResumeError(f"{parts} is in the way: the sweep keeps its chunks in that folder")
    if out.exists() and not force and not (resume and parts.is_dir()):
        _refuse_overwrite(out)  # (resuming a sweep that was started with force is fine)
    plan = _plan(object_ids, len(pose_set), chunk_size)
    parts.mkdir(exist_ok=True)
    with folder_lock(parts):
        try:
            # Checked again under the lock: another run may have finished `out` meanwhile.
            saved_work = _has_saved_work(parts)
            if not resume and saved_work:
                raise ResumeError(
                    f"{parts} holds an unfinished sweep; pass {option('resume')} to finish "
                    "it, or delete the folder to start over"
                )
            if out.exists() and not force and not saved_work:
                if not resume:
                    _refuse_overwrite(out)
                db = _resume_finished(out, meta)
                shutil.rmtree(parts, ignore_errors=True)
                return db
            done, partial = _load_finished(parts, plan, meta)
            _run(plan, done, partial, parts, meta, pose_set, config_yaml, fn, executor, workers,
                 progress)
        except BaseException:
            if not _has_saved_work(parts):  # nothing worth resuming: leave nothing behind
                shutil.rmtree(parts, ignore_errors=True)
            raise
        db = GraspDatabase.concatenate(object_ids, [done[c] for c in plan], meta)
        db.save(out)
        shutil.rmtree(parts, ignore_errors=True)
    return db


def _run(
    plan: list[_Chunk],
    done: dict[_Chunk, GraspDatabase],
    partial: dict[_Chunk, dict[int, GraspDatabase]],
    parts: Path,
    meta: dict[str, Any],
    pose_set: PoseSet,
    config_yaml: str | None,
    fn: GraspFn,
    executor: Executor | None,
    workers: int,
    progress: bool,
) -> None:
    """Run the grasps not saved yet, saving each as it ends (a chunk file once a chunk is
    whole, adding it to ``done``).

    The unit of work is one grasp, so that an interruption loses only the grasps in
    progress, never finished ones; a chunk is only the unit of files.
    """
    from tqdm.auto import tqdm

    todo = [
        (chunk, p)
        for chunk in plan
        if chunk not in done
        for p in range(chunk.start, chunk.stop)
        if p not in partial.get(chunk, {})
    ]
    total_grasps = sum(c.stop - c.start for c in plan)

    def expected_env(object_id: str) -> tuple[str | None, str]:
        hashes = provenance.object_model_hashes(meta["model_hashes"], [object_id])
        return meta["drake_version"], provenance.hashes_digest(hashes)

    def saved() -> int:
        return sum(len(p) for p in done.values()) + sum(len(g) for g in partial.values())

    bar = tqdm(
        total=total_grasps,
        initial=saved(),
        unit="grasp",
        desc="collect",
        disable=not progress,
        dynamic_ncols=True,
    )
    failed = sum(
        int(np.count_nonzero(p.status == "sim_failure"))
        for p in [*done.values(), *(g for gs in partial.values() for g in gs.values())]
    )
    grasps_dir = parts / GRASPS_DIR
    objects = meta["objects"]

    def accept(task: tuple[_Chunk, int], result: ChunkResult) -> None:
        nonlocal failed
        chunk, pose_index = task
        expected = expected_env(chunk.object_id)
        if (result.drake_version, result.models_digest) != expected:
            what = (
                f"Drake {result.drake_version} instead of {expected[0]}"
                if result.drake_version != expected[0]
                else "other model files (were they regenerated during the sweep?)"
            )
            raise SweepError(
                f"grasp {pose_index} of {chunk.object_id} ran with {what}; every worker "
                "needs the same installation as the process that started the sweep"
            )
        if len(result.outcomes) != 1:
            raise SweepError(
                f"a worker returned {len(result.outcomes)} grasps for grasp {pose_index} "
                f"of {chunk.object_id}"
            )
        grasp = GraspDatabase.from_outcomes(
            objects,
            [(chunk.object_index, pose_index, result.outcomes[0])],
            {**meta, "part": {**chunk.part_metadata, "grasp": pose_index}},
        )
        got = partial.setdefault(chunk, {})
        if len(got) + 1 < chunk.stop - chunk.start:
            grasp.save(grasps_dir / chunk.grasp_filename(pose_index))
            got[pose_index] = grasp
        else:  # the chunk is whole: one file for it, then its grasps' files go
            got[pose_index] = grasp
            whole = GraspDatabase.concatenate(
                objects, list(got.values()), {**meta, "part": chunk.part_metadata})
            whole.save(parts / chunk.filename)
            done[chunk] = whole
            del partial[chunk]
            for p in range(chunk.start, chunk.stop):
                (grasps_dir / chunk.grasp_filename(p)).unlink(missing_ok=True)
        failed += result.outcomes[0].status == "sim_failure"
        bar.set_postfix(failed=failed, refresh=False)
        bar.update(1)

    def args(task: tuple[_Chunk, int]) -> tuple[Any, ...]:
        chunk, pose_index = task
        return (chunk.object_id, [pose_set.poses[pose_index]], config_yaml, fn)

    def stop(error: BaseException) -> BaseException:
        """The exception to stop the sweep with (finished grasps are saved by now)."""
        if not isinstance(error, Exception):
            return error  # KeyboardInterrupt or SystemExit (also from inside a worker)
        where = (
            f"{saved()} of {total_grasps} grasps are saved in {parts}" if _has_saved_work(parts)
            else "no grasp had finished"
        )
        if _is_grasp_bug(error):  # a bug: its own type and traceback, with where things are
            error.add_note(f"the sweep stopped; {where}: fix the cause and rerun with "
                           f"{option('resume')}")
            return error
        if isinstance(error, OSError) and error.errno == errno.ENOSPC:
            return error  # a full disk, named by the save (GraspDatabase.save)
        return SweepError(_unfinished_message(error, where))

    grasps_dir.mkdir(exist_ok=True)
    try:
        if executor is None and workers == 1:
            for task in todo:
                try:
                    result = run_chunk(*args(task))
                except Exception as e:
                    raise stop(e) from (None if _is_grasp_bug(e) else e)
                accept(task, result)
        else:
            _run_on_executor(executor, workers, todo, args, accept, stop)
    finally:
        bar.close()


def _unfinished_message(error: BaseException, where: str) -> str:
    what = f"{type(error).__name__}: {error}"
    if type(error).__name__ == "BrokenProcessPool":
        what = f"a worker process died unexpectedly ({what})"
    return (
        f"sweep stopped: {what}. {where}; "
        f"fix the cause and rerun with {option('resume')} to finish the rest"
    )


def _run_on_executor(
    executor: Executor | None,
    workers: int,
    todo: list[tuple[_Chunk, int]],
    args: Callable[[tuple[_Chunk, int]], tuple[Any, ...]],
    accept: Callable[[tuple[_Chunk, int], ChunkResult], None],
    stop: Callable[[BaseException], BaseException],
) -> None:
    """Submit every grasp, save each as it finishes; at the first failure, save what has
    finished too and stop (a local pool's workers at once)."""
    with executor_for(executor, workers) as (pool, submitted):
        futures = {pool.submit(run_chunk, *args(t)): t for t in todo}
        submitted += futures
        accepted: set[Future] = set()

        def save_finished() -> None:
            """Save what has finished meanwhile, before the pool is stopped."""
            for future in futures:
                if future not in accepted and future.done() and not future.cancelled():
                    if future.exception() is None:
                        accepted.add(future)
                        accept(futures[future], future.result())

        error: BaseException | None = None
        try:
            for future in as_completed(futures):
                # exception(), not result(): re-raising one shared BrokenProcessPool per
                # future would pile up tracebacks.
                error = future.exception()
                if error is not None:
                    break
                accepted.add(future)
                accept(futures[future], future.result())
        except KeyboardInterrupt:
            save_finished()
            raise
        if error is None:
            return
        save_finished()
        stopping = stop(error)
        if stopping is error:
            raise error
        raise stopping from error
