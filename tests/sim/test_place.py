"""The place phase of the loop cycle (``loop.place``): after the read the hand lowers the
object it lifted back to the support, opens, then retracts; nothing before the read
changes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from haptic_drake.config import per_object_approaches
from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import FingerContacts
from haptic_drake.errors import ConfigError
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig, LoopTiming, loop_setpoints
from haptic_drake.sim.grasp import cycle_setpoints

CONFIG = GraspConfig()
CYCLE = CONFIG.cycle
APPROACH = per_object_approaches()["061_foam_brick"]
PLACE = LoopCycleConfig(place=True)
TIMING = LoopTiming(PLACE, CYCLE)
PLAIN = LoopTiming(LoopCycleConfig(), CYCLE)


def test_the_place_phase_lengthens_the_cycle_after_the_read_only():
    assert PLAIN.period == 1.375 and not LoopCycleConfig().place  # the default loop as it was
    assert TIMING.read == PLAIN.read
    grown = PLACE.place_lower_time + PLACE.place_open_time - CYCLE.release_time
    assert TIMING.period == pytest.approx(PLAIN.period + grown)


def test_before_the_read_the_place_loop_is_the_grasp_cycle():
    for tau in np.arange(0.0, CYCLE.read_time, 1.0 / 128):
        grip, wrist = loop_setpoints(TIMING.grasp_start + tau, TIMING, APPROACH, 0.05, 0.3, 1.2,
                                     place_depth=0.01)
        want_grip, want_wrist = cycle_setpoints(tau, CYCLE, APPROACH, 1.2)
        np.testing.assert_array_equal(grip, want_grip)
        np.testing.assert_array_equal(wrist, want_wrist)


def test_lower_closed_then_open_standing_still_then_retract():
    depth, standoff = 0.012, APPROACH.standoff
    closed = cycle_setpoints(CYCLE.close_start, CYCLE, APPROACH, 1.2)[0]
    lowered = TIMING.read + PLACE.place_lower_time
    for u in np.arange(TIMING.read, lowered, 1.0 / 256):
        grip, wrist = loop_setpoints(u, TIMING, APPROACH, 0.05, 0.3, 1.2, depth)
        np.testing.assert_array_equal(grip, closed)  # still holding it
        assert standoff - 1e-12 <= wrist[1] <= standoff + depth + 1e-12 and wrist[0] == 1.2
    for u in np.arange(lowered, TIMING.retreat_start, 1.0 / 256):
        grip, wrist = loop_setpoints(u, TIMING, APPROACH, 0.05, 0.3, 1.2, depth)
        assert np.all(grip[:3] == 0.0)  # open ...
        assert wrist[1] == pytest.approx(standoff + depth) and wrist[3] == 0.0  # ... in place
    end = loop_setpoints(TIMING.rise_start - 1e-9, TIMING, APPROACH, 0.05, 0.3, 1.2, depth)[1]
    assert end[1] == pytest.approx(0.0, abs=1e-6)  # back at the grasp cycle's start


def test_the_cycler_latches_how_far_to_lower_from_the_height_at_the_read():
    dut = GraspCycler(CYCLE, PLACE, APPROACH, lift=0.05)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.GetInputPort("grasp_yaw").FixValue(context, [math.radians(30)])
    dut.GetInputPort("contacts").FixValue(context, FingerContacts())
    dut.GetInputPort("object_height").FixValue(context, [0.015])
    simulator.AdvanceTo(TIMING.first_latch + TIMING.read - 1e-6)
    assert dut.place_depth(context) == 0.0
    simulator.AdvanceTo(TIMING.first_latch + TIMING.read + 1e-6)
    assert dut.place_depth(context) == pytest.approx(0.015 - PLACE.place_margin)
    assert dut.grasps_read(context) == 1


def test_place_times_off_the_plant_step_are_refused():
    with pytest.raises(ConfigError, match="place_open_time"):
        LoopCycleConfig(place=True, place_open_time=0.3).validate()
    LoopCycleConfig(place=False, place_open_time=0.3).validate()  # unused: not checked
