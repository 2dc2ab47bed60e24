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

The loop's config is in :mod:`haptic_drake.sim.loop_config`, its timing and setpoints
in :mod:`haptic_drake.sim.loop_timing`; every name they define is importable from here too.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiscreteValues,
    LeafSystem,
    State,
)

from haptic_drake.config import ApproachConfig, GraspCycleConfig
from haptic_drake.contact_types import FingerContacts, HandReading
from haptic_drake.errors import ConfigError
from haptic_drake.sim.grasp import ActionPlan
from haptic_drake.sim.hand import GRIP_SIZE
from haptic_drake.sim.loop_config import (  # noqa: F401 (re-exported)
    PLACE_RAMP, PLACE_WATCH_FROM, LoopCycleConfig, loop_for,
)
from haptic_drake.sim.loop_timing import (  # noqa: F401 (re-exported)
    LoopTiming, follow_velocity, gentle_open, home_carry, loop_setpoints, lowering,
    place_setpoints, planar_setpoint, slow_open_times, support_took_load, top_turn_lift,
    turn_lift, wrap_to_pi,
)

__all__ = [
    "GraspCycler", "LoopCycleConfig",
    "LoopTiming", "PLACE_RAMP", "PLACE_WATCH_FROM",
    "follow_velocity", "gentle_open", "home_carry",
    "loop_for", "loop_setpoints", "lowering", "place_setpoints", "planar_setpoint",
    "slow_open_times", "support_took_load", "top_turn_lift", "turn_lift", "wrap_to_pi",
]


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
