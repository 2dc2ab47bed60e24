"""The database grasp's schedule around the enclosure: the guarded approach (the probe)
before it, the weigh and the squeeze after the read (:mod:`haptic_drake.procedures_config`).
Pure functions of time and of what the sequencer latched, and the readings the runner
turns the sensors' values into (:func:`weight_reading`, :func:`compliance_reading`).

One database grasp, from its reset (t = 0): the probe (``times.probe`` s: the descent,
the back-off to the grasp's start, a wait), the grasp cycle up to its read
(:func:`~haptic_drake.sim.grasp.cycle_setpoints`), the weigh's lift and settle, the
squeeze; then (a full cycle) the release and retreat, shifted by the procedures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from haptic_drake.config import GraspCycleConfig
from haptic_drake.procedures_config import ProbeConfig, SqueezeConfig, WeighConfig


def on_grid(t: float, step: float) -> float:
    """``t`` rounded up to the plant's step grid (s), so each phase starts on a step."""
    return math.ceil(t / step - 1e-9) * step


@dataclass(frozen=True)
class GraspTimes:
    """When each part of a database grasp starts (s after its reset)."""

    probe: float
    """The probe's length: the grasp cycle starts here (0: no probe)."""
    read: float
    """The contacts' read (the cycle's ``read_time`` after ``probe``)."""
    weigh: float
    """The weigh's reading (``read`` when there is no weigh)."""
    squeeze_end: float
    """The squeeze's reading (``weigh`` when there is no squeeze)."""
    end: float
    """The end of the full cycle (after the squeeze: the lowering, release and retreat)."""
    lowered: float
    """The full cycle's lowering ends: the weighed object is back down where it was read
    before the hand lets go (``squeeze_end`` without a weigh)."""

    @property
    def extra(self) -> float:
        """How long the weigh, the squeeze and the lowering hold the cycle closed after
        its read (s)."""
        return self.lowered - self.read


def grasp_times(cycle: GraspCycleConfig, probe: ProbeConfig | None, weigh: WeighConfig | None,
                squeeze: SqueezeConfig | None, step: float) -> GraspTimes:
    p = on_grid(probe.duration, step) if probe is not None else 0.0
    read = p + cycle.read_time
    w = read + (on_grid(weigh.duration, step) if weigh is not None else 0.0)
    s = w + (on_grid(squeeze.duration, step) if squeeze is not None else 0.0)
    # Lowered back before letting go: dropped from the weigh's lift, a light object tips
    # onto two fingers that carry it off (the foam brick at 45 deg).
    down = s + (on_grid(weigh.lift_time, step) if weigh is not None else 0.0)
    return GraspTimes(p, read, w, s, down + cycle.release_time + cycle.retreat_time, down)


def ramped(t: float, speed: float, ramp: float) -> tuple[float, float]:
    """(distance, rate) ``t`` s into a move that speeds up smoothly over ``ramp`` s to a
    steady ``speed`` (m/s)."""
    if t <= 0.0:
        return 0.0, 0.0
    if t < ramp:
        x = t / ramp
        return speed * ramp * (x ** 3 - 0.5 * x ** 4), speed * x * x * (3.0 - 2.0 * x)
    return speed * (t - 0.5 * ramp), speed


def smooth(a: float, b: float, s: float, duration: float) -> tuple[float, float]:
    """(position, rate) ``s`` s into a smoothstep from ``a`` to ``b`` lasting ``duration``."""
    x = min(max(s / duration, 0.0), 1.0)
    return a + (b - a) * x * x * (3.0 - 2.0 * x), (b - a) * 6.0 * x * (1.0 - x) / duration


def probe_wrist(t: float, probe: ProbeConfig, start_q: float, stop: float | None,
                grasp_q: float, bottom_q: float | None = None) -> tuple[float, float]:
    """(wrist approach position, rate) ``t`` s into the probe: down from ``start_q`` (m
    along the downward approach axis) by :func:`ramped` until ``stop`` (s: the touch or
    the bottom, None: not yet), then back to ``grasp_q`` (the grasp cycle's start) in
    ``probe.backoff_time``. The descent goes no lower than ``bottom_q`` (default: where
    it is after ``probe.descent_time``)."""
    if bottom_q is None:
        bottom_q = start_q + ramped(probe.descent_time, probe.speed, probe.ramp_time)[0]
    if stop is None:
        d, rate = ramped(t, probe.speed, probe.ramp_time)
        return (start_q + d, rate) if start_q + d < bottom_q else (bottom_q, 0.0)
    at = min(start_q + ramped(stop, probe.speed, probe.ramp_time)[0], bottom_q)
    return smooth(at, grasp_q, t - stop, probe.backoff_time)


