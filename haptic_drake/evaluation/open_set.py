"""``reproduce --open-set``: the leave-one-out protocol of the reject option.

For every object k of the test set, train without k (its rows taken out of every training
database) and present k: an unknown object, to be rejected. Beside it, train on everything
and present every object: the closed set, with the reject option off and on. Every trial
runs the replay diagram with the reject option's evidence on; the decision at every margin
of :data:`MARGINS` (and with the option off) is read off one trajectory, because the belief
and the evidence do not depend on the margin (``haptic_drake.recognition.open_set``): the
ROC over the margin comes from the same trials. A trial runs until every margin decided or
the budget is spent.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from haptic_drake.evaluation.protocol import Cell, DatabaseRef, all_cells
from haptic_drake.evaluation.run import OPEN_SET_FILES
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.recognition.open_set import UNKNOWN, open_set_decision, unknown_probability

MARGINS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 5.0)
"""The reject thresholds the ROC sweeps (nats per key); the config's own is added."""
OPEN_SET_TRIALS = 25
"""Trials per object and cell when ``--trials`` is not given (a ycb20 run in ~10 min on
two workers)."""
OPEN_SET_BUDGET = 60
"""Grasps before a trial is undecided, when ``--budget`` is not given."""
FILES = OPEN_SET_FILES
"""What an open-set run writes into ``--out`` (with run.json)."""


@dataclass(frozen=True)
class OpenSetTask:
    """One training (all objects, or all but ``left_out``) and the trials run on it."""

    train: tuple[DatabaseRef, ...]
    test: DatabaseRef
    cell: Cell
    config: RecognitionConfig
    left_out: str | None
    objects: tuple[str, ...]
    seeds: tuple[int, ...]
    budget: int
    margins: tuple[float, ...]
    train_seed: int = 0

    @property
    def num_trials(self) -> int:
        return len(self.objects) * len(self.seeds)


@dataclass(frozen=True)
class OpenSetRecord:
    """One trial: per margin (then with the reject option off) the outcome (an object id,
    ``"unknown"`` or None undecided) and the grasp it came at (the budget when None)."""

    cell: Cell
    left_out: str | None
    object: str
    seed: int
    outcomes: tuple[str | None, ...]
    grasps: tuple[int, ...]


_RUNNERS: dict[tuple[Any, ...], Any] = {}


def _runner(task: OpenSetTask) -> Any:
    from pydrake.common.yaml import yaml_dump_typed

    from haptic_drake.data.subset import without_objects
    from haptic_drake.diagrams import ReplayRunner, build_replay_diagram
    from haptic_drake.diagrams.training import train_recognition
    from haptic_drake.evaluation.worker import _database

    key = (task.train, task.test, yaml_dump_typed(task.config), task.left_out,
           task.cell.exploration, task.train_seed)
    if key not in _RUNNERS:
        dbs = [_database(r) for r in task.train]
        if task.left_out is not None:
            dbs = [without_objects(db, [task.left_out]) for db in dbs]
            dbs = [db for db in dbs if len(db.objects)]
        recognizer, predictions, yaws = train_recognition(dbs, task.config, task.cell.exploration,
                                                          train_seed=task.train_seed)
        parts = build_replay_diagram(recognizer, _database(task.test), task.cell.exploration,
                                     predictions, task.config.threshold, yaws)
        _RUNNERS.clear()  # one training at a time: a worker runs one task after another
        _RUNNERS[key] = ReplayRunner(parts)
    return _RUNNERS[key]


