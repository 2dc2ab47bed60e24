"""One grasp cycle in full physics: open, place the hand at yaw phi, approach, close, hold,
read the contacts, release, retreat.

:class:`GraspSequencer` is the cycle's clock (a LeafSystem that commands the wrist and the
grip from the time since the cycle began); :class:`GraspRunner` builds the diagram once
per object and runs any number of cycles from a fresh initial state, deterministically.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.analysis import Simulator
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    DiscreteValues,
    LeafSystem,
)

from haptic_drake.config import ApproachConfig, GraspConfig, GraspCycleConfig
from haptic_drake.procedures_config import ProbeConfig, SqueezeConfig, WeighConfig
from haptic_drake.contact_types import (
    FINGER_NAMES,
    FingerContacts,
    GraspOutcome,
    GraspPose,
    HandReading,
    validate_yaw,  # noqa: F401 (re-exported: its old home)
)
from haptic_drake.failures import is_simulation_failure
from haptic_drake.sim.contacts import ContactExtractor
from haptic_drake.sim.hand import GRIP_SIZE, BarrettHandDriver
from haptic_drake.sim.hand_state import HandStateExtractor
from haptic_drake.sim.pose_sensor import ObjectTopSensor
from haptic_drake.sim.scene import GraspScene, add_grasp_scene, object_pose
from haptic_drake.sim.procedures import (
    compliance_reading, grasp_times, lifted, lowered, probe_touched, probe_wrist, squeeze_step,
    weight_reading,
)
from haptic_drake.sim.grasp_schedule import (  # noqa: F401 (their old home: importable here)
    ActionPlan,
    approach_offset,
    close_together,
    cycle_setpoints,
    grip_setpoint,
    smoothstep,
    wrist_setpoint,
)
from haptic_drake.sim.settle import SettleDetector, settled_monitor
from haptic_drake.sim.wrist_ft import WristForceTorqueSensor, vertical_load

PROBE_STATE = 11
"""The probe's discrete state: touched, decided, touch time, touch height, the tare (6),
tared."""


class GraspSequencer(LeafSystem):
    """The database grasp's clock: the probe (the guarded approach), the grasp cycle,
    the weigh and the squeeze (:mod:`haptic_drake.sim.procedures`).

    Input ports:
        object_top (1): a measured top (m) for the measured approach height without a
            probe (the vision modality: a camera's; read by :func:`initialize_grasp`).
        wrist_wrench (6): the wrist force-torque sensor's reading (torque then force),
            watched for the probe's first touch (tared at the start).
        hand_reading: :class:`HandReading` (the palm height from the wrist's encoder),
            latched at the touch.
    Output ports:
        grip (4): for :class:`BarrettHandDriver`'s grip input.
        wrist_desired_state (4): yaw, approach, and their rates, for the wrist servos.
        squeeze (1): how far the distal targets ease (rad), for the driver's
            ``squeeze``.
    State (discrete): the cycle's start time (s), its yaw (rad), the wrist offset (m, the
        approach height) and the action index; the probe's: touched (1/0), decided
        (1/0), touch time (s), the palm height at the touch (m), the tare (6).
    Events: with a probe, one every plant step during the descent: it tares the sensor
        at the first, then latches the first touch (the force past ``touch_force``) or
        the bottom, and the grasp's offset from it.
    Parameters: the cycle and the approach; ``plan`` the actions (default: the approach
        alone); ``probe``, ``weigh``, ``squeeze`` the procedures (None: off; the probe
        only with the measured policy); ``time_step`` the plant's step.
    """

    def __init__(self, cycle: GraspCycleConfig, approach: ApproachConfig,
                 plan: ActionPlan | None = None, probe: ProbeConfig | None = None,
                 weigh: WeighConfig | None = None, squeeze: SqueezeConfig | None = None,
                 time_step: float = 1.0 / 512.0):
        super().__init__()
        cycle.validate()
        self._cycle, self._approach = cycle, approach
        self.plan = plan or ActionPlan(approach)
        self.probe = probe if self.plan.measured else None
        self.weigh, self.squeeze = weigh, squeeze
        self.times = grasp_times(cycle, self.probe, weigh, squeeze, time_step)
        self.DeclareVectorInputPort("object_top", 1)
        self._wrench_in = self.DeclareVectorInputPort("wrist_wrench", 6)
        self._hand_in = self.DeclareAbstractInputPort(
            "hand_reading", AbstractValue.Make(HandReading()))
        self._state = self.DeclareDiscreteState(np.zeros(4))
        self._probe = self.DeclareDiscreteState(np.zeros(PROBE_STATE))
        deps = {self.time_ticket(), self.xd_ticket()}
        self.DeclareVectorOutputPort("grip", GRIP_SIZE, self._calc_grip, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "wrist_desired_state", 4, self._calc_wrist, prerequisites_of_calc=deps
        )
        self.DeclareVectorOutputPort(
            "squeeze", 1, self._calc_squeeze, prerequisites_of_calc={self.time_ticket(),
                                                                     self.xd_ticket()})
        if self.probe is not None:
            self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._watch_probe)

    def start_cycle(self, context: Context, start_time: float, yaw: float,
                    offset: float = 0.0, action: int = 0) -> None:
        context.SetDiscreteState(self._state, np.array([start_time, yaw, offset, action]))
        context.SetDiscreteState(self._probe, np.zeros(PROBE_STATE))

    def tare(self, context: Context) -> np.ndarray:
        """The wrist sensor's reading at the probe's start, in free air (zeros: none)."""
        return context.get_discrete_state(self._probe).get_value()[4:10].copy()

    def touch_height(self, context: Context) -> float:
        """The palm height at the probe's first touch (m); NaN: none (or no probe)."""
        touched, _, _, height = context.get_discrete_state(self._probe).get_value()[:4]
        return float(height) if touched else math.nan

    def probe_start_offset(self, k: int) -> float:
        """The wrist's approach position (m) with the palm at the probe's start height."""
        return self.plan.wrist_for_palm(k, self.probe.start_height)

    def _watch_probe(self, context: Context, discrete: DiscreteValues) -> None:
        # Every step of the descent: lean unless it is still watching.
        start, _, _, k = context.get_discrete_state(self._state).get_value()
        x = context.get_discrete_state(self._probe).get_value()
        t = context.get_time() - start
        if x[1] or not self._wrench_in.HasValue(context):
            return
        probe = self.probe
        if t < probe.watch_from:  # still speeding up: the hand's inertia loads the sensor
            return
        if not x[10]:  # the first step at the steady speed: the tare, in free air
            y = x.copy()
            y[4:10], y[10] = self._wrench_in.Eval(context), 1.0
            discrete.set_value(self._probe, y)
            return
        if t >= probe.descent_time:  # the bottom, untouched (the stop's jolt is no touch)
            touched = False
        else:
            touched = probe_touched(self._wrench_in.Eval(context), x[4:10], probe)
            if not touched:
                return
        y = x.copy()
        top = -math.inf  # no touch: the top is below the probe's bottom (the floor's grasp)
        y[1], y[2] = 1.0, t
        if touched:
            height = self._hand_in.Eval(context).palm_height
            y[0], y[3], top = 1.0, height, height
        discrete.set_value(self._probe, y)
        state = context.get_discrete_state(self._state).get_value().copy()
        state[2] = self.plan.offset(int(k), top)
        discrete.set_value(self._state, state)

    def _calc_grip(self, context: Context, output: BasicVector) -> None:
        start, _, _, k = context.get_discrete_state(self._state).get_value()
        tau = context.get_time() - start - self.times.probe
        approach = self.plan.approaches[int(k)]
        after = tau - self._cycle.read_time
        if 0.0 <= after < self.times.extra:  # the weigh and the squeeze hold it closed
            output.SetFromVector(grip_setpoint(self._cycle.close_start, self._cycle, approach))
            return
        if after >= self.times.extra:
            tau -= self.times.extra
        output.SetFromVector(grip_setpoint(tau, self._cycle, approach))

    def _calc_wrist(self, context: Context, output: BasicVector) -> None:
        start, yaw, offset, k = context.get_discrete_state(self._state).get_value()
        t = context.get_time() - start
        approach = self.plan.approaches[int(k)]
        if t < self.times.probe:
            x = context.get_discrete_state(self._probe).get_value()
            q, rate = probe_wrist(t, self.probe, self.probe_start_offset(int(k)),
                                  float(x[2]) if x[1] else None, offset)
            output.SetFromVector(np.array([yaw, q, 0.0, rate]))
            return
        tau = t - self.times.probe
        after = tau - self._cycle.read_time
        held = self.times.squeeze_end - self.times.read  # the weigh and the squeeze
        if after < 0:
            up, rate = 0.0, 0.0
        elif after < held:
            up, rate = lifted(after, self.weigh)
        else:  # back down before letting go
            up, rate = lowered(min(after, self.times.extra) - held, self.weigh)
        if after >= self.times.extra:
            tau -= self.times.extra
            rate = 0.0
        wrist = wrist_setpoint(min(tau, self._cycle.read_time) if 0 <= after < self.times.extra
                               else tau, self._cycle, approach, yaw, offset - up)
        wrist[3] -= rate
        output.SetFromVector(wrist)

    def _calc_squeeze(self, context: Context, output: BasicVector) -> None:
        start = context.get_discrete_state(self._state).get_value()[0]
        s = context.get_time() - start - self.times.weigh
        inside = s < self.times.squeeze_end - self.times.weigh
        output.SetAtIndex(0, squeeze_step(s, self.squeeze) if inside else 0.0)


@dataclass(frozen=True)
class GraspDiagram:
    diagram: Diagram
    scene: GraspScene
    driver: BarrettHandDriver
    sequencer: GraspSequencer
    extractor: ContactExtractor
    settle: SettleDetector | None = None
    """Only with the settled read (``config.cycle.settle``)."""
    hand_state: HandStateExtractor | None = None
    """The hand's reading (palm height, finger joints, palm contact)."""
    top_sensor: ObjectTopSensor | None = None
    """The vision modality's top (a camera's), only without the probe."""
    wrist_sensor: WristForceTorqueSensor | None = None


def build_grasp_diagram(
    object_name: str, config: GraspConfig | None = None, meshcat: Meshcat | None = None
) -> GraspDiagram:
    """Plant, hand driver, cycle sequencer and contact extractor, wired by port name.
    Headless unless a Meshcat is given."""
    config = config or GraspConfig()
    config.validate()  # one ConfigError before anything is built
    builder = DiagramBuilder()
    scene = add_grasp_scene(builder, object_name, config.scene)
    plant = scene.plant
    spread = math.radians(scene.approach.spread_deg)  # the start state is the model's:
    for finger in ("F1", "F2"):  # fingers spread, motors open, wrist at yaw 0 and slide 0
        plant.GetJointByName(f"{finger}_spread_joint", scene.hand).set_default_angle(spread)
    plant.SetDefaultFloatingBaseBodyPose(scene.object_body, object_pose())
    driver = builder.AddNamedSystem("hand_driver", BarrettHandDriver(
        plant, scene.hand, config.scene.hand, initial_motor=np.array([0.0, 0.0, 0.0, spread])))
    sequencer = builder.AddNamedSystem("grasp_sequencer", GraspSequencer(
        config.cycle, scene.approach, ActionPlan.of(scene, config), config.probe,
        config.weigh, config.squeeze, config.scene.plant.time_step))
    wrist_sensor = builder.AddNamedSystem("wrist_sensor", WristForceTorqueSensor(
        plant, scene.palm, config.wrist_sensor))
    builder.Connect(plant.get_reaction_forces_output_port(),
                    wrist_sensor.GetInputPort("reaction_forces"))
    builder.Connect(wrist_sensor.GetOutputPort("wrench"), sequencer.GetInputPort("wrist_wrench"))
    builder.Connect(sequencer.GetOutputPort("squeeze"), driver.GetInputPort("squeeze"))
    top = None
    if scene.measured and config.probe is None:  # vision: a camera gives the top
        top = builder.AddNamedSystem("object_top_sensor", ObjectTopSensor(
            plant, scene.scene_graph, scene.object_body))
        builder.Connect(plant.get_body_poses_output_port(), top.GetInputPort("body_poses"))
        builder.Connect(top.GetOutputPort("object_top"), sequencer.GetInputPort("object_top"))
    extractor = builder.AddNamedSystem(
        "contact_extractor",
        ContactExtractor(plant, scene.hand, scene.object_body, config.contacts),
    )
    builder.Connect(sequencer.GetOutputPort("grip"), driver.GetInputPort("grip"))
    builder.Connect(plant.get_state_output_port(scene.hand), driver.GetInputPort("hand_state"))
    builder.Connect(driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(scene.hand))
    builder.Connect(
        sequencer.GetOutputPort("wrist_desired_state"), plant.get_desired_state_input_port(scene.wrist)
    )
    builder.Connect(plant.get_contact_results_output_port(), extractor.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), extractor.GetInputPort("body_poses"))
    builder.ExportOutput(extractor.GetOutputPort("contacts"), "contacts")
    hand_state = builder.AddNamedSystem("hand_state_extractor", HandStateExtractor(
        plant, scene.hand, scene.wrist, scene.approach_joint, scene.object_body, config.contacts))
    builder.Connect(plant.get_state_output_port(scene.hand), hand_state.GetInputPort("hand_state"))
    builder.Connect(plant.get_state_output_port(scene.wrist), hand_state.GetInputPort("wrist_state"))
    builder.Connect(plant.get_contact_results_output_port(),
                    hand_state.GetInputPort("contact_results"))
    builder.ExportOutput(hand_state.GetOutputPort("hand_reading"), "hand_reading")
    builder.Connect(hand_state.GetOutputPort("hand_reading"), sequencer.GetInputPort("hand_reading"))
    settle = None
    if config.cycle.settle is not None:
        settle = builder.AddNamedSystem("settle_detector", SettleDetector(
            config.cycle.settle, plant.num_positions(scene.hand), plant.num_velocities(scene.hand),
            config.scene.plant.time_step))
        builder.Connect(plant.get_state_output_port(scene.hand), settle.GetInputPort("hand_state"))
        builder.Connect(extractor.GetOutputPort("contacts"), settle.GetInputPort("contacts"))
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(
            builder, scene.scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
        )
    return GraspDiagram(builder.Build(), scene, driver, sequencer, extractor, settle,
                        hand_state=hand_state, top_sensor=top, wrist_sensor=wrist_sensor)


