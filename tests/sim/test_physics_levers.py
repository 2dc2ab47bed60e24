"""The speed-up levers of issue 10, now the defaults (compliant feet under rigid objects,
a 10 mm hint on compliant objects, the read at 0.6875 s), and the rigid table with feet
left as an option. Each must keep the physics right: objects at rest stay at rest, the
read sees the settled grasp, and grasps still touch with three fingers on the object's
surface, converged when the step is halved."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from haptic_drake.config import GraspConfig, SceneConfig
from haptic_drake.contact_types import FingerContacts, GraspPose
from haptic_drake.sim.grasp import GraspRunner
from haptic_drake.sim.scene import FOOT_PREFIX, add_grasp_scene, object_pose
from tests.support import surface


def fast_config(step_scale: float = 1.0, rigid_table: bool = False) -> GraspConfig:
    """The default config (the levers of docs/grasp_tuning.md are its defaults, each
    measured below), optionally on the rigid table or with the step scaled."""
    config = GraspConfig()
    if rigid_table:
        config.scene.table.hydroelastic_modulus = math.inf
    config.scene.plant.time_step *= step_scale
    config.scene.hand.period *= step_scale
    return config


def settle(object_name: str, scene_config: SceneConfig, seconds: float = 0.25):
    """The scene alone (servos off, hand out of reach): the object left on the table for
    ``seconds``; returns its pose X_WO and the names of the geometry pairs in contact."""
    builder = DiagramBuilder()
    scene = add_grasp_scene(builder, object_name, scene_config)
    simulator = Simulator(builder.Build())
    plant, context = scene.plant, simulator.get_mutable_context()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    plant.SetFreeBodyPose(plant_context, scene.object_body, object_pose())
    simulator.AdvanceTo(seconds)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    inspector = scene.scene_graph.model_inspector()
    pairs = []
    for i in range(results.num_hydroelastic_contacts()):
        s = results.hydroelastic_contact_info(i).contact_surface()
        pairs.append(tuple(sorted(inspector.GetName(g) for g in (s.id_M(), s.id_N()))))
    pairs += [("point", "point")] * results.num_point_pair_contacts()
    return plant.EvalBodyPoseInWorld(plant_context, scene.object_body), sorted(pairs)


def _contact_change(a, b) -> tuple[float, float]:
    """Largest move of a finger's contact between two grasps: mm, deg."""
    mm = np.max(np.linalg.norm(a.position - b.position, axis=1)) * 1000
    cos = np.clip(np.sum(a.normal * b.normal, axis=1), -1.0, 1.0)
    return mm, np.max(np.degrees(np.arccos(cos)))


def test_the_default_read_sees_the_settled_grasp():
    """The read lever (0.6875 s, was 0.875 s): the grasp has settled by then, its
    contacts within 1 mm / 2 deg of the later read (docs/grasp_tuning.md: 0.4 mm / 0.9
    deg on the foam brick), while a read at 0.625 s is still closing (3-7 mm off)."""
    pose = GraspPose(yaw_deg=135.0)

    def read_with(**cycle) -> FingerContacts:
        config = GraspConfig()
        for name, value in cycle.items():
            setattr(config.cycle, name, value)
        outcome = GraspRunner("061_foam_brick", config).run(pose, full_cycle=False)
        assert outcome.status == "ok", outcome.reason
        return outcome.contacts

    default, late = read_with(), read_with(hold_time=0.25)
    early = read_with(close_time=0.5625)
    assert GraspConfig().cycle.read_time == 0.6875
    mm, deg = _contact_change(default, late)
    assert mm < 1.0 and deg < 2.0, (mm, deg)
    assert _contact_change(early, late)[0] > 3.0


@pytest.mark.parametrize("rigid_table", [False, True])
@pytest.mark.parametrize("obj", ["007_tuna_fish_can", "025_mug", "024_bowl"])
def test_feet_keep_a_rigid_object_at_rest_on_the_table(obj, rigid_table):
    X_WO, pairs = settle(obj, fast_config(rigid_table=rigid_table).scene)
    assert pairs == [(f"{obj}::{FOOT_PREFIX}{i}", "table") for i in range(3)]
    assert np.linalg.norm(X_WO.translation()) < 1e-4  # the feet sink by microns
    tilt = math.degrees(math.acos(min(1.0, X_WO.rotation().matrix()[2, 2])))
    assert tilt < 0.05


@pytest.mark.parametrize("obj", ["055_baseball", "061_foam_brick"])
def test_compliant_objects_get_no_feet_and_stay_at_rest_on_a_rigid_table(obj):
    X_WO, pairs = settle(obj, fast_config(rigid_table=True).scene)
    assert pairs == [(f"{obj}::collision", "table")]
    # The coarser baseball (10 mm hint) does not roll away by itself.
    assert np.linalg.norm(X_WO.translation()[:2]) < 2e-4


def test_resolution_hints_replace_the_models_own_for_compliant_geometry():
    config = SceneConfig(object_resolution_hint=0.01, hand_resolution_hint=0.02)

    def hints(scene, body):
        inspector = scene.scene_graph.model_inspector()
        return {inspector.GetProximityProperties(g).GetPropertyOrDefault(
            "hydroelastic", "resolution_hint", None)
            for g in scene.plant.GetCollisionGeometriesForBody(body)
            if not inspector.GetName(g).split("::")[-1].startswith(FOOT_PREFIX)}

    ball = add_grasp_scene(DiagramBuilder(), "baseball", config)
    assert hints(ball, ball.object_body) == {0.01}
    assert 0.02 in hints(ball, ball.palm)  # the palm's cylinder (boxes have no hint)
    can = add_grasp_scene(DiagramBuilder(), "tuna_can", config)
    assert hints(can, can.object_body) == {0.006}  # rigid: the model's own


@functools.cache
def fast_runner(object_id: str, step_scale: float = 1.0) -> GraspRunner:
    return GraspRunner(object_id, fast_config(step_scale))


@pytest.mark.parametrize("obj", ["007_tuna_fish_can", "025_mug", "055_baseball"])
def test_fast_grasp_touches_with_three_fingers_on_the_surface(obj):
    outcomes = [fast_runner(obj).run(GraspPose(yaw_deg=yaw), full_cycle=False) for yaw in (75.0, 230.0)]
    for outcome in outcomes:
        assert outcome.status == "ok", outcome.reason
    surface.assert_on_surface(
        obj,
        np.array([o.contacts.position for o in outcomes]),
        np.array([o.contacts.normal for o in outcomes]),
        np.array([o.contacts.valid for o in outcomes]),
        np.array([o.X_PO for o in outcomes]),
    )


def test_fast_grasp_converges_when_the_step_is_halved():
    # Not at 75 deg: there F3 lands on the mug's rim at 1/512 s and on its body at 1/1024
    # s, with today's defaults as with these options (docs/grasp_tuning.md).
    pose = GraspPose(yaw_deg=90.0)
    a = fast_runner("025_mug").run(pose, full_cycle=False).contacts
    b = fast_runner("025_mug", 0.5).run(pose, full_cycle=False).contacts
    assert np.all(a.valid) and np.all(b.valid)
    assert np.max(np.linalg.norm(a.position - b.position, axis=1)) < 1e-3
    assert np.max(np.degrees(np.arccos(np.clip(np.sum(a.normal * b.normal, axis=1), -1, 1)))) < 3.0
