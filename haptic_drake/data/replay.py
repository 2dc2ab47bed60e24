"""RecordedGraspSource: the grasp database as a LeafSystem with the ContactExtractor's output.

The paper's evaluation protocol ("values are not retaken, but analysed from the
previously created file") runs the same classifier and controller as the physics loop,
with this source in place of the plant.

Which recorded grasp answers a command: the object's rows whose hand yaw relative to the
object (``yaw_deg - object_yaw_deg``) is nearest to the commanded yaw relative to the
object as it lies now (``command - object_yaw``). On a ring database that is the exact
trained pose; on a held-out database (every grasp with its own placement) it is the
recorded grasp closest to what was asked, and the object then lies as that grasp left it.
With several actions (database field ``action_index``) only the rows of the commanded
action answer; a database without the field has every row at action 0.
"""

from __future__ import annotations

import math

from typing import Any

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from haptic_drake.catalog import resolve_object
from haptic_drake.contact_types import FingerContacts, HandReading
from haptic_drake.errors import HapticDrakeError
from haptic_drake.data.rows import reading_of_row, row_actions


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


def nearest(rows: np.ndarray, relative: np.ndarray, wanted: float) -> int:
    """Of ``rows`` (grasps at hand yaws ``relative`` to the object, rad), the one nearest
    the ``wanted`` relative yaw: the grasp a recorded database answers a command with."""
    return int(rows[int(np.argmin(np.abs(wrap_angle(relative - wanted))))])


def recorded_row(db: Any, object_name: str, yaw_deg: float, action: int = 0) -> int:
    """The row of ``db`` a :class:`RecordedGraspSource` answers a grasp of ``object_name``
    at hand yaw ``yaw_deg`` (relative to the object) and ``action`` with: a robot backed
    by a recorded database (``examples/fake_robot.py``)."""
    ycb_id = resolve_object(object_name).ycb_id
    if ycb_id not in db.objects:
        raise HapticDrakeError(f"the database has no grasps of {ycb_id}")
    rows = np.flatnonzero((db.object_index == db.objects.index(ycb_id))
                          & (row_actions(db) == int(action)))
    if rows.size == 0:
        raise HapticDrakeError(f"the database has no grasps of {ycb_id} with action {action}")
    return nearest(rows, np.radians(db.yaw_deg[rows] - db.object_yaw_deg[rows]),
                   math.radians(yaw_deg))


