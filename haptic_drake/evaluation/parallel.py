"""Run protocol specs on any ``concurrent.futures.Executor``, with a progress bar.

Local work goes to spawned processes (forking a process that runs Drake's threads can
hang), or stays in this process with ``workers=1``; a Dask ``Client.get_executor()`` works
the same. Workers only compute; results are put back in the spec's order, so the outcome
is the same whatever the executor, the worker count or the completion order.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass

from haptic_drake.errors import UsageError
from haptic_drake.evaluation.protocol import (
    ProtocolSpec,
    check_run_size,
    TrialRecord,
    TrialTask,
    make_tasks,
)
from haptic_drake.evaluation.worker import run_task
from haptic_drake.executors import executor_for


@dataclass(frozen=True)
class ProtocolResult:
    """A spec and its trials, ordered by cell (spec order), object (spec order), seed."""

    spec: ProtocolSpec
    records: tuple[TrialRecord, ...]


def run_specs(
    specs: Sequence[ProtocolSpec], executor: Executor | None = None, workers: int = 1,
    progress: bool = True, trials_per_task: int | None = None, desc: str = "reproduce",
) -> list[ProtocolResult]:
    """Run every trial of every spec (all tasks submitted at once, so a sweep keeps every
    worker busy) and return one result per spec."""
    from tqdm.auto import tqdm

    if workers < 1:
        raise UsageError(f"workers must be >= 1, got {workers}")
    for spec in specs:
        spec.validate()
    if specs:  # a sweep: every point's trials are kept until its table is written
        check_run_size(specs[0].trials, sum(len(s.cells) * len(s.objects) for s in specs),
                       f" x {len(specs)} sweep points" if len(specs) > 1 else "")
    jobs: list[tuple[int, TrialTask]] = [
        (k, task) for k, spec in enumerate(specs) for task in make_tasks(spec, trials_per_task)
    ]
    total = sum(t.num_trials for _, t in jobs)
    found: list[list[TrialRecord]] = [[] for _ in specs]
    bar = tqdm(total=total, unit="trial", desc=desc, disable=not progress, dynamic_ncols=True)
    try:
        if executor is None and workers == 1:
            for k, task in jobs:
                found[k] += run_task(task)
                bar.update(task.num_trials)
        else:
            _on_executor(executor, workers, jobs, found, bar)
    finally:
        bar.close()
    return [ProtocolResult(spec, _ordered(spec, recs)) for spec, recs in zip(specs, found)]


def _on_executor(executor: Executor | None, workers: int, jobs: list[tuple[int, TrialTask]],
                 found: list[list[TrialRecord]], bar) -> None:
    with executor_for(executor, workers) as (pool, submitted):
        futures = {pool.submit(run_task, task): (k, task) for k, task in jobs}
        submitted += futures
        for future in as_completed(futures):
            k, task = futures[future]
            found[k] += future.result()
            bar.update(task.num_trials)


def _ordered(spec: ProtocolSpec, records: list[TrialRecord]) -> tuple[TrialRecord, ...]:
    cell_rank = {c: i for i, c in enumerate(spec.cells)}
    obj_rank = {o: i for i, o in enumerate(spec.objects)}
    recs = sorted(records, key=lambda r: (cell_rank[r.cell], obj_rank[r.object], r.seed))
    expected = len(spec.cells) * len(spec.objects) * spec.trials
    if len(recs) != expected:
        raise RuntimeError(f"got {len(recs)} trial records, expected {expected}")
    return tuple(recs)
