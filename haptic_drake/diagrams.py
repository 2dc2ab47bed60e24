"""The ready diagrams: the replay loop (the paper's protocol) and the closed loop in
physics, with their run functions.

``build_replay_diagram`` wires RecordedGraspSource -> PPFClassifier -> ExplorationController
-> back to the source, with no plant: one grasp per ``GRASP_PERIOD`` of simulated time,
in three phases (controller chooses at 0, the source grasps at 1/4, the classifier
updates at 1/2). :class:`ReplayRunner` builds it once and re-runs it from fresh Contexts,
so 100 trials do not rebuild anything; a Simulator monitor that reads declared state only
ends each run when the belief passes the threshold or the budget is spent.

``build_physics_loop_diagram`` puts the same PPFClassifier and ExplorationController
classes in one diagram with the plant: GraspCycler -> hand and wrist -> ContactExtractor
-> (latched at each read) PPFClassifier -> ExplorationController -> GraspCycler; the
timing is in :mod:`haptic_drake.sim.cycle` and ``docs/closed_loop.md``.
:class:`PhysicsLoopRunner` runs it as the replay runner does.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, EventStatus

from haptic_drake.catalog import resolve_object
from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import FingerContacts
from haptic_drake.data.replay import RecordedGraspSource
from haptic_drake.errors import ConfigError, HapticDrakeError
from haptic_drake.exploration.controller import ExplorationController
from haptic_drake.exploration.predictions import predict_pose_likelihoods, ring_rows
from haptic_drake.exploration.strategies import PosePredictions, validate_strategy
from haptic_drake.recognition.classifier import PPFClassifier
from haptic_drake.recognition.config import RecognitionConfig, validate_threshold
from haptic_drake.recognition.recognizer import Recognizer
from haptic_drake.seeds import validate_seed
from haptic_drake.sim.contacts import ContactExtractor
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig, turn_lift
from haptic_drake.sim.hand import BarrettHandDriver
from haptic_drake.sim.placement import place_object, placement, validate_between
from haptic_drake.sim.pose_sensor import ObjectYawSensor, yaw_of
from haptic_drake.sim.scene import GraspScene, add_grasp_scene

GRASP_PERIOD = 1.0
"""Simulated seconds per replayed grasp (any positive value; replay has no physics)."""
SYSTEM_NAMES = ("grasp_source", "ppf_classifier", "exploration_controller")


@dataclass(frozen=True)
class ReplayDiagram:
    """The built replay diagram and its named systems."""

    diagram: Diagram
    source: RecordedGraspSource
    classifier: PPFClassifier
    controller: ExplorationController


def build_replay_diagram(
    recognizer: Recognizer, test_db: Any, strategy: str = "passive",
    predictions: PosePredictions | None = None, threshold: float | None = None,
    yaws: np.ndarray | None = None,
) -> ReplayDiagram:
    """Source + classifier + controller, wired by port name; exports ``belief``,
    ``decision`` and ``confidence``. ``yaws`` (rad) are the poses passive draws from
    (default: the predictions' ring, else a 1-degree ring)."""
    unknown = [o for o in test_db.objects if o not in recognizer.objects]
    if unknown:
        raise HapticDrakeError(
            f"the test database has objects the training lacks: {', '.join(unknown)}"
        )
    if yaws is None:
        yaws = predictions.yaws if predictions is not None else np.radians(np.arange(360.0))
    builder = DiagramBuilder()
    source = builder.AddNamedSystem(
        "grasp_source", RecordedGraspSource(test_db, GRASP_PERIOD, GRASP_PERIOD / 4)
    )
    classifier = builder.AddNamedSystem(
        "ppf_classifier",
        PPFClassifier(recognizer, threshold, poll_period=GRASP_PERIOD, poll_offset=GRASP_PERIOD / 2),
    )
    controller = builder.AddNamedSystem(
        "exploration_controller",
        ExplorationController(strategy, len(recognizer.objects), yaws, predictions,
                              period=GRASP_PERIOD, offset=0.0),
    )
    builder.Connect(controller.GetOutputPort("grasp_yaw"), source.GetInputPort("grasp_yaw"))
    builder.Connect(source.GetOutputPort("contacts"), classifier.GetInputPort("contacts"))
    builder.Connect(source.GetOutputPort("grasp_count"), classifier.GetInputPort("grasp_count"))
    builder.Connect(classifier.GetOutputPort("belief"), controller.GetInputPort("belief"))
    builder.Connect(source.GetOutputPort("object_yaw"), controller.GetInputPort("object_yaw"))
    for port in ("belief", "decision", "confidence"):
        builder.ExportOutput(classifier.GetOutputPort(port), port)
    return ReplayDiagram(builder.Build(), source, classifier, controller)


@dataclass(frozen=True)
class TrialResult:
    """One recognition run: what was grasped, what the belief did, what was decided."""

    object: str
    objects: tuple[str, ...]
    decision: int
    """Index into ``objects``, or -1 when the budget ran out first."""
    grasps: int
    poses_deg: list[float] = field(default_factory=list)
    """Hand yaw of each grasp relative to the object, degrees."""
    rows: list[int] = field(default_factory=list)
    """Database row of each grasp."""
    beliefs: list[list[float]] = field(default_factory=list)
    """The belief after each grasp (each sums to 1)."""
    object_poses: list[list[float]] = field(default_factory=list)
    """Physics only: the object's pose X_WO before each grasp, as [x, y, z] (m) and
    [roll, pitch, yaw] (deg) about W's axes."""
    wall_times_s: list[float] = field(default_factory=list)
    """Physics only: wall-clock seconds from one classifier update to the next (the first
    from the run's start): one loop cycle per grasp but the first."""

    @property
    def decided(self) -> bool:
        return self.decision >= 0

    @property
    def decided_object(self) -> str | None:
        return self.objects[self.decision] if self.decided else None

    @property
    def correct(self) -> bool:
        return self.decided_object == self.object


class ReplayRunner:
    """Runs recognition trials on one built replay diagram (headless, deterministic)."""

    def __init__(self, parts: ReplayDiagram):
        self.parts = parts
        self.simulator = Simulator(parts.diagram)
        self.simulator.set_target_realtime_rate(0.0)
        self._default = parts.diagram.CreateDefaultContext()

    def run(self, object_name: str, seed: int = 0, budget: int = 500) -> TrialResult:
        """Grasp ``object_name`` until the belief passes the threshold or ``budget``
        grasps are spent; ``seed`` fixes the exploration and the recognition noise."""
        if budget < 1:
            raise ConfigError(f"budget must be >= 1 grasp, got {budget}")
        seed = validate_seed(seed)
        p = self.parts
        ycb_id = resolve_object(object_name).ycb_id
        root = self.simulator.get_mutable_context()
        root.SetTimeStateAndParametersFrom(self._default)
        source_ctx = p.source.GetMyMutableContextFromRoot(root)
        p.source.set_object(source_ctx, ycb_id)
        p.classifier.set_seed(p.classifier.GetMyMutableContextFromRoot(root), seed)
        p.controller.set_seed(p.controller.GetMyMutableContextFromRoot(root), seed)
        db = p.source.database
        log: dict[str, list] = {"beliefs": [], "rows": []}

        def monitor(root_context: Context) -> EventStatus:
            ctx = p.classifier.GetMyContextFromRoot(root_context)
            used = p.classifier.grasps_used(ctx)
            if used > len(log["beliefs"]):
                log["beliefs"].append(p.classifier.belief(ctx).tolist())
                row = p.source.GetOutputPort("row").Eval(p.source.GetMyContextFromRoot(root_context))
                log["rows"].append(int(row[0]))
                if p.classifier.decision(ctx) >= 0 or used >= budget:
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
            rows=rows, beliefs=log["beliefs"],
        )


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


