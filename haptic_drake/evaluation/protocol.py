"""The paper's protocol (section V) on the replay diagram: cells x objects x seeded trials.

A *cell* is one (method, exploration, likelihood). For every cell, object and seed, one
trial runs at the highest threshold and every lower threshold is read off its belief
trajectory: the belief does not depend on the threshold (the classifier's state and the
controller's choices are functions of the beliefs only), so a run stopped at beta' would
have followed the same trajectory up to its first crossing of beta'. That is the paper's
stop rule (Eq. 4) at every beta from one run, which ``tests/evaluation`` checks against
separate runs. A trial that reaches the budget before crossing a threshold is a
*budget-out* at that threshold: counted, never dropped.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from haptic_drake.catalog import resolve_objects
from haptic_drake.errors import ConfigError, UsageError
from haptic_drake.exploration.strategies import STRATEGIES
from haptic_drake.recognition.config import (
    LIKELIHOODS,
    METHODS,
    RecognitionConfig,
    method_families,
)
from haptic_drake.seeds import validate_seed

THRESHOLDS = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99)
"""The paper's beta values (section IV-C)."""
DEFAULT_TRIALS = 100
DEFAULT_BUDGET = 500
"""Grasps before a trial is a budget-out; above the paper's worst case (327, P+passive)."""
MAX_RUN_TRIALS = 1_000_000
"""Most trials in one run (cells x objects x --trials, summed over a sweep's points):
every trial's record (~0.4 kB, measured) stays in memory until the tables are written,
with the per-trial grasps of summary.json beside it, and a replayed trial takes 5 ms (P,
passive, votes) to seconds (a budget-out); far beyond a million a run could only end in a
MemoryError or never."""
MAX_BUDGET = 100_000
"""Most grasps per trial: a trial keeps its belief after every grasp (and replays on
simulated time, budget x grasp period)."""


@dataclass(frozen=True, order=True)
class Cell:
    """One combination of the protocol: key method, exploration strategy, likelihood."""

    method: str
    exploration: str
    likelihood: str

    @property
    def label(self) -> str:
        return f"{self.method}+{self.exploration}+{self.likelihood}"


def all_cells(
    methods: Sequence[str] = METHODS, explorations: Sequence[str] = STRATEGIES,
    likelihoods: Sequence[str] = LIKELIHOODS,
) -> tuple[Cell, ...]:
    """Every combination, each name checked (one error listing the choices). A method is
    a feature family or a ``+`` combination of them (``PN+height``)."""
    for names, known, what in ((methods, METHODS, "method"), (explorations, STRATEGIES,
                               "exploration"), (likelihoods, LIKELIHOODS, "likelihood")):
        if not names:
            raise UsageError(f"need at least one {what}; choose from {', '.join(known)}")
        for name in names:
            if what == "method":
                try:
                    method_families(name)
                except ConfigError as e:
                    raise UsageError(str(e)) from None
            elif name not in known:
                raise UsageError(f"unknown {what} {name!r}; choose from {', '.join(known)}")
    return tuple(Cell(m, e, lk) for m in dict.fromkeys(methods)
                 for e in dict.fromkeys(explorations) for lk in dict.fromkeys(likelihoods))