def initialize_grasp(parts: GraspDiagram, context: Context, pose: GraspPose,
                     default: Context | None = None) -> None:
    """Make ``context`` (a root Context of ``parts.diagram``) the start of one grasp at
    ``pose``: the defaults (from ``default``, a default Context, if given), then the
    hand's yaw and the object's placement."""
    scene = parts.scene
    if default is not None:
        context.SetTimeStateAndParametersFrom(default)
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    yaw = math.radians(pose.yaw_deg)
    scene.yaw_joint.set_angle(plant_context, yaw)
    scene.plant.SetFreeBodyPose(
        plant_context, scene.object_body,
        object_pose(pose.object_dx, pose.object_dy, pose.object_yaw_deg),
    )
    sequencer = parts.sequencer
    seq_context = sequencer.GetMyMutableContextFromRoot(context)
    plan = sequencer.plan
    k = plan.index(pose.action_index)
    offset = 0.0
    if plan.measured:  # the palm's height: the probe's start, or from a camera's top
        if sequencer.probe is not None:
            offset = sequencer.probe_start_offset(k)
        else:
            offset = plan.offset(k, sequencer.GetInputPort("object_top").Eval(seq_context)[0])
        scene.approach_joint.set_translation(plant_context, offset)
    if k != 0:  # the model's start state has action 0's spread
        spread = math.radians(plan.approaches[k].spread_deg)
        for finger in ("F1", "F2"):
            scene.plant.GetJointByName(f"{finger}_spread_joint", scene.hand).set_angle(
                plant_context, spread)
        parts.driver.set_motor(parts.driver.GetMyMutableContextFromRoot(context),
                               np.array([0.0, 0.0, 0.0, spread]))
    sequencer.start_cycle(seq_context, 0.0, yaw, offset, k)


