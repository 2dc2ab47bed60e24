"""RecordedGraspSource alone: the commanded pose answered from the database."""

from __future__ import annotations

import numpy as np
import pytest

from haptic_drake.data.replay import RecordedGraspSource
from haptic_drake.errors import HapticDrakeError
from tests.support.tiny_db import two_object_ring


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
    assert names == ["contacts", "grasp_count", "object_yaw", "row"]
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
