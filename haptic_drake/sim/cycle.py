"""Grasp cycles back to back, for the closed loop: :class:`GraspCycler`.

:class:`~haptic_drake.sim.grasp.GraspSequencer` runs one cycle from a reset state; a
closed loop cannot reset the hand, so between two cycles the hand has to get from where
the last one left it (fingers still closing open, hand at the last yaw) to where the
next one starts (fingers open, hand at the next yaw). One loop cycle, timed from the
moment it latches the next yaw (``u = 0``):

1. ``turn``: hand lifted ``lift`` above its start height (its fingertips clear of the
   object), the wrist turns to the latched yaw; the fingers keep opening.
2. ``descend``: back down to the start height of the grasp cycle.
3. the grasp cycle itself, exactly the :class:`GraspSequencer`'s schedule
   (:func:`~haptic_drake.sim.grasp.cycle_setpoints`): approach, close, hold, **read**,
   release, retreat.
4. ``rise``: up by ``lift`` again, then hold until the next latch; the object may be put
   back here (``reset``/``shuffle``) and the next yaw is chosen here.

Three options a real robot has (``LoopCycleConfig``): ``place`` puts the object down before
opening, lowering it until the wrist feels the support take its weight (the approach
servo's force, :func:`support_took_load`); ``follow`` re-centres the hand over the
object at each latch, on a measured position (an ObjectCentreSensor), on a wrist that
also slides in x and y; ``place_home`` carries the held object back to where the run
found it while placing it (:func:`home_carry`). With the driver's motor angles measured
(the GraspStation connects them with ``place``), the place lets go gently: each finger
opens slowly from its measured motor angle until its proximal joint has opened a little
(:func:`slow_open_times`, :func:`gentle_open`) while the wrist rises a little, then at
full speed; and ``follow`` leads an object that still rolls by its measured velocity
(:func:`follow_velocity`).

The whole loop cycle lasts ``period``; the fingers have from the read to the next
approach (``release + retreat + rise + hold + turn + descend``) to open, which the
defaults make longer than the 0.67 s the most closed grasp (the foam brick's, 1.63 rad
at the read) needs at Barrett's 2.45 rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiscreteValues,
    LeafSystem,
    State,
)

from haptic_drake.catalog import ObjectInfo
from haptic_drake.config import FINGER_REACH, ApproachConfig, GraspCycleConfig
from haptic_drake.config_checks import check_fields
from haptic_drake.contact_types import FingerContacts, HandReading
from haptic_drake.errors import ConfigError
from haptic_drake.sim.grasp import (
    ActionPlan, close_together, cycle_setpoints, grip_setpoint, smoothstep,
)
from haptic_drake.sim.hand import GRIP_SIZE


PLACE_RAMP = 1.0 / 32.0
"""The force-aware lowering speeds up over this long (s), then goes at a steady speed."""
PLACE_WATCH_FROM = 2.0 * PLACE_RAMP
"""The load is watched from this long into the lowering (s): while the hand speeds up,
its own inertia (about 1.5 kg at up to 1.5 v / PLACE_RAMP) swamps a light object's
weight in the servo's force; at a steady speed the force is the object's weight."""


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


def _on_grid(value: float, step: float) -> bool:
    """Whether ``value`` is a whole multiple of ``step`` (to 1e-9 of a step)."""
    ratio = value / step
    return math.isclose(ratio, round(ratio), rel_tol=0, abs_tol=1e-9)


def _check_time(name: str, value: float, step: float, longest: tuple[str, float] | None = None,
                zero_ok: bool = False, grid: str = "the plant time_step") -> None:
    """One ConfigError unless ``loop.<name>`` is positive (or 0 when ``zero_ok``), a
    multiple of ``step`` (``grid`` names it) and at most ``longest`` (name, value)."""
    too_long = longest is not None and value > longest[1]
    if value < 0 or (value == 0 and not zero_ok) or not _on_grid(value, step) or too_long:
        bound = f", at most loop.{longest[0]} {longest[1]:g} s" if longest is not None else ""
        sign = "a non-negative" if zero_ok else "a positive"
        raise ConfigError(f"loop.{name} {value:g} s must be {sign} multiple of {grid} "
                          f"{step:.9g} s{bound}")


@dataclass
class LoopCycleConfig:
    """Timing of what the closed loop adds around each grasp cycle (s, m).

    Every time is a multiple of 1/64 s (so of the 1/512 s plant step), so every event of
    the loop falls on a plant step.
    """

    choose_lead: float = 1.0 / 64.0
    """How long before the latch the controller chooses the next yaw (after the object
    was put back, which happens ``choose_lead`` before that)."""
    turn_time: float = 6.0 / 64.0
    descend_time: float = 6.0 / 64.0
    rise_time: float = 6.0 / 64.0
    clearance: float = 0.01
    """How far the open fingertips stay above the object's top while the hand turns."""
    place: Optional[bool] = None
    """Put the object down before letting go, as a robot does: after the read the hand
    lowers the object it lifted back onto the support (``place_lower_time``), opens
    (``place_open_time``) and only then retracts; the loop cycle grows by
    ``place_lower_time + place_open_time - release_time``. False: the grasp cycle's own
    release and retreat, which drop the object from where the grasp lifted it (10-20
    mm). None (the default): on for a ``keep`` run (:func:`loop_for`, which
    ``identify --physics`` applies), off otherwise (the station reads None as off)."""
    place_lower_time: float = 24.0 / 64.0
    """The lowering's time bound: with the wrist's force measured (the GraspCycler's
    ``approach_force`` connected, as in the GraspStation) the hand lowers at a steady
    speed that reaches ``object_height + place_search`` at this time and stops as soon as
    the support takes the load; without it, it lowers by ``object_height - place_margin``."""
    place_open_time: float = 32.0 / 64.0
    """Long enough for the fingers to open past the object before the hand retracts
    (they go on opening while it retracts, turns and descends)."""
    place_open_speed: float = 1.0
    """The gentle release (with the driver's motor angles measured: the GraspCycler's
    ``motor`` connected, as the GraspStation does with ``place``): the fingers open
    from the motor angles measured at the open's start at this speed (rad/s, motor
    units) for ``place_slow_time``, then at the driver's full speed. At the read a
    small ball's fingers have all broken away (TorqueSwitch) and squeeze it with
    16-30 N; opening at full speed swings only the distals, whose tips slide down the
    ball and press it into the table, then the clutches re-engage unevenly and it
    squirts out at 300-440 mm/s (benchmarks/README.md, "Why the balls still leave the
    table"). Opened slowly (and with the wrist rising, ``place_open_rise``) the tips
    let go of it without a push. Without a motor reading: at once, as before."""
    place_open_clear: float = 0.1
    """The slow opening of each finger lasts until its proximal joint has opened by this
    much (rad) from where the encoders read it at the open's start: until its motor,
    opening at ``place_open_speed``, is this far below that proximal angle (a broken-away
    finger's clutch re-engages at its breakaway angle, about the proximal's; then the
    proximal pulls the tip away from the object). The golf ball's fingers then open
    slowly for 0.43-0.54 s; a finger that closed without breaking away opens slowly for
    only ``place_open_clear / place_open_speed``. Switched to full speed at a fixed
    0.375 s the golf ball and the racquetball were flung again (benchmarks/README.md)."""
    place_slow_time: float = 32.0 / 64.0
    """The slow opening lasts at most this long (s, at most ``place_open_time``): the
    fingers then have the retreat, rise, turn and descent (0.44 s) and
    ``place_open_time - place_slow_time`` to open at full speed before the next grasp."""
    place_open_rise: float = 0.01
    """With the gentle release: how far the wrist rises (m, back along the approach)
    over ``place_rise_time`` from the open's start, so the opening fingertips do not
    push the object down into the support; the retreat starts from there."""
    place_rise_time: float = 8.0 / 64.0
    """How long that rise takes (s, smoothstep, at most ``place_open_time``)."""
    place_margin: float = 0.001
    """Without a force reading: the object is lowered to this far above where it rests
    (m), a last millimetre of drop rather than pressing it into the support."""
    place_search: float = 0.005
    """With a force reading: how far below the measured rest height the lowering may go
    at most (m), when no drop in load stops it first (an object held tilted touches
    one edge first, above its frame's rest height)."""
    place_release: float = 0.5
    """The support has taken the load when the load on the wrist falls below this
    fraction of the load it carried once lowering at a steady speed (PLACE_WATCH_FROM
    in), measured: the foam brick's 0.275 N and the mug's 1.17 N steady within 2 %
    (after a 0.1-0.14 N overshoot that decays), then a drop within 2-3 steps of the
    first touch (benchmarks/README.md)."""
    place_min_load: float = 0.02
    """Below this load then (N) the hand carries nothing: it opens where it is."""
    follow: Optional[bool] = None
    """Re-centre the hand over the object at each latch (the GraspStation then adds the
    wrist's planar x/y servos and an ObjectCentreSensor): the hand turns about where the
    object is, not about a fixed axis, as an arm over a table would. None (the
    default): as ``place``, on for ``keep`` only. Measured with ``place`` over 30
    ``keep`` grasps of the twenty objects: benchmarks/README.md ("keep that holds")."""
    follow_lead: float = 44.0 / 64.0
    """With ``place`` and ``follow``: follow a rolling object. A ball let go of rolls on
    at 5-65 mm/s (nothing in the simulation brakes a rolling sphere), 10-40 mm by the
    time the fingers close on it, so a hand centred where it was at the latch pushes it
    away with one finger (with the ball stopped at each latch, the golf ball had three
    fingers at every grasp; benchmarks/README.md). The hand reads the object's centre
    over ``follow_lead_window`` before the latch and, when it moves steadily, its planar
    wrist moves on with that velocity for this long after the latch (s, on the plant's
    step grid; 0: off), at most ``follow_lead_step`` in all, and stops where a finger
    first touches the object (it does not drag what it holds). 44/64 s: until the
    fingers reach a small ball; at 32/64 s a rolling tennis ball passed the hand's axis
    first (benchmarks/README.md, "keep with every action")."""
    follow_lead_window: float = 8.0 / 64.0
    """The centre is read this long before the latch, half as long before and at it (s,
    a multiple of 2/512, at most the hold and rise before the latch); the object moves
    steadily when both halves' velocities point the same way and differ by at most a
    factor of 2: a ball rolls, a tall block that rocks on its edge (its centre swinging
    back and forth) is not led (with a lead from two readings 1/64 s apart the wood
    block lost three of fifteen grasps)."""
    follow_lead_step: float = 0.05
    """The farthest the follow's lead moves the hand (m)."""
    place_home: Optional[bool] = None
    """Put the object down at home, where the run found it (the wrist's axis at the start,
    x = y = 0), instead of where the grasp holds it: at the read the hand reads where the
    object is (the ObjectCentreSensor) and, while it lowers, carries it back by that much,
    at most ``place_home_step``. Each grasp moves the object by up to the palm's offset
    (it is pulled to where the fingers meet), so without it the object walks away, a
    random walk of 5-20 mm steps, out of reach after some tens of grasps; a robot that
    tidies up puts it back. Needs ``place`` and ``follow`` (the planar wrist). None (the
    default): on for ``keep`` when both are."""
    place_home_step: float = 0.03
    """The farthest one place carries the object (m): a gentle carry (peak 0.12 m/s over
    ``place_carry_time``); an object farther away comes home over several grasps."""
    place_carry_time: float = 24.0 / 64.0
    """How long the carry takes, from the read (s), at most ``place_lower_time``. The
    whole lowering: carried in 16/64 s the 200 mm wood block, held near its top, swung
    over (tilt 90 deg, 22 of 30 three-finger grasps); in 24/64 s it stays within 9 deg
    (30 of 30; benchmarks/README.md)."""
    avoid_misses: Optional[bool] = None
    """The exploration does not choose again an action whose grasp had fewer than two
    valid fingers (least-missed actions only), nor a grasp the training ring predicts
    to miss with a belief-weighted chance above ``miss_risk``: a miss pushes a free
    object away (the tripod rolls the golf ball 250 mm; docs/closed_loop.md). None (the
    default): on for ``keep`` (:func:`loop_for`), off for ``reset`` and ``shuffle``."""
    miss_risk: float = 0.05
    """With ``avoid_misses``: the largest predicted chance of a miss chosen (the least
    risky when every one is larger); the tripod's over ycb20 is 0.1 at the first grasp."""

    def validate(self, time_step: float = 1.0 / 512.0) -> None:
        check_fields(self, "loop")
        times = ("choose_lead", "turn_time", "descend_time", "rise_time")
        if self.place:
            times += ("place_lower_time", "place_open_time")
        for name in times:
            _check_time(name, getattr(self, name), time_step)
        if self.clearance < 0:
            raise ConfigError(f"loop.clearance must be >= 0, got {self.clearance:g} m")
        if not 0.0 <= self.miss_risk <= 1.0:
            raise ConfigError(f"loop.miss_risk must be in [0, 1], got {self.miss_risk:g}")
        if self.place_margin < 0:
            raise ConfigError(f"loop.place_margin must be >= 0, got {self.place_margin:g} m")
        if self.place_search < 0:
            raise ConfigError(f"loop.place_search must be >= 0, got {self.place_search:g} m")
        if not 0.0 < self.place_release < 1.0:
            raise ConfigError(f"loop.place_release must be in (0, 1), got {self.place_release:g}")
        if self.place_min_load < 0:
            raise ConfigError(f"loop.place_min_load must be >= 0, got {self.place_min_load:g} N")
        if self.place:
            for name in ("place_slow_time", "place_rise_time"):
                _check_time(name, getattr(self, name), time_step,
                            ("place_open_time", self.place_open_time))
            if self.place_open_clear < 0:
                raise ConfigError(
                    f"loop.place_open_clear must be >= 0, got {self.place_open_clear:g} rad")
            if self.place_open_speed <= 0:
                raise ConfigError(
                    f"loop.place_open_speed must be > 0, got {self.place_open_speed:g} rad/s")
            if self.place_open_rise < 0:
                raise ConfigError(
                    f"loop.place_open_rise must be >= 0, got {self.place_open_rise:g} m")
        if self.place and self.place_lower_time <= PLACE_WATCH_FROM:
            raise ConfigError(f"loop.place_lower_time must be > {PLACE_WATCH_FROM:g} s "
                              "(the lowering's speed-up)")
        if self.place and self.follow:
            _check_time("follow_lead", self.follow_lead, time_step, zero_ok=True)
            _check_time("follow_lead_window", self.follow_lead_window, 2.0 * time_step,
                        ("rise_time + 2 choose_lead", self.rise_time + 2.0 * self.choose_lead),
                        grid="twice the plant time_step")
            if self.follow_lead_step < 0:
                raise ConfigError(
                    f"loop.follow_lead_step must be >= 0, got {self.follow_lead_step:g} m")
        if self.place_home:
            if not (self.place and self.follow):
                raise ConfigError("loop.place_home needs loop.place and loop.follow (it "
                                  "carries the object on the planar wrist while placing it)")
            if self.place_home_step <= 0:
                raise ConfigError(f"loop.place_home_step must be > 0, got {self.place_home_step:g} m")
            _check_time("place_carry_time", self.place_carry_time, time_step,
                        ("place_lower_time", self.place_lower_time))


