"""One grasp cycle in full physics: open, place the hand at yaw phi, approach, close, hold,
read the contacts, release, retreat.

:class:`GraspSequencer` is the cycle's clock (a LeafSystem that commands the wrist and the
grip from the time since the cycle began); :class:`GraspRunner` builds the diagram once
per object and runs any number of cycles from a fresh initial state, deterministically.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    LeafSystem,
)

from haptic_drake.config import (
    ApproachConfig,
    ApproachPolicy,
    GraspAction,
    GraspConfig,
    GraspCycleConfig,
)
from haptic_drake.errors import ConfigError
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
from haptic_drake.sim.settle import SettleDetector, settled_monitor


def smoothstep(s: float) -> tuple[float, float]:
    """(value, d value / d s) of the cubic smoothstep on [0, 1]."""
    s = min(max(float(s), 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s)


def grip_setpoint(tau: float, cycle: GraspCycleConfig, approach: ApproachConfig) -> np.ndarray:
    """Grip command (4) at cycle time ``tau``: closed from close_start to the read."""
    closing = cycle.close_start <= tau < cycle.read_time
    motor = math.radians(cycle.grip_closed_deg) if closing else 0.0
    return np.array([motor, motor, motor, math.radians(approach.spread_deg)])


def close_together(tau: float, cycle: GraspCycleConfig, grip: np.ndarray, speed: float,
                   step: float) -> np.ndarray:
    """The grip command ``tau`` s into a grasp cycle, with its close (a step to closed)
    made a ramp at the motors' full ``speed`` (rad/s) that leads by two plant ``step``s:
    a finger that starts from open moves exactly as on the step (its motor slews at
    full speed either way), one still opening from the last grasp (after the gentle
    release F3 can be 0.1 rad from open at the close) joins the others instead of
    leading them and pushing the object alone."""
    if not cycle.close_start <= tau < cycle.read_time:
        return grip
    ramp = speed * (tau - cycle.close_start + 2.0 * step)
    out = grip.copy()
    out[:3] = np.minimum(grip[:3], ramp)
    return out


def wrist_setpoint(
    tau: float, cycle: GraspCycleConfig, approach: ApproachConfig, yaw: float,
    offset: float = 0.0,
) -> np.ndarray:
    """Wrist desired state (yaw, approach, their rates) at cycle time ``tau``; ``offset``
    (m along the approach axis) shifts the whole cycle: the measured approach height
    (:func:`approach_offset`)."""
    t_retreat = cycle.read_time + cycle.release_time
    if tau < t_retreat:
        s, ds = smoothstep(tau / cycle.approach_time)
        slide, rate = approach.standoff * s, approach.standoff * ds / cycle.approach_time
    else:
        s, ds = smoothstep((tau - t_retreat) / cycle.retreat_time)
        slide, rate = approach.standoff * (1.0 - s), -approach.standoff * ds / cycle.retreat_time
    return np.array([yaw, offset + slide, 0.0, rate])


def cycle_setpoints(
    tau: float, cycle: GraspCycleConfig, approach: ApproachConfig, yaw: float,
    offset: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Grip command and wrist desired state at cycle time ``tau``: the whole schedule."""
    return grip_setpoint(tau, cycle, approach), wrist_setpoint(tau, cycle, approach, yaw, offset)


def approach_offset(policy: ApproachPolicy, action: GraspAction, measured_top: float) -> float:
    """The wrist offset along the (downward) approach axis that puts the palm surface at
    the policy's height for ``measured_top``, from the floor height the palm is welded at
    (negative: higher)."""
    return policy.floor_height - policy.palm_height(action, measured_top)


