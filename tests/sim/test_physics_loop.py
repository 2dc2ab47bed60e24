"""The closed loop in physics: the loop cycle's schedule, the cycler as a system, the
diagram's names and classes, and short live runs (identification, keep/reset/shuffle,
the command line, a picture)."""

from __future__ import annotations

import copy
import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from haptic_drake.config import per_object_approaches
from haptic_drake.cli import main
from haptic_drake.config import DEFAULT_TIME_STEP, GraspConfig
from haptic_drake.contact_types import FingerContacts
from haptic_drake.data import load
from haptic_drake.diagrams import (
    PHYSICS_OUTPUTS,
    PHYSICS_SYSTEM_NAMES,
    PhysicsLoopRunner,
    ReplayRunner,
    build_physics_loop_diagram,
    build_replay_diagram,
)
from haptic_drake.errors import ConfigError
from haptic_drake.exploration import ExplorationController
from haptic_drake.recognition import PPFClassifier, Recognizer
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.sim.cycle import (
    GraspCycler,
    LoopCycleConfig,
    LoopTiming,
    loop_setpoints,
    wrap_to_pi,
)
from haptic_drake.sim.grasp import cycle_setpoints
from haptic_drake.sim.placement import SHUFFLE_RADIUS, placement
from haptic_drake.sim.station import KEEP_SYSTEM_NAMES, PLACER_SYSTEM_NAMES, STATION_SYSTEM_NAMES

DATA = Path(__file__).resolve().parents[2] / "data"
RING = DATA / "grasps_paper5_ring120x3.npz"  # the policy ring of the paper five
BRICK = "061_foam_brick"
SURE = 1.0 - 1e-12  # a threshold no belief passes: the run takes its whole budget
CONFIG = GraspConfig()
APPROACH = per_object_approaches()[BRICK]
TIMING = LoopTiming(LoopCycleConfig(), CONFIG.cycle)


def test_the_committed_ring_was_grasped_by_the_policy():
    """The grasp-for-grasp tests below compare the live loop, which grasps by the one
    approach policy, with the committed ring: it must have been collected with that
    policy too (no per-object approach in its recorded config), else they are moot and
    this fails (re-collect it: docs/database.md, "Approach and actions")."""
    from haptic_drake.config import load_config
    from haptic_drake.data import load as load_db

    recorded = load_db(RING, check=False).metadata["config_yaml"]
    assert not load_config(GraspConfig, text=recorded).scene.approaches


# --- the schedule (pure) ---------------------------------------------------------------

def test_loop_cycle_is_the_grasp_cycle_between_turn_and_rise():
    for tau in np.arange(0.0, CONFIG.cycle.duration, 1.0 / 128):
        grip, wrist = loop_setpoints(TIMING.grasp_start + tau, TIMING, APPROACH, 0.05, 0.3, 1.2)
        want_grip, want_wrist = cycle_setpoints(tau, CONFIG.cycle, APPROACH, 1.2)
        np.testing.assert_array_equal(grip, want_grip)
        np.testing.assert_array_equal(wrist, want_wrist)


def test_turn_is_lifted_and_lands_on_the_grasp_cycles_start():
    lift = 0.05
    start = loop_setpoints(0.0, TIMING, APPROACH, lift, 0.3, 1.2)[1]
    np.testing.assert_allclose(start, [0.3, -lift, 0.0, 0.0])
    turned = loop_setpoints(TIMING.loop.turn_time, TIMING, APPROACH, lift, 0.3, 1.2)[1]
    np.testing.assert_allclose(turned, [1.2, -lift, 0.0, 0.0])
    landed = loop_setpoints(TIMING.grasp_start - 1e-9, TIMING, APPROACH, lift, 0.3, 1.2)[1]
    np.testing.assert_allclose(landed, cycle_setpoints(0.0, CONFIG.cycle, APPROACH, 1.2)[1],
                               atol=1e-6)
    for u in np.arange(0.0, TIMING.grasp_start, 1.0 / 256):  # open fingers while away
        grip = loop_setpoints(u, TIMING, APPROACH, lift, 0.3, 1.2)[0]
        assert np.all(grip[:3] == 0.0)
    end = loop_setpoints(TIMING.period, TIMING, APPROACH, lift, 0.3, 1.2)[1]
    np.testing.assert_allclose(end, [1.2, -lift, 0.0, 0.0])  # risen, waiting for the next


