"""Physical truth of grasp contacts in the full scene (real Drake physics, no mocks)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from haptic_drake.config import per_object_approaches
from haptic_drake.catalog import object_set, resolve_object
from haptic_drake.config import GraspConfig, load_config
from haptic_drake.contact_types import GraspOutcome, GraspPose
from haptic_drake.errors import ConfigError
from haptic_drake.sim.grasp import GraspRunner, cycle_setpoints
from tests.support import surface

BALL_RADIUS = resolve_object("baseball").size[2] / 2  # the catalogue is the one source


@functools.lru_cache(maxsize=None)
def runner(object_id: str, time_step: float | None = None) -> GraspRunner:
    config = GraspConfig()  # a fresh config owned by this runner
    if time_step is not None:
        config.scene.plant.time_step = time_step
        config.scene.hand.period = time_step
    return GraspRunner(object_id, config)


@functools.lru_cache(maxsize=None)
def grasp(object_id: str, yaw: float, time_step: float | None = None) -> GraspOutcome:
    return runner(object_id, time_step).run(GraspPose(yaw_deg=yaw), full_cycle=False)


def to_object_frame(outcome: GraspOutcome) -> tuple[np.ndarray, np.ndarray]:
    c = outcome.contacts
    p_O, n_O = surface.to_object_frame(outcome.X_PO, c.position[None], c.normal[None])
    return p_O[0], n_O[0]


@pytest.mark.parametrize("obj", [o.ycb_id for o in object_set("paper5")])
def test_all_three_fingers_touch_every_object_on_its_surface(obj):
    outcomes = [grasp(obj, yaw) for yaw in (0.0, 75.0, 230.0)]
    for yaw, outcome in zip((0.0, 75.0, 230.0), outcomes):
        assert outcome.status == "ok", f"{obj} at {yaw} deg: {outcome.reason}"
        c = outcome.contacts
        assert np.all(c.force > 0.05)
        np.testing.assert_allclose(np.linalg.norm(c.normal, axis=1), 1.0, atol=1e-9)
        # In front of the palm surface (palm z > 79 mm).
        assert np.all(c.position[:, 2] > 0.079)
    # In the object frame, on the model's surface with outward normals.
    report = surface.assert_on_surface(
        obj,
        np.array([o.contacts.position for o in outcomes]),
        np.array([o.contacts.normal for o in outcomes]),
        np.array([o.contacts.valid for o in outcomes]),
        np.array([o.X_PO for o in outcomes]),
    )
    assert report.distance.size == 9


def test_baseball_contacts_lie_on_the_sphere_with_radial_normals():
    for yaw in (0.0, 75.0, 230.0):
        p_O, n_O = to_object_frame(grasp("055_baseball", yaw))
        offset = p_O - np.array([0.0, 0.0, BALL_RADIUS])
        radius = np.linalg.norm(offset, axis=1)
        # Compliant-compliant contact sits a little inside the nominal sphere.
        np.testing.assert_allclose(radius, BALL_RADIUS, atol=2.5e-3)
        radial = offset / radius[:, None]
        angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", radial, n_O), -1, 1)))
        assert np.all(angle < 5.0), angle


def test_foam_brick_normals_are_face_normals_away_from_edges():
    half = np.array([0.025, 0.025])
    faces = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], dtype=float)
    checked = 0
    for yaw in (0.0, 45.0, 75.0):
        p_O, n_O = to_object_frame(grasp("061_foam_brick", yaw))
        for p, n in zip(p_O, n_O):
            # Every normal points away from the brick's axis (outward)...
            assert np.dot(n[:2], p[:2]) > 0
            # ... and away from the vertical edges it equals a face normal.
            edge_distance = np.min(np.linalg.norm(np.abs(p[:2]) - half))
            if edge_distance > 0.012:
                checked += 1
                assert np.max(faces @ n) > np.cos(np.radians(4.0)), (yaw, p, n)
    assert checked >= 3


def test_contacts_converge_when_the_time_step_is_halved():
    base = GraspConfig().scene.plant.time_step
    for obj, yaw in (("007_tuna_fish_can", 30.0), ("061_foam_brick", 45.0)):
        a, b = grasp(obj, yaw), grasp(obj, yaw, base / 2)
        assert a.status == b.status == "ok"
        shift = np.linalg.norm(a.contacts.position - b.contacts.position, axis=1)
        turn = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", a.contacts.normal, b.contacts.normal), -1, 1)))
        assert np.all(shift < 1e-3), shift
        assert np.all(turn < 3.0), turn


def test_grasp_is_deterministic():
    r = runner("025_mug")
    a = r.run(GraspPose(yaw_deg=123.0), full_cycle=False)
    b = r.run(GraspPose(yaw_deg=123.0), full_cycle=False)
    np.testing.assert_array_equal(a.contacts.position, b.contacts.position)
    np.testing.assert_array_equal(a.X_PO, b.X_PO)


# Opened still 20 mm up after the weigh (issue 27's first schedule), the brick at 45 deg
# dropped, tipped onto F1 and F2 and was carried off (2 contacts, 0.048 m up at the end):
# the full cycle now lowers it back down before letting go.
@pytest.mark.parametrize("obj, yaw", [("061_foam_brick", 45.0), ("025_mug", 10.0)])
def test_full_cycle_releases_and_retreats(obj, yaw):
    r = runner(obj)
    r.run(GraspPose(yaw_deg=yaw), full_cycle=True)
    contacts, _ = r.read_contacts()
    assert contacts.num_valid == 0  # released and retreated: no finger touches any more
    # It ends after the probe (0.578125 s), the cycle with the weigh, the squeeze and the
    # lowering (1.0625 + 0.203125 + 0.078125 + 0.1015625 s), the release and the retreat.
    assert r.parts.sequencer.times.end == pytest.approx(2.0234375)
    assert r.simulator.get_context().get_time() == pytest.approx(r.parts.sequencer.times.end)
    # The object is back down, not carried off by the hand.
    plant = r.parts.scene.plant
    X_WO = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(r.simulator.get_context()),
                                     r.parts.scene.object_body)
    assert X_WO.translation()[2] < 0.01


def test_moved_object_is_still_grasped_and_its_pose_recorded():
    pose = GraspPose(yaw_deg=17.5, object_dx=0.004, object_dy=-0.003, object_yaw_deg=33.0)
    outcome = runner("007_tuna_fish_can").run(pose, full_cycle=False)
    assert outcome.status == "ok" and np.isfinite(outcome.X_PO).all()


def test_cycle_schedule_opens_closes_and_retreats():
    cycle = GraspConfig().cycle
    approach = per_object_approaches()["025_mug"]
    grip0, wrist0 = cycle_setpoints(0.0, cycle, approach, 0.3)
    grip1, wrist1 = cycle_setpoints(cycle.read_time - 1e-3, cycle, approach, 0.3)
    grip2, wrist2 = cycle_setpoints(cycle.duration, cycle, approach, 0.3)
    # The grip closes from the start (during the approach), opens after the read.
    assert grip0[0] == grip1[0] == pytest.approx(np.radians(140)) and grip2[0] == 0
    assert wrist0[1] == 0 and wrist1[1] == pytest.approx(approach.standoff) and wrist2[1] == 0
    assert wrist0[0] == wrist1[0] == 0.3


def test_impossible_cycle_is_one_clear_error():
    with pytest.raises(ConfigError, match="config text: grasp cycle: .*before the approach ends"):
        load_config(GraspConfig, text="cycle: {close_time: 0.05, hold_time: 0.0}")
    config = GraspConfig()
    config.cycle.close_time, config.cycle.hold_time = 0.05, 0.0
    with pytest.raises(ConfigError, match="before the approach ends"):
        GraspRunner("mug", config)


def test_config_round_trips_through_yaml():
    from haptic_drake.config import dump_config

    config = load_config(GraspConfig, text="cycle: {hold_time: 0.25}")
    assert config.cycle.hold_time == 0.25
    assert dump_config(load_config(GraspConfig, text=dump_config(config))) == dump_config(config)


def test_side_approach_closes_fingers_horizontally_on_the_baseball():
    # The side approach closes the fingers over a longer path than the top one: it needs
    # the later read (0.875 s); at the default 0.6875 s F2 has not reached the ball.
    config = load_config(GraspConfig, text=(
        "scene: {approaches: {055_baseball: {direction: side, height: 0.047, reach: 0.04}}}\n"
        "cycle: {close_time: 0.75, hold_time: 0.125}"))
    outcome = GraspRunner("055_baseball", config).run(GraspPose(yaw_deg=90.0), full_cycle=False)
    assert outcome.status == "ok", outcome.reason
    p_O, n_O = to_object_frame(outcome)
    offset = p_O - [0, 0, BALL_RADIUS]
    np.testing.assert_allclose(np.linalg.norm(offset, axis=1), BALL_RADIUS, atol=2.5e-3)
    radial = offset / np.linalg.norm(offset, axis=1)[:, None]
    assert np.all(np.einsum("ij,ij->i", radial, n_O) > np.cos(np.radians(5)))
    # Fingers close horizontally: F1 below the palm centre, F2 above it (palm x is up).
    assert p_O[0, 2] < p_O[2, 2] < p_O[1, 2]


def test_unknown_approach_direction_is_one_clear_error():
    with pytest.raises(ConfigError, match="025_mug.direction: unknown approach direction 'below'"):
        load_config(GraspConfig, text="scene: {approaches: {025_mug: {direction: below}}}")
    config = GraspConfig()
    config.scene.approaches = per_object_approaches()
    config.scene.approaches["025_mug"].direction = "below"
    with pytest.raises(ConfigError, match="approach direction 'below'"):
        GraspRunner("mug", config)