@dataclass(frozen=True)
class DatabaseRef:
    """A grasp database by path and content: workers refuse a file with other bytes."""

    path: str
    sha256: str

    @property
    def name(self) -> str:
        return Path(self.path).name


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass(frozen=True)
class ProtocolSpec:
    """Everything a protocol run is a function of (and nothing it is not)."""

    train: tuple[DatabaseRef, ...]
    test: DatabaseRef
    objects: tuple[str, ...]
    """Objects tested (YCB ids)."""
    known: tuple[str, ...]
    """Objects the recognizer knows (every training database's, in training order), its
    decision space."""
    cells: tuple[Cell, ...]
    base_config: RecognitionConfig = field(default_factory=RecognitionConfig)
    trials: int = DEFAULT_TRIALS
    first_seed: int = 0
    budget: int = DEFAULT_BUDGET
    thresholds: tuple[float, ...] = THRESHOLDS
    train_seed: int = 0
    pose_source: str | None = None
    """``touch``/``sensor``: run the pose belief beside the classifier (its yaw error is
    recorded) and take the active strategies' object yaw from it (touch) or from the
    recording (sensor); None: no pose belief (the sensor's yaw, as before)."""
    truth: tuple[tuple[str, str], ...] = ()
    """(tested object, known object) pairs: a decision naming the known object counts as
    correct for the tested one (``--truth``: a scan replayed against the procedural
    object it is a counterpart of)."""

    def config(self, cell: Cell) -> RecognitionConfig:
        """The base config with the cell's method and likelihood, stopping at the top beta."""
        c = self.base_config
        return replace(c, features=replace(c.features, method=cell.method),
                       likelihood=replace(c.likelihood, name=cell.likelihood),
                       threshold=max(self.thresholds))

    @property
    def seeds(self) -> list[int]:
        """Trial seeds of every object (the same list for each)."""
        return list(range(self.first_seed, self.first_seed + self.trials))

    def validate(self) -> None:
        if self.trials < 1:
            raise UsageError(f"trials must be >= 1, got {self.trials}")
        if self.budget < 1:
            raise UsageError(f"budget must be >= 1 grasp, got {self.budget}")
        validate_seed(self.first_seed, "the first seed")
        ts = self.thresholds
        if not ts or list(ts) != sorted(set(ts)) or not all(0.0 < t < 1.0 for t in ts):
            raise UsageError(f"thresholds must be increasing, distinct and in (0, 1), got {ts}")
        if not self.objects or not self.cells:
            raise UsageError("need at least one object and one cell")
        for tested, known in self.truth:
            if tested not in self.objects:
                raise UsageError(f"--truth {tested}={known}: {tested} is not tested")
            if known not in self.known:
                raise UsageError(f"--truth {tested}={known}: the training databases do not "
                                 f"know {known}")
        for cell in self.cells:
            self.config(cell).validate()
        if self.budget > MAX_BUDGET:
            raise UsageError(f"budget {self.budget} is more than the {MAX_BUDGET:,} grasps a "
                             "trial may take (each grasp's belief is kept)")
        check_run_size(self.trials, len(self.cells) * len(self.objects))


def check_run_size(trials: int, runs_per_trial: int, what: str = "") -> None:
    """Refuse a run of more than :data:`MAX_RUN_TRIALS` trials, naming the limit."""
    total = trials * runs_per_trial
    if total > MAX_RUN_TRIALS:
        raise UsageError(
            f"trials {trials:,} x {runs_per_trial:,} (cells x objects{what}) = {total:,} trials; "
            f"one run takes at most {MAX_RUN_TRIALS:,} (every trial's record is kept in "
            "memory until the tables are written)")


@dataclass(frozen=True)
class TrialRecord:
    """One trial, reduced to what the statistics need: first crossing per threshold."""

    cell: Cell
    object: str
    seed: int
    grasps: int
    """Grasps taken (up to the top threshold's crossing, or the budget)."""
    crossings: tuple[int, ...]
    """Per threshold, the grasp at which the largest belief first passed it; 0 = budget-out."""
    decisions: tuple[str | None, ...]
    """Per threshold, the most likely object at that crossing; None = budget-out."""
    ignored: int = 0
    """Grasps with fewer than two valid fingers (no evidence: the belief unchanged)."""
    action_counts: tuple[int, ...] = ()
    """Grasps taken with each action index (empty when every grasp was action 0)."""
    yaw_error_deg: float | None = None
    """With a pose belief: the yaw error of the estimate after the run's decision
    (modulo the object's period; None when wrong, undecided, or one yaw class)."""


def first_crossings(
    beliefs: Sequence[Sequence[float]], thresholds: Sequence[float], objects: Sequence[str],
) -> tuple[tuple[int, ...], tuple[str | None, ...]]:
    """Paper Eq. 4 at every beta of a belief trajectory (belief after grasp 1, 2, ...):
    the first grasp whose largest belief is > beta, and the argmax there."""
    b = np.asarray(beliefs, dtype=float).reshape(len(beliefs), len(objects))
    confidence = b.max(axis=1) if len(b) else np.zeros(0)
    crossings: list[int] = []
    decisions: list[str | None] = []
    for beta in thresholds:
        passed = np.flatnonzero(confidence > beta)
        if passed.size:
            t = int(passed[0])
            crossings.append(t + 1)
            decisions.append(objects[int(np.argmax(b[t]))])
        else:
            crossings.append(0)
            decisions.append(None)
    return tuple(crossings), tuple(decisions)