def test_every_event_is_on_the_plant_step_and_the_fingers_have_time_to_open():
    for t in (TIMING.period, TIMING.first_latch, TIMING.read, TIMING.grasp_start):
        assert math.isclose(t / DEFAULT_TIME_STEP, round(t / DEFAULT_TIME_STEP), abs_tol=1e-9)
    opening = TIMING.period - CONFIG.cycle.read_time  # read -> next grasp cycle start
    most_closed_at_read = 1.63  # rad, the foam brick's motors (docs/closed_loop.md)
    assert opening > most_closed_at_read / CONFIG.scene.hand.finger_speed


def test_turns_go_the_short_way_round():
    assert wrap_to_pi(math.radians(350)) == pytest.approx(math.radians(-10))
    assert wrap_to_pi(math.radians(-190)) == pytest.approx(math.radians(170))


def test_loop_times_off_the_plant_step_are_refused():
    with pytest.raises(ConfigError, match="turn_time"):
        LoopCycleConfig(turn_time=0.1).validate()


# --- placement (pure) -----------------------------------------------------------------

def test_placement_modes():
    assert placement("keep", 3, 0) is not None and placement("keep", 3, 1) is None
    assert placement("reset", 3, 4).object_dx == 0.0
    shuffles = [placement("shuffle", 3, k) for k in range(50)]
    assert all(math.hypot(p.object_dx, p.object_dy) <= SHUFFLE_RADIUS for p in shuffles)
    assert len({round(p.object_yaw_deg, 6) for p in shuffles}) == 50
    assert placement("shuffle", 3, 7) == shuffles[7] != placement("shuffle", 4, 7)
    with pytest.raises(ConfigError, match="keep, reset, shuffle"):
        placement("drop", 0, 0)


# --- the cycler as a system -----------------------------------------------------------

def test_cycler_latches_the_yaw_and_counts_reads():
    dut = GraspCycler(CONFIG.cycle, LoopCycleConfig(), APPROACH, lift=0.05)
    context = dut.CreateDefaultContext()
    assert dut.grasps_read(context) == 0
    np.testing.assert_allclose(dut.GetOutputPort("wrist_desired_state").Eval(context),
                               [0.0, -0.05, 0.0, 0.0])  # before the first latch: lifted
    dut.GetInputPort("grasp_yaw").FixValue(context, [math.radians(350)])
    contacts = FingerContacts(position=np.ones((3, 3)), normal=np.eye(3),
                              force=np.ones(3), valid=np.ones(3, dtype=bool))
    dut.GetInputPort("contacts").FixValue(context, contacts)
    context.SetTime(TIMING.first_latch)
    values = dut.AllocateDiscreteVariables()
    dut.CalcForcedDiscreteVariableUpdate(context, values)
    context.SetDiscreteState(values)
    assert dut.hand_yaw(context) == pytest.approx(math.radians(350))
    assert dut.latch_time(context) == TIMING.first_latch
    after = context.Clone()
    dut.CalcForcedUnrestrictedUpdate(context, after.get_mutable_state())
    context.SetTimeStateAndParametersFrom(after)
    assert dut.grasps_read(context) == 1
    assert dut.GetOutputPort("grasp_count").Eval(context)[0] == 1
    np.testing.assert_array_equal(dut.GetOutputPort("read_contacts").Eval(context).position,
                                  np.ones((3, 3)))


# --- the diagram and live runs ----------------------------------------------------------

@functools.cache
def trained() -> tuple:
    ring = load(RING, check=False)
    return ring, Recognizer.train(ring, RecognitionConfig(), seed=0)


