"""The one approach policy: the ObjectTopSensor's exact top, the height rule, the actions
in the config, the sweep over yaw x action, the cycler's measured turn; no physics run
(the collect test at the end is marked slow)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.framework import DiagramBuilder

from haptic_drake.cli import main
from haptic_drake.config import (
    FINGER_REACH,
    ApproachPolicy,
    GraspAction,
    GraspConfig,
    default_actions,
    load_config,
    per_object_approaches,
)
from haptic_drake.data import load
from haptic_drake.data.poses import parse_pose_set, with_actions
from haptic_drake.data.sweep import collect, default_config_yaml
from haptic_drake.errors import ConfigError, UsageError
from haptic_drake.sim.cycle import LoopCycleConfig, LoopTiming, loop_setpoints, top_turn_lift
from haptic_drake.sim.grasp import ActionPlan, approach_offset
from haptic_drake.sim.pose_sensor import object_top_function
from tests.support.synthetic import synthetic_grasp

SYNTHETIC = "tests.support.synthetic:synthetic_grasp"


def _body_with(shape, X_BG: RigidTransform):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    body = plant.AddRigidBody("thing", SpatialInertia(0.1, np.zeros(3), UnitInertia.SolidSphere(0.01)))
    plant.RegisterCollisionGeometry(body, X_BG, shape, "thing", __import__(
        "pydrake.geometry", fromlist=["ProximityProperties"]).ProximityProperties())
    plant.Finalize()
    return object_top_function(plant, scene_graph, body)


def _sampled_top(shape, X_WG: RigidTransform, n: int = 400_000) -> float:
    """Highest z of points sampled on the shape's surface (a lower bound of the top)."""
    rng = np.random.default_rng(0)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    if isinstance(shape, Sphere):
        p = shape.radius() * d
    elif isinstance(shape, Ellipsoid):
        p = d * [shape.a(), shape.b(), shape.c()]
    elif isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        p = np.sign(d) * half  # the corners (the top of a box is a corner or an edge)
    elif isinstance(shape, Cylinder):
        a = rng.uniform(0, 2 * np.pi, n)
        z = np.sign(d[:, 2]) * shape.length() / 2
        p = np.c_[shape.radius() * np.cos(a), shape.radius() * np.sin(a), z]
    else:  # capsule
        z = np.sign(d[:, 2]) * shape.length() / 2
        p = shape.radius() * d + np.c_[np.zeros(n), np.zeros(n), z]
    return float(np.max((X_WG.rotation().matrix() @ p.T)[2] + X_WG.translation()[2]))


@pytest.mark.parametrize("shape", [
    Sphere(0.03), Ellipsoid(0.02, 0.03, 0.05), Box(0.05, 0.08, 0.02),
    Cylinder(0.033, 0.1), Capsule(0.02, 0.06)], ids=lambda s: type(s).__name__)
def test_the_top_sensor_is_exact_for_every_primitive_at_any_tilt(shape):
    X_BG = RigidTransform(RollPitchYaw(0.1, -0.2, 0.3), [0.01, -0.02, 0.04])
    top = _body_with(shape, X_BG)
    for rpy in ([0, 0, 0], [0.4, 0.0, 1.0], [1.2, -0.7, 0.2]):
        X_WO = RigidTransform(RollPitchYaw(*rpy), [0.003, 0.002, 0.01])
        assert top(X_WO) == pytest.approx(_sampled_top(shape, X_WO @ X_BG), abs=2e-4)
        assert top(X_WO) >= _sampled_top(shape, X_WO @ X_BG) - 1e-12


def test_the_top_sensor_reads_a_mesh_objects_hull():
    """The mug's mesh (the station's object; its catalogue height is the mesh's top)."""
    from haptic_drake.catalog import resolve_object
    from haptic_drake.sim.pose_sensor import ObjectTopSensor
    from haptic_drake.sim.station import GraspStation

    station = GraspStation("mug")
    assert station.top_sensor is None  # touch: the probe finds the top (issue 27)
    scene = station.scene
    top_at = ObjectTopSensor(scene.plant, scene.scene_graph, scene.object_body).top_at
    assert top_at(RigidTransform()) == pytest.approx(resolve_object("mug").height, abs=1e-3)
    lifted = RigidTransform([0.0, 0.0, 0.02])
    assert top_at(lifted) == pytest.approx(top_at(RigidTransform()) + 0.02, abs=1e-12)


