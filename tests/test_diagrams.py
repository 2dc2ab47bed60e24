"""The replay diagram on the committed databases: the paper's protocol, end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from haptic_drake.data import load
from haptic_drake.diagrams import SYSTEM_NAMES, ReplayRunner, build_replay_diagram
from haptic_drake.errors import HapticDrakeError
from haptic_drake.exploration.predictions import predict_pose_likelihoods
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.config import RecognitionConfig

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def trained():
    ring = load(DATA / "grasps_ring360.npz", check=False)
    recognizer = Recognizer.train(ring, RecognitionConfig(), seed=0)
    return ring, recognizer, predict_pose_likelihoods(recognizer, ring, seed=0)


@pytest.fixture(scope="module")
def heldout():
    return load(DATA / "grasps_heldout100.npz", check=False)


def test_diagram_names_and_ports(trained):
    ring, recognizer, predictions = trained
    parts = build_replay_diagram(recognizer, ring, "active", predictions)
    names = [s.get_name() for s in parts.diagram.GetSystems()]
    assert names == ["station", *SYSTEM_NAMES[1:]]  # the ReplayStation, then recognition
    assert [s.get_name() for s in parts.diagram.GetSubsystemByName("station").GetSystems()] \
        == list(SYSTEM_NAMES[:1])
    outputs = [parts.diagram.get_output_port(i).get_name()
               for i in range(parts.diagram.num_output_ports())]
    assert outputs == ["belief", "decision", "confidence", "grasps_ignored"]


@pytest.mark.parametrize("strategy", ["passive", "active", "infogain"])
@pytest.mark.parametrize("test_set", ["ring", "heldout"])
def test_replay_identifies_every_object_well_above_chance(trained, heldout, strategy, test_set):
    ring, recognizer, predictions = trained
    test_db = ring if test_set == "ring" else heldout
    runner = ReplayRunner(build_replay_diagram(recognizer, test_db, strategy, predictions))
    for name in ring.objects:
        results = [runner.run(name, seed=s, budget=60) for s in range(5)]
        correct = sum(r.correct for r in results)
        assert correct >= 4, (name, [r.decided_object for r in results])  # chance: 1 in 5
        for r in results:
            assert r.grasps == len(r.beliefs) == len(r.poses_deg) >= 1
            np.testing.assert_allclose(np.sum(r.beliefs, axis=1), 1.0)
            assert max(r.beliefs[-1]) > 0.99


def test_same_seed_same_trial_other_seed_other_trial(trained):
    ring, recognizer, predictions = trained
    runner = ReplayRunner(build_replay_diagram(recognizer, ring, "passive"))
    a, b = runner.run("mug", seed=4), runner.run("mug", seed=4)
    assert a == b
    assert runner.run("mug", seed=5).poses_deg != a.poses_deg


def test_active_exploration_does_not_repeat_poses(trained):
    ring, recognizer, predictions = trained
    runner = ReplayRunner(build_replay_diagram(recognizer, ring, "active", predictions))
    result = runner.run("mug", seed=0, budget=30)
    assert len(set(result.poses_deg)) == len(result.poses_deg)


def test_test_objects_the_training_lacks_are_presented_as_unknown(trained):
    from dataclasses import replace

    from haptic_drake.recognition.open_set import OpenSetConfig

    ring, _, _ = trained
    config = replace(RecognitionConfig(), open_set=OpenSetConfig(enabled=True))
    small = Recognizer.train(ring, config, seed=0, objects=ring.objects[:2])
    runner = ReplayRunner(build_replay_diagram(small, ring))
    bowl = runner.run("bowl", seed=0, budget=30)
    assert bowl.unknown and bowl.correct and bowl.decided_object is None
    assert bowl.unknown_beliefs[-1] > 0.99 and len(bowl.unknown_beliefs) == bowl.grasps
    mug = runner.run("mug", seed=0, budget=30)
    assert mug.decided_object == "025_mug" and mug.unknown_beliefs[-1] < 0.5


# The names the one-module ``haptic_drake.diagrams`` gave before it was split by role.
_NAMES_BEFORE_THE_SPLIT = (
    "BarrettHandDriver CLASSIFY_DELAY ConfigError ContactExtractor ExplorationController "
    "FingerContacts GRASP_PERIOD GraspConfig GraspCycler GraspScene HapticDrakeError "
    "LoopCycleConfig ObjectYawSensor PHYSICS_OUTPUTS PHYSICS_SYSTEM_NAMES PPFClassifier "
    "PhysicsLoopDiagram PhysicsLoopRunner PhysicsSetup PosePredictions RecognitionConfig "
    "Recognizer RecordedGraspSource ReplayDiagram ReplayRunner ReplaySetup SYSTEM_NAMES "
    "TrialResult add_grasp_scene build_physics_loop_diagram build_replay_diagram "
    "identify_from_files identify_in_physics_from_files load_recognition_config "
    "make_physics_loop make_replay place_object placement pose_ring predict_pose_likelihoods "
    "resolve_object ring_rows train_recognition turn_lift validate_between validate_seed "
    "validate_strategy validate_threshold yaw_of"
).split()


def test_every_name_of_the_one_module_still_imports_from_the_package():
    import importlib

    import haptic_drake.diagrams as diagrams

    assert importlib.util.find_spec("haptic_drake.diagrams").submodule_search_locations
    missing = [n for n in _NAMES_BEFORE_THE_SPLIT if not hasattr(diagrams, n)]
    assert missing == []
    from haptic_drake.diagrams.from_files import identify_from_files
    from haptic_drake.diagrams import identify_from_files as again

    assert again is identify_from_files


def test_no_command_line_code_in_the_diagrams_package():
    import pathlib

    import haptic_drake.diagrams as diagrams

    for path in pathlib.Path(diagrams.__file__).parent.glob("*.py"):
        text = path.read_text()
        assert "argparse" not in text, path.name  # the identify functions take values


def test_identify_checks_the_threshold_once_and_training_never_sees_it(monkeypatch):
    import inspect

    import haptic_drake.diagrams.from_files as identify_files
    import haptic_drake.diagrams.replay as replay
    import haptic_drake.diagrams.training as training
    import haptic_drake.recognition.config as recognition_config
    from haptic_drake.recognition.config import validate_threshold

    assert "threshold" not in inspect.signature(training.train_recognition).parameters
    checked: list[float] = []

    def counting(threshold):
        checked.append(threshold)
        validate_threshold(threshold)

    for module in (identify_files, recognition_config, replay, training):
        if hasattr(module, "validate_threshold"):
            monkeypatch.setattr(module, "validate_threshold", counting)

    class Built(Exception):
        pass

    def stop(*args, **kwargs):
        raise Built

    monkeypatch.setattr(replay, "build_replay_diagram", stop)
    with pytest.raises(Built):
        identify_files.identify_from_files("mug", threshold=0.95, budget=1)
    assert checked.count(0.95) == 1