def run_open_set_task(task: OpenSetTask) -> list[OpenSetRecord]:
    """Every trial of a task, each decided at every margin and with the option off."""
    from haptic_drake.recognition.classifier import decide

    runner = _runner(task)
    beta = task.config.threshold
    records = []
    for obj in task.objects:
        for seed in task.seeds:
            n = len(task.margins) + 1
            outcomes: list[Any] = [False] * n  # False: not decided yet
            grasps = [task.budget] * n

            def until(classifier: Any, ctx: Any) -> bool:
                belief = classifier.belief(ctx)
                a, w = classifier.open_set_evidence(ctx)
                used = classifier.grasps_used(ctx)
                objects = classifier.objects
                for i in range(n):
                    if outcomes[i] is not False:
                        continue
                    if i < len(task.margins):
                        p = unknown_probability(a, w, task.margins[i], len(objects))
                        d = open_set_decision(belief, p, beta)
                    else:
                        d = decide(belief, beta)
                    if d != -1:
                        outcomes[i] = "unknown" if d == UNKNOWN else objects[d]
                        grasps[i] = used
                return all(o is not False for o in outcomes)

            runner.run(obj, seed=seed, budget=task.budget, until=until)
            records.append(OpenSetRecord(task.cell, task.left_out, obj, seed,
                                         tuple(None if o is False else o for o in outcomes),
                                         tuple(grasps)))
    return records


@dataclass(frozen=True)
class OpenSetSpec:
    train: tuple[DatabaseRef, ...]
    test: DatabaseRef
    objects: tuple[str, ...]
    known: tuple[str, ...]
    cells: tuple[Cell, ...]
    config: RecognitionConfig
    trials: int
    first_seed: int
    budget: int
    margins: tuple[float, ...]

    def validate(self) -> None:
        """The protocol's checks, before any training: whole trials and budget, a seed,
        and a run small enough to finish (every trial's record is kept, as
        :data:`~haptic_drake.evaluation.protocol.MAX_RUN_TRIALS` says)."""
        from haptic_drake.errors import UsageError
        from haptic_drake.evaluation.protocol import MAX_BUDGET, check_run_size
        from haptic_drake.seeds import validate_seed

        if self.trials < 1:
            raise UsageError(f"--trials must be >= 1 trial per object, got {self.trials}")
        if not 1 <= self.budget <= MAX_BUDGET:
            raise UsageError(f"--budget must be 1 to {MAX_BUDGET:,} grasps, got {self.budget}")
        validate_seed(self.first_seed, "--seed")
        # each object is presented twice per cell: left out, and in the closed set
        check_run_size(self.trials, 2 * len(self.cells) * len(self.objects),
                       " x 2, left out and in the closed set")

    def tasks(self) -> list[OpenSetTask]:
        seeds = tuple(range(self.first_seed, self.first_seed + self.trials))
        out = []
        for cell in self.cells:
            config = replace(self.config, likelihood=replace(self.config.likelihood,
                                                             name=cell.likelihood),
                             features=replace(self.config.features, method=cell.method),
                             open_set=replace(self.config.open_set, enabled=True))
            for k in self.objects:
                out.append(OpenSetTask(self.train, self.test, cell, config, k, (k,), seeds,
                                       self.budget, self.margins))
            out.append(OpenSetTask(self.train, self.test, cell, config, None, self.objects,
                                   seeds, self.budget, self.margins))
        return out


def plan_open_set(opts: Any) -> tuple[OpenSetSpec, dict[DatabaseRef, Any]]:
    """The spec of an open-set run from ``reproduce``'s options; every input checked."""
    from haptic_drake.data.training import training_objects
    from haptic_drake.errors import UsageError
    from haptic_drake.evaluation.protocol import check_cells_runnable, resolve_objects_in
    from haptic_drake.evaluation.run import load_databases, resolve_config, test_path, train_paths

    cells = all_cells(opts.methods, opts.explorations, opts.likelihoods)
    check_open_set_options(opts)
    config = resolve_config(opts)
    train = load_databases(train_paths(opts.train, opts.objects, opts.setting))
    tests = load_databases([test_path(opts.test, opts.objects, opts.setting)])
    test_ref, test_db = next(iter(tests.items()))
    check_cells_runnable(cells, list(train.values()))
    known = training_objects(list(train.values()))
    objects = resolve_objects_in(opts.objects, test_db, known)
    if len(known) < 3:
        raise UsageError("the open-set protocol needs at least three trained objects "
                         "(one left out, two to tell apart)")
    margins = tuple(sorted({*MARGINS, float(config.open_set.margin)}))
    spec = OpenSetSpec(tuple(train), test_ref, objects, known, cells, config, opts.trials,
                       opts.first_seed, opts.budget, margins)
    spec.validate()
    return spec, {**train, **tests}


