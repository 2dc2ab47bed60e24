"""Where the phases of one loop cycle start (:class:`LoopTiming`) and what the hand
is told at each moment of it (:func:`loop_setpoints`, :func:`place_setpoints`,
:func:`planar_setpoint`, and their helpers): pure functions of time and the latched
state, which the :class:`~haptic_drake.sim.cycle.GraspCycler` evaluates. The loop cycle's
phases are described in :mod:`haptic_drake.sim.cycle`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from haptic_drake.catalog import ObjectInfo
from haptic_drake.config import FINGER_REACH, ApproachConfig, GraspCycleConfig
from haptic_drake.sim.grasp import close_together, cycle_setpoints, grip_setpoint, smoothstep
from haptic_drake.procedures_config import ProbeConfig, SqueezeConfig, WeighConfig
from haptic_drake.sim.loop_config import PLACE_RAMP, LoopCycleConfig
from haptic_drake.sim.procedures import lifted as weigh_lifted, on_grid, probe_window, probe_wrist


def lowering(s: float, bound: float, duration: float) -> tuple[float, float]:
    """(depth, rate) of the force-aware lowering ``s`` s in: a smooth speed-up over
    PLACE_RAMP, then a steady speed that reaches ``bound`` (m) at ``duration``."""
    speed = bound / (duration - 0.5 * PLACE_RAMP)
    if s < PLACE_RAMP:
        x = max(s, 0.0) / PLACE_RAMP
        return speed * PLACE_RAMP * (x ** 3 - 0.5 * x ** 4), speed * x * x * (3.0 - 2.0 * x)
    if s < duration:
        return speed * (s - 0.5 * PLACE_RAMP), speed
    return bound, 0.0


def support_took_load(load: float, held: float, release: float) -> bool:
    """The place's decision: the support has taken the object when the load the wrist
    carries (N, upward) has fallen below ``release`` times what it carried at the read."""
    return load < release * held


def turn_lift(approach: ApproachConfig, info: ObjectInfo, clearance: float) -> float:
    """How far beyond the grasp cycle's start the wrist backs off to turn (m): the open,
    straight fingers (FINGER_REACH in front of the palm surface) then clear the object
    (its top for a top approach, its widest half-width for a side one) by ``clearance``."""
    if approach.direction == "top":
        return top_turn_lift(approach.height, approach.standoff, info.height, clearance)
    half_diagonal = 0.5 * math.hypot(info.size[0], info.size[1])
    fingertip = approach.reach + approach.standoff - FINGER_REACH
    return max(0.0, half_diagonal + clearance - fingertip)


def top_turn_lift(palm_height: float, standoff: float, top: float, clearance: float) -> float:
    """:func:`turn_lift` of a top approach ending with the palm surface at ``palm_height``
    over an object whose (measured) top is at ``top`` (m)."""
    fingertip = palm_height + standoff - FINGER_REACH
    return max(0.0, top + clearance - fingertip)


@dataclass(frozen=True)
class LoopTiming:
    """Where the phases of one loop cycle start, in s after its latch (see
    :mod:`haptic_drake.sim.cycle`)."""

    loop: LoopCycleConfig
    cycle: GraspCycleConfig
    probe: ProbeConfig | None = None
    """The guarded descent (the top by touch): the descent phase is then its window."""
    weigh: WeighConfig | None = None
    """The weigh after the read (the place or the release then waits for it)."""
    squeeze: SqueezeConfig | None = None
    """The squeeze after the weigh."""

    @property
    def weigh_time(self) -> float:
        return on_grid(self.weigh.duration, 1.0 / 64.0) if self.weigh is not None else 0.0

    @property
    def squeeze_time(self) -> float:
        return on_grid(self.squeeze.duration, 1.0 / 64.0) if self.squeeze is not None else 0.0

    @property
    def released(self) -> float:
        """After the read, the weigh and the squeeze: the place (or the release) starts."""
        return self.read + self.weigh_time + self.squeeze_time

    @property
    def lift(self) -> float:
        """How far the weigh lifted the wrist (m)."""
        return self.weigh.lift if self.weigh is not None else 0.0

    @property
    def descend(self) -> float:
        """The descent phase (s): ``loop.descend_time``, or the probe's window."""
        if self.probe is None:
            return self.loop.descend_time
        return probe_window(self.probe, 1.0 / 64.0)

    @property
    def grasp_start(self) -> float:
        return self.loop.turn_time + self.descend

    @property
    def read(self) -> float:
        return self.grasp_start + self.cycle.read_time

    @property
    def retreat_start(self) -> float:
        """After the read: the place phase (lower, open) or the cycle's own release."""
        if not self.loop.place:
            return self.released + self.cycle.release_time
        return self.released + self.loop.place_lower_time + self.loop.place_open_time

    @property
    def rise_start(self) -> float:
        if not self.loop.place:
            return self.grasp_start + self.cycle.duration + self.released - self.read
        return self.retreat_start + self.cycle.retreat_time

    @property
    def period(self) -> float:
        """Latch to latch: the rise, the put-back, then ``2 * choose_lead`` of hold (choose)."""
        return self.rise_start + self.loop.rise_time + self.put_back + 2.0 * self.loop.choose_lead

    @property
    def first_latch(self) -> float:
        """The first latch, ``put_back + 2 * choose_lead`` into the run (loop cycle k
        latches at ``first_latch + k * period``); the object is put back from
        ``k * period`` on, for ``put_back`` s."""
        return self.put_back + 2.0 * self.loop.choose_lead

    @property
    def put_back(self) -> float:
        """The world's time to put the object back (s; 0 for ``keep``)."""
        return self.loop.put_back_time or 0.0