def probe_touched(wrench: np.ndarray, tare: np.ndarray, probe: ProbeConfig) -> bool:
    """The guarded approach's touch: the tared force along the approach (the palm frame's
    z, the palm's normal) past ``probe.touch_force``. Only the axial force: the hand's own
    moves (the wrist turning, the F1/F2 spread stopping) load the sensor sideways."""
    return abs(float(wrench[5]) - float(tare[5])) > probe.touch_force


def at_bottom(t: float, probe: ProbeConfig, start_q: float, bottom_q: float) -> bool:
    """Whether the descent started at ``start_q`` has reached ``bottom_q`` ``t`` s in."""
    return start_q + ramped(t, probe.speed, probe.ramp_time)[0] >= bottom_q - 1e-12


def probe_window(probe: ProbeConfig, grid: float) -> float:
    """The loop's descent phase with the probe: the longest descent (from the start
    height to the bottom) and the back-off, on the loop's ``grid`` (s)."""
    return on_grid(probe.duration, grid)


def lifted(s: float, weigh: WeighConfig | None) -> tuple[float, float]:
    """(how far up the weigh has lifted the wrist, rate) ``s`` s after the read (m)."""
    if weigh is None:
        return 0.0, 0.0
    return smooth(0.0, weigh.lift, s, weigh.lift_time)


def lowered(s: float, weigh: WeighConfig | None) -> tuple[float, float]:
    """(how far up the wrist still is, rate) ``s`` s into the full cycle's lowering after
    the squeeze: from the weigh's lift back down (m)."""
    if weigh is None:
        return 0.0, 0.0
    return smooth(weigh.lift, 0.0, s, weigh.lift_time)


def squeeze_step(s: float, squeeze: SqueezeConfig | None) -> float:
    """How far (rad) the distal targets have eased ``s`` s into the squeeze."""
    if squeeze is None or s <= 0.0:
        return 0.0
    return smooth(0.0, squeeze.distal_step, s, squeeze.ramp_time)[0]


def weight_reading(force_up: float, moment: float, valid_read: np.ndarray,
                   valid_weigh: np.ndarray, position_read: np.ndarray,
                   position_weigh: np.ndarray, weigh: WeighConfig) -> tuple[float, float]:
    """(weight N, centre-of-mass offset m) from the tared wrist reading at the weigh
    (``force_up``: the load's downward pull, N; ``moment``: its horizontal moment about
    the wrist axis, N m) and the contacts (palm frame) at the read and at the weigh;
    (NaN, NaN) where the hand did not hold the object off the support
    (:class:`~haptic_drake.procedures_config.WeighConfig`)."""
    valid_weigh = np.asarray(valid_weigh, dtype=bool)
    both = valid_weigh & np.asarray(valid_read, dtype=bool)
    slid = np.linalg.norm(np.asarray(position_weigh)[both] - np.asarray(position_read)[both],
                          axis=-1)
    if (np.count_nonzero(valid_weigh) < 2 or (slid > weigh.slip).any()
            or not force_up >= weigh.min_weight):
        return math.nan, math.nan
    return float(force_up), float(moment) / float(force_up)


def compliance_reading(distal_before: np.ndarray, distal_after: np.ndarray,
                       target_before: np.ndarray, step: float, kp: np.ndarray,
                       held: np.ndarray) -> np.ndarray:
    """Per finger, the squeeze's compliance (rad / (N m)): how far the distal joint
    opened (its encoder, before minus after) per the torque its servo gave up: ``kp``
    times the change of the target's lead over the joint (the target eased by ``step``
    from ``target_before``). NaN where the finger did not hold (``held``: broken away
    and in contact before and after) or gave up no torque."""
    before = np.asarray(distal_before, dtype=float)
    after = np.asarray(distal_after, dtype=float)
    target = np.asarray(target_before, dtype=float)
    torque_drop = np.asarray(kp) * ((target - before) - (target - step - after))
    with np.errstate(divide="ignore", invalid="ignore"):
        compliance = (before - after) / torque_drop
    gave_up = torque_drop > 0.01 * np.asarray(kp) * step  # not just rounding
    return np.where(np.asarray(held, dtype=bool) & gave_up, compliance, np.nan)