def check_open_set_options(opts: Any) -> None:
    """Refuse what the open-set protocol does not do, one line each, before any loading:
    an option silently ignored would make a run look like what it is not."""
    from haptic_drake.errors import UsageError

    for flag, value in (("--baseline", opts.baseline), ("--pose-source", opts.pose_source),
                        ("--truth", getattr(opts, "truth", ()))):
        if value:
            raise UsageError(f"{flag} does not apply with --open-set (the closed-set "
                             "protocol's option)")


def run_open_set(spec: OpenSetSpec, executor: Executor | None = None, workers: int = 1,
                 progress: bool = True) -> list[OpenSetRecord]:
    """Every task, locally or on an executor; records in the spec's order."""
    from tqdm.auto import tqdm

    from haptic_drake.executors import executor_for

    tasks = spec.tasks()
    bar = tqdm(total=sum(t.num_trials for t in tasks), unit="trial", desc="open set",
               disable=not progress, dynamic_ncols=True)
    found: list[list[OpenSetRecord]] = [[] for _ in tasks]
    try:
        if executor is None and workers == 1:
            for i, task in enumerate(tasks):
                found[i] = run_open_set_task(task)
                bar.update(task.num_trials)
        else:
            with executor_for(executor, workers) as (pool, submitted):
                futures = {pool.submit(run_open_set_task, t): i for i, t in enumerate(tasks)}
                submitted += futures
                for future in as_completed(futures):
                    i = futures[future]
                    found[i] = future.result()
                    bar.update(tasks[i].num_trials)
    finally:
        bar.close()
    return [r for recs in found for r in recs]


def _rate(flags: Sequence[bool]) -> float:
    return round(float(np.mean(flags)), 4) if len(flags) else float("nan")


def _mean(values: Sequence[float]) -> float | None:
    return round(float(np.mean(values)), 3) if len(values) else None


def auroc(points: Sequence[tuple[float, float]]) -> float:
    """Area under the ROC through ``(fpr, tpr)`` points, closed by (0, 0) and (1, 1)."""
    pts = sorted({(0.0, 0.0), (1.0, 1.0), *((float(f), float(t)) for f, t in points)})
    f, t = np.array(pts).T
    return round(float(np.sum(np.diff(f) * (t[1:] + t[:-1]) / 2)), 4)


def summarize(spec: OpenSetSpec, records: Sequence[OpenSetRecord]) -> dict[str, Any]:
    """Per cell: each left-out object's rejects, the closed set on and off, the ROC."""
    on = spec.margins.index(float(spec.config.open_set.margin))
    order = {o: i for i, o in enumerate(spec.known)}
    cells = []
    for cell in spec.cells:
        recs = [r for r in records if r.cell == cell]
        loo = [r for r in recs if r.left_out is not None]
        closed = [r for r in recs if r.left_out is None]
        left_out = {}
        for k in spec.objects:
            rs = [r for r in loo if r.object == k]
            left_out[k] = {
                "rejected": _rate([r.outcomes[on] == "unknown" for r in rs]),
                "misnamed": _rate([r.outcomes[on] not in (None, "unknown") for r in rs]),
                "undecided": _rate([r.outcomes[on] is None for r in rs]),
                "grasps_to_reject": _mean([r.grasps[on] for r in rs if r.outcomes[on] == "unknown"]),
                "named_as": _most([r.outcomes[on] for r in rs], order),
                "named_as_off": _most([r.outcomes[-1] for r in rs], order),
            }
        known = {}
        for o in spec.objects:
            rs = [r for r in closed if r.object == o]
            known[o] = {
                "off": {"correct": _rate([r.outcomes[-1] == o for r in rs]),
                        "grasps": _mean([r.grasps[-1] for r in rs])},
                "on": {"correct": _rate([r.outcomes[on] == o for r in rs]),
                       "rejected": _rate([r.outcomes[on] == "unknown" for r in rs]),
                       "misnamed": _rate([r.outcomes[on] not in (None, "unknown", o) for r in rs]),
                       "undecided": _rate([r.outcomes[on] is None for r in rs]),
                       "grasps": _mean([r.grasps[on] for r in rs])},
            }
        roc = []
        for i, m in enumerate(spec.margins):
            roc.append({
                "margin": m,
                "tpr": _rate([r.outcomes[i] == "unknown" for r in loo]),
                "fpr": _rate([r.outcomes[i] == "unknown" for r in closed]),
                "known_error": _rate([r.outcomes[i] != r.object for r in closed]),
                "left_out_named": _rate([r.outcomes[i] not in (None, "unknown") for r in loo]),
            })
        totals = {
            "left_out_rejected": _rate([r.outcomes[on] == "unknown" for r in loo]),
            "left_out_grasps_to_reject": _mean([r.grasps[on] for r in loo
                                                if r.outcomes[on] == "unknown"]),
            "known_correct_off": _rate([r.outcomes[-1] == r.object for r in closed]),
            "known_grasps_off": _mean([r.grasps[-1] for r in closed]),
            "known_correct_on": _rate([r.outcomes[on] == r.object for r in closed]),
            "known_rejected_on": _rate([r.outcomes[on] == "unknown" for r in closed]),
            "known_misnamed_on": _rate([r.outcomes[on] not in (None, "unknown", r.object)
                                        for r in closed]),
            "known_grasps_on": _mean([r.grasps[on] for r in closed]),
            "auroc": auroc([(p["fpr"], p["tpr"]) for p in roc]),
        }
        cells.append({"label": cell.label, "totals": totals, "left_out": left_out,
                      "closed_set": known, "roc": roc})
    return {"cells": cells}


