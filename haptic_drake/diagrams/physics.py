"""The closed loop in physics and its runner.

``build_physics_loop_diagram`` puts the same PPFClassifier and ExplorationController
classes in one diagram with the plant: GraspCycler -> hand and wrist -> ContactExtractor
-> (latched at each read) PPFClassifier -> ExplorationController -> GraspCycler; the
timing is in :mod:`haptic_drake.sim.cycle` and ``docs/closed_loop.md``.
:class:`PhysicsLoopRunner` runs it as the replay runner does.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, EventStatus

from haptic_drake.catalog import resolve_object
from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import FingerContacts
from haptic_drake.diagrams.training import miss_table, train_recognition
from haptic_drake.diagrams.trial import TrialResult
from haptic_drake.diagrams.pose import pose_config_for
from haptic_drake.diagrams.stop import StopRule
from haptic_drake.errors import ConfigError
from haptic_drake.exploration.controller import ExplorationController
from haptic_drake.exploration.strategies import PosePredictions
from haptic_drake.recognition.classifier import PPFClassifier
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.recognition.pose_belief import PoseBeliefConfig
from haptic_drake.recognition.pose_classifier import PoseBeliefClassifier, validate_pose_source
from haptic_drake.recognition.pose_tables import PoseTable
from haptic_drake.recognition.recognizer import Recognizer
from haptic_drake.seeds import validate_seed
from haptic_drake.sim.contacts import ContactExtractor
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig, loop_for
from haptic_drake.sim.hand import BarrettHandDriver
from haptic_drake.sim.placement import validate_between
from haptic_drake.sim.pose_sensor import ObjectYawSensor, yaw_of
from haptic_drake.sim.scene import GraspScene
from haptic_drake.sim.station import (
    CLASSIFY_DELAY,
    STATION_SYSTEM_NAMES,
    GraspStation,
    check_between,
    initialize,
)

PHYSICS_SYSTEM_NAMES = (*STATION_SYSTEM_NAMES, "ppf_classifier", "exploration_controller")
"""The loop's leaf systems: the station's, then the recognition side's."""
PHYSICS_OUTPUTS = ("belief", "decision", "confidence", "grasp_count", "grasp_yaw")


@dataclass(frozen=True)
class PhysicsLoopDiagram:
    """The built closed loop and its named systems (the plant, hand and object in ``scene``)."""

    diagram: Diagram
    scene: GraspScene
    driver: BarrettHandDriver
    cycler: GraspCycler
    extractor: ContactExtractor
    yaw_sensor: ObjectYawSensor | None
    """None with the pose from touch: the loop has no pose sensor."""
    classifier: PPFClassifier
    controller: ExplorationController
    config: GraspConfig
    station: GraspStation | None = None
    """The sub-diagram holding everything but the classifier and the controller."""
    pose: PoseBeliefClassifier | None = None
    pose_source: str = "sensor"


