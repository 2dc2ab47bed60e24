"""Exploration over (yaw, action) candidates and the replay of several actions, on a
synthetic 3-action database with every hand-state field."""

import numpy as np
import pytest

from haptic_drake.contact_types import HandReading
from haptic_drake.data.replay import RecordedGraspSource
from haptic_drake.diagrams import ReplayRunner, build_replay_diagram, train_recognition
from haptic_drake.errors import ConfigError, HapticDrakeError
from haptic_drake.exploration import ExplorationController
from haptic_drake.exploration.predictions import predict_pose_likelihoods, ring_candidates
from haptic_drake.exploration.strategies import GraspCandidates
from haptic_drake.recognition import FeatureConfig, RecognitionConfig, Recognizer
from haptic_drake.recognition.config import LikelihoodConfig
from tests.support.tiny_db import action_twins_database, two_object_ring


def config(method: str, likelihood: str = "naive_bayes") -> RecognitionConfig:
    return RecognitionConfig(FeatureConfig(method=method), likelihood=LikelihoodConfig(likelihood))


def test_ring_candidates_are_every_yaw_of_every_action():
    db = action_twins_database(num_yaws=12)
    candidates, rows = ring_candidates(db, db.objects)
    assert rows.shape == (2, 36)
    np.testing.assert_array_equal(candidates.actions, np.repeat([0, 1, 2], 12))
    np.testing.assert_allclose(candidates.yaws, np.tile(np.radians(np.arange(0, 360, 30)), 3))
    np.testing.assert_array_equal(db.action_index[rows], np.tile(candidates.actions, (2, 1)))


def test_a_single_action_ring_keeps_its_yaws():
    db = two_object_ring()
    _, _, yaws = train_recognition([db], RecognitionConfig(), "passive")
    assert isinstance(yaws, np.ndarray) and yaws.size == 36


def test_passive_draws_yaw_and_action_uniformly():
    candidates = GraspCandidates(np.radians([0.0, 90.0, 0.0, 90.0, 0.0, 90.0]),
                                 np.array([0, 0, 1, 1, 2, 2]))
    controller = ExplorationController("passive", 2, candidates)
    seen = []
    for seed in range(60):
        context = controller.CreateDefaultContext()
        controller.set_seed(context, seed)
        controller.GetInputPort("belief").FixValue(context, [0.5, 0.5])
        controller.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())
        k = int(controller.GetOutputPort("pose_index").Eval(context)[0])
        action = controller.GetOutputPort("grasp_action").Eval(context)[0]
        assert action == candidates.actions[k]
        seen.append(k)
    assert set(seen) == set(range(6))


def test_the_grasp_action_is_0_with_one_action():
    controller = ExplorationController("passive", 2, np.radians([0.0, 90.0]))
    context = controller.CreateDefaultContext()
    controller.GetInputPort("belief").FixValue(context, [0.5, 0.5])
    controller.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())
    assert controller.GetOutputPort("grasp_action").Eval(context)[0] == 0.0


@pytest.mark.parametrize("strategy", ["active", "infogain"])
def test_active_strategies_choose_the_action_that_separates_twins(strategy):
    db = action_twins_database()
    recognizer = Recognizer.train(db, config("PN"))
    predictions = predict_pose_likelihoods(recognizer, db, seed=0)
    np.testing.assert_array_equal(predictions.actions, np.repeat([0, 1, 2], 12))
    controller = ExplorationController(strategy, 2, predictions=predictions)
    context = controller.CreateDefaultContext()
    controller.GetInputPort("belief").FixValue(context, [0.5, 0.5])
    state = context.get_mutable_discrete_state()
    controller.CalcForcedDiscreteVariableUpdate(context, state)  # the first grasp: random
    context.SetDiscreteState(state)
    controller.GetInputPort("belief").FixValue(context, [0.6, 0.4])
    controller.CalcForcedDiscreteVariableUpdate(context, state)
    context.SetDiscreteState(state)
    assert controller.GetOutputPort("grasp_action").Eval(context)[0] == 1.0


def test_the_source_answers_the_commanded_action_and_its_hand_reading():
    db = action_twins_database()
    source = RecordedGraspSource(db, object_name="master_chef_can")
    context = source.CreateDefaultContext()
    source.GetInputPort("grasp_yaw").FixValue(context, [np.radians(61.0)])
    for action in (2, 0, 1):
        source.GetInputPort("grasp_action").FixValue(context, [action])
        state = context.get_mutable_discrete_state()
        source.CalcForcedDiscreteVariableUpdate(context, state)
        context.SetDiscreteState(state)
        row = int(source.GetOutputPort("row").Eval(context)[0])
        assert db.action_index[row] == action and db.yaw_deg[row] == 60.0
        assert db.objects[db.object_index[row]] == "002_master_chef_can"
        assert source.GetOutputPort("action").Eval(context)[0] == action
        hand = source.GetOutputPort("hand_reading").Eval(context)
        assert hand.palm_height == db.palm_height[row]
        np.testing.assert_array_equal(hand.finger_joints, db.finger_joints[row])
        assert hand.palm_contact == (action == 2)
    source.GetInputPort("grasp_action").FixValue(context, [3])
    with pytest.raises(HapticDrakeError, match="action 3"):
        source.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())


