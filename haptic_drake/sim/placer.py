"""The world putting the object back between two grasps, inside the diagram.

``reset`` and ``shuffle`` (:mod:`~haptic_drake.sim.placement`) move the object between
grasps. A Drake system may change only its own state, so the :class:`ObjectPlacer` does
it as a person's hand would: through the plant's ``applied_spatial_force`` input. At
each put-back (``k * period``, k >= 1, while the hand waits lifted clear) it latches
where the object is and where it goes (``placement(between, seed, k)``), then carries
it there on a stiff, critically damped pose servo with the object's weight
compensated: up by a few millimetres (enough to turn it upright if it fell over),
across and turned, down to the placed pose, held there until the servo has settled,
and let go at rest. With the plant's discrete step the servo is explicit, so its
natural frequency is bounded by the step (``omega * h`` = 0.39 at 1/512 s). In the
0.25 s the loop gives it (``loop.put_back_time``) it puts the object within 0.1 um of
its place; the rest is the object settling on the support (``python
benchmarks/bench_put_back.py``).

The placer is the world, not the robot: it knows the object (its mass, inertia and
size, as a person who puts it back sees it) and its output goes only to the plant;
nothing the hand reads comes from it. The seed is part of its Context
(:meth:`ObjectPlacer.set_seed`, which :func:`~haptic_drake.sim.station.initialize`
calls), so a cloned Context continues identically and a plain ``AdvanceTo`` on a
user's own diagram places as ``identify --physics`` does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.multibody.tree import Body, BodyIndex
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from haptic_drake.errors import ConfigError
from haptic_drake.seeds import validate_seed
from haptic_drake.sim.cycle_state import StateLayout, entries
from haptic_drake.sim.placement import SHUFFLE_RADIUS, placement
from haptic_drake.sim.scene import object_pose

PLACER_OMEGA = 200.0
"""The pose servo's natural frequency (rad/s), critically damped; ``omega * h`` stays
well inside the explicit step's stability bound (2) for a 1/512 s plant (a coarser
plant step gets ``0.4 / h``)."""
PLACER_RISE = 0.003
"""How far the placer lifts an upright object off the support before carrying it (m)."""
UPRIGHT_TILT = 0.1
"""An object tilted more than this (rad) is lifted by its half-diagonal too, so that it
clears the support while it is turned upright."""
PHASES = (0.125, 0.375, 0.125, 0.375)
"""The put-back's phases, as fractions of its time: lift, carry (across and turned),
lower, hold (the servo settles; then it lets go)."""


@dataclass(frozen=True)
class PlacerState(StateLayout):
    """The placer's discrete state, by name: the current put-back's start time (s;
    negative: none yet), the pose it starts from (position, rotation
    matrix by rows), where it goes (position), the turn from start to goal (axis times
    angle, world frame) and its lift (m)."""

    start: float
    p_from: np.ndarray = entries(3)
    R_from: np.ndarray = entries(9)
    p_to: np.ndarray = entries(3)
    turn: np.ndarray = entries(3)
    lift: float = 0.0


def _smooth(s: float) -> tuple[float, float]:
    """Smoothstep k(s) and dk/ds on [0, 1], clamped."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s)