def build_physics_loop_diagram(
    recognizer: Recognizer, object_name: str, strategy: str = "passive",
    predictions: PosePredictions | None = None, threshold: float | None = None,
    yaws: np.ndarray | None = None, config: GraspConfig | None = None,
    loop: LoopCycleConfig | None = None, meshcat: Meshcat | None = None,
    pose_table: PoseTable | None = None, pose_source: str = "sensor",
    pose_config: PoseBeliefConfig | None = None, miss_table: np.ndarray | None = None,
    between: str = "keep",
) -> PhysicsLoopDiagram:
    """A :class:`~haptic_drake.sim.station.GraspStation` on ``object_name`` (plant, hand,
    wrist, table, object, BarrettHandDriver, GraspCycler, ContactExtractor,
    ObjectYawSensor) + PPFClassifier + ExplorationController, wired by port name; exports
    ``belief``, ``decision``, ``confidence``, ``grasp_count`` and ``grasp_yaw``.

    One loop cycle (``cycler.timing.period`` s, latched at ``first_latch``): the object
    may be put back at its start; the controller chooses ``choose_lead`` later, the cycler
    latches that yaw ``choose_lead`` after that, turns, grasps, reads; the classifier
    updates ``CLASSIFY_DELAY`` after the read. Headless unless a Meshcat is given.

    With a ``pose_table`` a PoseBeliefClassifier runs beside the classifier (the hand yaw
    of each grasp: the controller's command, which the wrist holds); with
    ``pose_source="touch"`` it feeds the controller's ``object_yaw`` and the station is
    built without the ObjectYawSensor. With ``loop.avoid_misses`` (``keep``) the
    controller reads the station's contacts and avoids actions that missed and, with a
    ``miss_table`` (:func:`~haptic_drake.exploration.predictions.ring_misses`), grasps
    the training predicts to miss."""
    from haptic_drake.diagrams.factory import Trained, make_recognition_loop, make_station
    from haptic_drake.scenario import Scenario

    validate_pose_source(pose_source)
    if pose_source == "touch" and pose_table is None:
        raise ConfigError("pose source touch needs a pose table")
    config = config or GraspConfig()
    # An object the training lacks is an unknown object (the reject option can say so).
    if resolve_object(object_name).ycb_id in config.scene.approaches:  # the hand knows the object
        raise ConfigError("scene.approaches (per-object approaches) are for database studies; "
                          "recognition grasps every object by the measured policy: leave it empty")
    recognition = recognizer.config if threshold is None else replace(
        recognizer.config, threshold=float(threshold))
    scenario = Scenario(object=object_name, grasp=config, loop=loop or LoopCycleConfig(),
                        recognition=recognition, exploration=strategy, between=between,
                        pose_source=pose_source if pose_table is not None else None,
                        pose=pose_config)
    builder = DiagramBuilder()
    station = make_station(scenario, builder, meshcat)
    trained = Trained(recognizer, predictions, yaws, miss_table, (), pose_table)
    parts = make_recognition_loop(station, trained, scenario, builder)
    for port in ("belief", "decision", "confidence"):
        builder.ExportOutput(parts.classifier.GetOutputPort(port), port)
    builder.ExportOutput(station.GetOutputPort("grasp_count"), "grasp_count")
    builder.ExportOutput(parts.controller.GetOutputPort("grasp_yaw"), "grasp_yaw")
    return PhysicsLoopDiagram(builder.Build(), station.scene, station.driver, station.cycler,
                              station.extractor, station.yaw_sensor, parts.classifier,
                              parts.controller, station.config, station, parts.pose,
                              pose_source)


def _pose_row(X_WO: Any) -> list[float]:
    rpy = np.degrees(RollPitchYaw(X_WO.rotation()).vector())
    return [float(v) for v in (*X_WO.translation(), *rpy)]