def loop_for(loop: LoopCycleConfig, between: str) -> LoopCycleConfig:
    """``loop`` with its unset levers (``place``, ``follow``, ``avoid_misses``: None)
    decided for a run with ``between``: on for ``keep`` (the object stays where the hand
    left it, so the hand puts it down, at home, follows it and does not try again an
    action that missed it, as a robot does), off for ``reset`` and ``shuffle``
    (the world puts it back; their runs stay what they were)."""
    keep = between == "keep"
    place = keep if loop.place is None else loop.place
    follow = keep if loop.follow is None else loop.follow
    home = keep and place and follow if loop.place_home is None else loop.place_home
    avoid = keep if loop.avoid_misses is None else loop.avoid_misses
    return replace(loop, place=place, follow=follow, place_home=home, avoid_misses=avoid)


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
    """Where the phases of one loop cycle start, in s after its latch (see module doc)."""

    loop: LoopCycleConfig
    cycle: GraspCycleConfig

    @property
    def grasp_start(self) -> float:
        return self.loop.turn_time + self.loop.descend_time

    @property
    def read(self) -> float:
        return self.grasp_start + self.cycle.read_time

    @property
    def retreat_start(self) -> float:
        """After the read: the place phase (lower, open) or the cycle's own release."""
        if not self.loop.place:
            return self.read + self.cycle.release_time
        return self.read + self.loop.place_lower_time + self.loop.place_open_time

    @property
    def rise_start(self) -> float:
        if not self.loop.place:
            return self.grasp_start + self.cycle.duration
        return self.retreat_start + self.cycle.retreat_time

    @property
    def period(self) -> float:
        """Latch to latch: the rise, then ``2 * choose_lead`` of hold (put back, choose)."""
        return self.rise_start + self.loop.rise_time + 2.0 * self.loop.choose_lead

    @property
    def first_latch(self) -> float:
        """The first latch, ``2 * choose_lead`` into the run (loop cycle k latches at
        ``first_latch + k * period``); the object is put back at ``k * period``."""
        return 2.0 * self.loop.choose_lead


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
) -> tuple[np.ndarray, np.ndarray]:
    """The place phase, ``s`` s after the read: still closed, the hand goes ``depth``
    (m) further along the approach (down, for a top approach) so the object it lifted
    rests on the support again; then it opens, standing still; then it retracts from
    there to the cycle's start as the grasp cycle's retreat does. ``bound``: the
    force-aware lowering (:func:`lowering` toward ``bound``, stopped at ``depth``);
    None: a smoothstep to ``depth``. ``open_from``: the motor angles (3) measured at the
    open's start and each finger's slow time (3), for the gentle release
    (:func:`gentle_open`, the wrist rising
    ``place_open_rise`` meanwhile); None: open at once, standing still."""
    loop, cycle = timing.loop, timing.cycle
    standoff = approach.standoff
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
) -> tuple[np.ndarray, np.ndarray]:
    """Grip command (4) and wrist desired state (yaw, approach, rates) at ``u`` s after
    the latch of a loop cycle that turns the hand from ``yaw_from`` to ``yaw_to``
    (``place_depth``: how far the place phase lowers the object, m). ``offset``: the
    cycle's wrist offset (the measured height, m along the approach); ``slide_from``:
    where the wrist was at the latch (default: lifted above this cycle's start, ``offset
    - lift``), from where it moves there while turning; ``open_from``: the gentle
    release's measured motor angles (:func:`place_setpoints`); ``close_speed``: (the
    motors' full speed, the plant step), the fingers close together
    (:func:`close_together`)."""
    loop, cycle = timing.loop, timing.cycle
    open_grip = grip_setpoint(cycle.duration, cycle, approach)
    lifted = offset - lift
    if timing.grasp_start <= u < timing.rise_start:
        if loop.place and u >= timing.read:
            return place_setpoints(u - timing.read, timing, approach, yaw_to, place_depth, offset,
                                   place_bound, open_from)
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
    if len(centre) > 4 and u > timing.read:
        k, dk = smoothstep((u - timing.read) / loop.place_carry_time)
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