def pose_ring(train_dbs: Sequence[Any], objects: Sequence[str] | None = None) -> Any | None:
    """The first training database, in training order, that is a ring holding every one of
    ``objects`` (default: every object of the training set): the active strategies' pose
    table."""
    from haptic_drake.data.training import is_ring, training_objects, training_order

    objects = training_objects(train_dbs) if objects is None else objects
    for db in training_order(train_dbs):
        if is_ring(db) and all(o in db.objects for o in objects):
            return db
    return None


def make_replay(
    train_dbs: Sequence[Any], test_db: Any, config: RecognitionConfig | None = None,
    strategy: str = "passive", threshold: float | None = None, train_seed: int = 0,
) -> ReplaySetup:
    """Train on ``train_dbs`` (a table over the union of their objects; pose predictions
    from the first ring holding them all) and build the replay runner for ``test_db``,
    which may hold any of those objects."""
    config = config or RecognitionConfig()
    threshold = config.threshold if threshold is None else float(threshold)
    recognizer, predictions, yaws = train_recognition(train_dbs, config, strategy, threshold,
                                                      train_seed)
    parts = build_replay_diagram(recognizer, test_db, strategy, predictions, threshold, yaws)
    return ReplaySetup(ReplayRunner(parts), config, strategy, threshold)