def test_the_source_of_an_old_database_reads_unknown_hands_at_action_0():
    source = RecordedGraspSource(two_object_ring())
    context = source.CreateDefaultContext()
    source.GetInputPort("grasp_yaw").FixValue(context, [0.3])
    source.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())
    hand = source.GetOutputPort("hand_reading").Eval(context)
    assert np.isnan(hand.palm_height) and not hand.palm_contact
    assert source.GetOutputPort("action").Eval(context)[0] == 0.0


def test_the_replay_station_has_the_hand_ports():
    from haptic_drake.diagrams import ReplayStation

    station = ReplayStation(action_twins_database(), "cup_a")
    assert station.HasInputPort("hand.action_command")
    assert station.HasOutputPort("hand.reading")


@pytest.mark.parametrize("method, strategy", [("PN+height", "passive"), ("PN", "infogain"),
                                              ("PN", "active"), ("joints", "passive"),
                                              ("PN+height+joints+palm", "infogain")])
def test_replayed_twins_are_told_apart(method, strategy):
    db = action_twins_database()
    recognizer, predictions, yaws = train_recognition([db], config(method), strategy)
    runner = ReplayRunner(build_replay_diagram(recognizer, db, strategy, predictions, 0.99, yaws))
    for name in db.objects:
        for seed in range(3):
            trial = runner.run(name, seed=seed, budget=40)
            assert trial.decided_object == name
            assert len(trial.actions) == trial.grasps and trial.grasps_ignored == 0
            if strategy != "passive" and method == "PN" and trial.grasps > 1:
                assert 1 in trial.actions[1:]  # it went to the separating action


def test_pn_alone_on_one_action_cannot_tell_the_twins():
    db = action_twins_database()
    keep = db.action_index != 1
    for name in ("object_index", "yaw_deg", "position", "normal", "valid", "object_dx",
                 "object_dy", "object_yaw_deg", "force", "action_index", "palm_height",
                 "finger_joints", "palm_contact"):
        setattr(db, name, getattr(db, name)[keep])
    recognizer, _, yaws = train_recognition([db], config("PN"), "passive")
    trial = ReplayRunner(build_replay_diagram(recognizer, db, "passive", None, 0.99,
                                              yaws)).run("master_chef_can", seed=0, budget=20)
    assert not trial.decided


def test_a_hand_method_on_an_old_test_database_is_refused():
    db = action_twins_database()
    old = action_twins_database(hand=False)
    recognizer, _, yaws = train_recognition([db], config("PN+height"), "passive")
    with pytest.raises(HapticDrakeError, match="test database has no palm_height"):
        build_replay_diagram(recognizer, old, "passive", None, 0.99, yaws)


def test_a_station_without_an_action_port_refuses_a_ring_of_several_actions():
    from pydrake.systems.framework import DiagramBuilder

    from haptic_drake.diagrams.compose import add_classifier, add_controller
    from haptic_drake.diagrams import ReplayStation

    class OldStation(ReplayStation):
        def HasInputPort(self, name):  # a station before actions existed
            return name != "hand.action_command" and super().HasInputPort(name)

    db = action_twins_database()
    recognizer, _, yaws = train_recognition([db], config("PN"), "passive")
    builder = DiagramBuilder()
    station = builder.AddSystem(OldStation(db, "cup_a"))
    classifier = add_classifier(builder, station, recognizer)
    with pytest.raises(ConfigError, match="3 actions"):
        add_controller(builder, station, classifier, "passive", None, yaws)


def test_a_test_database_lacking_an_action_of_the_ring_is_refused_before_any_grasp():
    db = action_twins_database()
    old = two_object_ring()
    old.objects = db.objects  # the same objects, one action only
    recognizer, predictions, yaws = train_recognition([db], config("PN"), "infogain")
    with pytest.raises(HapticDrakeError, match="with action\\(s\\) 1, 2"):
        build_replay_diagram(recognizer, old, "infogain", predictions, 0.99, yaws)


def test_the_separating_action_is_named():
    from haptic_drake.evaluation.separation import action_separation, separation_rows

    db = action_twins_database()
    recognizer = Recognizer.train(db, config("PN"))
    predictions = predict_pose_likelihoods(recognizer, db, seed=0)
    s = action_separation(predictions, 0, 1)
    assert s[1] > 1.0 and abs(s[0]) < 0.2 and abs(s[2]) < 0.2
    rows = separation_rows(predictions, recognizer.objects, [db.objects], ["top", "wide", "low"])
    assert rows[0] == ["object_a", "object_b", "top", "wide", "low"]
    assert rows[1][:2] == list(db.objects) and rows[1][3] == round(s[1], 4)
