"""The settled read: a LeafSystem that tells when a grasp has come to rest.

The fixed read time of the grasp cycle has to be long enough for the slowest object and
approach, and is wasted time for the others. :class:`SettleDetector` watches the hand's
joint speeds and the fingers' contact forces at a fixed period and latches the time at
which both have stayed quiet for a few checks in a row; :func:`settled_monitor` turns that
into a Simulator monitor, so that ``AdvanceTo(read_time)`` stops at the settled read and
the fixed read time stays the upper bound.

The contacts are evaluated only when every joint is already slow (a cheap check on the
plant state): while any finger still closes, a check costs a few microseconds.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, DiscreteValues, EventStatus, LeafSystem

from haptic_drake.config import SettleConfig
from haptic_drake.contact_types import FingerContacts

_COUNT, _SETTLED, _FORCE = 0, 1, slice(2, 5)
NOT_SETTLED = -1.0
"""The ``settled_time`` before the grasp has settled."""


class SettleDetector(LeafSystem):
    """Latches the time at which the grasp has settled.

    Input ports:
        hand_state: the hand instance's state from the plant (positions, then velocities).
        contacts: :class:`FingerContacts` from the ContactExtractor.
    State (discrete): [quiet checks in a row, settled time (``NOT_SETTLED`` before), the
        three finger forces at the last check]. The default state is "not settled", so a
        Context reset to its defaults restarts the detector.
    Events: a periodic discrete update every ``config.check_period`` from
        ``config.earliest``.
    Parameters: the :class:`~haptic_drake.config.SettleConfig`, the numbers of hand
        positions and velocities (the state's layout) and the plant step, whose grid the
        checks must lie on.
    """

    def __init__(self, config: SettleConfig, num_positions: int, num_velocities: int,
                 time_step: float):
        super().__init__()
        config.validate()
        config.validate_step(time_step)
        self._config, self._nq = config, int(num_positions)
        self._hand_state = self.DeclareVectorInputPort(
            "hand_state", num_positions + num_velocities).get_index()
        self._contacts = self.DeclareAbstractInputPort(
            "contacts", AbstractValue.Make(FingerContacts())).get_index()
        self._state = self.DeclareDiscreteState(np.array([0.0, NOT_SETTLED, 0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(config.check_period, config.earliest, self._check)

    def settled_time(self, context: Context) -> float:
        """When the grasp settled (s), or ``NOT_SETTLED``."""
        return float(context.get_discrete_state(self._state).get_value()[_SETTLED])

    def _check(self, context: Context, state: DiscreteValues) -> None:
        x = context.get_discrete_state(self._state).get_value().copy()
        if x[_SETTLED] != NOT_SETTLED:
            return
        c = self._config
        speeds = self.get_input_port(self._hand_state).Eval(context)[self._nq:]
        quiet = bool(np.all(np.abs(speeds) < c.joint_speed))
        force = x[_FORCE]
        if quiet:  # only then the (Python) contact extraction: a closing grasp skips it
            force = np.asarray(self.get_input_port(self._contacts).Eval(context).force, float)
            # The first quiet check only records the forces: a rate needs two of them.
            if x[_COUNT] > 0:
                rate = np.abs(force - x[_FORCE]) / c.check_period
                quiet = bool(np.all(rate < c.force_rate))
        x[_COUNT] = x[_COUNT] + 1 if quiet else 0
        x[_FORCE] = force
        if x[_COUNT] > c.checks:  # the recording check, then ``checks`` quiet rates
            x[_SETTLED] = context.get_time()
        state.set_value(self._state, x)


def settled_monitor(detector: SettleDetector) -> Callable[[Context], EventStatus]:
    """A Simulator monitor that ends ``AdvanceTo`` once ``detector`` has latched."""

    def monitor(context: Context) -> EventStatus:
        sub = detector.GetMyContextFromRoot(context)
        if detector.settled_time(sub) != NOT_SETTLED:
            return EventStatus.ReachedTermination(detector, "the grasp has settled")
        return EventStatus.Succeeded()

    return monitor