class GraspCycler(LeafSystem):
    """Repeats grasp cycles, each at the yaw the controller asks for.

    Input ports:
        grasp_yaw (1): hand yaw for the next cycle (rad, world), e.g. the
            ExplorationController's; latched once per cycle.
        grasp_action (1): the action index of the next cycle (``scene.actions``), latched
            with the yaw (unconnected: action 0).
        object_top (1): the measured top of the object (m, an ObjectTopSensor's), read at
            each latch: the cycle's approach height and turn lift (unconnected: the
            ``lift`` parameter, no height offset).
        contacts: :class:`FingerContacts` from the ContactExtractor; read once per cycle,
            at the read.
        hand_reading: :class:`HandReading` from the HandStateExtractor; latched with the
            contacts (unconnected: unknown).
        object_height (1): how high the object is held (an ObjectHeightSensor's), read
            at the read for the place phase's depth.
        approach_force (1): the force the approach servo applies along the approach
            axis (N; its actuation, from the plant's net actuation), watched during the
            place phase (unconnected: the place lowers by the height alone).
        object_centre (2): where the object is (m, x and y in W, an ObjectCentreSensor's),
            read at each latch when ``loop.follow``, and at the read with
            ``loop.place_home`` (unconnected: the hand stays put).
        motor (3): the finger motors' angles (the BarrettHandDriver's ``motor``, its
            encoders), latched at the open's start for the gentle release
            (``loop.place_open_speed``; unconnected: the hand opens at once).
    Output ports:
        grip (4): for :class:`BarrettHandDriver`'s grip input.
        wrist_desired_state (4): yaw, approach and their rates, for the wrist servos.
        read_contacts: the contacts latched at the last read (palm frame), for the
            classifier's ``contacts``.
        read_hand_reading: the hand's reading latched at the last read, for the
            classifier's ``hand_reading``.
        grasp_count (1): grasps read so far, for the classifier's ``grasp_count``.
        grasp_action (1): the action index of the current cycle (latched).
        planar_desired_state (4): x, y and their rates for the planar wrist servos
            (``loop.follow``): to the centre latched, while the hand turns.
    State: discrete [latch time, yaw from, yaw to, wrist slide at the latch, wrist
        offset, lift, action], [grasps read], the place's [depth to stop at, depth
        bound, load held at the read, force-aware 0/1], the planar wrist's [x, y
        from, x, y to, carry x, y] and the release's [motor angles at the open's start,
        measured 0/1]; abstract: the contacts and the hand's reading of the last read.
    Events (period ``timing.period``): a discrete update at ``timing.first_latch`` (mod
        the period) latches the yaw, turned the short way round (the wrist joint is
        unbounded); an unrestricted update ``timing.read`` later latches the contacts and
        counts the grasp. Both also forced. With ``loop.place``: a discrete update at the
        read latches the place's depth and load (and, with ``loop.place_home``, the carry
        home), and one every plant step watches the load while lowering (it stops the
        lowering where the support took the load); one at the open's start latches the
        motor angles and, from them and the proximal joints', each finger's slow time.
    Parameters: the grasp cycle and loop configs, the object's approach, the turn lift (m),
        the plant's time step (s), whose grid every loop time must lie on; ``plan`` the
        actions (default: the approach alone) and ``start_offset`` the wrist offset of
        the start state (m); ``finger_speed`` the driver's full finger speed (rad/s): with
        ``loop.place`` the fingers then close together (:func:`close_together`).

    The run starts with the hand lifted at yaw 0 (``wrist_approach = start_offset -
    lift``): the state before the first latch holds it there.
    """

    def __init__(self, cycle: GraspCycleConfig, loop: LoopCycleConfig,
                 approach: ApproachConfig, lift: float, time_step: float = 1.0 / 512.0,
                 plan: ActionPlan | None = None, start_offset: float = 0.0,
                 finger_speed: float | None = None):
        super().__init__()
        cycle.validate()
        if cycle.settle is not None:
            raise ConfigError("cycle.settle (the settled read) is for the database grasp; the "
                              "closed loop reads at its fixed schedule: leave cycle.settle null")
        loop.validate(time_step)
        self._timing = LoopTiming(loop, cycle)
        # With the place (its gentle release), the fingers close together (close_together).
        self._close_speed = ((float(finger_speed), float(time_step))
                             if loop.place and finger_speed is not None else None)
        self._approach, self._lift = approach, float(lift)
        self.plan = plan or ActionPlan(approach)
        self._yaw_in = self.DeclareVectorInputPort("grasp_yaw", 1)
        self._action_in = self.DeclareVectorInputPort("grasp_action", 1)
        self._top_in = self.DeclareVectorInputPort("object_top", 1)
        self._contacts_in = self.DeclareAbstractInputPort(
            "contacts", AbstractValue.Make(FingerContacts())
        )
        # Before the first latch: a cycle that ended long ago (hand lifted, yaw 0).
        start = self.start_offset = float(start_offset)
        self._cycle = self.DeclareDiscreteState(
            np.array([-1e6, 0.0, 0.0, start - self._lift, start, self._lift, 0.0]))
        self._count = self.DeclareDiscreteState(np.zeros(1))
        self._read = self.DeclareAbstractState(AbstractValue.Make(FingerContacts()))
        self._hand_in = self.DeclareAbstractInputPort(
            "hand_reading", AbstractValue.Make(HandReading()))
        self._read_hand = self.DeclareAbstractState(AbstractValue.Make(HandReading()))
        # The place phase: how high the object is held (a sensor's), latched at the read.
        self._height_in = self.DeclareVectorInputPort("object_height", 1)
        self._place = self.DeclareDiscreteState(np.zeros(4))  # [stop, bound, held, force]
        self._force_in = self.DeclareVectorInputPort("approach_force", 1)
        # The gentle release: the finger motors' angles, latched at the open's start.
        self._motor_in = self.DeclareVectorInputPort("motor", 3)
        self._open_from = self.DeclareDiscreteState(np.zeros(7))  # [motor, slow time, measured]
        deps = {self.time_ticket(), self.discrete_state_ticket(self._cycle),
                self.discrete_state_ticket(self._place),
                self.discrete_state_ticket(self._open_from)}
        self.DeclareVectorOutputPort("grip", GRIP_SIZE, self._calc_grip, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "wrist_desired_state", 4, self._calc_wrist, prerequisites_of_calc=deps
        )
        self.DeclareStateOutputPort("read_contacts", self._read)
        self.DeclareStateOutputPort("read_hand_reading", self._read_hand)
        self.DeclareStateOutputPort("grasp_count", self._count)
        self.DeclareVectorOutputPort(
            "grasp_action", 1,
            lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._cycle).get_value()[6]),
            prerequisites_of_calc={self.discrete_state_ticket(self._cycle)})
        t = self._timing
        self.DeclarePeriodicDiscreteUpdateEvent(t.period, t.first_latch, self._latch)
        self.DeclarePeriodicUnrestrictedUpdateEvent(t.period, t.first_latch + t.read, self._read_out)
        self.DeclareForcedDiscreteUpdateEvent(self._latch)
        self.DeclareForcedUnrestrictedUpdateEvent(self._read_out)
        if loop.place:
            self.DeclarePeriodicDiscreteUpdateEvent(t.period, t.first_latch + t.read,
                                                    self._latch_place)
            self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._watch_place)
            self.DeclarePeriodicDiscreteUpdateEvent(
                t.period, t.first_latch + t.read + loop.place_lower_time, self._latch_open)
        # The planar wrist (loop.follow): from where it was to the centre latched.
        self._centre_in = self.DeclareVectorInputPort("object_centre", 2)
        self._centre = self.DeclareDiscreteState(np.zeros(8))  # from, to, carry, velocity
        # The follow's lead: the centre read follow_lead_window and half that before each
        # latch [x, y, x, y, read 0/1].
        self._centre_before = self.DeclareDiscreteState(np.zeros(5))
        self._lead = bool(loop.follow and loop.place and loop.follow_lead > 0)
        # How long this cycle's lead lasts: follow_lead, or until a finger first touched.
        self._lead_until = self.DeclareDiscreteState(np.array([loop.follow_lead]))
        if self._lead:
            self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._watch_touch)
            w = loop.follow_lead_window
            self.DeclarePeriodicDiscreteUpdateEvent(t.period, t.first_latch - w,
                                                    self._read_centre_first)
            self.DeclarePeriodicDiscreteUpdateEvent(t.period, t.first_latch - 0.5 * w,
                                                    self._read_centre_middle)
        self.DeclareVectorOutputPort(
            "planar_desired_state", 4, self._calc_planar,
            prerequisites_of_calc={self.time_ticket(), self.discrete_state_ticket(self._cycle),
                                   self.discrete_state_ticket(self._centre),
                                   self.discrete_state_ticket(self._lead_until)})

    @property
    def timing(self) -> LoopTiming:
        return self._timing

    @property
    def lift(self) -> float:
        return self._lift

    def grasps_read(self, context: Context) -> int:
        return int(context.get_discrete_state(self._count).get_value()[0])

    def latch_time(self, context: Context) -> float:
        return float(context.get_discrete_state(self._cycle).get_value()[0])

    def hand_yaw(self, context: Context) -> float:
        """The latched hand yaw of the current cycle (rad, in [0, 2 pi))."""
        return float(context.get_discrete_state(self._cycle).get_value()[2] % (2.0 * math.pi))

    def action(self, context: Context) -> int:
        """The latched action index of the current cycle."""
        return int(context.get_discrete_state(self._cycle).get_value()[6])

    def _latch(self, context: Context, state: DiscreteValues) -> None:
        _, _, yaw_now, _, offset, lift, _ = context.get_discrete_state(self._cycle).get_value()
        target = float(self._yaw_in.Eval(context)[0])
        yaw_to = yaw_now + wrap_to_pi(target - yaw_now)
        plan = self.plan
        k = plan.index(self._action_in.Eval(context)[0]) if self._action_in.HasValue(context) else 0
        slide_now = offset - lift  # lifted, where the last cycle left the wrist
        new_offset, new_lift = 0.0, self._lift
        if self._top_in.HasValue(context):  # the height and the lift from the measured top
            top = float(self._top_in.Eval(context)[0])
            new_offset = plan.offset(k, top)
            approach = plan.approaches[k]
            if approach.direction == "top":
                new_lift = top_turn_lift(approach.height - new_offset, approach.standoff, top,
                                         self._timing.loop.clearance)
        state.set_value(self._cycle, np.array(
            [context.get_time(), yaw_now, yaw_to, slide_now, new_offset, new_lift, k]))
        if self._timing.loop.follow and self._centre_in.HasValue(context):
            centre = context.get_discrete_state(self._centre).get_value()
            loop = self._timing.loop
            # where the last cycle left the planar wrist
            lead = context.get_discrete_state(self._lead_until).get_value()[0]
            here = centre[2:4] + centre[4:6] + centre[6:8] * lead
            now = self._centre_in.Eval(context)
            before = context.get_discrete_state(self._centre_before).get_value()
            velocity = (follow_velocity(before[:2], before[2:4], now, loop.follow_lead_window,
                                        loop.follow_lead, loop.follow_lead_step)
                        if self._lead and before[4] else np.zeros(2))
            state.set_value(self._centre, np.concatenate([here, now, np.zeros(2), velocity]))
            state.set_value(self._lead_until, np.array([loop.follow_lead]))

    def _watch_touch(self, context: Context, state: DiscreteValues) -> None:
        # Every step while the hand leads: a finger touching the object (the contacts
        # the hand feels) ends the lead there, so the hand does not drag what it holds.
        u = context.get_time() - self.latch_time(context)
        until = context.get_discrete_state(self._lead_until).get_value()[0]
        if not self._timing.grasp_start <= u < until or not self._contacts_in.HasValue(context):
            return
        if self._contacts_in.Eval(context).num_valid > 0:
            state.set_value(self._lead_until, np.array([u]))

    def _read_centre_first(self, context: Context, state: DiscreteValues) -> None:
        if self._centre_in.HasValue(context):
            state.set_value(self._centre_before, np.concatenate(
                [self._centre_in.Eval(context), np.zeros(3)]))

    def _read_centre_middle(self, context: Context, state: DiscreteValues) -> None:
        if self._centre_in.HasValue(context):
            before = context.get_discrete_state(self._centre_before).get_value().copy()
            before[2:4], before[4] = self._centre_in.Eval(context), 1.0
            state.set_value(self._centre_before, before)

    def _read_out(self, context: Context, state: State) -> None:
        c = self._contacts_in.Eval(context)  # a reference into the extractor's cache: copy
        read = FingerContacts(c.position.copy(), c.normal.copy(), c.force.copy(), c.valid.copy())
        state.get_mutable_abstract_state(self._read).set_value(read)
        h = self._hand_in.Eval(context) if self._hand_in.HasValue(context) else HandReading()
        state.get_mutable_abstract_state(self._read_hand).set_value(
            HandReading(h.palm_height, h.finger_joints.copy(), h.palm_contact))
        count = context.get_discrete_state(self._count).get_value()
        state.get_mutable_discrete_state(self._count).SetFromVector(count + 1.0)

    def place_depth(self, context: Context) -> float:
        """How far this cycle's place phase lowers the object (m)."""
        return float(context.get_discrete_state(self._place).get_value()[0])

    def place_load(self, context: Context) -> float:
        """The load the wrist carries now (N, up along a top approach): minus the approach
        servo's force along its (downward) axis; 0 if unconnected."""
        return -float(self._force_in.Eval(context)[0]) if self._force_in.HasValue(context) else 0.0

    def _latch_place(self, context: Context, state: DiscreteValues) -> None:
        # Lowering goes along the approach: only a top approach lowers (unconnected: none).
        loop = self._timing.loop
        height = float(self._height_in.Eval(context)[0]) if self._height_in.HasValue(context) else 0.0
        lower = self.plan.approaches[self.action(context)].direction == "top"
        if loop.place_home and self._centre_in.HasValue(context):  # carry it home
            centre = context.get_discrete_state(self._centre).get_value()
            state.set_value(self._centre, np.concatenate(
                [centre[:4], home_carry(self._centre_in.Eval(context), loop.place_home_step),
                 centre[6:8]]))
        if not self._force_in.HasValue(context):  # by the height alone
            depth = max(0.0, height - loop.place_margin) if lower else 0.0
            state.set_value(self._place, np.array([depth, 0.0, 0.0, 0.0]))
            return
        bound = max(0.0, height + loop.place_search) if lower else 0.0
        state.set_value(self._place, np.array([bound, bound, 0.0, 1.0]))  # held: not yet

    def _watch_place(self, context: Context, state: DiscreteValues) -> None:
        # Every step: lean unless lowering. Stops the lowering where it is once the
        # support has taken the load (the depth to stop at becomes the depth now).
        loop = self._timing.loop
        s = context.get_time() - self.latch_time(context) - self._timing.read
        if not PLACE_WATCH_FROM <= s < loop.place_lower_time:
            return
        stop, bound, held, force = context.get_discrete_state(self._place).get_value()
        if not force:
            return
        depth, _ = lowering(s, bound, loop.place_lower_time)
        if depth >= stop:  # stopped (or at the bound)
            return
        load = self.place_load(context)
        if held <= 0.0:  # the first watch: at a steady speed, the load is what it carries
            held = load
            if held < loop.place_min_load:  # nothing carried: open where it is
                state.set_value(self._place, np.array([depth, bound, loop.place_min_load, force]))
                return
            state.set_value(self._place, np.array([stop, bound, held, force]))
        elif support_took_load(load, held, loop.place_release):
            state.set_value(self._place, np.array([depth, bound, held, force]))

    def _latch_open(self, context: Context, state: DiscreteValues) -> None:
        # The open's start: where the finger motors are (stalled, below the command).
        if self._motor_in.HasValue(context):
            loop = self._timing.loop
            motor = self._motor_in.Eval(context)
            proximal = (self._hand_in.Eval(context).finger_joints[:, 0]
                        if self._hand_in.HasValue(context) else np.full(3, np.nan))
            slow = slow_open_times(motor, proximal, loop.place_open_clear, loop.place_open_speed,
                                   loop.place_slow_time)
            state.set_value(self._open_from, np.concatenate([motor, slow, [1.0]]))

    def _calc_planar(self, context: Context, output: BasicVector) -> None:
        u = context.get_time() - self.latch_time(context)
        output.SetFromVector(planar_setpoint(
            u, self._timing, context.get_discrete_state(self._centre).get_value(),
            context.get_discrete_state(self._lead_until).get_value()[0]))

    def _setpoints(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        latch, yaw_from, yaw_to, slide_from, offset, lift, k = (
            context.get_discrete_state(self._cycle).get_value())
        stop, bound, _, force = context.get_discrete_state(self._place).get_value()
        open_from = context.get_discrete_state(self._open_from).get_value()
        return loop_setpoints(context.get_time() - latch, self._timing, self.plan.approaches[int(k)],
                              lift, yaw_from, yaw_to, stop, offset, slide_from,
                              bound if force else None, open_from[:6] if open_from[6] else None,
                              self._close_speed)

    def _calc_grip(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._setpoints(context)[0])

    def _calc_wrist(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._setpoints(context)[1])
