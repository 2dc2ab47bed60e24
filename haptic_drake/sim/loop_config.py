"""The closed loop's config: :class:`LoopCycleConfig` (what the loop adds around each
grasp cycle: its timing and the ``place``/``follow``/``place_home``/``avoid_misses``
levers) and :func:`loop_for`, which decides the unset levers for a ``between`` mode.

How the loop runs them: :mod:`haptic_drake.sim.cycle` (the GraspCycler) and
:mod:`haptic_drake.sim.loop_timing` (where each phase starts, the setpoints).

No ``from __future__ import annotations`` here: pydrake's YAML (the scenario's ``loop``)
reads real field types.
"""

import math
from dataclasses import dataclass, replace
from typing import Optional

from haptic_drake.config_checks import check_fields
from haptic_drake.errors import ConfigError


PLACE_RAMP = 1.0 / 32.0
"""The force-aware lowering speeds up over this long (s), then goes at a steady speed."""
PLACE_WATCH_FROM = 2.0 * PLACE_RAMP
"""The load is watched from this long into the lowering (s): while the hand speeds up,
its own inertia (about 1.5 kg at up to 1.5 v / PLACE_RAMP) swamps a light object's
weight in the servo's force; at a steady speed the force is the object's weight."""
PUT_BACK_TIME = 16.0 / 64.0
"""How long ``reset`` and ``shuffle`` give the world to put the object back (s): the
ObjectPlacer's servo settles to well under a micrometre in its last 3/8 of it."""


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
    put_back_time: Optional[float] = None
    """How long the world takes to put the object back before each latch (s): the
    ObjectPlacer's lift, carry, lower and settle (:mod:`~haptic_drake.sim.placer`), with
    the hand waiting lifted clear. None (the default): PUT_BACK_TIME for ``reset`` and
    ``shuffle``, 0 for ``keep`` (:func:`loop_for`)."""
    classify_delay: float = 1.0 / 64.0
    """A classifier on a GraspStation polls this long after each read (s, on the plant's
    step grid): the station's ``schedule.classify_offset``."""
    shuffle_radius: float = 0.005
    """``shuffle``: the largest planar offset of the object put back from its nominal
    position (m; uniform in the disc, :func:`~haptic_drake.sim.placement.placement`)."""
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
    squirts out at 300-440 mm/s (docs/closed_loop.md). Opened slowly (and with the wrist
    rising, ``place_open_rise``) the tips let go of it without a push. Without a motor reading: at once, as before."""
    place_open_clear: float = 0.1
    """The slow opening of each finger lasts until its proximal joint has opened by this
    much (rad) from where the encoders read it at the open's start: until its motor,
    opening at ``place_open_speed``, is this far below that proximal angle (a broken-away
    finger's clutch re-engages at its breakaway angle, about the proximal's; then the
    proximal pulls the tip away from the object). The golf ball's fingers then open
    slowly for 0.43-0.54 s; a finger that closed without breaking away opens slowly for
    only ``place_open_clear / place_open_speed``. Switched to full speed at a fixed
    0.375 s the golf ball and the racquetball were flung again (docs/closed_loop.md)."""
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
    first touch (docs/closed_loop.md)."""
    place_min_load: float = 0.02
    """Below this load then (N) the hand carries nothing: it opens where it is."""
    vision: bool = False
    """A camera, the labelled vision modality: the object's top (ObjectTopSensor) sets
    each grasp's height, its height above the support (ObjectHeightSensor) the place's
    depth and its centre (ObjectCentreSensor) the follow. False (the default): touch
    only: the top from the guarded approach (``grasp.probe``, the wrist force-torque
    sensor), the place's depth bounded by the palm's height over that top, and the
    centre where the fingers felt the object at the read (ContactCentre)."""
    follow: Optional[bool] = None
    """Re-centre the hand over the object at each latch (the GraspStation then adds the
    wrist's planar x/y servos and an ObjectCentreSensor): the hand turns about where the
    object is, not about a fixed axis, as an arm over a table would. None (the
    default): as ``place``, on for ``keep`` only. Measured with ``place`` over 30
    ``keep`` grasps of the twenty objects: docs/closed_loop.md ("What the loop measures")."""
    follow_lead: float = 44.0 / 64.0
    """With ``place`` and ``follow``: follow a rolling object. A ball let go of rolls on
    at 5-65 mm/s (nothing in the simulation brakes a rolling sphere), 10-40 mm by the
    time the fingers close on it, so a hand centred where it was at the latch pushes it
    away with one finger (with the ball stopped at each latch, the golf ball had three
    fingers at every grasp; docs/closed_loop.md). The hand reads the object's centre
    over ``follow_lead_window`` before the latch and, when it moves steadily, its planar
    wrist moves on with that velocity for this long after the latch (s, on the plant's
    step grid; 0: off), at most ``follow_lead_step`` in all, and stops where a finger
    first touches the object (it does not drag what it holds). 44/64 s: until the
    fingers reach a small ball; at 32/64 s a rolling tennis ball passed the hand's axis
    first (docs/closed_loop.md)."""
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
    (30 of 30; docs/closed_loop.md)."""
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
        if self.put_back_time:
            _check_time("put_back_time", self.put_back_time, time_step, zero_ok=True)
        _check_time("classify_delay", self.classify_delay, time_step)
        if not 0.0 <= self.shuffle_radius <= 0.1:
            raise ConfigError(f"loop.shuffle_radius must be in [0, 0.1] m (the hand's reach), "
                              f"got {self.shuffle_radius:g}")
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
    put_back = ((0.0 if keep else PUT_BACK_TIME) if loop.put_back_time is None
                else loop.put_back_time)
    return replace(loop, place=place, follow=follow, place_home=home, avoid_misses=avoid,
                   put_back_time=put_back)
