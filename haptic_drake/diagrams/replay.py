"""The replay loop (the paper's protocol) and its runner.

``build_replay_diagram`` wires a ReplayStation (a RecordedGraspSource behind the
station's ports) -> PPFClassifier -> ExplorationController -> back to the station (yaw and
action; the recorded row gives the classifier its hand reading), the same recognition
side as every loop (``compose.add_recognition``), with no plant: one grasp per
``GRASP_PERIOD`` of simulated time,
in three phases (controller chooses at 0, the source grasps at 1/4, the classifier
updates at 1/2). :class:`ReplayRunner` builds it once and re-runs it from fresh Contexts,
so 100 trials do not rebuild anything; a Simulator monitor that reads declared state only
ends each run when the belief passes the threshold or the budget is spent.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, EventStatus

from haptic_drake.catalog import resolve_object
from haptic_drake.data.replay import RecordedGraspSource
from haptic_drake.diagrams.compose import add_recognition
from haptic_drake.diagrams.pose import yaw_classes  # noqa: F401 (its old home)
from haptic_drake.diagrams.replay_station import ReplayStation, start_yaw  # noqa: F401
from haptic_drake.diagrams.stop import StopRule
from haptic_drake.diagrams.training import train_recognition
from haptic_drake.diagrams.trial import TrialResult
from haptic_drake.errors import ConfigError, HapticDrakeError
from haptic_drake.exploration.controller import ExplorationController
from haptic_drake.exploration.strategies import PosePredictions
from haptic_drake.recognition.classifier import PPFClassifier
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.recognition.observations import require_fields, row_actions
from haptic_drake.recognition.pose_belief import PoseBeliefConfig
from haptic_drake.recognition.pose_classifier import PoseBeliefClassifier, validate_pose_source
from haptic_drake.recognition.pose_tables import PoseTable
from haptic_drake.recognition.recognizer import Recognizer
from haptic_drake.seeds import validate_seed
from haptic_drake.sim.station import initialize

GRASP_PERIOD = 1.0
"""Simulated seconds per replayed grasp (any positive value; replay has no physics)."""
SYSTEM_NAMES = ("grasp_source", "ppf_classifier", "exploration_controller")
"""The replay diagram's leaf systems: the ReplayStation's source (inside ``station``), then
the recognition side's."""


@dataclass(frozen=True)
class ReplayDiagram:
    """The built replay diagram and its named systems."""

    diagram: Diagram
    source: RecordedGraspSource
    classifier: PPFClassifier
    controller: ExplorationController
    pose: PoseBeliefClassifier | None = None
    """The pose belief beside the classifier (with a pose table), else None."""
    pose_source: str = "sensor"


def build_replay_diagram(
    recognizer: Recognizer, test_db: Any, strategy: str = "passive",
    predictions: PosePredictions | None = None, threshold: float | None = None,
    yaws: np.ndarray | None = None, pose_table: PoseTable | None = None,
    pose_source: str = "sensor", pose_config: PoseBeliefConfig | None = None,
) -> ReplayDiagram:
    """The paper protocol's loop: a :class:`ReplayStation` on ``test_db`` and the
    recognition side every loop has (:func:`~haptic_drake.diagrams.compose.add_recognition`:
    the classifier, the controller and, with a ``pose_table``, the pose belief), wired by
    port name; exports ``belief``, ``decision``, ``confidence`` and ``grasps_ignored``.
    ``yaws`` (rad) are the poses passive draws from (default: the predictions' ring, else
    a 1-degree ring). The test database may hold objects the training lacks: they are
    presented as unknown objects (the reject option, ``config.open_set``, can answer
    "unknown"). With a ``pose_table`` the object stays where it lies (the station's
    ``still``), so that its yaw can be followed by touch, and with
    ``pose_source="touch"`` the pose belief gives the controller its ``object_yaw`` in
    place of the recorded one."""
    validate_pose_source(pose_source)
    if pose_source == "touch" and pose_table is None:
        raise ConfigError("pose source touch needs a pose table")
    if yaws is None:
        yaws = predictions.yaws if predictions is not None else np.radians(np.arange(360.0))
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", ReplayStation(
        test_db, period=GRASP_PERIOD, still=pose_table is not None))
    source = station.source
    wanted = set(np.asarray(getattr(yaws, "actions", ()), dtype=int).tolist())
    if predictions is not None and predictions.actions is not None:
        wanted |= set(np.asarray(predictions.actions, dtype=int).tolist())
    for k, name in enumerate(test_db.objects):
        lacking = sorted(wanted - set(source.actions_of(k)))
        if lacking and source.actions_of(k):
            raise HapticDrakeError(
                f"the test database has no grasps of {name} with action(s) "
                f"{', '.join(map(str, lacking))}, which the exploration may choose "
                f"(it has {', '.join(map(str, source.actions_of(k)))})")
    if recognizer.needs_hand:
        require_fields(test_db, recognizer.config.features.method, "the test database")
    classifier, controller, pose = add_recognition(
        builder, station, recognizer, threshold, strategy, predictions, yaws,
        pose_table, pose_source if pose_table is not None else None, pose_config)
    for port in ("belief", "decision", "confidence", "grasps_ignored"):
        builder.ExportOutput(classifier.GetOutputPort(port), port)
    return ReplayDiagram(builder.Build(), source, classifier, controller, pose, pose_source)