@functools.cache
def ring_candidates_of_ring():
    """The (yaw, action) candidates passive draws from: the ring's own, as the trained
    loop gets them (``train_recognition``)."""
    from haptic_drake.diagrams.training import train_recognition

    ring, _ = trained()
    return train_recognition([ring], RecognitionConfig())[2]


@functools.cache
def runner(threshold: float, between: str = "keep") -> PhysicsLoopRunner:
    _, recognizer = trained()
    return PhysicsLoopRunner(build_physics_loop_diagram(recognizer, BRICK, threshold=threshold,
                                                        yaws=ring_candidates_of_ring(),
                                                        between=between))


@functools.cache
def run_and_read(between: str, seed: int = 0, budget: int = 2, threshold: float = SURE):
    """One run and the contacts of its last read, taken at once: the runner is shared,
    so its ``last_read_contacts`` later belong to whichever test ran it last."""
    shared = runner(threshold, between)
    result = shared.run(seed=seed, budget=budget)
    return result, copy.deepcopy(shared.last_read_contacts)


def run(between: str, seed: int = 0, budget: int = 2, threshold: float = SURE):
    return run_and_read(between, seed, budget, threshold)[0]


def test_diagram_names_ports_and_the_same_classes_as_replay():
    ring, recognizer = trained()
    parts = runner(SURE, "reset").parts
    names = [s.get_name() for s in parts.diagram.GetSystems()]
    assert names == ["station", "ppf_classifier", "exploration_controller"]
    leaves = [s.get_name() for s in parts.station.GetSystems()] + names[1:]
    # reset (and shuffle) add the world's hand that puts the object back.
    assert leaves == [*STATION_SYSTEM_NAMES, *PLACER_SYSTEM_NAMES, *names[1:]]
    assert list(PHYSICS_SYSTEM_NAMES) == [*STATION_SYSTEM_NAMES, *names[1:]]
    # keep (the default) adds what holds the object instead: the approach servo's force
    # for the place, the object's centre for the following wrist.
    keep = [s.get_name() for s in runner(SURE).parts.station.GetSystems()]
    assert keep == [*STATION_SYSTEM_NAMES, *KEEP_SYSTEM_NAMES]
    outputs = [parts.diagram.get_output_port(i).get_name()
               for i in range(parts.diagram.num_output_ports())]
    assert outputs == list(PHYSICS_OUTPUTS)
    replay = build_replay_diagram(recognizer, ring)
    # One class each, not a fork: both diagrams hold exactly the recognition package's.
    for physics_system, replay_system, cls in (
        (parts.classifier, replay.classifier, PPFClassifier),
        (parts.controller, replay.controller, ExplorationController),
    ):
        assert type(physics_system) is cls and type(replay_system) is cls
    classes = {type(s) for s in parts.diagram.GetSystems() if isinstance(s, LeafSystem)}
    assert {PPFClassifier, ExplorationController} <= classes
    assert parts.classifier.GetInputPort("contacts").get_name() == "contacts"


def test_closed_loop_identifies_the_foam_brick():
    result = run("keep", seed=0, budget=4, threshold=0.9)
    assert result.decided and result.correct, result.beliefs
    parts = runner(0.9, "keep").parts
    root = runner(0.9, "keep").simulator.get_context()
    used = parts.classifier.grasps_used(parts.classifier.GetMyContextFromRoot(root))
    read = parts.cycler.grasps_read(parts.cycler.GetMyContextFromRoot(root))
    assert used == read == result.grasps == len(result.beliefs) == len(result.poses_deg)
    assert len(result.object_poses) == len(result.wall_times_s) == result.grasps
    np.testing.assert_allclose(np.sum(result.beliefs, axis=1), 1.0)
    assert max(result.beliefs[-1]) > 0.9


