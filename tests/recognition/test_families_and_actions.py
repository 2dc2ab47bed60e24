"""Feature families (PN/P/triangle + height/joints/palm), actions in the keys, and the
two-finger rule: on synthetic databases with 3 actions and every hand-state field."""

from dataclasses import replace

import numpy as np
import pytest

from haptic_drake.contact_types import FingerContacts, HandReading
from haptic_drake.errors import ConfigError, HapticDrakeError
from haptic_drake.recognition import (
    FeatureConfig,
    NoiseConfig,
    PPFClassifier,
    RecognitionConfig,
    Recognizer,
    build_table,
)
from haptic_drake.recognition.config import LikelihoodConfig, method_families
from haptic_drake.recognition.features import ACTION_SHIFT, grasp_keys, with_action
from haptic_drake.recognition.likelihood import grasp_likelihood
from haptic_drake.recognition.observations import MissingHandStateError, reading_of_row
from tests.support.tiny_db import action_twins_database, two_object_ring


def config(method: str, likelihood: str = "votes") -> RecognitionConfig:
    return RecognitionConfig(FeatureConfig(method=method), NoiseConfig(),
                             LikelihoodConfig(name=likelihood))


def contacts_of(db, row: int) -> FingerContacts:
    return FingerContacts(db.position[row].copy(), db.normal[row].copy(),
                          np.where(db.valid[row], 1.0, 0.0), db.valid[row].copy())


def test_methods_are_families_joined_by_plus():
    assert method_families("PN") == ("PN",)
    assert method_families("PN+height+joints") == ("PN", "height", "joints")
    assert method_families("palm") == ("palm",)
    for bad in ("", "PN+", "PN+PN", "width", "PN+Height"):
        with pytest.raises(ConfigError):
            FeatureConfig(method=bad).validate()


@pytest.mark.parametrize("method", ["PN", "P", "triangle"])
def test_action_zero_leaves_every_key_bit_identical(method):
    db = two_object_ring()
    before = build_table(db, FeatureConfig(method=method), NoiseConfig(), seed=3)
    db.action_index = np.zeros(len(db.object_index), dtype=np.int32)
    after = build_table(db, FeatureConfig(method=method), NoiseConfig(), seed=3)
    np.testing.assert_array_equal(after.keys, before.keys)
    np.testing.assert_array_equal(after.counts, before.counts)
    # No contact key uses bits 48..55: they are the action's.
    assert not np.any((before.keys >> ACTION_SHIFT) & 0xFF)


def test_the_action_sits_in_bits_48_to_55():
    db = two_object_ring()
    keys, _ = grasp_keys(db.position[:4], db.normal[:4], db.valid[:4], FeatureConfig())
    assert with_action(keys, 0) is keys
    np.testing.assert_array_equal(with_action(keys, 5), keys | (np.int64(5) << 48))
    np.testing.assert_array_equal((with_action(keys, 5) >> 48) & 0xFF, 5)


def test_tables_are_keyed_by_action():
    db = action_twins_database()
    table = build_table(db, FeatureConfig(), NoiseConfig(), seed=0)
    actions = set(((table.keys >> ACTION_SHIFT) & 0xFF).tolist())
    assert actions == {0, 1, 2}


def test_contacts_of_twins_do_not_tell_them_apart_but_the_height_does():
    db = action_twins_database()
    row_cup, row_can = 0, int(np.flatnonzero((db.object_index == 1) & (db.action_index == 0))[0])
    pn = Recognizer.train(db, config("PN"))
    both = Recognizer.train(db, config("PN+height"))
    height = Recognizer.train(db, config("height"))
    for row, truth in ((row_cup, 0), (row_can, 1)):
        hand = reading_of_row(db, row)
        lik = pn.likelihood(contacts_of(db, row), np.random.default_rng(1), hand, 0)
        assert lik == pytest.approx([0.5, 0.5], abs=0.05)
        for r in (both, height):
            lik = r.likelihood(contacts_of(db, row), np.random.default_rng(1), hand, 0,
                               np.random.default_rng(2))
            assert lik[truth] > 0.95


@pytest.mark.parametrize("family", ["joints", "palm"])
def test_joints_and_palm_are_evidence_of_their_own(family):
    db = action_twins_database()
    recognizer = Recognizer.train(db, config(family, "naive_bayes"))
    row = int(np.flatnonzero((db.object_index == 1) & (db.action_index == 2))[0])
    lik = recognizer.likelihood(contacts_of(db, row), np.random.default_rng(0),
                                reading_of_row(db, row), 2)
    assert lik[1] > 0.6


@pytest.mark.parametrize("likelihood", ["votes", "naive_bayes"])
def test_family_likelihoods_multiply(likelihood):
    db = action_twins_database()
    recognizer = Recognizer.train(db, config("PN+height+joints", likelihood))
    row = int(np.flatnonzero(db.object_index == 1)[5])
    hand, action = reading_of_row(db, row), int(db.action_index[row])
    combined = recognizer.likelihood(contacts_of(db, row), np.random.default_rng(4), hand,
                                     action, np.random.default_rng(5))
    # Each family on its own, from the same noise streams, and their product renormalised.
    from haptic_drake.recognition.features import hand_keys, sample_noisy_contacts, sample_noisy_hand

    c = recognizer.config
    p, n = sample_noisy_contacts(db.position[row], db.normal[row], c.noise,
                                 np.random.default_rng(4))
    keys, usable = grasp_keys(p, n, np.broadcast_to(db.valid[row], p.shape[:-1]), c.features, "PN")
    parts = [grasp_likelihood(recognizer.family_table("PN"), with_action(keys[usable], action),
                              c.likelihood, c.noise.samples)]
    h, j, pc = sample_noisy_hand(hand.palm_height, hand.finger_joints, hand.palm_contact,
                                 c.noise, np.random.default_rng(5))
    for family in ("height", "joints"):
        keys, usable = hand_keys(family, h, j, pc, c.features)
        parts.append(grasp_likelihood(recognizer.family_table(family),
                                      with_action(keys[usable], action), c.likelihood,
                                      c.noise.samples))
    product = np.prod(parts, axis=0)
    np.testing.assert_allclose(combined, product / product.sum(), rtol=1e-9)