class ReplayRunner:
    """Runs recognition trials on one built replay diagram (headless, deterministic)."""

    def __init__(self, parts: ReplayDiagram):
        self.parts = parts
        self.simulator = Simulator(parts.diagram)
        self.simulator.set_target_realtime_rate(0.0)
        self._default = parts.diagram.CreateDefaultContext()

    def run(self, object_name: str, seed: int = 0, budget: int = 500,
            until: Callable[[PPFClassifier, Context], bool] | None = None) -> TrialResult:
        """Grasp ``object_name`` until the belief passes the threshold or ``budget``
        grasps are spent; ``seed`` fixes the exploration and the recognition noise.
        ``until(classifier, its context)``, asked after each grasp, replaces the stop on
        a decision (the open-set protocol runs on until every margin it sweeps decided)."""
        stop = StopRule(budget, until)
        seed = validate_seed(seed)
        p = self.parts
        ycb_id = resolve_object(object_name).ycb_id
        root = self.simulator.get_mutable_context()
        root.SetTimeStateAndParametersFrom(self._default)
        p.source.set_object(p.source.GetMyMutableContextFromRoot(root), ycb_id)
        # The one episode start: every seed, and with a pose belief the object at a yaw of
        # the seed's (the hand never knows), as a user's diagram of the same calls starts.
        initialize(p.diagram, root, seed)
        db = p.source.database
        log: dict[str, list] = {"beliefs": [], "rows": [], "unknown": []}

        def monitor(root_context: Context) -> EventStatus:
            ctx = p.classifier.GetMyContextFromRoot(root_context)
            used = p.classifier.grasps_used(ctx)
            if used > len(log["beliefs"]):
                log["beliefs"].append(p.classifier.belief(ctx).tolist())
                row = p.source.GetOutputPort("row").Eval(p.source.GetMyContextFromRoot(root_context))
                log["rows"].append(int(row[0]))
                log["unknown"].append(p.classifier.unknown_belief(ctx))
                if stop.done(p.classifier, ctx):
                    return EventStatus.ReachedTermination(p.classifier, "decided or budget spent")
            return EventStatus.Succeeded()

        self.simulator.set_monitor(monitor)
        self.simulator.Initialize()
        self.simulator.AdvanceTo((budget + 1) * GRASP_PERIOD)
        ctx = p.classifier.GetMyContextFromRoot(root)
        rows = log["rows"]
        relative = (db.yaw_deg[rows] - db.object_yaw_deg[rows]) % 360.0 if rows else []
        return TrialResult(
            object=ycb_id, objects=p.classifier.objects, decision=p.classifier.decision(ctx),
            grasps=p.classifier.grasps_used(ctx), poses_deg=[float(y) for y in relative],
            rows=rows, beliefs=log["beliefs"], unknown_beliefs=log["unknown"],
            actions=[int(a) for a in row_actions(db)[rows]] if rows else [],
            grasps_ignored=p.classifier.grasps_ignored(ctx), **self._pose_fields(root),
        )

    def _pose_fields(self, root: Context) -> dict[str, Any]:
        from haptic_drake.diagrams.pose import pose_fields

        p = self.parts
        if p.pose is None:
            return {}
        belief = p.classifier.belief(p.classifier.GetMyContextFromRoot(root))
        truth = p.source.GetOutputPort("object_yaw").Eval(p.source.GetMyContextFromRoot(root))[0]
        return pose_fields(p.pose, p.pose.GetMyContextFromRoot(root), int(np.argmax(belief)),
                           float(truth), p.pose_source)


@dataclass(frozen=True)
class ReplaySetup:
    """A trained recognizer wired into a ready replay runner, and what it was made of."""

    runner: ReplayRunner
    config: RecognitionConfig
    strategy: str
    threshold: float
    train_paths: tuple[Path, ...] = ()
    replay_path: Path | None = None
    model_mismatch: str | None = None
    """Which databases were made with other model files than the installed ones (None:
    all match); the replay uses their recorded grasps all the same."""
    left_out: tuple[str, ...] = ()
    """Objects the training was made without (``identify --leave-out``)."""



def make_replay(
    train_dbs: Sequence[Any], test_db: Any, config: RecognitionConfig | None = None,
    strategy: str = "passive", threshold: float | None = None, train_seed: int = 0,
    pose_source: str | None = None, pose_config: PoseBeliefConfig | None = None,
) -> ReplaySetup:
    """Train on ``train_dbs`` (a table over the union of their objects; pose predictions
    from the first ring holding them all) and build the replay runner for ``test_db``,
    which may hold any of those objects. ``pose_source`` (``touch``/``sensor``) also
    trains a pose table and runs the pose belief (None: none, as before)."""
    config = config or RecognitionConfig()
    threshold = config.threshold if threshold is None else float(threshold)
    recognizer, predictions, yaws = train_recognition(train_dbs, config, strategy,
                                                      train_seed=train_seed)
    table = None
    if pose_source is not None:
        from haptic_drake.recognition.pose_classifier import train_pose_table

        validate_pose_source(pose_source)
        table = train_pose_table(recognizer, train_dbs, train_seed, pose_config)
    parts = build_replay_diagram(recognizer, test_db, strategy, predictions, threshold, yaws,
                                 table, pose_source or "sensor", pose_config)
    return ReplaySetup(ReplayRunner(parts), config, strategy, threshold)