@dataclass(frozen=True)
class TrialTask:
    """The unit of work sent to an executor: configs and file references, never diagrams.

    Its cells share one trained recognizer (same method and likelihood); active and
    infogain go together because they also share the pose predictions, the costliest
    part of training."""

    train: tuple[DatabaseRef, ...]
    test: DatabaseRef
    cells: tuple[Cell, ...]
    config: RecognitionConfig
    thresholds: tuple[float, ...]
    budget: int
    train_seed: int
    trials: tuple[tuple[str, int], ...]
    """(object, seed) pairs, each run for every cell."""
    pose_source: str | None = None

    @property
    def num_trials(self) -> int:
        return len(self.cells) * len(self.trials)


COST_WEIGHT = {"passive": 3.0, "active": 1.0, "infogain": 1.0, "P": 2.0, "PN": 2.0,
               "triangle": 0.5}
"""Rough relative cost of a cell's trials, to start the long tasks first."""


def training_groups(cells: Sequence[Cell]) -> list[tuple[Cell, ...]]:
    """Cells that can share a training: each passive cell alone (its training is only
    the key table), the active strategies of one method and likelihood together."""
    groups: dict[tuple[str, ...], list[Cell]] = {}
    for c in cells:
        key = (c.method, c.likelihood, "passive") if c.exploration == "passive" else (
            c.method, c.likelihood, "predicted")
        groups.setdefault(key, []).append(c)
    return [tuple(g) for g in groups.values()]


def make_tasks(spec: ProtocolSpec, trials_per_task: int | None = None) -> list[TrialTask]:
    """The spec's trials in tasks (default: one per training group, so that each worker
    trains a recognizer once), longest first."""
    pairs = [(o, s) for o in spec.objects for s in spec.seeds]
    size = trials_per_task or len(pairs)
    if size < 1:
        raise UsageError(f"trials per task must be >= 1, got {size}")
    tasks = [
        TrialTask(spec.train, spec.test, group, spec.config(group[0]), tuple(spec.thresholds),
                  spec.budget, spec.train_seed, tuple(pairs[i:i + size]), spec.pose_source)
        for group in training_groups(spec.cells) for i in range(0, len(pairs), size)
    ]

    def weight(task: TrialTask) -> float:
        return sum(COST_WEIGHT.get(c.method, 1.0) * COST_WEIGHT.get(c.exploration, 1.0)
                   for c in task.cells)

    return sorted(tasks, key=lambda t: -weight(t))  # stable: spec order among equals


def check_cells_runnable(cells: Sequence[Cell], train_dbs: Sequence[Any]) -> None:
    """Active strategies need a ring among the training databases that holds every
    trained object (their pose table); a method with a hand-state family needs its
    fields in every training database (checked where the databases are named:
    :func:`check_hand_fields`)."""
    from haptic_drake.diagrams import pose_ring

    if pose_ring(train_dbs) is None:
        active = sorted({c.exploration for c in cells if c.exploration != "passive"})
        if active:
            raise ConfigError(
                f"exploration {', '.join(active)} needs a ring among the training databases "
                "that holds every trained object"
            )


def check_hand_fields(cells: Sequence[Cell], named_dbs: Sequence[tuple[str, Any]]) -> None:
    """Refuse, before any trial, a database that lacks a hand-state field a cell's method
    needs, naming the file and the field."""
    from haptic_drake.recognition.observations import require_fields

    for method in dict.fromkeys(c.method for c in cells):
        for name, db in named_dbs:
            require_fields(db, method, name)


def resolve_objects_in(
    names: Sequence[str] | None, test_db: Any, known: Sequence[str],
) -> tuple[str, ...]:
    """Objects to test: the names given (ids, aliases or set names such as ``paper5``),
    else every object of the test set; each one the training knows (``known``: the
    trained objects, and those a ``--truth`` maps to one)."""
    ids = list(test_db.objects) if not names else [o.ycb_id for o in resolve_objects(list(names))]
    missing = [o for o in ids if o not in test_db.objects]
    if missing:
        raise UsageError(f"the test database has no grasps of {', '.join(missing)}")
    unknown = [o for o in ids if o not in known]
    if unknown:
        raise UsageError(f"the training databases do not know {', '.join(unknown)}")
    return tuple(dict.fromkeys(ids))
