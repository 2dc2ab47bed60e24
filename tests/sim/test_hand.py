"""The Barrett hand model against the fact sheet, and its drive (couplings, TorqueSwitch)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.geometry import AddRigidHydroelasticProperties, Box, ProximityProperties
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import ModelInstanceIndex, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from haptic_drake.assets import barrett
from haptic_drake.assets import locate
from haptic_drake.config import DEFAULT_TIME_STEP, ContactConfig, HandConfig, SceneConfig
from haptic_drake.errors import ConfigError
from haptic_drake.sim.contacts import ContactExtractor
from haptic_drake.sim.hand import BarrettHandDriver, finger_targets, update_clutch
from haptic_drake.sim.scene import add_barrett_hand


def _hand_plant(time_step: float = 0.0) -> tuple[MultibodyPlant, ModelInstanceIndex]:
    plant = MultibodyPlant(time_step)
    hand = add_barrett_hand(plant, weld_palm_to_world=True)
    plant.Finalize()
    return plant, hand


def test_joint_names_and_limits_match_fact_sheet():
    plant, hand = _hand_plant()
    expected = {
        "F1_spread_joint": 180, "F2_spread_joint": 180,
        "F1_proximal_joint": 140, "F2_proximal_joint": 140, "F3_proximal_joint": 140,
        "F1_distal_joint": 48, "F2_distal_joint": 48, "F3_distal_joint": 48,
    }
    for name, upper_deg in expected.items():
        joint = plant.GetJointByName(name, hand)
        assert joint.position_lower_limits()[0] == 0.0
        assert math.degrees(joint.position_upper_limits()[0]) == pytest.approx(upper_deg)
    assert plant.num_positions() == 8  # F3 has no spread joint


def test_masses_match_barrett_values():
    plant, hand = _hand_plant()
    mass = {plant.get_body(i).name(): plant.get_body(i).default_mass() for i in plant.GetBodyIndices(hand)}
    assert mass["palm"] == pytest.approx(0.60858)
    assert mass["F1_knuckle"] == mass["F2_knuckle"] == pytest.approx(0.14109)
    for f in barrett.FINGERS:
        assert mass[f"{f}_proximal"] == pytest.approx(0.062139)
        assert mass[f"{f}_distal"] == pytest.approx(0.04166)
    assert sum(mass.values()) == pytest.approx(1.20, abs=0.01)


def test_forward_kinematics_matches_fact_sheet():
    plant, hand = _hand_plant()
    context = plant.CreateDefaultContext()
    tip = np.array([0.05, 0.0095, 0.0])  # Barrett's tip frame in the distal link

    def f3_tip(prox: float, dist: float) -> np.ndarray:
        plant.GetJointByName("F3_proximal_joint").set_angle(context, prox)
        plant.GetJointByName("F3_distal_joint").set_angle(context, dist)
        return plant.GetFrameByName("F3_distal").CalcPoseInWorld(context).multiply(tip)

    np.testing.assert_allclose(f3_tip(0, 0), [0, 0.152, 0.118], atol=1.5e-3)
    np.testing.assert_allclose(f3_tip(2.443, 2.443 / 3), [0, -0.033, 0.075], atol=1.5e-3)
    # Spread 90 deg puts F1 on -x, F2 on +x (a "T").
    plant.GetJointByName("F1_spread_joint").set_angle(context, math.pi / 2)
    plant.GetJointByName("F2_spread_joint").set_angle(context, math.pi / 2)
    p1 = plant.GetFrameByName("F1_proximal").CalcPoseInWorld(context).translation()
    p2 = plant.GetFrameByName("F2_proximal").CalcPoseInWorld(context).translation()
    assert p1[0] == pytest.approx(-0.075, abs=1e-3) and p2[0] == pytest.approx(0.075, abs=1e-3)


def test_hand_contact_geometry_is_compliant_and_self_filtered():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(SceneConfig().plant, builder)
    hand = add_barrett_hand(plant)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    geometries = [g for b in plant.GetBodyIndices(hand)
                  for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))]
    assert len(geometries) == 4 + 2 * 2 + 3 * (1 + 2)
    for g in geometries:
        props = inspector.GetProximityProperties(g)
        assert props.GetProperty("hydroelastic", "hydroelastic_modulus") == barrett.HAND_MODULUS
    assert all(inspector.CollisionFiltered(a, b) for a in geometries for b in geometries if a != b)


def test_torque_switch_pure_rules():
    motor = np.array([1.0, 1.0, 1.0])
    blocked = np.zeros(3, dtype=bool)
    prox, dist = finger_targets(motor, blocked, np.zeros(3))
    np.testing.assert_allclose(dist, prox / 3)
    # F2 lags its motor by more than the clutch allows: it breaks away at m = 1.
    blocked, theta_b = update_clutch(motor, np.array([0.99, 0.5, 1.0]), blocked, np.zeros(3), 0.025)
    assert blocked.tolist() == [False, True, False] and theta_b[1] == 1.0
    prox, dist = finger_targets(np.array([1.0, 1.3, 1.0]), blocked, theta_b)
    assert prox[1] == 1.0 and dist[1] == pytest.approx(1.3 * 4 / 3 - 1.0)
    # Reopening below the breakaway angle re-engages the clutch.
    blocked, _ = update_clutch(np.array([0.9, 0.9, 0.9]), np.array([0.9, 0.9, 0.9]), blocked, theta_b, 0.025)
    assert not blocked.any()


def _closing_hand(obstacle: bool, duration: float = 0.8, grip_command: float = 2.443,
                  finger: str = "F3"):
    """Hand welded palm-up in the world, all grips closing to ``grip_command`` (rad);
    optionally a rigid block in F3's path. Returns logged (time, proximal, distal)
    samples of ``finger``'s simulated joints and the final breakaway flags."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(SceneConfig().plant, builder)
    hand = add_barrett_hand(plant, weld_palm_to_world=True)
    if obstacle:
        props = ProximityProperties()
        AddRigidHydroelasticProperties(0.01, props)
        # A block over the palm, in F3's closing path (F3 sweeps the +y half above z 0.1).
        plant.RegisterCollisionGeometry(
            plant.world_body(), RigidTransform([0.0, 0.02, 0.16]), Box(0.06, 0.04, 0.04), "block", props)
    plant.Finalize()
    driver = builder.AddSystem(BarrettHandDriver(plant, hand, HandConfig()))
    grip = builder.AddSystem(ConstantVectorSource(np.array([grip_command] * 3 + [0.0])))
    builder.Connect(grip.get_output_port(), driver.GetInputPort("grip"))
    builder.Connect(plant.get_state_output_port(hand), driver.GetInputPort("hand_state"))
    builder.Connect(driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(hand))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(context)
    prox = plant.GetJointByName(f"{finger}_proximal_joint")
    dist = plant.GetJointByName(f"{finger}_distal_joint")
    samples = []
    for t in np.arange(0.05, duration + 1e-9, 0.05):
        simulator.AdvanceTo(t)
        samples.append((t, prox.get_angle(plant_context), dist.get_angle(plant_context)))
    flags = driver.GetOutputPort("breakaway").Eval(driver.GetMyContextFromRoot(context))
    return np.array(samples), flags


@pytest.mark.parametrize("finger", barrett.FINGERS)
def test_free_closing_keeps_distal_at_one_third_of_proximal(finger):
    """Measured on the simulated joints, all the way to fully closed: the 1/3 coupling
    holds while the finger moves, and it ends at the 140 deg proximal stop."""
    samples, flags = _closing_hand(obstacle=False, duration=1.2, finger=finger)
    moving = samples[samples[:, 1] > 0.2]
    assert len(moving) >= 15
    np.testing.assert_allclose(moving[:, 2] / moving[:, 1], 1 / 3, atol=0.005)
    np.testing.assert_allclose(samples[-1, 1:], [math.radians(140), math.radians(140) / 3],
                               atol=3e-3)
    assert not flags.any()


def test_a_grip_command_past_the_stops_leaves_the_joints_within_their_limits():
    """The simulated joints stay inside the fact sheet's range however far the grip is
    commanded (the proximal at 140 deg, the distal at a third of it, under its 48 deg)."""
    samples, _ = _closing_hand(obstacle=False, duration=1.2, grip_command=4.0)
    assert np.all(samples[:, 1] <= barrett.PROXIMAL_LIMIT + 1e-3)
    assert np.all((samples[:, 2] >= 0.0) & (samples[:, 2] <= barrett.DISTAL_LIMIT + 1e-3))
    np.testing.assert_allclose(samples[-1, 1], barrett.PROXIMAL_LIMIT, atol=3e-3)


def test_breakaway_when_proximal_is_blocked():
    samples, flags = _closing_hand(obstacle=True, duration=1.0)
    assert flags[2] == 1.0, "F3's TorqueSwitch should have slipped"
    prox_end = samples[-4:, 1]
    # The proximal link stopped (blocked), far short of closed ...
    assert np.ptp(prox_end) < 0.02 and prox_end[-1] < 1.8
    # ... while the distal link kept closing past the 1/3 ratio, toward its limit.
    assert samples[-1, 2] > samples[-1, 1] / 3 + 0.15


def _driven_hand(config: HandConfig, time_step: float = DEFAULT_TIME_STEP):
    """Hand welded in the world, the driver closing every grip; returns its simulator."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=time_step, discrete_contact_approximation="similar"), builder)
    hand = add_barrett_hand(plant, weld_palm_to_world=True)
    plant.Finalize()
    driver = builder.AddSystem(BarrettHandDriver(plant, hand, config))
    grip = builder.AddSystem(ConstantVectorSource(np.array([2.443, 2.443, 2.443, 0.0])))
    builder.Connect(grip.get_output_port(), driver.GetInputPort("grip"))
    builder.Connect(plant.get_state_output_port(hand), driver.GetInputPort("hand_state"))
    builder.Connect(driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(hand))
    return Simulator(builder.Build())


def test_driver_rejects_a_period_off_the_plant_step_grid():
    with pytest.raises(ConfigError, match="not an integer multiple"):
        _driven_hand(HandConfig(period=0.003))


@pytest.mark.parametrize("steps_per_update", [1, 4])
def test_driver_on_the_grid_adds_no_simulator_steps(steps_per_update):
    # Off the grid, every driver update between two plant steps would be a step of its own.
    simulator = _driven_hand(HandConfig(period=steps_per_update * DEFAULT_TIME_STEP))
    simulator.AdvanceTo(64 * DEFAULT_TIME_STEP)
    assert simulator.get_num_steps_taken() == 64


def test_one_driver_update_slews_each_motor_at_its_speed():
    plant, hand = _hand_plant(DEFAULT_TIME_STEP)
    config = HandConfig()
    dut = BarrettHandDriver(plant, hand, config)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("grip").FixValue(context, [2.443, 0.001, -1.0, 1.0])
    dut.GetInputPort("hand_state").FixValue(context, np.zeros(16))
    motor = dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector().get_value()[:4]
    max_step = np.array([config.finger_speed] * 3 + [config.spread_speed]) * config.period
    np.testing.assert_allclose(motor, [max_step[0], 0.001, -max_step[2], max_step[3]])


def test_committed_hand_model_is_what_the_generator_writes(tmp_path):
    from haptic_drake.assets.locate import models_dir

    written = barrett.write_hand_model(tmp_path)
    assert [p.name for p in written] == [barrett.HAND_FILE]
    assert written[0].read_bytes() == (models_dir() / "barrett" / barrett.HAND_FILE).read_bytes()


def test_stalled_motor_stops_where_the_distal_servo_saturates():
    from haptic_drake.sim.hand import stall_motor_angle

    theta_b = np.array([1.0, 1.0, 1.0])
    stall = stall_motor_angle(np.array([0.3, 0.8, 0.0]), theta_b, 0.2)
    # Distal target m*4/3 - theta_b leads the link by the stall error, or sits at its limit.
    np.testing.assert_allclose(stall * 4 / 3 - theta_b, [0.5, barrett.DISTAL_LIMIT, 0.2])


angles = st.floats(min_value=-1.0, max_value=4.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(motor=st.lists(angles, min_size=3, max_size=3), theta_b=st.lists(angles, min_size=3, max_size=3),
       blocked=st.lists(st.booleans(), min_size=3, max_size=3))
def test_torque_switch_targets_always_within_joint_limits(motor, theta_b, blocked):
    prox, dist = finger_targets(np.array(motor), np.array(blocked), np.array(theta_b))
    assert np.all((0 <= prox) & (prox <= barrett.PROXIMAL_LIMIT))
    assert np.all((0 <= dist) & (dist <= barrett.DISTAL_LIMIT))


# ----------------------------------------------------------------- the hand in your own diagram

def test_add_barrett_hand_gives_the_servos_their_gains_before_finalize():
    plant = MultibodyPlant(DEFAULT_TIME_STEP)
    gains = HandConfig(proximal_kp=33.0, distal_kd=0.07)
    hand = add_barrett_hand(plant, gains=gains)
    by_joint = {plant.get_joint_actuator(i).joint().name(): plant.get_joint_actuator(i)
                for i in plant.GetJointActuatorIndices()}
    # Seven actuators: F2's spread follows F1's (a coupler constraint).
    assert len(by_joint) == 7 and all(a.has_controller() for a in by_joint.values())
    assert by_joint["F1_spread_joint"].get_controller_gains().p == gains.spread_kp
    assert by_joint["F3_proximal_joint"].get_controller_gains().p == 33.0
    assert by_joint["F1_distal_joint"].get_controller_gains().d == 0.07
    plant.Finalize()
    # Building a driver with other gains in its config leaves the plant's servos alone.
    BarrettHandDriver(plant, hand, HandConfig(proximal_kp=1.0, distal_kp=1.0))
    assert by_joint["F3_proximal_joint"].get_controller_gains().p == 33.0
    assert by_joint["F1_distal_joint"].get_controller_gains().p == gains.distal_kp


def test_driver_rejects_a_hand_without_servos():
    plant = MultibodyPlant(DEFAULT_TIME_STEP)
    parser = Parser(plant)
    locate.add_package(parser.package_map())
    (hand,) = parser.AddModels(url=barrett.HAND_URL)  # the bare model: no PD gains
    plant.Finalize()
    with pytest.raises(ValueError, match="no PD gains"):
        BarrettHandDriver(plant, hand, HandConfig())


def test_user_built_diagram_grasps_a_box():
    """Own builder and plant, the hand, the driver, the extractor and a welded box over the
    palm; no add_grasp_scene. The closed fingers press the box's sides."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=DEFAULT_TIME_STEP, discrete_contact_approximation="similar"), builder)
    hand = add_barrett_hand(plant, weld_palm_to_world=True)  # palm surface up, at z 79 mm
    plant.set_gravity_enabled(hand, False)
    half = np.array([0.025, 0.025, 0.06])  # taller than the proximal links reach
    center = np.array([0.0, 0.0, 0.079 + 0.005 + half[2]])
    box = plant.AddRigidBody("box", plant.AddModelInstance("box"), SpatialInertia(
        0.1, np.zeros(3), UnitInertia.SolidBox(*(2 * half))))
    props = ProximityProperties()
    AddRigidHydroelasticProperties(0.01, props)
    plant.RegisterCollisionGeometry(box, RigidTransform(), Box(*(2 * half)), "box", props)
    plant.WeldFrames(plant.world_frame(), box.body_frame(), RigidTransform(center))
    plant.Finalize()
    driver = builder.AddSystem(BarrettHandDriver(plant, hand, HandConfig()))
    extractor = builder.AddSystem(ContactExtractor(plant, hand, box, ContactConfig()))
    grip = builder.AddSystem(ConstantVectorSource(np.array([2.443, 2.443, 2.443, 0.0])))
    builder.Connect(grip.get_output_port(), driver.GetInputPort("grip"))
    builder.Connect(plant.get_state_output_port(hand), driver.GetInputPort("hand_state"))
    builder.Connect(driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(hand))
    builder.Connect(plant.get_contact_results_output_port(), extractor.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), extractor.GetInputPort("body_poses"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(1.0)
    c = extractor.GetOutputPort("contacts").Eval(extractor.GetMyContextFromRoot(simulator.get_context()))
    assert c.valid.all(), c
    assert np.all(c.force > 0.05)
    # The palm is the world frame: each contact on the box surface, its normal the outward
    # normal of the face it is on (F3 on +y, F1 and F2 on -y).
    local = c.position - center
    distance_outside = np.max(np.abs(local) - half, axis=1)
    assert np.all(np.abs(distance_outside) < 2e-3), distance_outside
    np.testing.assert_allclose(c.normal, [[0, -1, 0], [0, -1, 0], [0, 1, 0]], atol=0.05)