class GraspRunner:
    """Runs grasp cycles on one object; builds its diagram once.

    Every :meth:`run` starts from the same initial state (only the hand yaw and the
    object's placement change), so a grasp is reproducible bit for bit.
    """

    def __init__(self, object_name: str, config: GraspConfig | None = None,
                 meshcat: Meshcat | None = None):
        self.config = config or GraspConfig()
        self.parts = build_grasp_diagram(object_name, self.config, meshcat)
        self.simulator = Simulator(self.parts.diagram)
        self.simulator.set_target_realtime_rate(1.0 if meshcat is not None else 0.0)
        self._default_context = self.parts.diagram.CreateDefaultContext()
        self.last_wall_time = 0.0
        self.last_read_positions: np.ndarray | None = None
        """The plant's positions at the last read (to render the grasp)."""

    @property
    def object_id(self) -> str:
        return self.parts.scene.object_info.ycb_id

    def _reset(self, pose: GraspPose) -> None:
        """The default Context (the model's start state), then what ``pose`` changes."""
        initialize_grasp(self.parts, self.simulator.get_mutable_context(), pose,
                         self._default_context)

    def read_contacts(self) -> tuple[FingerContacts, np.ndarray]:
        """Contacts now, and the object's pose X_PO in the palm frame."""
        context = self.simulator.get_context()
        scene = self.parts.scene
        contacts = self.parts.extractor.GetOutputPort("contacts").Eval(
            self.parts.extractor.GetMyContextFromRoot(context)
        )
        plant_context = scene.plant.GetMyContextFromRoot(context)
        X_WP = scene.plant.EvalBodyPoseInWorld(plant_context, scene.palm)
        X_WO = scene.plant.EvalBodyPoseInWorld(plant_context, scene.object_body)
        return contacts, (X_WP.inverse() @ X_WO).GetAsMatrix4()

    def read_hand(self) -> HandReading:
        """The hand's reading now (palm height, finger joints, palm contact), with the
        probe's touch height."""
        extractor, sequencer = self.parts.hand_state, self.parts.sequencer
        context = self.simulator.get_context()
        r = extractor.GetOutputPort("hand_reading").Eval(extractor.GetMyContextFromRoot(context))
        return HandReading(r.palm_height, r.finger_joints.copy(), r.palm_contact,
                           touch_height=sequencer.touch_height(
                               sequencer.GetMyContextFromRoot(context)))

    def _wrench(self) -> np.ndarray:
        """The wrist sensor's reading now, less the probe's tare (zeros without a probe)."""
        context = self.simulator.get_context()
        sensor, sequencer = self.parts.wrist_sensor, self.parts.sequencer
        wrench = sensor.GetOutputPort("wrench").Eval(sensor.GetMyContextFromRoot(context))
        return wrench - sequencer.tare(sequencer.GetMyContextFromRoot(context))

    def _palm_rotation(self) -> np.ndarray:
        """R_WP now: the palm's orientation, from the wrist's encoders and the hand's
        fixed geometry (what the arm's kinematics give)."""
        scene = self.parts.scene
        plant_context = scene.plant.GetMyContextFromRoot(self.simulator.get_context())
        return scene.plant.EvalBodyPoseInWorld(plant_context, scene.palm).rotation().matrix()

    def _weigh_and_squeeze(self, read: FingerContacts, hand: HandReading) -> HandReading:
        """Run the weigh and the squeeze after the read; ``hand`` with their readings."""
        seq, times = self.parts.sequencer, self.parts.sequencer.times
        if seq.weigh is None and seq.squeeze is None:
            return hand
        weight = com = math.nan
        wrench = np.full(6, np.nan)
        self.simulator.AdvanceTo(times.weigh)
        held, _ = self.read_contacts()
        if seq.weigh is not None:
            wrench = self._wrench()
            load = vertical_load(wrench, self._palm_rotation())
            weight, com = weight_reading(load.weight, load.weight * load.com_offset, read.valid,
                                         held.valid, read.position, held.position, seq.weigh)
        compliance = np.full(3, np.nan)
        if seq.squeeze is not None:
            before = self.read_hand().finger_joints[:, 1]
            driver = self.parts.driver
            driver_context = driver.GetMyContextFromRoot(self.simulator.get_context())
            stalled = driver.GetOutputPort("breakaway").Eval(driver_context) > 0.5
            target = driver.distal_targets(driver_context)
            self.simulator.AdvanceTo(times.squeeze_end)
            after, still = self.read_hand().finger_joints[:, 1], self.read_contacts()[0]
            compliance = compliance_reading(before, after, target, seq.squeeze.distal_step,
                                            driver.distal_kp, held.valid & stalled & still.valid)
        return dataclasses.replace(hand, weight=weight, com_offset=com, wrist_wrench=wrench,
                                   compliance=compliance)

    def run(self, pose: GraspPose, full_cycle: bool = True) -> GraspOutcome:
        """One grasp cycle; ``full_cycle=False`` stops after reading (skips release and
        retreat, which a database sweep that resets every grasp does not need)."""
        validate_yaw(pose.yaw_deg)
        start = time.perf_counter()
        self._reset(pose)
        settle = self.parts.settle
        read_time = None
        try:
            if settle is not None:  # AdvanceTo ends at the settled read, read_time at the latest
                self.simulator.set_monitor(settled_monitor(settle))
            self.simulator.Initialize()
            times = self.parts.sequencer.times
            self.simulator.AdvanceTo(times.read)
            if settle is not None:
                self.simulator.clear_monitor()
                read_time = self.simulator.get_context().get_time()
            contacts, X_PO = self.read_contacts()
            hand = self.read_hand()
            plant = self.parts.scene.plant
            self.last_read_positions = plant.GetPositions(
                plant.GetMyContextFromRoot(self.simulator.get_context())).copy()
            hand = self._weigh_and_squeeze(contacts, hand)
            if full_cycle:
                self.simulator.AdvanceTo(times.end)
        except RuntimeError as err:
            if not is_simulation_failure(err):  # anything but the solver giving up is a bug
                raise
            # Drake's solver failing is data, not a crash of the sweep.
            return GraspOutcome(self.object_id, pose, FingerContacts(), "sim_failure", str(err),
                                hand_reading=HandReading())
        finally:
            self.last_wall_time = time.perf_counter() - start
        if contacts.num_valid == 3:
            return GraspOutcome(self.object_id, pose, contacts, "ok", "", X_PO, read_time,
                                hand_reading=hand)
        missing = [FINGER_NAMES[i] for i in range(3) if not contacts.valid[i]]
        return GraspOutcome(
            self.object_id, pose, contacts, "no_contact", "no contact on " + ", ".join(missing),
            X_PO, read_time, hand_reading=hand,
        )