def test_the_height_rule_uses_only_the_measured_top():
    policy = ApproachPolicy()
    spread0 = GraspAction("spread0", 0.0, 0.045)
    assert policy.palm_height(spread0, 0.04) == policy.floor_height  # small: the floor
    assert policy.palm_height(spread0, 0.14) == pytest.approx(0.185)  # tall: top + 45 mm
    # The offset from the floor (where the palm is welded) along the downward approach.
    assert approach_offset(policy, spread0, 0.14) == pytest.approx(0.12 - 0.185)
    plan = ActionPlan(policy.approach(spread0), policy, default_actions())
    assert [a.spread_deg for a in plan.approaches] == [0.0, 30.0, 60.0]
    low = ActionPlan(policy.approach(spread0), policy, [spread0, GraspAction("low", 0.0, 0.025)])
    assert low.offset(1, 0.14) > low.offset(0, 0.14)  # 'low' grasps lower
    with pytest.raises(ConfigError, match="action index 3 out of range"):
        plan.index(3)


def test_the_default_grasps_every_object_by_the_policy_and_per_object_is_explicit():
    config = GraspConfig()
    assert config.scene.approaches == {}
    assert config.scene.action_names() == ["spread0", "spread30", "tripod"]
    assert set(per_object_approaches()) >= {"025_mug", "036_wood_block"}
    with pytest.raises(ConfigError, match="action names must be distinct"):
        load_config(GraspConfig, text="scene: {actions: [{name: a}, {name: a}]}")
    with pytest.raises(ConfigError, match="above_top must be in"):
        load_config(GraspConfig, text=f"scene: {{actions: [{{name: a, above_top: {FINGER_REACH}}}]}}")


def test_the_held_out_set_covers_every_action_at_the_same_placements():
    heldout = parse_pose_set("heldout:5:0")
    both = with_actions(heldout, 3)
    assert len(both) == 15 and both.spec == heldout.spec
    for k, pose in enumerate(both.poses):
        assert pose.action_index == k % 3
        assert dataclasses.replace(pose, action_index=0) == heldout.poses[k // 3]


def test_a_sweep_records_the_action_of_every_row_and_the_action_names(tmp_path):
    db = collect(["mug", "bowl"], "ring:4", tmp_path / "a.npz", grasp_fn=synthetic_grasp,
                 actions=["wide", "narrow"], progress=False)
    assert db.metadata["actions"] == ["wide", "narrow"] == db.actions
    assert len(db) == 16
    np.testing.assert_array_equal(db.action_index, np.tile([0, 1], 8))
    np.testing.assert_array_equal(db.yaw_deg[:8], np.repeat([0.0, 90.0, 180.0, 270.0], 2))
    again = load(tmp_path / "a.npz", check=False)
    assert again.equals(db) and again.pose(3).action_index == 1
    assert "pose set ring:4 x 2 actions (wide, narrow)" in again.format_info()
    # Without actions: no field, every row action 0 (as a file from before the actions).
    one = collect(["mug"], "ring:2", tmp_path / "b.npz", grasp_fn=synthetic_grasp, progress=False)
    assert one.action_index is None and "actions" not in one.metadata
    assert list(one.action_of()) == [0, 0] and one.actions == ["ring:2"]


def test_the_physics_sweep_chooses_actions_from_the_config(tmp_path):
    from haptic_drake.data.sweep import sweep_actions

    text, names = sweep_actions(default_config_yaml(["025_mug"]), ["025_mug"], ["tripod", "spread0"])
    assert names == ["tripod", "spread0"]
    assert [a.name for a in load_config(GraspConfig, text=text).scene.actions] == names
    with pytest.raises(UsageError, match="unknown action 'side'"):
        sweep_actions(default_config_yaml(["025_mug"]), ["025_mug"], ["side"])
    per_object = default_config_yaml(["025_mug"], approach="per-object")
    assert sweep_actions(per_object, ["025_mug"], None) == (per_object, ["per-object"])
    with pytest.raises(UsageError, match="one action"):
        sweep_actions(per_object, ["025_mug"], ["spread30"])


def test_collect_refuses_an_unknown_action_before_any_grasp(tmp_path, capsys):
    code = main(["collect", "--objects", "mug", "--poses", "ring:2", "--actions", "spread30,side",
                 "--out", str(tmp_path / "x.npz"), "--no-progress"])
    assert code == 2 and "unknown action 'side'" in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


def test_the_cycler_moves_between_measured_heights_while_it_turns():
    """From where the last cycle left the wrist to above this cycle's start, smoothly."""
    timing = LoopTiming(LoopCycleConfig(), GraspConfig().cycle)
    approach = ApproachPolicy().approach(default_actions()[0])
    offset, lift, slide_from = -0.06, 0.02, -0.01
    wrist = [loop_setpoints(u, timing, approach, lift, 0.0, 1.0, 0.0, offset, slide_from)[1]
             for u in np.linspace(0.0, timing.grasp_start, 200)]
    slides = np.array([w[1] for w in wrist])
    assert slides[0] == pytest.approx(slide_from) and slides[-1] == pytest.approx(offset)
    assert np.max(np.abs(np.diff(slides))) < 0.002
    # The open fingertips (FINGER_REACH in front of the palm) clear the measured top.
    assert top_turn_lift(0.185, 0.03, 0.14, 0.01) == pytest.approx(0.15 - (0.215 - FINGER_REACH))
    assert top_turn_lift(0.3, 0.03, 0.14, 0.01) == 0.0  # already clear: no lift


def test_collect_with_the_new_defaults_end_to_end(tmp_path, capsys):
    """The physics sweep's defaults (the measured policy, every action) on one small case."""
    out = tmp_path / "ball.npz"
    assert main(["collect", "--objects", "golf_ball", "--poses", "ring:1", "--out", str(out),
                 "--no-progress"]) == 0
    db = load(out, expect_config_yaml=default_config_yaml(["058_golf_ball"]))
    assert db.actions == ["spread0", "spread30", "tripod"]
    assert list(db.action_index) == [0, 1, 2]
    assert int(db.valid[0].sum()) == 3  # spread 0 over the measured top: three fingers


def test_grasp_names_an_unknown_action(capsys):
    assert main(["grasp", "--object", "mug", "--action", "side"]) == 2
    assert "unknown action 'side'; the actions are spread0, spread30, tripod" in capsys.readouterr().err


def test_the_closed_loops_first_grasp_is_the_database_grasp_of_its_action():
    """The station's cycler (height and lift from the top sensor at the latch, the action
    from ``hand.action_command``) grasps as the database grasp does: on the master chef
    can, whose measured top sets the height, within 10 um (the can has sunk a few um into
    the compliant table by the latch, so the sensor reads a slightly lower top)."""
    from pydrake.systems.analysis import Simulator

    from haptic_drake.contact_types import GraspPose
    from haptic_drake.sim.grasp import GraspRunner
    from haptic_drake.sim.station import GraspStation

    station = GraspStation("master_chef_can", between="reset")  # the database's scene
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("wrist.yaw_command").FixValue(context, [0.3])
    station.GetInputPort("hand.action_command").FixValue(context, [1.0])
    t = station.cycler.timing
    simulator.AdvanceTo(t.first_latch + t.read + 1.0 / 64)
    live = station.GetOutputPort("contacts").Eval(context)
    assert station.GetOutputPort("hand.action").Eval(context)[0] == 1.0
    recorded = GraspRunner("master_chef_can").run(
        GraspPose(math.degrees(0.3), action_index=1), full_cycle=False)
    assert live.valid.all() and recorded.contacts.valid.all()
    np.testing.assert_allclose(live.position, recorded.contacts.position, rtol=0, atol=1e-5)


def test_the_replay_station_answers_with_a_row_of_the_commanded_action(tmp_path):
    from pydrake.systems.analysis import Simulator

    from haptic_drake.diagrams import ReplayStation

    db = collect(["mug"], "ring:4", tmp_path / "a.npz", grasp_fn=synthetic_grasp,
                 actions=["wide", "narrow", "low"], progress=False)
    station = ReplayStation(db, "mug")
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("wrist.yaw_command").FixValue(context, [math.radians(90.0)])
    for action in (2, 0, 1):
        station.GetInputPort("hand.action_command").FixValue(context, [float(action)])
        simulator.AdvanceTo(context.get_time() + 1.0)
        row = int(station.GetOutputPort("row").Eval(context)[0])
        assert db.action_index[row] == action and db.yaw_deg[row] == 90.0