def slow_open_times(motor: np.ndarray, proximal: np.ndarray, clear: float, speed: float,
                    longest: float) -> np.ndarray:
    """How long each finger opens slowly (s): until its motor, from ``motor`` at
    ``speed`` (rad/s), is ``clear`` (rad) below its proximal joint's angle ``proximal``
    (both measured at the open's start), at most ``longest``; ``longest`` where the
    proximal angle is unknown (NaN)."""
    times = (np.asarray(motor, dtype=float) - np.asarray(proximal, dtype=float) + clear) / speed
    return np.clip(np.where(np.isnan(times), longest, times), 0.0, longest)


def gentle_open(s: float, motor: np.ndarray, speed: float, slow_times: np.ndarray) -> np.ndarray:
    """The fingers' motor targets (3) ``s`` s into the gentle release that opens from
    the motor angles ``motor`` measured at its start: down at ``speed`` (rad/s, never
    below 0) for each finger's ``slow_times`` (:func:`slow_open_times`), then 0 (the
    driver opens it at its full speed)."""
    return np.where(s < slow_times, np.maximum(motor - speed * max(s, 0.0), 0.0), 0.0)


def place_setpoints(
    s: float, timing: LoopTiming, approach: ApproachConfig, yaw: float, depth: float,
    offset: float = 0.0, bound: float | None = None, open_from: np.ndarray | None = None,
    lift: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The place phase, ``s`` s after the read: still closed, the hand goes ``depth``
    (m) further along the approach (down, for a top approach) so the object it lifted
    rests on the support again; then it opens, standing still; then it retracts from
    there to the cycle's start as the grasp cycle's retreat does. ``bound``: the
    force-aware lowering (:func:`lowering` toward ``bound``, stopped at ``depth``);
    None: a smoothstep to ``depth``. ``open_from``: the motor angles (3) measured at the
    open's start and each finger's slow time (3), for the gentle release
    (:func:`gentle_open`, the wrist rising
    ``place_open_rise`` meanwhile); None: open at once, standing still. ``lift``: how far
    the weigh lifted the wrist before (m): the lowering starts from there."""
    loop, cycle = timing.loop, timing.cycle
    standoff = approach.standoff - lift
    if s < loop.place_lower_time:
        closed = grip_setpoint(cycle.close_start, cycle, approach)
        if bound is not None:
            d, rate = lowering(s, bound, loop.place_lower_time)
            d, rate = (d, rate) if d < depth else (depth, 0.0)
            return closed, np.array([yaw, offset + standoff + d, 0.0, rate])
        k, dk = smoothstep(s / loop.place_lower_time)
        return closed, np.array([yaw, offset + standoff + depth * k, 0.0,
                                 depth * dk / loop.place_lower_time])
    open_grip = grip_setpoint(cycle.duration, cycle, approach)
    s -= loop.place_lower_time
    reach = standoff + depth
    if open_from is not None:
        reach -= loop.place_open_rise
    if s < loop.place_open_time:
        if open_from is None:
            return open_grip, np.array([yaw, offset + reach, 0.0, 0.0])
        grip = open_grip.copy()
        grip[:3] = gentle_open(s, open_from[:3], loop.place_open_speed, open_from[3:6])
        k, dk = smoothstep(min(s / loop.place_rise_time, 1.0))
        rise = loop.place_open_rise
        return grip, np.array([yaw, offset + reach + rise * (1.0 - k), 0.0,
                               -rise * dk / loop.place_rise_time])
    k, dk = smoothstep((s - loop.place_open_time) / cycle.retreat_time)
    return open_grip, np.array([yaw, offset + reach * (1.0 - k), 0.0,
                                -reach * dk / cycle.retreat_time])


def loop_setpoints(
    u: float, timing: LoopTiming, approach: ApproachConfig, lift: float,
    yaw_from: float, yaw_to: float, place_depth: float = 0.0,
    offset: float = 0.0, slide_from: float | None = None, place_bound: float | None = None,
    open_from: np.ndarray | None = None, close_speed: tuple[float, float] | None = None,
    probe: tuple[float, float | None, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Grip command (4) and wrist desired state (yaw, approach, rates) at ``u`` s after
    the latch of a loop cycle that turns the hand from ``yaw_from`` to ``yaw_to``
    (``place_depth``: how far the place phase lowers the object, m). ``offset``: the
    cycle's wrist offset (the measured height, m along the approach); ``slide_from``:
    where the wrist was at the latch (default: lifted above this cycle's start, ``offset
    - lift``), from where it moves there while turning; ``open_from``: the gentle
    release's measured motor angles (:func:`place_setpoints`); ``close_speed``: (the
    motors' full speed, the plant step), the fingers close together
    (:func:`close_together`); ``probe``: (where the guarded descent started, when it
    stopped or None, its bottom), with ``timing.probe`` (:func:`probe_wrist`)."""
    loop, cycle = timing.loop, timing.cycle
    open_grip = grip_setpoint(cycle.duration, cycle, approach)
    lifted = offset - lift
    if timing.grasp_start <= u < timing.rise_start:
        if timing.read <= u < timing.released:  # the weigh's lift and the squeeze, closed
            up, rate = weigh_lifted(u - timing.read, timing.weigh)
            return (grip_setpoint(cycle.close_start, cycle, approach),
                    np.array([yaw_to, offset + approach.standoff - up, 0.0, -rate]))
        if loop.place and u >= timing.released:
            return place_setpoints(u - timing.released, timing, approach, yaw_to, place_depth,
                                   offset, place_bound, open_from, timing.lift)
        if u >= timing.released:  # the release and retreat, from where the weigh lifted it
            return cycle_setpoints(u - timing.grasp_start - (timing.released - timing.read),
                                   cycle, replace(approach, standoff=approach.standoff - timing.lift),
                                   yaw_to, offset)
        grip, wrist = cycle_setpoints(u - timing.grasp_start, cycle, approach, yaw_to, offset)
        if close_speed is not None:
            grip = close_together(u - timing.grasp_start, cycle, grip, *close_speed)
        return grip, wrist
    if u < loop.turn_time:  # lifted, turning (u < 0 does not happen after a latch)
        s, ds = smoothstep(u / loop.turn_time)
        yaw = yaw_from + (yaw_to - yaw_from) * s
        start = lifted if slide_from is None else slide_from
        return open_grip, np.array([yaw, start + (lifted - start) * s,
                                    (yaw_to - yaw_from) * ds / loop.turn_time,
                                    (lifted - start) * ds / loop.turn_time])
    if u < timing.grasp_start and timing.probe is not None and probe is not None:
        q, rate = probe_wrist(u - loop.turn_time, timing.probe, probe[0], probe[1], offset,
                              probe[2])  # the guarded descent, then back to the start
        return open_grip, np.array([yaw_to, q, 0.0, rate])
    if u < timing.grasp_start:  # descending to the grasp cycle's start
        s, ds = smoothstep((u - loop.turn_time) / loop.descend_time)
        return open_grip, np.array([yaw_to, offset - lift * (1.0 - s), 0.0,
                                    lift * ds / loop.descend_time])
    s, ds = smoothstep((u - timing.rise_start) / loop.rise_time)  # rising, then lifted
    return open_grip, np.array([yaw_to, offset - lift * s, 0.0, -lift * ds / loop.rise_time])


def planar_setpoint(u: float, timing: LoopTiming, centre: np.ndarray,
                    lead: float | None = None) -> np.ndarray:
    """The planar wrist's desired state [x, y, vx, vy] ``u`` s after a latch that moves
    it from ``centre[:2]`` to ``centre[2:4]`` (m): while the hand turns, lifted clear,
    and on at the object's velocity ``centre[6:8]`` (m/s) for ``loop.follow_lead``; then,
    with ``loop.place_home``, from the read it carries the held object by
    ``centre[4:6]`` over ``place_carry_time``. ``lead``: how long the lead lasts (s,
    default ``loop.follow_lead``; the cycler stops it where a finger first touched)."""
    loop = timing.loop
    lead = loop.follow_lead if lead is None else lead
    s, ds = smoothstep(u / loop.turn_time)
    step = centre[2:4] - centre[:2]
    at, rate = centre[:2] + step * s, step * (ds / loop.turn_time)
    if len(centre) > 6:  # the lead: on with the object's velocity
        at = at + centre[6:8] * min(u, lead)
        if u < lead:
            rate = rate + centre[6:8]
    if len(centre) > 4 and u > timing.released:
        k, dk = smoothstep((u - timing.released) / loop.place_carry_time)
        at, rate = at + centre[4:6] * k, rate + centre[4:6] * (dk / loop.place_carry_time)
    return np.concatenate([at, rate])


def follow_velocity(first: np.ndarray, middle: np.ndarray, now: np.ndarray, window: float,
                    lead: float, limit: float) -> np.ndarray:
    """The object's steady planar velocity (m/s) from three centre readings over
    ``window`` s (its start, middle and end), scaled down so that ``lead`` s of it moves
    at most ``limit`` m; zero unless both halves' velocities point the same way and
    differ by at most a factor of 2 (a rocking object's centre swings back)."""
    a = np.asarray(middle, dtype=float) - np.asarray(first, dtype=float)
    b = np.asarray(now, dtype=float) - np.asarray(middle, dtype=float)
    na, nb = float(np.hypot(*a)), float(np.hypot(*b))
    if na == 0.0 or nb == 0.0 or float(a @ b) <= 0.0 or max(na, nb) > 2.0 * min(na, nb):
        return np.zeros(2)
    velocity = (a + b) / window
    shift = float(np.hypot(*velocity)) * lead
    return velocity * (limit / shift) if shift > limit else velocity


def home_carry(centre: np.ndarray, limit: float) -> np.ndarray:
    """The carry that brings an object held with its centre at ``centre`` (x, y, m) home
    to x = y = 0, at most ``limit`` long (m)."""
    carry = -np.asarray(centre, dtype=float)
    length = float(np.hypot(*carry))
    return carry * (limit / length) if length > limit else carry


def wrap_to_pi(angle: float) -> float:
    """An angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi

