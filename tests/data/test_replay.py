"""RecordedGraspSource alone: the commanded pose answered from the database."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from haptic_drake.diagrams import replay_station
from haptic_drake.contact_types import FingerContacts, HandReading
from haptic_drake.data.replay import RecordedGraspSource
from haptic_drake.diagrams import ReplayRunner, build_replay_diagram
from haptic_drake.errors import HapticDrakeError, UsageError
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.config import RecognitionConfig
from tests.support.tiny_db import ring_database, two_object_ring


def step(source, context, yaw_rad):
    source.GetInputPort("grasp_yaw").FixValue(context, [yaw_rad])
    state = source.AllocateDiscreteVariables()
    source.CalcForcedDiscreteVariableUpdate(context, state)
    context.SetDiscreteState(state)


def test_answers_the_nearest_relative_yaw_and_counts_grasps():
    db = two_object_ring()
    db.object_yaw_deg = np.where(db.object_index == 1, 30.0, 0.0)  # 'oval' lies turned
    source = RecordedGraspSource(db)
    names = [source.get_output_port(i).get_name() for i in range(source.num_output_ports())]
    assert names == ["contacts", "grasp_count", "object_yaw", "row", "hand_reading", "action",
                     "hand_yaw"]
    context = source.CreateDefaultContext()
    with pytest.raises(HapticDrakeError, match="unknown object|no grasps"):
        source.set_object(context, "025_mug")
    # Select 'oval' by index: the tiny database has no catalogue names.
    source.set_object_index(context, 1)
    assert source.GetOutputPort("row").Eval(context)[0] == -1
    assert not source.GetOutputPort("contacts").Eval(context).valid.any()
    step(source, context, np.radians(94.0))  # relative yaw 94 (object at 0 so far)
    row = int(source.GetOutputPort("row").Eval(context)[0])
    relative = db.yaw_deg[row] - db.object_yaw_deg[row]
    assert db.object_index[row] == 1 and relative == pytest.approx(90.0)
    assert source.GetOutputPort("object_yaw").Eval(context)[0] == pytest.approx(np.radians(30))
    contacts = source.GetOutputPort("contacts").Eval(context)
    np.testing.assert_array_equal(contacts.position, db.position[row])
    # Now the object lies at 30 deg: a hand yaw of 30 + 200 asks for relative 200.
    step(source, context, np.radians(230.0))
    row = int(source.GetOutputPort("row").Eval(context)[0])
    assert db.yaw_deg[row] - db.object_yaw_deg[row] == pytest.approx(200.0)
    assert source.GetOutputPort("grasp_count").Eval(context)[0] == 2


# --- the replay runner with this source (and with a user's source) --------------------

SURE = 1.0 - 1e-12  # a threshold no belief passes: every run takes its whole budget


def catalogue_ring():
    """The tiny two-object ring under catalogue ids, so that the runner can name them."""
    return ring_database({"025_mug": lambda yaw: (0.03, 0.06),
                          "024_bowl": lambda yaw: (0.03, 0.08 if abs(yaw - 90.0) < 20.0 else 0.06)})


def replay_runner(db):
    recognizer = Recognizer.train(db, RecognitionConfig(), seed=0)
    return ReplayRunner(build_replay_diagram(recognizer, db, threshold=SURE))


def test_seeds_past_2_53_stay_apart():
    # 2**53 and 2**53 + 1 are one double: a seed that went through a float gave one run.
    runner = replay_runner(catalogue_ring())
    a, b = (runner.run("mug", seed=s, budget=6) for s in (2**53, 2**53 + 1))
    assert a.rows != b.rows
    for seed, result in ((2**53, a), (2**53 + 1, b)):  # the first pose is the seed's own draw
        k = np.random.default_rng([seed, 0, 3]).integers(360)
        assert result.poses_deg[0] == pytest.approx(10.0 * round(k / 10.0) % 360.0)
    with pytest.raises(UsageError, match="seed must be >= 0, got -1"):
        runner.run("mug", seed=-1, budget=1)


class ScriptedSource(LeafSystem):
    """A user's grasp source: RecordedGraspSource's ports and constructor, its own state
    (a count only); grasp k answers with row SCRIPT[k - 1], whatever was commanded."""

    SCRIPT = (40, 45, 38, 61)

    def __init__(self, db, period, offset, object_name=None, still=False):
        super().__init__()
        self.database = db
        self.DeclareVectorInputPort("grasp_yaw", 1)
        self.DeclareVectorInputPort("grasp_action", 1)
        count = self.DeclareDiscreteState(1)

        def row(context):
            n = int(context.get_discrete_state(count).get_value()[0])
            return self.SCRIPT[n - 1] if n else -1

        def contacts(context, output):
            r = row(context)
            output.set_value(FingerContacts() if r < 0 else FingerContacts(
                db.position[r], db.normal[r], db.force[r], db.valid[r]))

        self.DeclareAbstractOutputPort("contacts", lambda: AbstractValue.Make(FingerContacts()),
                                       contacts)
        self.DeclareStateOutputPort("grasp_count", count)
        self.DeclareVectorOutputPort("object_yaw", 1, lambda c, out: out.SetAtIndex(0, 0.0))
        self.DeclareVectorOutputPort("row", 1, lambda c, out: out.SetAtIndex(0, row(c)))
        self.DeclareAbstractOutputPort("hand_reading", lambda: AbstractValue.Make(HandReading()),
                                       lambda c, out: out.set_value(HandReading()))
        for name in ("action", "hand_yaw"):
            self.DeclareVectorOutputPort(name, 1, lambda c, out: out.SetAtIndex(0, 0.0))
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, lambda c, s: s.set_value(
            count, c.get_discrete_state(count).get_value() + 1.0))

    def set_object(self, context, name):
        pass

    def actions_of(self, k):
        return (0,)


def test_the_runner_logs_the_rows_of_the_sources_row_port(monkeypatch):
    # Any source with the ports' contract will do: the runner reads the `row` port, not
    # where RecordedGraspSource happens to keep its row.
    monkeypatch.setattr(replay_station, "RecordedGraspSource", ScriptedSource)
    db = catalogue_ring()
    result = replay_runner(db).run("mug", seed=0, budget=4)
    assert result.rows == list(ScriptedSource.SCRIPT)
    assert result.poses_deg == pytest.approx(db.yaw_deg[list(ScriptedSource.SCRIPT)])


def test_a_still_object_keeps_its_yaw_and_the_hand_goes_to_the_recorded_grasp():
    db = two_object_ring()
    db.object_yaw_deg = np.where(db.object_index == 1, 30.0, 0.0)
    source = RecordedGraspSource(db, still=True)
    context = source.CreateDefaultContext()
    source.set_object_index(context, 1)
    source.set_object_yaw(context, np.radians(100.0))
    step(source, context, np.radians(100.0 + 94.0))  # relative 94: the 90-degree row
    row = int(source.GetOutputPort("row").Eval(context)[0])
    assert db.yaw_deg[row] - db.object_yaw_deg[row] == pytest.approx(90.0)
    assert np.degrees(source.GetOutputPort("object_yaw").Eval(context)[0]) == pytest.approx(100.0)
    assert np.degrees(source.GetOutputPort("hand_yaw").Eval(context)[0]) == pytest.approx(-170.0)