class ActionPlan:
    """The approach of each action of a scene: the measured policy's (one per action,
    spread from the action, height from the measured top) or an object's own (one action,
    no offset). Shared by the GraspSequencer and the GraspCycler."""

    def __init__(self, approach: ApproachConfig, policy: ApproachPolicy | None = None,
                 actions: list[GraspAction] | None = None):
        self.policy, self.actions = policy, list(actions or [])
        self.measured = policy is not None
        self.approaches = ([policy.approach(a) for a in self.actions] if self.measured
                           else [approach])

    @classmethod
    def of(cls, scene: GraspScene, config: GraspConfig) -> ActionPlan:
        if scene.measured:
            return cls(scene.approach, config.scene.policy, config.scene.actions)
        return cls(scene.approach)

    def __len__(self) -> int:
        return len(self.approaches)

    def index(self, action: float) -> int:
        """The action index a ``grasp_action`` value or a pose names (checked)."""
        k = int(round(float(action)))
        if not 0 <= k < len(self.approaches):
            what = (f"{len(self.approaches)} actions" if self.measured
                    else "one action (the object's own approach)")
            raise ConfigError(f"action index {action!r} out of range: the scene has {what}")
        return k

    def offset(self, k: int, measured_top: float) -> float:
        """Wrist offset of action ``k`` for ``measured_top`` (0 for an object's own)."""
        if not self.measured:
            return 0.0
        return approach_offset(self.policy, self.actions[k], measured_top)


class GraspSequencer(LeafSystem):
    """The grasp cycle's clock.

    Input ports:
        object_top (1): the measured top (m), from an ObjectTopSensor; read by
            :func:`initialize_grasp` for the measured approach height.
    Output ports:
        grip (4): for :class:`BarrettHandDriver`'s grip input.
        wrist_desired_state (4): yaw, approach, and their rates, for the wrist servos.
    State (discrete): cycle start time (s), the yaw phi of this cycle (rad), the wrist
        offset (m, the measured height) and the action index.
    Parameters: the cycle and the approach; ``plan`` the actions (default: the approach
        alone).
    """

    def __init__(self, cycle: GraspCycleConfig, approach: ApproachConfig,
                 plan: ActionPlan | None = None):
        super().__init__()
        cycle.validate()
        self._cycle, self._approach = cycle, approach
        self.plan = plan or ActionPlan(approach)
        self.DeclareVectorInputPort("object_top", 1)
        self._state = self.DeclareDiscreteState(np.zeros(4))
        deps = {self.time_ticket(), self.xd_ticket()}
        self.DeclareVectorOutputPort("grip", GRIP_SIZE, self._calc_grip, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "wrist_desired_state", 4, self._calc_wrist, prerequisites_of_calc=deps
        )

    def start_cycle(self, context: Context, start_time: float, yaw: float,
                    offset: float = 0.0, action: int = 0) -> None:
        context.SetDiscreteState(self._state, np.array([start_time, yaw, offset, action]))

    def _calc_grip(self, context: Context, output: BasicVector) -> None:
        start, _, _, k = context.get_discrete_state(self._state).get_value()
        output.SetFromVector(grip_setpoint(context.get_time() - start, self._cycle,
                                           self.plan.approaches[int(k)]))

    def _calc_wrist(self, context: Context, output: BasicVector) -> None:
        start, yaw, offset, k = context.get_discrete_state(self._state).get_value()
        output.SetFromVector(wrist_setpoint(context.get_time() - start, self._cycle,
                                            self.plan.approaches[int(k)], yaw, offset))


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
        config.cycle, scene.approach, ActionPlan.of(scene, config)))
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
                        hand_state=hand_state, top_sensor=top)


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
    if plan.measured:  # the palm's height from the measured top, the spread from the action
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
        """The hand's reading now (palm height, finger joints, palm contact)."""
        extractor = self.parts.hand_state
        r = extractor.GetOutputPort("hand_reading").Eval(
            extractor.GetMyContextFromRoot(self.simulator.get_context()))
        return HandReading(r.palm_height, r.finger_joints.copy(), r.palm_contact)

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
            self.simulator.AdvanceTo(self.config.cycle.read_time)
            if settle is not None:
                self.simulator.clear_monitor()
                read_time = self.simulator.get_context().get_time()
            contacts, X_PO = self.read_contacts()
            hand = self.read_hand()
            plant = self.parts.scene.plant
            self.last_read_positions = plant.GetPositions(
                plant.GetMyContextFromRoot(self.simulator.get_context())).copy()
            if full_cycle:
                self.simulator.AdvanceTo(self.config.cycle.duration)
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