def train_recognition(
    train_dbs: Sequence[Any], config: RecognitionConfig, strategy: str, threshold: float,
    train_seed: int = 0,
) -> tuple[Recognizer, PosePredictions | None, np.ndarray | None]:
    """What both loops are trained with: the recognizer (a table over every object of
    ``train_dbs``, in :func:`~haptic_drake.data.training.training_order`, so that the
    order of the databases does not matter), and from the first ring holding every one
    of those objects the trained yaws and, for active and infogain, the pose predictions
    (passive takes its yaws from any ring)."""
    from haptic_drake.data.training import is_ring, training_order

    validate_strategy(strategy)
    validate_threshold(threshold)
    recognizer = Recognizer.train(list(train_dbs), config, seed=train_seed)
    ring = pose_ring(train_dbs, recognizer.objects)
    predictions, yaws = None, None
    if ring is not None:
        yaws = ring_rows(ring, recognizer.objects)[0]
        if strategy != "passive":
            predictions = predict_pose_likelihoods(recognizer, ring, seed=train_seed)
    elif strategy != "passive":
        raise ConfigError(f"exploration {strategy!r} needs a ring among the training databases "
                          "that holds every trained object")
    else:
        any_ring = next((db for db in training_order(train_dbs) if is_ring(db)), None)
        if any_ring is not None:
            yaws = ring_rows(any_ring, any_ring.objects)[0]
    return recognizer, predictions, yaws


def load_recognition_config(
    path: str | Path | None = None, method: str | None = None, likelihood: str | None = None,
) -> RecognitionConfig:
    """A RecognitionConfig from YAML (or the defaults), with method/likelihood overrides."""
    from haptic_drake.config import load_config

    config = load_config(RecognitionConfig, path=path) if path is not None else RecognitionConfig()
    if method is not None:
        config = replace(config, features=replace(config.features, method=method))
    if likelihood is not None:
        config = replace(config, likelihood=replace(config.likelihood, name=likelihood))
    config.validate()
    return config


def identify_from_files(
    object_name: str, method: str = "PN", exploration: str = "passive",
    likelihood: str = "votes", threshold: float | None = None, seed: int = 0,
    budget: int = 500, train: Sequence[str | Path] | None = None,
    replay: str | Path | None = None, config_path: str | Path | None = None,
    note: Callable[[str], None] | None = None,
) -> tuple[TrialResult, ReplaySetup]:
    """The ``identify`` verb as a function: one trial on recorded grasps, with every
    input checked before any work (names list their choices). ``replay`` defaults to the
    first training database that holds the object. Databases made with other model files
    than the installed ones are replayed all the same: ``note`` (if given) gets one line
    saying so, and the setup's ``model_mismatch`` holds it."""
    from haptic_drake.data import load
    from haptic_drake.data.defaults import train_paths_for
    from haptic_drake.data.training import model_mismatch

    ycb_id = resolve_object(object_name).ycb_id
    config = load_recognition_config(config_path, method, likelihood)
    validate_strategy(exploration)
    validate_threshold(config.threshold if threshold is None else threshold)
    validate_seed(seed)
    if budget < 1:
        raise ConfigError(f"budget must be >= 1 grasp, got {budget}")
    train_paths = tuple(Path(p) for p in (train or train_paths_for([object_name])))
    train_dbs = [load(p, check=False) for p in train_paths]
    if replay is not None:
        replay_path, test_db = Path(replay), load(replay, check=False)
    else:
        replay_path, test_db = next(((p, db) for p, db in zip(train_paths, train_dbs)
                                     if ycb_id in db.objects), (train_paths[0], train_dbs[0]))
    mismatch = model_mismatch([*zip(map(str, train_paths), train_dbs), (str(replay_path), test_db)])
    if mismatch is not None and note is not None:
        note(f"{mismatch}; replaying the recorded grasps as they are")
    setup = make_replay(train_dbs, test_db, config, exploration, threshold)
    setup = replace(setup, train_paths=train_paths, replay_path=replay_path,
                    model_mismatch=mismatch)
    return setup.runner.run(object_name, seed=seed, budget=budget), setup


