"""The reject option: the "unknown" hypothesis, its evidence, its decision, its training."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pydrake.common.value import AbstractValue

from haptic_drake.contact_types import FingerContacts
from haptic_drake.data.subset import without_objects
from haptic_drake.diagrams.trial import TrialResult
from haptic_drake.errors import ConfigError
from haptic_drake.recognition import PPFClassifier, Recognizer
from haptic_drake.recognition.config import (
    LikelihoodConfig,
    NoiseConfig,
    RecognitionConfig,
)
from haptic_drake.recognition.open_set import (
    UNKNOWN,
    OpenSetConfig,
    OpenSetModel,
    decision_name,
    open_set_decision,
    unknown_probability,
)
from tests.support.tiny_db import ring_database


def three_shapes():
    """'round' and 'oval' alike but near yaw 90; 'wide' unlike both."""
    def oval(yaw):
        return (0.03, 0.08 if abs(yaw - 90.0) < 20.0 else 0.06)
    return ring_database({"round": lambda yaw: (0.03, 0.06), "oval": oval,
                          "wide": lambda yaw: (0.11, 0.14)})


def config(likelihood="naive_bayes", enabled=True, margin=1.0):
    return RecognitionConfig(noise=NoiseConfig(position_mm=1.0, normal_deg=3.0),
                             likelihood=LikelihoodConfig(name=likelihood),
                             open_set=OpenSetConfig(enabled=enabled, margin=margin))


def contacts_of(db, row) -> FingerContacts:
    return FingerContacts(db.position[row], db.normal[row], db.force[row], db.valid[row])


def run_grasps(classifier, db, rows, seed=3, hand=False):
    """Feed ``rows`` one grasp at a time (``hand``: with each row's hand reading on the
    hand_reading port); the belief, P(unknown) and decision after each."""
    from haptic_drake.recognition.observations import reading_of_row

    context = classifier.CreateDefaultContext()
    classifier.set_seed(context, seed)
    state = classifier.AllocateDiscreteVariables()
    out = []
    for k, row in enumerate(rows, start=1):
        classifier.GetInputPort("contacts").FixValue(context, AbstractValue.Make(contacts_of(db, row)))
        if hand:
            classifier.GetInputPort("hand_reading").FixValue(
                context, AbstractValue.Make(reading_of_row(db, row)))
        classifier.GetInputPort("grasp_count").FixValue(context, [float(k)])
        classifier.CalcForcedDiscreteVariableUpdate(context, state)
        context.SetDiscreteState(state)
        out.append((classifier.belief(context),
                    float(classifier.GetOutputPort("unknown_belief").Eval(context)[0]),
                    int(classifier.GetOutputPort("decision").Eval(context)[0])))
    return out


def test_off_by_default_and_checked():
    assert RecognitionConfig().open_set.enabled is False
    with pytest.raises(ConfigError, match="evidence_per_grasp"):
        replace(RecognitionConfig(), open_set=OpenSetConfig(evidence_per_grasp=0.0)).validate()
    with pytest.raises(ConfigError, match="open_set"):
        OpenSetConfig(margin=float("nan")).validate()


def test_the_reject_option_is_read_from_yaml(tmp_path):
    from haptic_drake.recognition.config import load_recognition_config

    path = tmp_path / "r.yaml"
    path.write_text("open_set: {enabled: true, margin: 0.5}\n")
    loaded = load_recognition_config(path)
    assert loaded.open_set == OpenSetConfig(enabled=True, margin=0.5)


def test_mu_is_minus_the_log_of_each_objects_effective_number_of_keys():
    """An object spreading its keys evenly over n of the table's keys has mu = -log n
    (its keys' mean log-probability under its own table, nearly unsmoothed); one whose
    every key is the same has mu = 0; and a key another object makes does not move it."""
    from haptic_drake.recognition.tables import KeyTable

    counts = np.array([[5, 0, 9], [5, 0, 0], [5, 0, 0], [5, 7, 0]])  # 4 keys x 3 objects
    table = KeyTable(np.array([2, 3, 5, 8]), counts, ("even", "one", "other"))
    mu = OpenSetModel.from_table(table, 1e-9).mu
    assert mu == pytest.approx([-np.log(4.0), 0.0, 0.0], abs=1e-6)


def test_prior_is_one_more_object_and_the_margin_is_linear():
    assert unknown_probability(0.0, 0.0, 1.0, 4) == pytest.approx(0.2)
    a, w = 3.0, 2.0
    lo = [np.log(unknown_probability(a, w, m, 4) / (1 - unknown_probability(a, w, m, 4)))
          for m in (0.0, 0.5, 1.0)]
    assert np.diff(lo) == pytest.approx([-1.0, -1.0])
    assert unknown_probability(-1e6, 1.0, 1.0, 4) == 0.0


def test_decision_rule():
    belief = np.array([0.995, 0.005])
    assert open_set_decision(belief, 0.999, 0.99) == UNKNOWN
    assert open_set_decision(belief, 0.2, 0.99) == 0
    assert open_set_decision(belief, 0.6, 0.99) == -1  # "unknown" more likely: not named
    assert open_set_decision(np.array([0.6, 0.4]), 0.2, 0.99) == -1
    assert decision_name(UNKNOWN, ("a", "b")) == "unknown"
    assert decision_name(1, ("a", "b")) == "b" and decision_name(-1, ("a", "b")) is None


@pytest.mark.parametrize("likelihood", ["votes", "naive_bayes"])
def test_the_belief_is_the_same_with_the_reject_option_on(likelihood):
    db = three_shapes()
    rows = [int(np.flatnonzero(db.object_index == 1)[i]) for i in (9, 3, 20, 8)]
    on = run_grasps(PPFClassifier(Recognizer.train(db, config(likelihood), seed=0)), db, rows)
    off = run_grasps(PPFClassifier(Recognizer.train(db, config(likelihood, False), seed=0)),
                     db, rows)
    for (b_on, u_on, _), (b_off, u_off, _) in zip(on, off):
        np.testing.assert_array_equal(b_on, b_off)
        assert u_off == 0.0 and 0.0 < u_on < 1.0


@pytest.mark.parametrize("likelihood", ["votes", "naive_bayes"])
def test_an_object_never_trained_on_is_rejected_and_a_known_one_named(likelihood):
    db = three_shapes()
    known = without_objects(db, ["wide"])
    classifier = PPFClassifier(Recognizer.train(known, config(likelihood), seed=0), 0.99)
    wide = np.flatnonzero(db.object_index == 2)[[0, 5, 11, 17, 23, 29]]
    trace = run_grasps(classifier, db, wide)
    assert trace[-1][2] == UNKNOWN and trace[-1][1] > 0.99
    # A known object at yaws drawn as passive would: mostly its common grasps, now and
    # then one that tells it from its twin (a sequence of its rare grasps alone would look
    # unlike its typical keys: docs/recognition.md, "Open set").
    oval = np.flatnonzero(db.object_index == 1)[[0, 9, 18, 27, 10, 3, 8, 20, 14, 25, 31, 9]]
    decisions = [d for _, _, d in run_grasps(classifier, db, oval)]
    assert UNKNOWN not in decisions
    if likelihood == "naive_bayes":  # the votes need more grasps to tell the twins apart
        assert 1 in decisions


def test_without_objects_trains_what_a_database_without_them_would():
    db = three_shapes()
    small = without_objects(db, ["oval"])
    assert small.objects == ("round", "wide") and len(small.object_index) == 72
    assert set(np.unique(small.object_index)) == {0, 1}
    a = Recognizer.train(small, config(), seed=0).table
    b = Recognizer.train(db, config(), seed=0, objects=("round", "wide")).table
    np.testing.assert_array_equal(a.keys, b.keys)
    np.testing.assert_array_equal(a.counts, b.counts)
    assert without_objects(db, ["mug"]) is db  # holds none of them: itself


def test_trial_result_of_an_unknown():
    rejected = TrialResult("mug", ("round", "oval"), decision=-2, grasps=3)
    assert rejected.decided and rejected.unknown and rejected.correct
    assert rejected.decided_object is None
    wrongly = TrialResult("round", ("round", "oval"), decision=-2, grasps=3)
    assert not wrongly.correct
    named = TrialResult("mug", ("round", "oval"), decision=0, grasps=3)
    assert named.decided and not named.unknown and not named.correct
    assert not TrialResult("round", ("round", "oval"), decision=-1, grasps=3).decided


def test_evidence_over_several_tables_adds_up():
    """Split one table's keys into two parts: the same evidence (families add up)."""
    from haptic_drake.recognition.open_set import combined_evidence

    db = three_shapes()
    recognizer = Recognizer.train(db, config(), seed=0)
    model = OpenSetModel.from_table(recognizer.table, 0.01)
    keys = recognizer.sample_keys(db.position[80], db.normal[80], db.valid[80],
                                  np.random.default_rng(1))
    belief = np.array([0.2, 0.5, 0.3])
    whole = model.evidence(recognizer.table, keys, belief, 50)
    split = combined_evidence([(model, recognizer.table, keys[:40]),
                               (model, recognizer.table, keys[40:])], belief, 50)
    assert split == pytest.approx(whole, rel=1e-12)
    assert combined_evidence([(model, recognizer.table, keys[:0])], belief, 50) is None


def known_objects_rejected(method: str, seeds: range) -> int:
    """How many replays of the paper's five, each a trained object, end "unknown"
    (the default policy databases: ring for training, held-out grasps presented)."""
    from haptic_drake.data import load
    from haptic_drake.data.defaults import test_paths_for, train_paths_for
    from haptic_drake.diagrams.replay import make_replay

    recognition = RecognitionConfig(likelihood=LikelihoodConfig(name="naive_bayes"),
                                    open_set=OpenSetConfig(enabled=True))
    recognition = replace(recognition, features=replace(recognition.features, method=method))
    train = [load(p, check=False) for p in train_paths_for(None)]
    heldout = load(test_paths_for(None)["heldout"], check=False)
    runner = make_replay(train, heldout, recognition, "passive").runner
    return sum(runner.run(o, seed=s, budget=30).unknown for o in heldout.objects for s in seeds)


def test_hand_families_reject_known_objects_no_more_often_than_contacts_alone():
    """Each family's keys are scored against its own background (issue 25/27: the
    hand keys were scored against a background of the whole table and rejected 84 % of
    the known objects with PN+height+joints, against 6 % with PN)."""
    seeds = range(6)
    with_hand = known_objects_rejected("PN+height+joints", seeds)
    assert with_hand <= known_objects_rejected("PN", seeds)
    assert with_hand <= 3  # of 30 trials


def weighed_shapes(unknown_weight_rows=()):
    """:func:`three_shapes` with a weight per object (round 1.0 N, oval 1.5 N, wide
    3.0 N; NaN in ``unknown_weight_rows``: still supported) and the v2 hand state."""
    db = three_shapes()
    n = len(db.object_index)
    db.palm_height = np.full(n, 0.1)
    db.finger_joints = np.zeros((n, 3, 2))
    db.palm_contact = np.zeros(n, dtype=bool)
    db.weight = np.array([1.0, 1.5, 3.0])[db.object_index]
    db.weight[list(unknown_weight_rows)] = np.nan
    db.com_offset = np.full(n, np.nan)
    db.compliance = np.full((n, 3), np.nan)
    return db


def run_weighed(classifier, db, rows, seed=3):
    """The decisions of :func:`run_grasps` with the hand readings."""
    return [d for _, _, d in run_grasps(classifier, db, rows, seed, hand=True)]


def weighed_config(method):
    return replace(config(), features=replace(config().features, method=method),
                   noise=NoiseConfig(position_mm=1.0, normal_deg=3.0, weight_n=0.05))


def test_the_weight_family_has_its_own_background_on_its_own_keys():
    """Issue 27 item 4 with a weight family: the background of the weight keys is the
    weight table's (not the whole table's), so a known object is rejected no more often
    with PN+weight than with PN, and the left-out 'wide' (3 N) is still rejected."""
    db = weighed_shapes()
    known = without_objects(db, ["wide"])
    with_weight = PPFClassifier(Recognizer.train(known, weighed_config("PN+weight"), seed=0), 0.99)
    recognizer = with_weight._recognizer
    assert set(with_weight.open_set) == {"PN", "weight"}
    weight_table = recognizer.family_table("weight")
    own = OpenSetModel.from_table(weight_table, recognizer.config.likelihood.smoothing,
                                  recognizer.config.open_set)
    np.testing.assert_array_equal(with_weight.open_set["weight"].mu, own.mu)
    pn = PPFClassifier(Recognizer.train(known, weighed_config("PN"), seed=0), 0.99)
    oval = np.flatnonzero(db.object_index == 1)[[0, 9, 18, 27, 10, 3, 8, 20, 14, 25, 31, 9]]
    rounds = np.flatnonzero(db.object_index == 0)[[0, 5, 11, 17, 23, 29, 2, 7]]
    for rows in (oval, rounds):
        for seed in range(3):
            rejected = UNKNOWN in run_weighed(with_weight, db, rows, seed)
            assert rejected <= (UNKNOWN in run_weighed(pn, db, rows, seed))
            assert not rejected
    wide = np.flatnonzero(db.object_index == 2)[[0, 5, 11, 17, 23, 29]]
    assert run_weighed(with_weight, db, wide)[-1] == UNKNOWN


def test_an_unknown_weight_adds_no_weight_evidence():
    """A grasp whose weight is unknown (the object still touched the support) has no
    weight key: its open-set evidence is its contacts' alone, as with PN."""
    from haptic_drake.contact_types import HandReading

    db = weighed_shapes()
    recognizer = Recognizer.train(db, weighed_config("PN+weight"), seed=0)
    keys = recognizer.family_keys(contacts_of(db, 3), np.random.default_rng(0),
                                  HandReading(0.1, np.zeros((3, 2)), False), 0)
    assert keys["weight"].size == 0 and keys["PN"].size > 0
