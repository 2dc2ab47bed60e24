"""The grasp station: everything on the robot's side of the closed loop as one Diagram.

In the manner of ``manipulation``'s ``MakeHardwareStation``: :class:`GraspStation` holds
the plant and scene graph (hand on the wrist, table, object), the
:class:`~haptic_drake.sim.hand.BarrettHandDriver`, the
:class:`~haptic_drake.sim.cycle.GraspCycler`, the
:class:`~haptic_drake.sim.wrist_ft.WristForceTorqueSensor` (the probe's touch, the weigh),
the :class:`~haptic_drake.sim.contacts.ContactExtractor`, the hand-state extractor and,
unless ``yaw_sensor=False`` (the pose from touch, ``identify``'s default), the
:class:`~haptic_drake.sim.pose_sensor.ObjectYawSensor`; no object top, height or centre
sensor unless ``loop.vision`` (a camera); for ``reset`` and ``shuffle`` the
:class:`~haptic_drake.sim.placer.ObjectPlacer`, the world putting the object back between
grasps. It exports dotted port names:

    input  wrist.yaw_command (1)  hand yaw of the next grasp (rad, world), latched per cycle
    input  hand.action_command (1) action index of the next grasp (``scene.actions``),
                                  latched with the yaw (unconnected: action 0)
    output contacts               FingerContacts latched at each read (palm frame)
    output grasp_count (1)        grasps read so far
    output object_yaw (1)         the object's yaw, as a pose sensor on the table gives it
                                  (not with ``yaw_sensor=False``)
    output touch_height (1)       the palm's height at this grasp's first touch (m, the
                                  guarded approach on the wrist sensor; NaN: none)
    output wrist.wrench (6)       the wrist force-torque sensor (torque, force; palm frame)
    output object_top (1)         with ``loop.vision`` only: the object's highest point (m),
                                  as a depth camera gives it: the approach height, turn lift
    output hand.action (1)        the action index of the current grasp (latched)
    output hand.state             the hand's joint positions and velocities (its encoders)
    output hand.reading           HandReading latched at each read (palm height, finger
                                  joints, palm contact: HandStateExtractor)
    output wrist.state            the wrist's yaw and approach and their rates
    output object_centre (2)      with ``loop.follow`` only: where the object is (m, x, y),
                                  where the fingers felt it at the last read (a camera's
                                  with ``loop.vision``)

:class:`~haptic_drake.diagrams.replay_station.ReplayStation` answers the same ports from a
grasp database, so a user swaps simulated for recorded grasps by changing the line that
makes the station. Each station says when its
grasps happen (:class:`GraspSchedule`): when to choose the next yaw and when a new grasp
can be read, for the recognition systems' periodic events.

The start state is the model's: the joints' defaults (wrist at yaw 0, lifted ``lift``
clear of the object, spread at the approach's), the object's default floating pose (its
nominal pose on the table) and the driver's declared initial motors, so
``CreateDefaultContext()`` is the start of a run; :func:`initialize` then applies a seed
(the recognition noise, the exploration, the ``shuffle`` placement).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain

from haptic_drake.config import GraspConfig
from haptic_drake.errors import ConfigError
from haptic_drake.sim.contacts import ContactExtractor
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig, loop_for, top_turn_lift, turn_lift
from haptic_drake.sim.grasp import ActionPlan
from haptic_drake.sim.hand import BarrettHandDriver
from haptic_drake.sim.hand_state import HandStateExtractor
from haptic_drake.sim.placement import grasp_config_for, place_object, placement, validate_between
from haptic_drake.sim.placer import ObjectPlacer
from haptic_drake.sim.pose_sensor import (
    ObjectCentreSensor,
    ObjectHeightSensor,
    ObjectTopSensor,
    ObjectYawSensor,
)
from haptic_drake.sim.touch_centre import ContactCentre
from haptic_drake.sim.wrist_ft import WristForceTorqueSensor
from haptic_drake.sim.scene import GraspScene, add_grasp_scene, object_pose

CLASSIFY_DELAY = LoopCycleConfig.classify_delay
"""A classifier on a GraspStation updates this long after each read (s; on the plant's
step grid): the default of ``loop.classify_delay``, which a station uses."""
STATION_SYSTEM_NAMES = (
    "plant", "scene_graph", "hand_driver", "grasp_cycler", "wrist_sensor", "contact_extractor",
    "object_yaw_sensor", "hand_state_extractor",
)
"""The leaf systems of a touch-only station (the default); ``loop.vision`` adds the
camera's ``object_height_sensor`` and ``object_top_sensor`` after the yaw sensor."""
PLACER_SYSTEM_NAMES = ("object_placer",)
"""What a ``reset`` or ``shuffle`` station adds (after the others): the world's hand that
puts the object back between grasps (:class:`~haptic_drake.sim.placer.ObjectPlacer`)."""
KEEP_SYSTEM_NAMES = ("approach_force", "contact_centre")
"""What a ``keep`` station adds (after the others): the approach servo's force, which the
place feels, and the object's centre as the fingers felt it, which the following wrist
reads (``object_centre_sensor`` with ``loop.vision``)."""
STATION_INPUTS = ("wrist.yaw_command", "hand.action_command")
STATION_OUTPUTS = ("contacts", "grasp_count", "object_yaw", "hand.state", "wrist.state",
                   "touch_height", "wrist.wrench", "hand.action")