# --- The closed loop in physics ------------------------------------------------------

PHYSICS_SYSTEM_NAMES = (
    "plant", "scene_graph", "hand_driver", "grasp_cycler", "contact_extractor",
    "object_yaw_sensor", "ppf_classifier", "exploration_controller",
)
PHYSICS_OUTPUTS = ("belief", "decision", "confidence", "grasp_count", "grasp_yaw")
CLASSIFY_DELAY = 1.0 / 64.0
"""The classifier updates this long after each read (s; on the plant's step grid)."""


@dataclass(frozen=True)
class PhysicsLoopDiagram:
    """The built closed loop and its named systems (the plant, hand and object in ``scene``)."""

    diagram: Diagram
    scene: GraspScene
    driver: BarrettHandDriver
    cycler: GraspCycler
    extractor: ContactExtractor
    yaw_sensor: ObjectYawSensor
    classifier: PPFClassifier
    controller: ExplorationController
    config: GraspConfig


def build_physics_loop_diagram(
    recognizer: Recognizer, object_name: str, strategy: str = "passive",
    predictions: PosePredictions | None = None, threshold: float | None = None,
    yaws: np.ndarray | None = None, config: GraspConfig | None = None,
    loop: LoopCycleConfig | None = None, meshcat: Meshcat | None = None,
) -> PhysicsLoopDiagram:
    """Plant + scene (hand on the wrist, table, ``object_name``) + BarrettHandDriver +
    GraspCycler + ContactExtractor + ObjectYawSensor + PPFClassifier +
    ExplorationController, wired by port name; exports ``belief``, ``decision``,
    ``confidence``, ``grasp_count`` and ``grasp_yaw``.

    One loop cycle (``cycler.timing.period`` s, latched at ``first_latch``): the object
    may be put back at its start; the controller chooses ``choose_lead`` later, the cycler
    latches that yaw ``choose_lead`` after that, turns, grasps, reads; the classifier
    updates ``CLASSIFY_DELAY`` after the read. Headless unless a Meshcat is given."""
    config = config or GraspConfig()
    loop = loop or LoopCycleConfig()
    config.validate()
    loop.validate(config.scene.plant.time_step)
    if yaws is None:
        yaws = predictions.yaws if predictions is not None else np.radians(np.arange(360.0))
    builder = DiagramBuilder()
    scene = add_grasp_scene(builder, object_name, config.scene)
    if scene.object_info.ycb_id not in recognizer.objects:
        raise HapticDrakeError(f"the training lacks {scene.object_info.ycb_id}")
    plant = scene.plant
    driver = builder.AddNamedSystem(
        "hand_driver", BarrettHandDriver(plant, scene.hand, config.scene.hand)
    )
    lift = turn_lift(scene.approach, scene.object_info, loop.clearance)
    cycler = builder.AddNamedSystem(
        "grasp_cycler", GraspCycler(config.cycle, loop, scene.approach, lift, plant.time_step())
    )
    extractor = builder.AddNamedSystem(
        "contact_extractor", ContactExtractor(plant, scene.hand, scene.object_body, config.contacts)
    )
    sensor = builder.AddNamedSystem("object_yaw_sensor", ObjectYawSensor(scene.object_body))
    t = cycler.timing
    classifier = builder.AddNamedSystem("ppf_classifier", PPFClassifier(
        recognizer, threshold, poll_period=t.period,
        poll_offset=t.first_latch + t.read + CLASSIFY_DELAY,
    ))
    controller = builder.AddNamedSystem("exploration_controller", ExplorationController(
        strategy, len(recognizer.objects), yaws, predictions,
        period=t.period, offset=t.first_latch - loop.choose_lead,
    ))
    connect = builder.Connect
    connect(cycler.GetOutputPort("grip"), driver.GetInputPort("grip"))
    connect(plant.get_state_output_port(scene.hand), driver.GetInputPort("hand_state"))
    connect(driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(scene.hand))
    connect(cycler.GetOutputPort("wrist_desired_state"),
            plant.get_desired_state_input_port(scene.wrist))
    connect(plant.get_contact_results_output_port(), extractor.GetInputPort("contact_results"))
    connect(plant.get_body_poses_output_port(), extractor.GetInputPort("body_poses"))
    connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    connect(extractor.GetOutputPort("contacts"), cycler.GetInputPort("contacts"))
    connect(cycler.GetOutputPort("read_contacts"), classifier.GetInputPort("contacts"))
    connect(cycler.GetOutputPort("grasp_count"), classifier.GetInputPort("grasp_count"))
    connect(classifier.GetOutputPort("belief"), controller.GetInputPort("belief"))
    connect(sensor.GetOutputPort("object_yaw"), controller.GetInputPort("object_yaw"))
    connect(controller.GetOutputPort("grasp_yaw"), cycler.GetInputPort("grasp_yaw"))
    for port in ("belief", "decision", "confidence"):
        builder.ExportOutput(classifier.GetOutputPort(port), port)
    builder.ExportOutput(cycler.GetOutputPort("grasp_count"), "grasp_count")
    builder.ExportOutput(controller.GetOutputPort("grasp_yaw"), "grasp_yaw")
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(
            builder, scene.scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
        )
    return PhysicsLoopDiagram(builder.Build(), scene, driver, cycler, extractor, sensor,
                              classifier, controller, config)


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
        p, scene = self.parts, self.parts.scene
        root = self.simulator.get_mutable_context()
        root.SetTimeStateAndParametersFrom(self._default)
        plant_context = scene.plant.GetMyMutableContextFromRoot(root)
        spread = np.radians(scene.approach.spread_deg)
        scene.yaw_joint.set_angle(plant_context, 0.0)
        scene.approach_joint.set_translation(plant_context, -p.cycler.lift)  # lifted clear
        for finger in ("F1", "F2"):
            scene.plant.GetJointByName(f"{finger}_spread_joint", scene.hand).set_angle(
                plant_context, spread)
        place_object(scene.plant, plant_context, scene.object_body, placement(between, seed, 0))
        p.driver.set_motor(p.driver.GetMyMutableContextFromRoot(root),
                           np.array([0.0, 0.0, 0.0, spread]))
        p.classifier.set_seed(p.classifier.GetMyMutableContextFromRoot(root), seed)
        p.controller.set_seed(p.controller.GetMyMutableContextFromRoot(root), seed)

    def run(self, seed: int = 0, budget: int = 30, between: str = "keep",
            progress: Callable[[int, TrialResult], None] | None = None) -> TrialResult:
        """Grasp until the belief passes the threshold or ``budget`` grasps are spent;
        ``seed`` fixes the exploration, the recognition noise and the shuffles;
        ``progress(grasp, partial result)`` is called after each grasp's update."""
        if budget < 1:
            raise ConfigError(f"budget must be >= 1 grasp, got {budget}")
        seed = validate_seed(seed)
        validate_between(between)
        p, scene = self.parts, self.parts.scene
        self._start(seed, between)
        log: dict[str, Any] = {"latch": None, "read": 0, "beliefs": [], "poses": [],
                               "object": [], "walls": [], "clock": time.perf_counter()}

        def partial(used: int) -> TrialResult:
            return TrialResult(
                object=self.object_id, objects=p.classifier.objects, decision=-1,
                grasps=used, poses_deg=list(log["poses"]), beliefs=list(log["beliefs"]),
                object_poses=list(log["object"]), wall_times_s=list(log["walls"]),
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
            ctx = p.classifier.GetMyContextFromRoot(root_context)
            used = p.classifier.grasps_used(ctx)
            if used > len(log["beliefs"]):
                now = time.perf_counter()
                log["walls"].append(now - log["clock"])
                log["clock"] = now
                log["beliefs"].append(p.classifier.belief(ctx).tolist())
                if progress is not None:
                    progress(used, partial(used))
                if p.classifier.decision(ctx) >= 0 or used >= budget:
                    return EventStatus.ReachedTermination(p.classifier, "decided or budget spent")
            return EventStatus.Succeeded()

        self.simulator.set_monitor(monitor)
        self.simulator.Initialize()
        period = p.cycler.timing.period
        try:
            if between == "keep":
                self.simulator.AdvanceTo((budget + 1) * period)
            else:
                for k in range(1, budget + 1):
                    status = self.simulator.AdvanceTo(k * period)  # hand lifted, at rest
                    if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
                        break
                    root = self.simulator.get_mutable_context()
                    place_object(scene.plant, scene.plant.GetMyMutableContextFromRoot(root),
                                 scene.object_body, placement(between, seed, k))
        finally:
            self.simulator.clear_monitor()
        ctx = p.classifier.GetMyContextFromRoot(self.simulator.get_context())
        used = p.classifier.grasps_used(ctx)
        return replace(partial(used), decision=p.classifier.decision(ctx),
                       poses_deg=log["poses"][:used], object_poses=log["object"][:used])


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


def make_physics_loop(
    train_dbs: Sequence[Any], object_name: str, config: RecognitionConfig | None = None,
    strategy: str = "passive", threshold: float | None = None, train_seed: int = 0,
    grasp_config: GraspConfig | None = None, loop: LoopCycleConfig | None = None,
    meshcat: Meshcat | None = None,
) -> PhysicsSetup:
    """Train as :func:`make_replay` does and build the physics loop on ``object_name``."""
    config = config or RecognitionConfig()
    threshold = config.threshold if threshold is None else float(threshold)
    resolve_object(object_name)
    recognizer, predictions, yaws = train_recognition(train_dbs, config, strategy, threshold,
                                                      train_seed)
    parts = build_physics_loop_diagram(recognizer, object_name, strategy, predictions,
                                       threshold, yaws, grasp_config, loop, meshcat)
    runner = PhysicsLoopRunner(parts, realtime_rate=1.0 if meshcat is not None else 0.0)
    return PhysicsSetup(runner, config, strategy, threshold)


def identify_in_physics_from_files(
    object_name: str, method: str = "PN", exploration: str = "passive",
    likelihood: str = "votes", threshold: float | None = None, seed: int = 0,
    budget: int = 30, train: Sequence[str | Path] | None = None,
    config_path: str | Path | None = None, between: str = "keep",
    grasp_config_path: str | Path | None = None, meshcat: Meshcat | None = None,
    progress: Callable[[int, TrialResult], None] | None = None,
    allow_model_mismatch: bool = False, note: Callable[[str], None] | None = None,
) -> tuple[TrialResult, PhysicsSetup]:
    """``identify --physics`` as a function: every input checked before any work.

    Live grasps of the installed models against tables trained on grasps of other model
    files compare two different hands or objects, so training databases whose recorded
    model hashes differ from the installed files are refused (ModelMismatchError, naming
    the objects and files) unless ``allow_model_mismatch``; then ``note`` (if given) gets
    one line and the setup's ``model_mismatch`` holds it."""
    from haptic_drake.config import load_config
    from haptic_drake.data import load
    from haptic_drake.data.defaults import train_paths_for
    from haptic_drake.data.training import ModelMismatchError, model_mismatch

    resolve_object(object_name)
    config = load_recognition_config(config_path, method, likelihood)
    validate_strategy(exploration)
    validate_threshold(config.threshold if threshold is None else threshold)
    validate_seed(seed)
    validate_between(between)
    if budget < 1:
        raise ConfigError(f"budget must be >= 1 grasp, got {budget}")
    grasp_config = (load_config(GraspConfig, path=grasp_config_path)
                    if grasp_config_path is not None else None)
    train_paths = tuple(Path(p) for p in (train or train_paths_for([object_name])))
    train_dbs = [load(p, check=False) for p in train_paths]
    mismatch = model_mismatch(zip(map(str, train_paths), train_dbs))
    if mismatch is not None:
        if not allow_model_mismatch:
            raise ModelMismatchError(f"{mismatch} (collect them again for these models, or "
                                     "pass --allow-model-mismatch to run anyway)")
        if note is not None:
            note(f"{mismatch}; running anyway (--allow-model-mismatch)")
    setup = make_physics_loop(train_dbs, object_name, config, exploration, threshold,
                              grasp_config=grasp_config, meshcat=meshcat)
    setup = replace(setup, train_paths=train_paths, model_mismatch=mismatch)
    result = setup.runner.run(seed=seed, budget=budget, between=between, progress=progress)
    return result, setup
