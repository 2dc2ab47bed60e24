"""What a worker process runs: one :class:`TrialTask` on cached trained recognizers.

Training (the key table and, for the active strategies, a prediction for every pose)
costs far more than a trial, so each process keeps the last few trainings, keyed by
everything they are made from, and one replay runner per (training, exploration).
Databases are loaded from their paths and refused if their bytes differ from what the
main process saw (a Dask worker with another checkout, say).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np

from haptic_drake.evaluation.protocol import (
    Cell,
    DatabaseRef,
    TrialRecord,
    TrialTask,
    file_sha256,
    first_crossings,
)

MAX_CACHED = 4
_TRAINED: OrderedDict[tuple[Any, ...], Any] = OrderedDict()
_RUNNERS: OrderedDict[tuple[Any, ...], Any] = OrderedDict()
_DATABASES: dict[DatabaseRef, Any] = {}


class WorkerMismatchError(RuntimeError):
    """A worker sees other data than the process that planned the run."""


def _remember(cache: OrderedDict, key: tuple[Any, ...], value: Any) -> Any:
    cache[key] = value
    while len(cache) > MAX_CACHED:
        cache.popitem(last=False)
    return value


def _database(ref: DatabaseRef) -> Any:
    db = _DATABASES.get(ref)
    if db is None:
        from haptic_drake.data import load

        found = file_sha256(ref.path)
        if found != ref.sha256:
            raise WorkerMismatchError(
                f"{ref.path} on this worker has SHA-256 {found[:12]}, expected {ref.sha256[:12]}"
            )
        db = _DATABASES[ref] = load(ref.path, check=False)
    return db


def _trained(task: TrialTask) -> tuple[Any, Any, Any]:
    """(recognizer, pose predictions or None, yaws), as make_replay trains them."""
    from pydrake.common.yaml import yaml_dump_typed

    from haptic_drake.diagrams.training import train_recognition

    predicted = any(c.exploration != "passive" for c in task.cells)
    key = (task.train, yaml_dump_typed(task.config), task.train_seed, predicted,
           task.pose_source)
    if key in _TRAINED:
        _TRAINED.move_to_end(key)
        return _TRAINED[key]
    strategy = "active" if predicted else "passive"
    dbs = [_database(r) for r in task.train]
    trained = train_recognition(dbs, task.config, strategy, train_seed=task.train_seed)
    if task.pose_source is not None:
        from haptic_drake.recognition.pose_classifier import train_pose_table

        trained = (*trained, train_pose_table(trained[0], dbs, task.train_seed))
    return _remember(_TRAINED, key, trained)


def _runner(task: TrialTask, cell: Cell) -> Any:
    from pydrake.common.yaml import yaml_dump_typed

    from haptic_drake.diagrams import ReplayRunner, build_replay_diagram

    key = (task.train, task.test, yaml_dump_typed(task.config), task.train_seed, cell.exploration,
           task.pose_source)
    if key in _RUNNERS:
        _RUNNERS.move_to_end(key)
        return _RUNNERS[key]
    recognizer, predictions, yaws, *pose_table = _trained(task)
    if cell.exploration == "passive":
        predictions = None  # exactly what make_replay builds for passive
    table = pose_table[0] if pose_table else None
    parts = build_replay_diagram(recognizer, _database(task.test), cell.exploration,
                                 predictions, max(task.thresholds), yaws, table,
                                 task.pose_source or "sensor")
    return _remember(_RUNNERS, key, ReplayRunner(parts))


def run_task(task: TrialTask) -> list[TrialRecord]:
    """Run the task's trials for each of its cells in this process; one record each."""
    records = []
    for cell in task.cells:
        runner = _runner(task, cell)
        for obj, seed in task.trials:
            trial = runner.run(obj, seed=seed, budget=task.budget)
            crossings, decisions = first_crossings(trial.beliefs, task.thresholds,
                                                   trial.objects)
            _check_consistent(trial, crossings, decisions, task.budget)
            counts = tuple(int(c) for c in np.bincount(trial.actions)) if any(
                trial.actions) else ()
            records.append(TrialRecord(cell, obj, seed, trial.grasps, crossings, decisions,
                                       trial.grasps_ignored, counts, trial.yaw_error_deg))
    return records


def _check_consistent(trial: Any, crossings: tuple[int, ...], decisions: tuple[Any, ...],
                      budget: int) -> None:
    """The trajectory's top crossing is the run's own stop: anything else is a bug."""
    top_ok = (crossings[-1] == trial.grasps and decisions[-1] == trial.decided_object
              if trial.decided else crossings[-1] == 0 and trial.grasps == budget)
    if not top_ok or len(trial.beliefs) != trial.grasps:
        raise AssertionError(
            f"trial of {trial.object}: the belief trajectory ({len(trial.beliefs)} grasps, "
            f"top crossing {crossings[-1]}) disagrees with the run ({trial.grasps} grasps, "
            f"decision {trial.decided_object})"
        )