def _most(values: Sequence[str | None], order: dict[str, int]) -> str | None:
    """The object named most often (None and "unknown" aside); a tie goes to the first in
    the known objects' order, never to a set's (string hashes differ run to run)."""
    vals = [v for v in values if v not in (None, "unknown")]
    return min(set(vals), key=lambda v: (-vals.count(v), order.get(v, len(order)), v),
               default=None)


def write_open_set(spec: OpenSetSpec, records: Sequence[OpenSetRecord], dbs: dict, out: Path,
                   command: str, run_info: dict[str, Any]) -> dict[str, Any]:
    """open_set.json, three CSV tables, the ROC figure and run.json, swapped in whole."""
    from pydrake.common.yaml import yaml_dump_typed

    from haptic_drake.evaluation.summary import _database, versions
    from haptic_drake.fileio import atomic_write_text, folder_written_whole

    doc = {
        "format": "haptic_drake.evaluation.open_set", "format_version": 1,
        "command": command,
        "protocol": {
            "train": [_database(r, dbs.get(r)) for r in spec.train],
            "test": _database(spec.test, dbs.get(spec.test)),
            "objects": list(spec.objects), "known_objects": list(spec.known),
            "trials_per_object": spec.trials,
            "seeds": list(range(spec.first_seed, spec.first_seed + spec.trials)),
            "budget": spec.budget, "margins": list(spec.margins),
            "margin_on": float(spec.config.open_set.margin),
            "config_yaml": yaml_dump_typed(spec.config),
            "rule": "left-out object k: trained without k, k presented (should be rejected); "
                    "closed set: trained on every object, each presented; 'on' is the "
                    "reject option at margin_on, 'off' without it",
        },
        "versions": versions(),
        **summarize(spec, records),
    }
    with folder_written_whole(out) as stage:
        atomic_write_text(stage / "open_set.json", json.dumps(doc, indent=1) + "\n")
        atomic_write_text(stage / "open_set_left_out.csv", _left_out_csv(doc))
        atomic_write_text(stage / "open_set_closed.csv", _closed_csv(doc))
        atomic_write_text(stage / "open_set_roc.csv", _roc_csv(doc))
        _roc_figure(doc, stage / "open_set_roc.png")
        atomic_write_text(stage / "run.json", json.dumps(run_info, indent=1) + "\n")
    return doc


def _fmt(v: Any) -> str:
    return "" if v is None else str(v)


def _left_out_csv(doc: dict) -> str:
    lines = ["cell,left_out,rejected,misnamed,undecided,grasps_to_reject,named_as,named_as_off"]
    for c in doc["cells"]:
        for k, e in c["left_out"].items():
            lines.append(",".join(map(_fmt, (c["label"], k, e["rejected"], e["misnamed"],
                                              e["undecided"], e["grasps_to_reject"],
                                              e["named_as"], e["named_as_off"]))))
    return "\n".join(lines) + "\n"