class PhysicsLoopRunner:
    """Runs closed-loop trials on one built physics diagram, each from a fresh Context.

    Everything the robot decides (the next yaw, when to stop) is decided in the diagram;
    the runner only sets the initial state, puts the object back between grasps for
    ``reset``/``shuffle`` (the world acting, with the hand lifted clear) and records what
    the Simulator monitor sees. The monitor reads declared state only and ends the run
    with ``ReachedTermination`` when a belief passes the threshold or the budget is spent.
    """

    def __init__(self, parts: PhysicsLoopDiagram, realtime_rate: float = 0.0):
        self.parts = parts
        self.simulator = Simulator(parts.diagram)
        self.simulator.set_target_realtime_rate(realtime_rate)
        self._default = parts.diagram.CreateDefaultContext()
        self.last_read_positions: np.ndarray | None = None
        """Plant positions one step after the last read (for a picture of the grasp)."""
        self.last_read_contacts: FingerContacts | None = None

    @property
    def object_id(self) -> str:
        return self.parts.scene.object_info.ycb_id

    def _start(self, seed: int, between: str) -> None:
        root = self.simulator.get_mutable_context()
        root.SetTimeStateAndParametersFrom(self._default)  # the model's start state
        initialize(self.parts.diagram, root, seed, between)

    def run(self, seed: int = 0, budget: int = 30, between: str | None = None,
            progress: Callable[[int, TrialResult], None] | None = None) -> TrialResult:
        """Grasp until the belief passes the threshold or ``budget`` grasps are spent;
        ``seed`` fixes the exploration, the recognition noise and the shuffles;
        ``progress(grasp, partial result)`` is called after each grasp's update."""
        stop = StopRule(budget)
        seed = validate_seed(seed)
        if between is not None:
            validate_between(between)
            check_between(self.parts.station, between)
        between = self.parts.station.between
        p, scene = self.parts, self.parts.scene
        self._start(seed, between)
        log: dict[str, Any] = {"latch": None, "read": 0, "beliefs": [], "poses": [],
                               "object": [], "walls": [], "clock": time.perf_counter(),
                               "actions": [], "unknown": [], "fingers": []}

        def partial(used: int) -> TrialResult:
            return TrialResult(
                object=self.object_id, objects=p.classifier.objects, decision=-1,
                grasps=used, poses_deg=list(log["poses"]), beliefs=list(log["beliefs"]),
                object_poses=list(log["object"]), wall_times_s=list(log["walls"]),
                actions=list(log["actions"]), fingers=list(log["fingers"]),
                unknown_beliefs=list(log["unknown"]),
            )

        def monitor(root_context: Context) -> EventStatus:
            cycler_ctx = p.cycler.GetMyContextFromRoot(root_context)
            latch = p.cycler.latch_time(cycler_ctx)
            if latch != log["latch"] and latch >= 0.0:  # a new cycle: the object as placed
                log["latch"] = latch
                X_WO = scene.plant.GetFreeBodyPose(
                    scene.plant.GetMyContextFromRoot(root_context), scene.object_body)
                log["object"].append(_pose_row(X_WO))
                yaw = np.degrees(p.cycler.hand_yaw(cycler_ctx) - yaw_of(X_WO)) % 360.0
                log["poses"].append(float(yaw))
            read = p.cycler.grasps_read(cycler_ctx)
            if read > log["read"]:
                log["read"] = read
                plant_ctx = scene.plant.GetMyContextFromRoot(root_context)
                self.last_read_positions = scene.plant.GetPositions(plant_ctx).copy()
                self.last_read_contacts = p.cycler.GetOutputPort("read_contacts").Eval(cycler_ctx)
                log["fingers"].append(int(self.last_read_contacts.num_valid))
            ctx = p.classifier.GetMyContextFromRoot(root_context)
            used = p.classifier.grasps_used(ctx)
            if used > len(log["beliefs"]):
                now = time.perf_counter()
                log["walls"].append(now - log["clock"])
                log["clock"] = now
                log["beliefs"].append(p.classifier.belief(ctx).tolist())
                log["actions"].append(int(p.controller.GetOutputPort("grasp_action").Eval(
                    p.controller.GetMyContextFromRoot(root_context))[0]))
                log["unknown"].append(p.classifier.unknown_belief(ctx))
                if progress is not None:
                    progress(used, partial(used))
                if stop.done(p.classifier, ctx):
                    return EventStatus.ReachedTermination(p.classifier, "decided or budget spent")
            return EventStatus.Succeeded()

        self.simulator.set_monitor(monitor)
        self.simulator.Initialize()
        period = p.cycler.timing.period
        try:  # the station's ObjectPlacer puts the object back (reset, shuffle)
            self.simulator.AdvanceTo((budget + 1) * period)
        finally:
            self.simulator.clear_monitor()
        ctx = p.classifier.GetMyContextFromRoot(self.simulator.get_context())
        used = p.classifier.grasps_used(ctx)
        return replace(partial(used), decision=p.classifier.decision(ctx),
                       poses_deg=log["poses"][:used], object_poses=log["object"][:used],
                       fingers=log["fingers"][:used],
                       grasps_ignored=p.classifier.grasps_ignored(ctx),
                       **self._pose_fields(log["object"][:used]))

    def object_pose(self) -> list[float]:
        """Where the object is now (X_WO as in ``TrialResult.object_poses``): after a run,
        where the run left it."""
        scene = self.parts.scene
        plant_context = scene.plant.GetMyContextFromRoot(self.simulator.get_context())
        return _pose_row(scene.plant.GetFreeBodyPose(plant_context, scene.object_body))

    def object_centre(self) -> np.ndarray:
        """Where the object's centre is now (x, y, z in W, m): the middle of its vertical
        axis (:func:`~haptic_drake.sim.pose_sensor.object_axis_point`), whether it stands,
        lies or has rolled."""
        from haptic_drake.sim.pose_sensor import object_axis_point

        scene = self.parts.scene
        plant_context = scene.plant.GetMyContextFromRoot(self.simulator.get_context())
        X_WO = scene.plant.GetFreeBodyPose(plant_context, scene.object_body)
        return X_WO.multiply(object_axis_point(scene.plant, scene.scene_graph, scene.object_body))

    def _pose_fields(self, object_poses: list[list[float]]) -> dict[str, Any]:
        from haptic_drake.diagrams.pose import pose_fields

        p, root = self.parts, self.simulator.get_context()
        if p.pose is None:
            return {}
        belief = p.classifier.belief(p.classifier.GetMyContextFromRoot(root))
        truth = np.radians(object_poses[-1][5]) if object_poses else None
        return pose_fields(p.pose, p.pose.GetMyContextFromRoot(root), int(np.argmax(belief)),
                           truth, p.pose_source)