class RecordedGraspSource(LeafSystem):
    """Answers grasp commands from a grasp database.

    Input ports:
        grasp_yaw (1): hand yaw of the next grasp (rad, world), e.g. the
            ExplorationController's output.
        grasp_action (1): action index of the next grasp (the ExplorationController's
            ``grasp_action``). Optional: unconnected means action 0.
    Output ports:
        contacts: :class:`FingerContacts` of the last grasp (palm frame), as the
            ContactExtractor gives them.
        hand_reading: :class:`HandReading` of the last grasp's row (unknown where the
            database has no hand-state fields, and before the first grasp).
        action (1): action index of the last grasp's row (0 before the first).
        grasp_count (1): grasps finished so far.
        object_yaw (1): the object's yaw as the last grasp left it (rad).
        row (1): database row of the last grasp (-1 before the first).
        hand_yaw (1): the hand's yaw of the last grasp (rad, world: the object's yaw plus
            the row's relative yaw; 0 before the first).
    State (discrete): [row, grasp count, object yaw] (a row index and a count: exact in
        doubles, as they stay far below 2**53).
    Context parameter (abstract): the index of the replayed object, an int.
    Events: periodic discrete update every ``period`` s at ``offset``: one grasp.
    Parameters: the database; the object to replay is chosen per Context
        (:meth:`set_object`), so one diagram serves every object. ``still``: the object
        stays where it lies (:meth:`set_object_yaw`) instead of taking each recorded
        row's own yaw, and the hand goes to the row's relative yaw from there (output
        ``hand_yaw``: the command snapped to the nearest recorded grasp), so that a pose
        estimated from touch can follow the object; the rows chosen are the same.
    """

    def __init__(self, db: Any, period: float = 1.0, offset: float = 0.0,
                 object_name: str | None = None, still: bool = False):
        super().__init__()
        self._db, self._still = db, bool(still)
        self._rows = [np.flatnonzero(db.object_index == k) for k in range(len(db.objects))]
        self._row_actions = row_actions(db)
        # Per (object, action): its rows and their yaws relative to the object.
        self._by_action: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        for k, rows in enumerate(self._rows):
            for a in np.unique(self._row_actions[rows]):
                r = rows[self._row_actions[rows] == a]
                self._by_action[(k, int(a))] = (
                    r, np.radians(db.yaw_deg[r] - db.object_yaw_deg[r]))
        self._command = self.DeclareVectorInputPort("grasp_yaw", 1)
        self._action = self.DeclareVectorInputPort("grasp_action", 1)
        self._state = self.DeclareDiscreteState(np.array([-1.0, 0.0, 0.0]))  # [row, count, yaw]
        # The default Context replays ``object_name`` (default: the first object).
        self._object = self.DeclareAbstractParameter(AbstractValue.Make(
            0 if object_name is None else self._object_index(object_name)))
        deps = {self.discrete_state_ticket(self._state)}
        self.DeclareAbstractOutputPort(
            "contacts", lambda: AbstractValue.Make(FingerContacts()), self._calc_contacts,
            prerequisites_of_calc=deps,
        )
        for name, index in (("grasp_count", 1), ("object_yaw", 2), ("row", 0)):
            self.DeclareVectorOutputPort(
                name, 1, lambda c, out, i=index: out.SetAtIndex(0, self._value(c, i)),
                prerequisites_of_calc=deps,
            )
        self.DeclareAbstractOutputPort(
            "hand_reading", lambda: AbstractValue.Make(HandReading()), self._calc_hand,
            prerequisites_of_calc=deps,
        )
        self.DeclareVectorOutputPort(
            "action", 1, lambda c, out: out.SetAtIndex(0, self._action_of_last(c)),
            prerequisites_of_calc=deps,
        )
        self.DeclareVectorOutputPort("hand_yaw", 1, self._calc_hand_yaw,
                                     prerequisites_of_calc=deps)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)

    @property
    def database(self) -> Any:
        return self._db

    def actions_of(self, k: int) -> tuple[int, ...]:
        """The action indices ``database.objects[k]`` has rows of."""
        return tuple(sorted(a for kk, a in self._by_action if kk == k))

    def set_object(self, context: Context, name: str) -> None:
        """Replay this object (YCB id or alias) in this Context."""
        self.set_object_index(context, self._object_index(name))

    def _object_index(self, name: str) -> int:
        ycb_id = resolve_object(name).ycb_id
        if ycb_id not in self._db.objects:
            raise HapticDrakeError(
                f"the test database has no grasps of {ycb_id} (it has {', '.join(self._db.objects)})"
            )
        k = self._db.objects.index(ycb_id)
        if self._rows[k].size == 0:
            raise HapticDrakeError(f"the test database has no grasps of {ycb_id}")
        return k

    def set_object_index(self, context: Context, k: int) -> None:
        """Replay ``database.objects[k]`` in this Context, from its first grasp."""
        if not 0 <= k < len(self._rows) or self._rows[k].size == 0:
            raise HapticDrakeError(f"the test database has no grasps of object index {k}")
        context.get_mutable_abstract_parameter(self._object).set_value(int(k))
        context.SetDiscreteState(self._state, np.array([-1.0, 0.0, 0.0]))

    def set_object_yaw(self, context: Context, yaw: float) -> None:
        """Where the object lies before the first grasp (rad; the default is 0)."""
        context.SetDiscreteState(self._state, np.array([-1.0, 0.0, float(yaw)]))

    def _value(self, context: Context, index: int) -> float:
        return float(context.get_discrete_state(self._state).get_value()[index])

    def _update(self, context: Context, state: DiscreteValues) -> None:
        _, count, object_yaw = context.get_discrete_state(self._state).get_value()
        k = context.get_abstract_parameter(self._object).get_value()
        action = self._commanded_action(context)
        found = self._by_action.get((k, action))
        if found is None:
            have = sorted(a for kk, a in self._by_action if kk == k)
            raise HapticDrakeError(
                f"the test database has no grasps of {self._db.objects[k]} with action "
                f"{action} (it has actions {', '.join(map(str, have))})")
        rows, relative = found
        row = nearest(rows, relative, self._command.Eval(context)[0] - object_yaw)
        yaw = object_yaw if self._still else np.radians(self._db.object_yaw_deg[row])
        state.set_value(self._state, np.array([row, count + 1, yaw]))

    def _calc_hand_yaw(self, context: Context, output: Any) -> None:
        row, _, yaw = context.get_discrete_state(self._state).get_value()
        relative = 0.0 if row < 0 else np.radians(
            self._db.yaw_deg[int(row)] - self._db.object_yaw_deg[int(row)])
        output.SetAtIndex(0, float(wrap_angle(yaw + relative)) if row >= 0 else 0.0)

    def _commanded_action(self, context: Context) -> int:
        if not self._action.HasValue(context):
            return 0
        value = float(self._action.Eval(context)[0])
        if not value.is_integer() or value < 0:
            raise HapticDrakeError(f"grasp_action must be a whole action index >= 0, got {value!r}")
        return int(value)

    def _action_of_last(self, context: Context) -> float:
        row = int(self._value(context, 0))
        return 0.0 if row < 0 else float(self._row_actions[row])

    def _calc_hand(self, context: Context, output: AbstractValue) -> None:
        row = int(self._value(context, 0))
        output.set_value(HandReading() if row < 0 else reading_of_row(self._db, row))

    def _calc_contacts(self, context: Context, output: AbstractValue) -> None:
        row = int(self._value(context, 0))
        if row < 0:
            output.set_value(FingerContacts())
            return
        db = self._db
        # Copies: a downstream system must never be able to write into the database.
        output.set_value(FingerContacts(db.position[row].copy(), db.normal[row].copy(),
                                        db.force[row].copy(), db.valid[row].copy()))
