"""PPFClassifier alone: ports, one forced update per finished grasp, the Bayes update."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantValueSource

from haptic_drake.contact_types import FingerContacts
from haptic_drake.errors import ConfigError, UsageError
from haptic_drake.recognition import PPFClassifier, Recognizer
from haptic_drake.recognition.classifier import GraspCountError
from haptic_drake.recognition.config import (
    LikelihoodConfig,
    NoiseConfig,
    RecognitionConfig,
)
from haptic_drake.recognition.recognizer import ContactsError


@pytest.fixture
def dut(two_objects):
    config = RecognitionConfig(noise=NoiseConfig(position_mm=1.0, normal_deg=3.0),
                               likelihood=LikelihoodConfig(name="naive_bayes", evidence_per_grasp=1.0))
    recognizer = Recognizer.train(two_objects, config, seed=0)
    classifier = PPFClassifier(recognizer, threshold=0.9)
    return classifier, recognizer, two_objects


def contacts_of(db, row) -> FingerContacts:
    return FingerContacts(db.position[row], db.normal[row], db.force[row], db.valid[row])


def test_ports_and_initial_state(dut):
    classifier, _, _ = dut
    inputs = [classifier.get_input_port(i).get_name() for i in range(classifier.num_input_ports())]
    outputs = [classifier.get_output_port(i).get_name()
               for i in range(classifier.num_output_ports())]
    assert inputs == ["contacts", "grasp_count", "hand_reading", "grasp_action"]
    assert outputs == ["belief", "decision", "confidence", "grasps_used", "grasps_ignored",
                       "unknown_belief"]
    context = classifier.CreateDefaultContext()
    np.testing.assert_array_equal(classifier.GetOutputPort("belief").Eval(context), [0.5, 0.5])
    assert classifier.GetOutputPort("decision").Eval(context)[0] == -1


def naive_bayes_posterior(recognizer, contacts, rng) -> np.ndarray:
    """The belief after one grasp from a flat prior, written out from the table's counts
    (section IV-C's noisy samples and keys, then P(key | o) = (count + s) / (total +
    s (K + 1)), tempered by evidence_per_grasp / N, and Eq. 3), not by the recognizer."""
    from haptic_drake.recognition.features import grasp_keys, sample_noisy_contacts

    config, table = recognizer.config, recognizer.table
    p, n = sample_noisy_contacts(contacts.position, contacts.normal, config.noise, rng)
    keys, usable = grasp_keys(p, n, np.broadcast_to(contacts.valid, p.shape[:-1]), config.features)
    keys = keys[usable]
    at = np.searchsorted(table.keys, keys)
    known = (at < table.keys.size) & (table.keys[np.minimum(at, table.keys.size - 1)] == keys)
    counts = np.where(known[:, None], table.counts[np.minimum(at, table.keys.size - 1)], 0)
    s = config.likelihood.smoothing
    log_p = np.log((counts + s) / (table.counts.sum(axis=0) + s * (table.keys.size + 1)))
    log_l = config.likelihood.evidence_per_grasp / config.noise.samples * log_p.sum(axis=0)
    posterior = 0.5 * np.exp(log_l - log_l.max())
    return posterior / posterior.sum()


def test_one_update_per_finished_grasp_matches_the_pure_pipeline(dut):
    classifier, recognizer, db = dut
    context = classifier.CreateDefaultContext()
    classifier.set_seed(context, 11)
    row = int(np.flatnonzero(db.object_index == 1)[9])  # 'oval' at 90 deg: tells them apart
    classifier.GetInputPort("contacts").FixValue(context, AbstractValue.Make(contacts_of(db, row)))
    classifier.GetInputPort("grasp_count").FixValue(context, [0.0])
    state = classifier.AllocateDiscreteVariables()
    classifier.CalcForcedDiscreteVariableUpdate(context, state)
    np.testing.assert_array_equal(state.get_vector(0).get_value(), [0.5, 0.5])  # no grasp yet

    classifier.GetInputPort("grasp_count").FixValue(context, [1.0])
    classifier.CalcForcedDiscreteVariableUpdate(context, state)
    context.SetDiscreteState(state)
    expected = naive_bayes_posterior(recognizer, contacts_of(db, row), np.random.default_rng([11, 1]))
    np.testing.assert_allclose(classifier.belief(context), expected, rtol=1e-12, atol=1e-15)
    assert classifier.grasps_used(context) == 1
    assert expected[1] > 0.9 and classifier.GetOutputPort("decision").Eval(context)[0] == 1
    # The same count again: nothing new to consume.
    classifier.CalcForcedDiscreteVariableUpdate(context, state)
    np.testing.assert_array_equal(state.get_vector(0).get_value(), classifier.belief(context))


def test_a_grasp_without_contacts_leaves_the_belief(dut):
    classifier, _, _ = dut
    context = classifier.CreateDefaultContext()
    classifier.GetInputPort("contacts").FixValue(context, AbstractValue.Make(FingerContacts()))
    classifier.GetInputPort("grasp_count").FixValue(context, [1.0])
    state = classifier.AllocateDiscreteVariables()
    classifier.CalcForcedDiscreteVariableUpdate(context, state)
    np.testing.assert_array_equal(state.get_vector(0).get_value(), [0.5, 0.5])
    np.testing.assert_array_equal(state.get_vector(1).get_value()[0], 1.0)


def test_nan_contacts_and_bad_threshold_are_named(dut):
    classifier, recognizer, db = dut
    bad = contacts_of(db, 0)
    position = bad.position.copy()
    position[2, 1] = np.nan
    bad = FingerContacts(position, bad.normal, bad.force, bad.valid)
    context = classifier.CreateDefaultContext()
    classifier.GetInputPort("contacts").FixValue(context, AbstractValue.Make(bad))
    classifier.GetInputPort("grasp_count").FixValue(context, [1.0])
    with pytest.raises(ContactsError, match="F3 marked valid but position or normal is not finite"):
        classifier.CalcForcedDiscreteVariableUpdate(context, classifier.AllocateDiscreteVariables())
    with pytest.raises(ConfigError, match=r"threshold must be in \(0, 1\)"):
        PPFClassifier(recognizer, threshold=1.0)


class GraspCounter(LeafSystem):
    """A user's grasp source: one more finished grasp every ``period`` s (the count only;
    the contacts come from a constant source)."""

    def __init__(self, period: float):
        super().__init__()
        count = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("grasp_count", count)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period, period, lambda context, state: state.set_value(
                count, context.get_discrete_state(count).get_value() + 1.0))


def user_diagram(dut, grasp_period: float, poll_period: float, poll_offset: float):
    classifier_in, recognizer, db = dut
    builder = DiagramBuilder()
    counter = builder.AddSystem(GraspCounter(grasp_period))
    contacts = builder.AddSystem(ConstantValueSource(AbstractValue.Make(contacts_of(db, 9))))
    classifier = builder.AddSystem(PPFClassifier(recognizer, threshold=classifier_in.threshold,
                                                 poll_period=poll_period, poll_offset=poll_offset))
    builder.Connect(counter.get_output_port(), classifier.GetInputPort("grasp_count"))
    builder.Connect(contacts.get_output_port(), classifier.GetInputPort("contacts"))
    simulator = Simulator(builder.Build())
    return simulator, classifier


def test_a_user_diagram_polling_slower_than_its_grasps_is_refused_not_thinned(dut):
    # Grasps every 0.25 s, polled every 0.5 s: the poll at 0.3 s takes grasp 1; the one at
    # 0.8 s would see grasps 2 and 3 but only grasp 3's contacts. The classifier names the
    # counts instead of silently counting a grasp it never saw.
    simulator, classifier = user_diagram(dut, grasp_period=0.25, poll_period=0.5, poll_offset=0.3)
    simulator.AdvanceTo(0.5)
    assert classifier.grasps_used(classifier.GetMyContextFromRoot(simulator.get_context())) == 1
    with pytest.raises(GraspCountError, match=r"grasp_count went from 1 to 3 between two polls"):
        simulator.AdvanceTo(0.9)


def test_a_user_diagram_polling_once_per_grasp_consumes_every_grasp(dut):
    simulator, classifier = user_diagram(dut, grasp_period=0.25, poll_period=0.25, poll_offset=0.3)
    simulator.AdvanceTo(1.1)  # grasps at 0.25 .. 1.0, polls at 0.3 .. 1.05
    context = classifier.GetMyContextFromRoot(simulator.get_context())
    assert classifier.grasps_used(context) == 4


def test_the_seed_stays_an_exact_int_and_seeds_past_2_53_differ(dut):
    classifier, _, db = dut
    beliefs = []
    for seed in (2**53, 2**53 + 1):
        context = classifier.CreateDefaultContext()
        classifier.set_seed(context, seed)
        classifier.GetInputPort("contacts").FixValue(context, AbstractValue.Make(contacts_of(db, 9)))
        classifier.GetInputPort("grasp_count").FixValue(context, [1.0])
        state = classifier.AllocateDiscreteVariables()
        classifier.CalcForcedDiscreteVariableUpdate(context, state)
        beliefs.append(state.get_vector(0).get_value().copy())
    assert not np.array_equal(beliefs[0], beliefs[1])  # two seeds, two noise draws
    assert classifier.seed(context) == 2**53 + 1 and type(classifier.seed(context)) is int
    with pytest.raises(UsageError, match="seed must be >= 0, got -1"):
        classifier.set_seed(classifier.CreateDefaultContext(), -1)


@pytest.mark.parametrize("count,message", [
    (0.0, "went down from 1 to 0"), (1.5, "must be a whole number, got 1.5"),
    (float("nan"), "must be a whole number, got nan"), (3.0, "went from 1 to 3"),
])
def test_a_grasp_count_that_is_not_the_next_one_is_named(dut, count, message):
    classifier, _, db = dut
    context = classifier.CreateDefaultContext()
    classifier.GetInputPort("contacts").FixValue(context, AbstractValue.Make(contacts_of(db, 9)))
    classifier.GetInputPort("grasp_count").FixValue(context, [1.0])
    state = classifier.AllocateDiscreteVariables()
    classifier.CalcForcedDiscreteVariableUpdate(context, state)
    context.SetDiscreteState(state)
    assert classifier.grasps_used(context) == 1
    classifier.GetInputPort("grasp_count").FixValue(context, [count])
    with pytest.raises(GraspCountError, match=message):
        classifier.CalcForcedDiscreteVariableUpdate(context, state)