def test_reset_puts_the_object_back_and_repeats_the_recorded_ring_grasps():
    result, contacts = run_and_read("reset")
    ring, _ = trained()
    # The ring's rows of the action the last grasp took (one ring holds every action).
    rows = np.flatnonzero((ring.object_index == ring.objects.index(BRICK))
                          & (ring.action_of() == result.actions[-1]))
    for pose, relative in zip(result.object_poses, result.poses_deg):
        np.testing.assert_allclose(pose[:2], 0.0, atol=1e-6)  # nominal, at rest
        np.testing.assert_allclose(pose[3:], 0.0, atol=1e-4)
        assert relative == pytest.approx(round(relative), abs=1e-6)  # a ring yaw
    # The last grasp (from the reset pose, at a ring yaw) is the ring's own grasp.
    row = rows[np.argmin(np.abs((ring.yaw_deg[rows] - result.poses_deg[-1] + 180) % 360 - 180))]
    # Within 2 um, not bit for bit: the database grasp's guarded descent starts 0.27 m
    # from rest, the loop's from its lifted travel height: the read contacts differ
    # (measured: 1.53 um; the normals 5.7e-5 apart).
    np.testing.assert_allclose(contacts.position, ring.position[row], atol=2e-6)
    np.testing.assert_allclose(contacts.normal, ring.normal[row], atol=1e-4)


def test_physics_with_reset_is_the_replay_of_the_ring():
    """The pose-free claim's control: put back every time, the live loop grasps exactly
    what the ring recorded, so it makes the replay's trial, grasp for grasp."""
    ring, recognizer = trained()
    live = run("reset")
    replay = ReplayRunner(build_replay_diagram(recognizer, ring, threshold=SURE,
                                               yaws=ring_candidates_of_ring()))
    recorded = replay.run(BRICK, seed=0, budget=2)
    np.testing.assert_allclose(live.poses_deg, recorded.poses_deg, atol=1e-6)
    np.testing.assert_allclose(live.beliefs, recorded.beliefs, rtol=1e-9, atol=1e-12)


def test_the_reset_test_holds_after_other_runs_on_its_runner():
    """The live tests share cached runners and run in any order (``pytest -p randomly``):
    after other runs on the same runner (here keep and a fresh shuffle), the reset test
    still sees its own run's contacts (it read the runner's latest, 0.72 mm off)."""
    run("reset")  # cached: the test below reuses it ...
    run("keep")  # ... after these other runs on the same runner
    runner(SURE, "shuffle").run(seed=5, budget=1)
    test_reset_puts_the_object_back_and_repeats_the_recorded_ring_grasps()


def test_keep_leaves_the_object_where_the_grasp_put_it():
    first, second = run("keep").object_poses
    np.testing.assert_allclose(first, 0.0, atol=2e-5)  # starts nominal
    moved = math.hypot(second[0], second[1]) * 1000  # mm
    assert moved > 0.1 or abs(second[5]) > 0.5, second  # each grasp lifts and drops it
    assert abs(second[3]) < 5 and abs(second[4]) < 5  # still upright


def test_shuffle_places_the_object_as_drawn_and_the_hand_follows_its_yaw():
    result = run("shuffle", seed=3)
    for k, (pose, relative) in enumerate(zip(result.object_poses, result.poses_deg)):
        drawn = placement("shuffle", 3, k)
        np.testing.assert_allclose(pose[:2], [drawn.object_dx, drawn.object_dy], atol=2e-5)
        yaw_error = (pose[5] - drawn.object_yaw_deg + 180) % 360 - 180
        assert abs(yaw_error) < 0.01
        # The hand yaw is the controller's ring yaw relative to the sensed object yaw.
        assert relative == pytest.approx(round(relative), abs=1e-3)


def test_same_seed_same_run():
    a = run("shuffle", seed=3)
    b = runner(SURE, "shuffle").run(seed=3, budget=2)
    assert (a.beliefs, a.poses_deg, a.object_poses) == (b.beliefs, b.poses_deg, b.object_poses)