"""A touch-only station's outputs (``loop.vision`` adds ``object_top`` before
``touch_height``)."""
STATION_OUTPUTS += ("hand.reading",)  # the hand's reading at each read (HandStateExtractor)


@dataclass(frozen=True)
class GraspSchedule:
    """When a station's grasps happen (s): one grasp per ``period``; the next yaw is best
    chosen at ``choose_offset`` (mod the period), a new grasp can be read from
    ``classify_offset`` on."""

    period: float
    choose_offset: float
    classify_offset: float


class GraspStation(Diagram):
    """The robot's side of the closed loop on ``object_name`` (see the module doc).

    Parameters: the object (YCB id or alias), the physics and grasp cycle
    (:class:`GraspConfig`), the loop timing (:class:`LoopCycleConfig`), a Meshcat to
    draw in (headless if None), and ``between``: what happens to the object between two
    grasps, ``keep`` (the default, as ``identify --physics``), ``reset`` or ``shuffle``.
    Everything ``between`` implies is derived here, so a station built by hand runs as
    the command line's does: for ``keep`` the loop's unset levers go on (the place, the
    following wrist, the place at home, the gentle release, avoiding an action that
    missed: :func:`~haptic_drake.sim.cycle.loop_for`) and the object rests on its own
    geometry, without ``scene.table.object_feet``
    (:func:`~haptic_drake.sim.placement.grasp_config_for`); the config and loop as run
    are ``config`` and ``loop``. Handles to the parts: ``scene`` (plant, joints, bodies),
    ``driver``, ``cycler``, ``extractor``, ``yaw_sensor``, ``hand_state``; ``schedule`` for the
    recognition systems. ``yaw_sensor=False`` leaves the ObjectYawSensor (and the
    ``object_yaw`` output) out: a robot without a pose sensor (``yaw_sensor`` is None).
    """

    def __init__(self, object_name: str, config: GraspConfig | None = None,
                 loop: LoopCycleConfig | None = None, meshcat: Meshcat | None = None,
                 yaw_sensor: bool = True, between: str = "keep"):
        super().__init__()
        config = grasp_config_for(config or GraspConfig(), between)  # checks between
        loop = loop_for(loop or LoopCycleConfig(), between)
        config.validate()
        loop.validate(config.scene.plant.time_step)
        builder = DiagramBuilder()
        scene = add_grasp_scene(builder, object_name, config.scene, planar=loop.follow)
        plant = scene.plant
        plan = ActionPlan.of(scene, config)
        # Touch only: the measured policy finds each top with the guarded approach.
        probe = config.probe if plan.measured and not loop.vision else None
        top = (None if probe is not None
               else ObjectTopSensor(plant, scene.scene_graph, scene.object_body))
        if probe is not None:  # the start state: the palm at the probe's start height
            start_offset, lift = plan.wrist_for_palm(0, probe.start_height), 0.0
        else:  # lifted clear of the top at its nominal pose, as the camera reads it
            top0 = top.top_at(object_pose())
            start_offset = plan.offset(0, top0)
            lift = (top_turn_lift(scene.approach.height - start_offset, scene.approach.standoff,
                                  top0, loop.clearance)
                    if scene.approach.direction == "top"
                    else turn_lift(scene.approach, scene.object_info, loop.clearance))
        spread = math.radians(scene.approach.spread_deg)
        # The start state, in the model: yaw 0, lifted clear, fingers spread, object nominal.
        scene.yaw_joint.set_default_angle(0.0)
        scene.approach_joint.set_default_translation(start_offset - lift)
        for finger in ("F1", "F2"):
            plant.GetJointByName(f"{finger}_spread_joint", scene.hand).set_default_angle(spread)
        plant.SetDefaultFloatingBaseBodyPose(scene.object_body, object_pose())
        driver = builder.AddNamedSystem("hand_driver", BarrettHandDriver(
            plant, scene.hand, config.scene.hand, initial_motor=np.array([0.0, 0.0, 0.0, spread])))
        cycler = builder.AddNamedSystem(
            "grasp_cycler", GraspCycler(config.cycle, loop, scene.approach, lift, plant.time_step(),
                                        plan, start_offset, config.scene.hand.finger_speed,
                                        probe, centre_from_touch=loop.follow and not loop.vision,
                                        weigh=config.weigh, squeeze=config.squeeze,
                                        palm_rotation=_palm_rotation(scene), distal_kp=driver.distal_kp)
        )
        connect_driver = builder.Connect
        connect_driver(driver.GetOutputPort("breakaway"), cycler.GetInputPort("breakaway"))
        connect_driver(driver.GetOutputPort("distal_target"), cycler.GetInputPort("distal_target"))
        connect_driver(cycler.GetOutputPort("squeeze"), driver.GetInputPort("squeeze"))
        wrist_sensor = builder.AddNamedSystem("wrist_sensor", WristForceTorqueSensor(
            plant, scene.palm, config.wrist_sensor))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        wrist_sensor.GetInputPort("reaction_forces"))
        builder.Connect(wrist_sensor.GetOutputPort("wrench"), cycler.GetInputPort("wrist_wrench"))
        extractor = builder.AddNamedSystem(
            "contact_extractor",
            ContactExtractor(plant, scene.hand, scene.object_body, config.contacts),
        )
        sensor = (builder.AddNamedSystem("object_yaw_sensor", ObjectYawSensor(scene.object_body))
                  if yaw_sensor else None)
        height = (builder.AddNamedSystem("object_height_sensor",
                                         ObjectHeightSensor(scene.object_body))
                  if top is not None else None)
        if top is not None:
            builder.AddNamedSystem("object_top_sensor", top)
        connect = builder.Connect
        connect(cycler.GetOutputPort("grip"), driver.GetInputPort("grip"))
        connect(plant.get_state_output_port(scene.hand), driver.GetInputPort("hand_state"))
        connect(driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(scene.hand))
        connect(cycler.GetOutputPort("wrist_desired_state"),
                plant.get_desired_state_input_port(scene.wrist))
        connect(plant.get_contact_results_output_port(), extractor.GetInputPort("contact_results"))
        connect(plant.get_body_poses_output_port(), extractor.GetInputPort("body_poses"))
        if sensor is not None:
            connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
        connect(extractor.GetOutputPort("contacts"), cycler.GetInputPort("contacts"))
        if top is not None:  # the camera
            connect(plant.get_body_poses_output_port(), height.GetInputPort("body_poses"))
            connect(height.GetOutputPort("object_height"), cycler.GetInputPort("object_height"))
            connect(plant.get_body_poses_output_port(), top.GetInputPort("body_poses"))
            connect(top.GetOutputPort("object_top"), cycler.GetInputPort("object_top"))
        builder.ExportInput(cycler.GetInputPort("grasp_yaw"), "wrist.yaw_command")
        builder.ExportInput(cycler.GetInputPort("grasp_action"), "hand.action_command")
        builder.ExportOutput(cycler.GetOutputPort("read_contacts"), "contacts")
        builder.ExportOutput(cycler.GetOutputPort("grasp_count"), "grasp_count")
        if sensor is not None:
            builder.ExportOutput(sensor.GetOutputPort("object_yaw"), "object_yaw")
        builder.ExportOutput(plant.get_state_output_port(scene.hand), "hand.state")
        builder.ExportOutput(plant.get_state_output_port(scene.wrist), "wrist.state")
        hand_state = builder.AddNamedSystem("hand_state_extractor", HandStateExtractor(
            plant, scene.hand, scene.wrist, scene.approach_joint, scene.object_body,
            config.contacts))
        connect(plant.get_state_output_port(scene.hand), hand_state.GetInputPort("hand_state"))
        connect(plant.get_state_output_port(scene.wrist), hand_state.GetInputPort("wrist_state"))
        connect(plant.get_contact_results_output_port(), hand_state.GetInputPort("contact_results"))
        connect(hand_state.GetOutputPort("hand_reading"), cycler.GetInputPort("hand_reading"))
        if top is not None:
            builder.ExportOutput(top.GetOutputPort("object_top"), "object_top")
        builder.ExportOutput(cycler.GetOutputPort("touch_height"), "touch_height")
        builder.ExportOutput(wrist_sensor.GetOutputPort("wrench"), "wrist.wrench")
        builder.ExportOutput(cycler.GetOutputPort("grasp_action"), "hand.action")
        builder.ExportOutput(cycler.GetOutputPort("read_hand_reading"), "hand.reading")
        _add_keep_levers(builder, scene, cycler, loop, driver, extractor)
        placer = None
        if between != "keep":  # the world puts the object back between grasps
            size = scene.object_info.size
            placer = builder.AddNamedSystem("object_placer", ObjectPlacer(
                plant, scene.object_body, between, cycler.timing.period, loop.put_back_time,
                0.5 * math.sqrt(sum(x * x for x in size)), loop.shuffle_radius))
            connect(plant.get_body_poses_output_port(), placer.GetInputPort("body_poses"))
            connect(plant.get_body_spatial_velocities_output_port(),
                    placer.GetInputPort("body_spatial_velocities"))
            connect(placer.GetOutputPort("spatial_force"),
                    plant.get_applied_spatial_force_input_port())
        if meshcat is not None:
            MeshcatVisualizer.AddToBuilder(
                builder, scene.scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
            )
        builder.BuildInto(self)
        self.scene: GraspScene = scene
        self.config, self.loop, self.between = config, loop, between
        self.driver, self.cycler, self.extractor, self.yaw_sensor = driver, cycler, extractor, sensor
        self.hand_state = hand_state
        self.placer = placer
        """The ObjectPlacer (``reset``, ``shuffle``); None for ``keep``."""
        self.top_sensor = top
        """The camera's top (``loop.vision``, or an object's own approach); None: touch."""
        self.wrist_sensor = wrist_sensor
        t = cycler.timing
        self.schedule = GraspSchedule(t.period, t.first_latch - loop.choose_lead,
                                      t.first_latch + t.released + loop.classify_delay)

    @property
    def object_id(self) -> str:
        return self.scene.object_info.ycb_id

    def place_object(self, root_context: Context, between: str, seed: int, grasp: int) -> None:
        """Put the object where ``between`` puts it before grasp number ``grasp`` (the
        world acting, with the hand lifted clear); nothing for ``keep`` after the first."""
        pose = placement(between, seed, grasp, self.loop.shuffle_radius)
        if pose is not None:
            plant = self.scene.plant
            place_object(plant, plant.GetMyMutableContextFromRoot(root_context),
                         self.scene.object_body, pose)


