"""The gentle release of ``keep``'s place phase: the fingers open slowly from the measured
motor angles, each until its proximal joint has opened by ``place_open_clear``, while the
wrist rises ``place_open_rise``; the follow leads a rolling object by its measured
velocity. Without a motor reading the place opens at once, as before."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from haptic_drake.config import GraspConfig, per_object_approaches
from haptic_drake.errors import ConfigError
from haptic_drake.sim.cycle import (
    LoopCycleConfig, LoopTiming, follow_velocity, gentle_open, loop_for, place_setpoints,
    planar_setpoint, slow_open_times,
)
from haptic_drake.sim.placement import grasp_config_for

CYCLE = GraspConfig().cycle
APPROACH = per_object_approaches()["061_foam_brick"]
PLACE = LoopCycleConfig(place=True, follow=True)
TIMING = LoopTiming(PLACE, CYCLE)


def test_each_finger_opens_slowly_until_its_proximal_has_opened_by_the_clearance():
    motor, proximal = np.array([1.65, 2.443, 1.6]), np.array([1.25, 2.443, np.nan])
    times = slow_open_times(motor, proximal, 0.1, 1.0, 0.5)
    np.testing.assert_allclose(times, [0.5, 0.1, 0.5])  # capped; a free finger; unknown
    np.testing.assert_allclose(slow_open_times(motor, proximal, 0.05, 2.0, 0.5), [0.225, 0.025, 0.5])
    np.testing.assert_allclose(gentle_open(0.0, motor, 1.0, times), motor)
    np.testing.assert_allclose(gentle_open(0.2, motor, 1.0, times), [1.45, 0.0, 1.4])
    np.testing.assert_array_equal(gentle_open(0.5, motor, 1.0, times), np.zeros(3))
    assert np.all(gentle_open(0.49, np.full(3, 0.3), 1.0, times) >= 0.0)  # never below open


def test_the_place_opens_gently_rising_then_retracts_from_the_raised_wrist():
    depth, standoff, rise = 0.012, APPROACH.standoff, PLACE.place_open_rise
    open_from = np.array([1.65, 1.6, 1.62, 0.45, 0.1, 0.5])
    lower = PLACE.place_lower_time
    grip, wrist = place_setpoints(lower, TIMING, APPROACH, 1.2, depth, 0.0, None, open_from)
    np.testing.assert_allclose(grip[:3], open_from[:3])
    assert wrist[1] == pytest.approx(standoff + depth)
    grip, wrist = place_setpoints(lower + PLACE.place_rise_time, TIMING, APPROACH, 1.2, depth,
                                  0.0, None, open_from)
    assert wrist[1] == pytest.approx(standoff + depth - rise) and wrist[3] == 0.0
    np.testing.assert_allclose(grip[:3], [1.65 - 0.125, 0.0, 1.62 - 0.125])
    end = lower + PLACE.place_open_time
    grip, wrist = place_setpoints(lower + 0.46, TIMING, APPROACH, 1.2, depth, 0.0, None, open_from)
    np.testing.assert_allclose(grip[:3], [0.0, 0.0, 1.62 - 0.46])  # F1 done, F3 still slow
    assert wrist[1] == pytest.approx(standoff + depth - rise)
    done = place_setpoints(end + CYCLE.retreat_time, TIMING, APPROACH, 1.2, depth, 0.0, None,
                           open_from)[1]
    assert done[1] == pytest.approx(0.0, abs=1e-12)
    # Without the motors measured: open at once, standing still, as before.
    grip, wrist = place_setpoints(lower + 0.1, TIMING, APPROACH, 1.2, depth)
    assert np.all(grip[:3] == 0.0) and wrist[1] == pytest.approx(standoff + depth)


def test_the_follow_leads_a_steadily_rolling_object_by_its_measured_velocity():
    w = 0.125
    v = follow_velocity(np.zeros(2), np.array([0.001, -0.001]), np.array([0.0024, -0.0024]),
                        w, 0.5, 0.05)
    np.testing.assert_allclose(v, [0.0192, -0.0192])
    fast = follow_velocity(np.zeros(2), np.array([0.01, 0.0]), np.array([0.02, 0.0]), w, 0.5, 0.05)
    np.testing.assert_allclose(fast, [0.1, 0.0])  # 0.16 m/s capped: 0.05 m over 0.5 s
    rocking = follow_velocity(np.zeros(2), np.array([0.002, 0.0]), np.array([0.001, 0.0]), w, 0.5, 0.05)
    np.testing.assert_array_equal(rocking, np.zeros(2))  # swung back: not led
    jolted = follow_velocity(np.zeros(2), np.array([0.0001, 0.0]), np.array([0.003, 0.0]), w, 0.5, 0.05)
    np.testing.assert_array_equal(jolted, np.zeros(2))  # not steady: not led
    at_rest = follow_velocity(np.ones(2), np.ones(2), np.ones(2), w, 0.5, 0.05)
    np.testing.assert_array_equal(at_rest, np.zeros(2))
    centre = np.array([0.0, 0.0, 0.02, -0.01, 0.0, 0.0, 0.02, 0.0])
    lead = PLACE.follow_lead
    at = planar_setpoint(0.5 * lead, TIMING, centre)
    assert at[0] == pytest.approx(0.02 + 0.02 * 0.5 * lead) and at[2] == pytest.approx(0.02)
    held = planar_setpoint(lead + 0.01, TIMING, centre)
    np.testing.assert_allclose(held, [0.02 + 0.02 * lead, -0.01, 0.0, 0.0], atol=1e-12)


def test_the_release_settings_are_checked_with_the_place_only():
    for bad in (dict(place_slow_time=0.3), dict(place_rise_time=1.0), dict(place_open_speed=0.0),
                dict(place_open_rise=-0.001), dict(place_open_clear=-0.1), dict(follow_lead=0.01),
                dict(follow_lead_window=1.0 / 512), dict(follow_lead_window=1.0),
                dict(follow_lead_step=-1.0)):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            LoopCycleConfig(place=True, follow=True, **bad).validate()
        LoopCycleConfig(place=False, **bad).validate()  # unused: not checked


def test_a_golf_ball_let_go_of_under_keep_stays_near_the_axis_at_rest():
    """The first keep grasp of the golf ball: opened at once it squirts out (300-440
    mm/s) and rolls 120 mm away; the gentle release leaves it near the axis, rolling
    slowly at most."""
    from haptic_drake.sim.station import GraspStation

    station = GraspStation("golf_ball", config=grasp_config_for(GraspConfig(), "keep"),
                           loop=loop_for(LoopCycleConfig(), "keep"))
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("wrist.yaw_command").FixValue(context, [0.3])
    plant, body = station.scene.plant, station.scene.object_body
    simulator.AdvanceTo(station.schedule.period)
    pc = plant.GetMyContextFromRoot(context)
    X = plant.GetFreeBodyPose(pc, body).translation()
    v = plant.EvalBodySpatialVelocityInWorld(pc, body).translational()
    assert station.GetOutputPort("contacts").Eval(context).num_valid == 3
    assert math.hypot(X[0], X[1]) < 0.015
    assert np.linalg.norm(v) < 0.05