@dataclass(frozen=True)
class PhysicsSetup:
    """A trained recognizer in a ready physics loop, and what it was made of."""

    runner: PhysicsLoopRunner
    config: RecognitionConfig
    strategy: str
    threshold: float
    train_paths: tuple[Path, ...] = ()
    model_mismatch: str | None = None
    """Which training databases were made with other model files than the installed ones
    (only with ``allow_model_mismatch``; None: all match)."""
    left_out: tuple[str, ...] = ()
    """Objects the training was made without (``identify --leave-out``)."""


def make_physics_loop(
    train_dbs: Sequence[Any], object_name: str, config: RecognitionConfig | None = None,
    strategy: str = "passive", threshold: float | None = None, train_seed: int = 0,
    grasp_config: GraspConfig | None = None, loop: LoopCycleConfig | None = None,
    meshcat: Meshcat | None = None, pose_source: str | None = None,
    pose_config: PoseBeliefConfig | None = None, between: str = "keep",
) -> PhysicsSetup:
    """Train as :func:`make_replay` does and build the physics loop on ``object_name``
    (``pose_source``: with the pose belief, as :func:`make_replay`), for runs with
    ``between`` (keep, the default, as ``identify --physics``: keep's levers and the
    object's own geometry are derived inside, :class:`~haptic_drake.sim.station.GraspStation`;
    the pose belief's motion model too, unless ``pose_config`` is given)."""
    loop = loop_for(loop or LoopCycleConfig(), between)
    if pose_config is None:
        pose_config = pose_config_for(between)
    config = config or RecognitionConfig()
    threshold = config.threshold if threshold is None else float(threshold)
    resolve_object(object_name)
    recognizer, predictions, yaws = train_recognition(train_dbs, config, strategy,
                                                      train_seed=train_seed)
    table = None
    if pose_source is not None:
        from haptic_drake.recognition.pose_classifier import train_pose_table

        validate_pose_source(pose_source)
        table = train_pose_table(recognizer, train_dbs, train_seed, pose_config)
    parts = build_physics_loop_diagram(recognizer, object_name, strategy, predictions,
                                       threshold, yaws, grasp_config, loop, meshcat,
                                       table, pose_source or "sensor", pose_config,
                                       miss_table(train_dbs, recognizer, loop), between)
    runner = PhysicsLoopRunner(parts, realtime_rate=1.0 if meshcat is not None else 0.0)
    return PhysicsSetup(runner, config, strategy, threshold)