def _palm_rotation(scene: GraspScene) -> np.ndarray:
    """R_WP of the palm at yaw 0: the wrist's fixed geometry (the weigh's vertical)."""
    plant = scene.plant
    return plant.EvalBodyPoseInWorld(plant.CreateDefaultContext(), scene.palm).rotation().matrix()


def _add_keep_levers(builder: DiagramBuilder, scene: GraspScene, cycler: GraspCycler,
                     loop: LoopCycleConfig, driver: BarrettHandDriver,
                     extractor: ContactExtractor) -> None:
    """What ``keep`` needs to hold: the place phase feels the approach servo's force (its
    actuation, as a motor's current gives it) and opens gently from the finger motors'
    measured angles (the driver's ``motor``, its encoders), and ``follow`` re-centres the planar wrist
    on an ObjectCentreSensor's reading (exported as ``object_centre``)."""
    plant = scene.plant
    if loop.place:
        actuators = [plant.get_joint_actuator(i).name() for i in plant.GetJointActuatorIndices(scene.wrist)]
        select = np.zeros((1, len(actuators)))
        select[0, actuators.index(scene.approach_joint.name())] = 1.0
        force = builder.AddNamedSystem("approach_force", MatrixGain(select))
        builder.Connect(plant.get_net_actuation_output_port(scene.wrist), force.get_input_port())
        builder.Connect(force.get_output_port(), cycler.GetInputPort("approach_force"))
        builder.Connect(driver.GetOutputPort("motor"), cycler.GetInputPort("motor"))
    if loop.follow:
        if loop.vision:
            centre = builder.AddNamedSystem("object_centre_sensor", ObjectCentreSensor(
                plant, scene.scene_graph, scene.object_body))
        else:  # where the fingers feel it
            centre = builder.AddNamedSystem("contact_centre", ContactCentre(scene.palm))
            builder.Connect(extractor.GetOutputPort("contacts"), centre.GetInputPort("contacts"))
        builder.Connect(plant.get_body_poses_output_port(), centre.GetInputPort("body_poses"))
        builder.Connect(centre.GetOutputPort("object_centre"), cycler.GetInputPort("object_centre"))
        builder.Connect(cycler.GetOutputPort("planar_desired_state"),
                        plant.get_desired_state_input_port(scene.wrist_base))
        builder.ExportOutput(centre.GetOutputPort("object_centre"), "object_centre")