class ObjectPlacer(LeafSystem):
    """Puts ``body`` back where ``between`` puts it before each grasp (module doc).

    Inputs: ``body_poses`` and ``body_spatial_velocities`` (the plant's). Output:
    ``spatial_force`` (a list of ExternallyAppliedSpatialForce for the plant's
    ``applied_spatial_force`` input; empty outside a put-back). Events: a periodic
    discrete update every ``period`` s from ``period`` on latches a put-back lasting
    ``duration`` s. ``half_diagonal``: the object's largest half-extent (m), for the
    lift that turns a fallen object upright; ``radius``: ``shuffle``'s disc (m).
    """

    def __init__(self, plant: MultibodyPlant, body: Body, between: str, period: float,
                 duration: float, half_diagonal: float, radius: float = SHUFFLE_RADIUS):
        super().__init__()
        if between == "keep":
            raise ConfigError("keep leaves the object where the grasp put it: no placer")
        placement(between, 0, 1)  # checks between
        self._between, self._period, self._duration = between, float(period), float(duration)
        self._half_diagonal, self._radius = float(half_diagonal), float(radius)
        self._index = int(body.index())
        self._body = BodyIndex(self._index)
        inertia = body.default_spatial_inertia()
        self._mass = float(inertia.get_mass())
        self._com_B = np.asarray(inertia.get_com()).copy()
        self._I_B = np.asarray(inertia.Shift(inertia.get_com()).CalcRotationalInertia()
                               .CopyToFullMatrix3()) if self._mass > 0 else np.eye(3)
        self._weight = -self._mass * np.asarray(plant.gravity_field().gravity_vector())
        self._omega = min(PLACER_OMEGA, 0.4 / plant.time_step()) if plant.time_step() > 0 \
            else PLACER_OMEGA
        ends = np.cumsum(PHASES) * self._duration
        self._ends = ends
        self._poses_in = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._velocities_in = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()]))
        state = PlacerState(start=-1.0, p_from=np.zeros(3), R_from=np.eye(3).ravel(),
                            p_to=np.zeros(3), turn=np.zeros(3))
        self._state = self.DeclareDiscreteState(state.to_vector())
        self._seed = self.DeclareAbstractParameter(AbstractValue.Make(0))  # an exact int
        self.DeclareAbstractOutputPort(
            "spatial_force", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_force, prerequisites_of_calc={self.all_input_ports_ticket(),
                                                     self.time_ticket(), self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, self._period, self._latch)

    radius = property(lambda self: self._radius, doc="``shuffle``'s disc (m).")

    def state(self, context: Context) -> PlacerState:
        return PlacerState.from_vector(context.get_discrete_state(self._state).get_value())

    def set_seed(self, context: Context, seed: int) -> None:
        """The run's seed (the ``shuffle`` draws), kept in the Context as an exact int."""
        context.get_mutable_abstract_parameter(self._seed).set_value(validate_seed(seed))

    def seed(self, context: Context) -> int:
        return context.get_abstract_parameter(self._seed).get_value()

    def _latch(self, context: Context, discrete_state: DiscreteValues) -> None:
        k = int(round(context.get_time() / self._period))
        X_WO = self._poses_in.Eval(context)[self._index]
        goal = placement(self._between, self.seed(context), k, self._radius)
        X_goal = object_pose(goal.object_dx, goal.object_dy, goal.object_yaw_deg)
        R0 = X_WO.rotation()
        turn = (X_goal.rotation().multiply(R0.inverse())).ToAngleAxis()
        tilt = float(np.arccos(np.clip(R0.matrix()[2, 2], -1.0, 1.0)))
        lift = PLACER_RISE + (self._half_diagonal if tilt > UPRIGHT_TILT else 0.0)
        new = PlacerState(start=context.get_time(),
                          p_from=np.asarray(X_WO.translation()), R_from=R0.matrix().ravel(),
                          p_to=np.asarray(X_goal.translation()),
                          turn=np.asarray(turn.axis()) * turn.angle(), lift=lift)
        discrete_state.set_value(self._state, new.to_vector())

    def _setpoint(self, s: PlacerState, u: float) -> tuple[np.ndarray, np.ndarray,
                                                           RotationMatrix, np.ndarray]:
        """Where the object's frame should be ``u`` s into the put-back: position and
        velocity, rotation and angular velocity (world)."""
        lift_end, carry_end, lower_end, _ = self._ends
        up = np.array([0.0, 0.0, s.lift])
        R_from = RotationMatrix(s.R_from.reshape(3, 3))
        angle = float(np.linalg.norm(s.turn))
        axis = s.turn / angle if angle > 0.0 else np.array([0.0, 0.0, 1.0])
        if u < lift_end:
            k, dk = _smooth(u / lift_end)
            return (s.p_from + k * up, dk / lift_end * up, R_from, np.zeros(3))
        if u < carry_end:
            span = carry_end - lift_end
            k, dk = _smooth((u - lift_end) / span)
            rotation = RotationMatrix(AngleAxis(k * angle, axis)).multiply(R_from)
            return (s.p_from + up + k * (s.p_to - s.p_from), dk / span * (s.p_to - s.p_from),
                    rotation, dk / span * angle * axis)
        goal = RotationMatrix(AngleAxis(angle, axis)).multiply(R_from)
        span = lower_end - carry_end
        k, dk = _smooth((u - carry_end) / span)
        return s.p_to + (1.0 - k) * up, -dk / span * up, goal, np.zeros(3)

    def _calc_force(self, context: Context, output: AbstractValue) -> None:
        start = context.get_discrete_state(self._state).get_value()[0]  # PlacerState.start
        u = context.get_time() - start
        if start < 0.0 or u >= self._duration:  # every step outside a put-back: at once
            output.set_value([])
            return
        s = self.state(context)
        X_WO = self._poses_in.Eval(context)[self._index]
        V = self._velocities_in.Eval(context)[self._index]
        p_d, v_d, R_d, w_d = self._setpoint(s, u)
        R = X_WO.rotation()
        # The servo acts at the centre of mass; the setpoint is the body frame's origin.
        com_W = R.multiply(self._com_B)
        w = np.asarray(V.rotational())
        v_com = np.asarray(V.translational()) + np.cross(w, com_W)
        p_com = np.asarray(X_WO.translation()) + com_W
        p_com_d = p_d + R_d.multiply(self._com_B)
        wn = self._omega
        force = self._mass * (wn * wn * (p_com_d - p_com) + 2.0 * wn * (v_d - v_com)) + self._weight
        error = R_d.multiply(R.inverse()).ToAngleAxis()
        I_W = R.matrix() @ self._I_B @ R.matrix().T
        torque = I_W @ (wn * wn * np.asarray(error.axis()) * error.angle() + 2.0 * wn * (w_d - w))
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body
        applied.p_BoBq_B = self._com_B
        applied.F_Bq_W = SpatialForce(torque, force)
        output.set_value([applied])