def _closed_csv(doc: dict) -> str:
    lines = ["cell,object,correct_off,grasps_off,correct_on,rejected_on,misnamed_on,"
             "undecided_on,grasps_on"]
    for c in doc["cells"]:
        for o, e in c["closed_set"].items():
            lines.append(",".join(map(_fmt, (c["label"], o, e["off"]["correct"],
                                              e["off"]["grasps"], e["on"]["correct"],
                                              e["on"]["rejected"], e["on"]["misnamed"],
                                              e["on"]["undecided"], e["on"]["grasps"]))))
    return "\n".join(lines) + "\n"


def _roc_csv(doc: dict) -> str:
    lines = ["cell,margin,tpr_left_out_rejected,fpr_known_rejected,known_error,left_out_named"]
    for c in doc["cells"]:
        for p in c["roc"]:
            lines.append(",".join(map(_fmt, (c["label"], p["margin"], p["tpr"], p["fpr"],
                                              p["known_error"], p["left_out_named"]))))
    return "\n".join(lines) + "\n"


def _roc_figure(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from haptic_drake.fileio import atomic_write

    fig, ax = plt.subplots(figsize=(5.5, 5))
    for c in doc["cells"]:
        pts = sorted((p["fpr"], p["tpr"]) for p in c["roc"])
        f, t = zip(*[(0.0, 0.0), *pts, (1.0, 1.0)])
        ax.plot(f, t, marker="o", label=f"{c['label']} (AUROC {c['totals']['auroc']:.3f})")
    ax.plot([0, 1], [0, 1], color="0.7", lw=0.8, ls="--")
    ax.set_xlabel("known objects rejected (closed set)")
    ax.set_ylabel("left-out objects rejected")
    ax.set_title(f"open set, leave-one-out over the margin\n{doc['protocol']['test']['name']}")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(-0.02, 1.02)
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    atomic_write(path, lambda f: f.write(buf.getvalue()))


def format_open_set(doc: dict) -> str:
    """The totals of each cell and the left-out objects, for the terminal."""
    lines = []
    for c in doc["cells"]:
        t = c["totals"]
        lines.append(f"{c['label']}: left-out rejected {100 * t['left_out_rejected']:.1f} % "
                     f"(in {t['left_out_grasps_to_reject']} grasps); known correct "
                     f"{100 * t['known_correct_off']:.1f} % in {t['known_grasps_off']} grasps "
                     f"off, {100 * t['known_correct_on']:.1f} % in {t['known_grasps_on']} on "
                     f"(rejected {100 * t['known_rejected_on']:.1f} %, misnamed "
                     f"{100 * t['known_misnamed_on']:.1f} %); AUROC {t['auroc']:.3f}")
        for k, e in c["left_out"].items():
            lines.append(f"  {k:22s} rejected {100 * e['rejected']:5.1f} %  misnamed "
                         f"{100 * e['misnamed']:5.1f} %  grasps {_fmt(e['grasps_to_reject']):>6}"
                         f"  named as {_fmt(e['named_as'])}")
    return "\n".join(lines)


def reproduce_open_set(opts: Any, out: Path, executor: Executor | None = None,
                       workers: int = 1, progress: bool = True) -> tuple[dict, float]:
    """Check, run, write; the document and the wall time (s)."""
    from haptic_drake.errors import UsageError
    from haptic_drake.evaluation.run import canonical_command, check_output_dir, machine

    if workers < 1:
        raise UsageError(f"--workers must be >= 1, got {workers}")
    spec, dbs = plan_open_set(opts)
    out = check_output_dir(out)
    start = time.perf_counter()
    records = run_open_set(spec, executor, workers, progress)
    wall = time.perf_counter() - start
    info = {"wall_time_s": round(wall, 2), "workers": workers,
            "executor": type(executor).__name__ if executor else "local",
            "machine": machine(), "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d")}
    command = canonical_command(opts).replace("haptic-drake reproduce",
                                              "haptic-drake reproduce --open-set", 1)
    return write_open_set(spec, records, dbs, out, command, info), wall