@pytest.mark.parametrize("between", ["reset", "keep"])
def test_identify_physics_json_and_picture(tmp_path, capsys, between):
    """keep (the default) follows with a planar wrist: its two extra joints are in the
    picture's scene too (a Drake abort in SetPositions, issue 25, when they were not)."""
    picture = tmp_path / "grasp.png"
    code = main(["identify", "--physics", "--object", "foam_brick", "--threshold", "0.9",
                 "--budget", "3", "--train", str(RING), "--between", between,
                 "--render", str(picture), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["correct"] and out["physics"] and out["between"] == between
    for key in ("object", "method", "exploration", "likelihood", "threshold", "seed",
                "decision", "decided", "correct", "grasps", "poses", "beliefs",
                "objects", "budget", "train", "replay", "object_poses", "wall_times_s",
                "fingers"):
        assert key in out, key
    assert len(out["object_poses"]) == len(out["wall_times_s"]) == out["grasps"]
    # The first grasp is from the nominal pose: the ring's own grasp at its yaw and action
    # (identify's default, infogain, takes action 2 at 36 deg: two fingers, as recorded).
    ring, _ = trained()
    rows = np.flatnonzero((ring.object_index == ring.objects.index(BRICK))
                          & (ring.action_of() == out["actions"][0]))
    row = rows[np.argmin(np.abs((ring.yaw_deg[rows] - out["poses"][0] + 180) % 360 - 180))]
    assert out["fingers"][0] == int(ring.valid[row].sum())
    assert min(out["fingers"]) >= 2
    from PIL import Image

    image = np.asarray(Image.open(picture).convert("RGB"))
    assert image.shape == (600, 800, 3)
    assert image.std() > 20  # a scene, not a blank frame


@pytest.mark.parametrize("args,message", [
    (["--between", "reset"], "--between needs --physics"),
    (["--physics", "--replay", str(RING)], "exclude each other"),
    (["--physics", "--render", "x.jpg"], "give a .png"),
])
def test_identify_physics_bad_flags(capsys, args, message):
    assert main(["identify", "--object", "mug", *args]) == 2
    assert message in capsys.readouterr().err


def test_with_the_pose_from_touch_the_loop_has_no_pose_sensor():
    """The object's yaw comes from the PoseBeliefClassifier: the station has no
    ObjectYawSensor and no object_yaw port; two grasps of active exploration run on it,
    and the yaw from touch is the object's (the brick back at its nominal pose each
    grasp: its true yaw 0, modulo the brick's 90 deg)."""
    from haptic_drake.diagrams.training import train_recognition
    from haptic_drake.recognition.pose_classifier import train_pose_table

    ring = load(RING, check=False)
    recognizer, predictions, yaws = train_recognition([ring], RecognitionConfig(), "active")
    parts = build_physics_loop_diagram(
        recognizer, BRICK, "active", predictions, SURE, yaws,
        pose_table=train_pose_table(recognizer, [ring]), pose_source="touch", between="reset")
    names = {s.get_name() for s in parts.station.GetSystems()}
    assert "object_yaw_sensor" not in names and parts.yaw_sensor is None
    assert not parts.station.HasOutputPort("object_yaw")
    trial = PhysicsLoopRunner(parts).run(seed=1, budget=2)
    assert trial.grasps == 2 and trial.pose_source == "touch"
    assert trial.yaw_period_deg == pytest.approx(90.0)  # the brick's square, from the ring
    assert trial.object_yaw_deg % 90.0 == pytest.approx(0.0, abs=1e-3) or \
        trial.object_yaw_deg % 90.0 == pytest.approx(90.0, abs=1e-3)
    error = trial.yaw_estimate_deg % 90.0
    assert min(error, 90.0 - error) < 2.0  # measured 0.1 deg; chance is 22.5 on average


@pytest.mark.slow
def test_identify_physics_keep_with_meshcat(monkeypatch, capsys):
    """The default keep (its following wrist) in a live Meshcat view: the run decides as
    without the view. Meshcat serves on localhost only; Enter is answered by EOF."""
    monkeypatch.setenv("DRAKE_ALLOW_NETWORK", "package_map:meshcat")
    monkeypatch.setattr("builtins.input", lambda prompt="": (_ for _ in ()).throw(EOFError))
    code = main(["identify", "--physics", "--object", "foam_brick", "--threshold", "0.9",
                 "--budget", "1", "--train", str(RING), "--meshcat", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["between"] == "keep" and out["correct"] and out["grasps"] == 1