def _subsystems(system: Any):
    yield system
    if isinstance(system, Diagram):
        for child in system.GetSystems():
            yield from _subsystems(child)


def initialize(diagram: Diagram, context: Context, seed: int = 0, between: str | None = None) -> None:
    """Make ``context`` (a root Context of ``diagram``, at its defaults) the start of run
    ``seed``: every system with a seed (PPFClassifier, ExplorationController) takes it,
    and every station's object is placed as its ``between`` places it before the first
    grasp (``keep``/``reset``: nominal, the default; ``shuffle``: drawn from the seed).
    ``between``, if given, must be the one the stations were built with.

    The one place a run's start is set, as dm_control's ``initialize_episode``: the
    physics runner, the examples and a user's own diagram all call it.
    """
    from haptic_drake.seeds import validate_seed

    seed = validate_seed(seed)
    if between is not None:
        validate_between(between)
    for system in _subsystems(diagram):
        if hasattr(system, "set_seed"):
            system.set_seed(system.GetMyMutableContextFromRoot(context), seed)
        if isinstance(system, GraspStation):
            check_between(system, between)
            system.place_object(context, system.between, seed, 0)
        elif isinstance(system, Diagram) and hasattr(system, "place_object"):  # a replay
            system.place_object(context, "keep", seed, 0)


def check_between(station: Any, between: str | None) -> None:
    """Refuse a run whose ``between`` is not the one ``station`` was built for: keep's
    levers and the object's feet are part of the station (:class:`GraspStation`)."""
    built = getattr(station, "between", None)
    if between is not None and built is not None and between != built:
        raise ConfigError(f"this station was built for between={built!r}, not {between!r}: "
                          f"build it with GraspStation(..., between={between!r})")


def __getattr__(name: str) -> Any:
    """``ReplayStation`` moved to :mod:`haptic_drake.diagrams.replay_station` (it joins
    ``sim`` and ``data``); this old name still works, with a DeprecationWarning."""
    if name == "ReplayStation":
        return _moved(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _moved(name: str) -> Any:
    import importlib
    import warnings

    warnings.warn(f"haptic_drake.sim.station.{name} is deprecated: import it from "
                  "haptic_drake.diagrams", DeprecationWarning, stacklevel=3)
    # By name: a deprecated alias is not a dependency of sim on diagrams (the layers).
    return getattr(importlib.import_module("haptic_drake.diagrams.replay_station"), name)