def test_each_family_has_its_own_key_table():
    db = action_twins_database()
    recognizer = Recognizer.train(db, config("PN+height+palm"))
    sizes = {f: recognizer.family_table(f).keys.size for f in recognizer.families}
    assert sum(sizes.values()) == recognizer.table.keys.size
    assert all(size > 0 for size in sizes.values())


def test_a_hand_method_on_an_old_database_names_the_database_and_the_field():
    db = two_object_ring()  # no hand-state fields: an older file
    with pytest.raises(MissingHandStateError, match="palm_height.*PN\\+height"):
        Recognizer.train(db, config("PN+height"))
    with pytest.raises(MissingHandStateError, match="finger_joints"):
        Recognizer.train(db, config("joints"))
    Recognizer.train(db, config("PN"))  # contact families need nothing new


def test_a_two_finger_grasp_is_evidence_with_its_one_pair():
    db = two_object_ring()
    db.valid[:, 2] = db.object_index == 1  # 'round' never has F3 on it: one pair a grasp
    db.position[~db.valid] = np.nan
    db.normal[~db.valid] = np.nan
    table = build_table(db, FeatureConfig(), NoiseConfig(), seed=0)
    assert table.totals[0] == 36 * 50  # one pair key per noisy sample of every grasp
    recognizer = Recognizer(table, config("PN"))
    lik = recognizer.likelihood(contacts_of(db, 0), np.random.default_rng(0))
    assert lik is not None and lik[0] > 0.5


@pytest.mark.parametrize("method", ["PN", "height", "PN+height"])
def test_fewer_than_two_fingers_leave_the_belief_unchanged_and_are_counted(method):
    db = action_twins_database()
    classifier = PPFClassifier(Recognizer.train(db, config(method)), 0.99, 1.0, 0.5)
    context = classifier.CreateDefaultContext()
    one = contacts_of(db, 30)
    one = FingerContacts(np.where([[1], [0], [0]], one.position, np.nan),
                         np.where([[1], [0], [0]], one.normal, np.nan),
                         np.array([1.0, 0, 0]), np.array([True, False, False]))
    classifier.GetInputPort("contacts").FixValue(context, one)
    classifier.GetInputPort("hand_reading").FixValue(context, reading_of_row(db, 30))
    for count in (1, 2):
        classifier.GetInputPort("grasp_count").FixValue(context, [count])
        classifier.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())
    np.testing.assert_array_equal(classifier.belief(context), [0.5, 0.5])
    assert classifier.grasps_used(context) == 2
    assert classifier.GetOutputPort("grasps_ignored").Eval(context)[0] == 2


def update_once(classifier, context, contacts, hand=None, action=None):
    classifier.GetInputPort("contacts").FixValue(context, contacts)
    if hand is not None:
        classifier.GetInputPort("hand_reading").FixValue(context, hand)
    if action is not None:
        classifier.GetInputPort("grasp_action").FixValue(context, [action])
    classifier.GetInputPort("grasp_count").FixValue(context, [1])
    state = context.get_mutable_discrete_state()
    classifier.CalcForcedDiscreteVariableUpdate(context, state)
    return classifier.belief(context)


def test_the_classifier_reads_the_hand_reading_and_the_action():
    db = action_twins_database()
    row = int(np.flatnonzero((db.object_index == 1) & (db.action_index == 1))[0])
    classifier = PPFClassifier(Recognizer.train(db, config("PN+height")), 0.99, 1.0, 0.5)
    belief = update_once(classifier, classifier.CreateDefaultContext(), contacts_of(db, row),
                         reading_of_row(db, row), 1)
    assert belief[1] > 0.95
    # The same contacts keyed as action 0 are the twins' shared grasp: PN alone says nothing.
    pn = PPFClassifier(Recognizer.train(db, config("PN")), 0.99, 1.0, 0.5)
    as_zero = update_once(pn, pn.CreateDefaultContext(), contacts_of(db, 0), action=0)
    as_one = update_once(pn, pn.CreateDefaultContext(), contacts_of(db, row), action=1)
    assert as_zero == pytest.approx([0.5, 0.5], abs=0.05) and as_one[1] > 0.7


def test_a_hand_method_without_its_hand_reading_port_says_so():
    db = action_twins_database()
    classifier = PPFClassifier(Recognizer.train(db, config("PN+height")), 0.99, 1.0, 0.5)
    with pytest.raises(HapticDrakeError, match="hand_reading"):
        update_once(classifier, classifier.CreateDefaultContext(), contacts_of(db, 0))


def test_hand_noise_is_seeded_and_apart_from_the_contact_noise():
    db = action_twins_database()
    base = Recognizer.train(db, config("PN"))
    both = Recognizer.train(db, config("PN+height"))
    pn_keys = set(base.table.keys.tolist())
    assert pn_keys == set(both.family_table("PN").keys.tolist())
    np.testing.assert_array_equal(both.family_table("PN").counts, base.table.counts)
    again = Recognizer.train(db, config("PN+height"))
    np.testing.assert_array_equal(again.table.counts, both.table.counts)
    noisier = replace(config("height"), noise=NoiseConfig(height_mm=6.0))
    assert Recognizer.train(db, noisier).table.keys.size > Recognizer.train(
        db, config("height")).table.keys.size
