"""ExplorationController: belief in, the next grasp's hand yaw and action out."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from haptic_drake.contact_types import FingerContacts
from haptic_drake.exploration.strategies import (
    GraspCandidates,
    PosePredictions,
    allowed_by_misses,
    allowed_by_risk,
    choose_pose,
    validate_strategy,
)
from haptic_drake.errors import ConfigError
from haptic_drake.seeds import validate_seed


class ExplorationController(LeafSystem):
    """Chooses the next grasp pose with a strategy (passive, active, infogain).

    Input ports:
        belief (M): the classifier's belief.
        object_yaw (1): the object's yaw about the vertical axis in the world (rad), from
            a pose sensor; active strategies turn their relative pose into a hand yaw with
            it. Optional: unconnected means 0 (passive needs no pose).
        pose_belief (M * Y): only with ``yaw_classes`` Y > 0, optional: the belief over
            (object, object yaw class) (a PoseBeliefClassifier's); when connected, active
            and infogain score each hand yaw expected over it
            (:mod:`haptic_drake.exploration.pose_aware`) instead of using ``object_yaw``.
        contacts, grasp_count (1): only with ``avoid_misses``: the contacts of the last
            grasp read and the grasps read so far (a station's); a grasp with fewer than
            two valid fingers is a miss of the action it was commanded with, and only
            the least-missed actions are chosen from (:func:`allowed_by_misses`), and
            with a ``miss_table`` among them the candidates whose belief-weighted chance
            of a miss is at most ``miss_risk`` (:func:`allowed_by_risk`). Unconnected:
            nothing counts as a miss.
    Output ports:
        grasp_yaw (1): hand yaw for the next grasp, world frame (rad).
        pose_index (1): the trained pose chosen (index into the ring; with several
            actions, into the candidates, action-major).
        grasp_action (1): the action of the next grasp (an index into the action set, as
            a double; 0 when there is one action).
    State (discrete): [pose index, grasp yaw, grasps commanded, action]; visits (L) per
        candidate (indices and counts: exact in doubles, as they stay far below 2**53);
        with ``avoid_misses``, [the last grasp checked for a miss, misses per action].
    Context parameter (abstract): the seed, a Python int (exact at any size).
    Events: periodic discrete update every ``period`` s at ``offset``: choose the next
        pose (the first one at random). Also forced.
    Parameters: strategy name, the ring's relative yaws (L) or :class:`GraspCandidates`
        (yaws with actions) or full :class:`PosePredictions` (required by active and
        infogain). Every candidate (yaw, action) is a pose to the strategies: passive
        draws one uniformly, active and infogain score each. ``avoid_misses``: count what
        each action's grasps measured (above), for a run in which a missed grasp has
        pushed the object away (``keep``); ``miss_table`` (C, M): whether object m's
        training grasp at candidate c had fewer than two fingers
        (:func:`~haptic_drake.exploration.predictions.ring_misses`), ``miss_risk`` the
        largest chance of a miss chosen.
    """

    def __init__(
        self, strategy: str, num_objects: int,
        yaws: np.ndarray | GraspCandidates | None = None,
        predictions: PosePredictions | None = None, period: float = 1.0, offset: float = 0.0,
        yaw_classes: int = 0, avoid_misses: bool = False,
        miss_table: np.ndarray | None = None, miss_risk: float = 0.05,
    ):
        super().__init__()
        validate_strategy(strategy)
        if strategy != "passive" and predictions is None:
            raise ConfigError(f"exploration {strategy!r} needs pose predictions (a ring database)")
        self._strategy = strategy
        self._predictions = predictions
        if predictions is not None:
            yaws = predictions.candidates
        actions = None
        if isinstance(yaws, GraspCandidates):
            yaws, actions = yaws.yaws, yaws.actions
        self._yaws = np.asarray(yaws, dtype=float)
        if self._yaws.ndim != 1 or self._yaws.size == 0:
            raise ConfigError("exploration needs at least one trained pose")
        self._actions = (np.zeros(self._yaws.size) if actions is None
                         else np.asarray(actions, dtype=float))
        self._belief = self.DeclareVectorInputPort("belief", num_objects)
        self._object_yaw = self.DeclareVectorInputPort("object_yaw", 1)
        self._pose_belief = (self.DeclareVectorInputPort("pose_belief", num_objects * yaw_classes)
                             if yaw_classes > 0 else None)
        self._command = self.DeclareDiscreteState(np.zeros(4))  # [pose, yaw, commanded, action]
        self._seed = self.DeclareAbstractParameter(AbstractValue.Make(0))
        self._visits = self.DeclareDiscreteState(np.zeros(self._yaws.size))
        self._misses = None
        if avoid_misses:
            self._contacts = self.DeclareAbstractInputPort(
                "contacts", AbstractValue.Make(FingerContacts()))
            self._read_count = self.DeclareVectorInputPort("grasp_count", 1)
            self._misses = self.DeclareDiscreteState(np.zeros(1 + int(self._actions.max()) + 1))
        self._miss_table, self._miss_risk = None, float(miss_risk)
        if avoid_misses and miss_table is not None:
            table = np.asarray(miss_table, dtype=float)
            if table.shape != (self._yaws.size, num_objects):
                raise ConfigError(f"miss table {table.shape}, expected "
                                  f"({self._yaws.size}, {num_objects}): candidates x objects")
            self._miss_table = table
        deps = {self.discrete_state_ticket(self._command)}
        self.DeclareVectorOutputPort("grasp_yaw", 1, self._calc_yaw, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("pose_index", 1, self._calc_index, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "grasp_action", 1,
            lambda c, out: out.SetAtIndex(0, c.get_discrete_state(self._command).get_value()[3]),
            prerequisites_of_calc=deps)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)

    @property
    def strategy(self) -> str:
        return self._strategy

    @property
    def yaws(self) -> np.ndarray:
        return self._yaws.copy()

    @property
    def actions(self) -> np.ndarray:
        """The action index of each candidate (all 0 with one action)."""
        return self._actions.astype(np.int64)

    def set_seed(self, context: Context, seed: int) -> None:
        """Seed the exploration of this run (kept in the Context, as an exact int)."""
        context.get_mutable_abstract_parameter(self._seed).set_value(validate_seed(seed))

    def seed(self, context: Context) -> int:
        return context.get_abstract_parameter(self._seed).get_value()

    def misses(self, context: Context) -> np.ndarray:
        """Grasps of each action that gave fewer than two fingers so far (zeros without
        ``avoid_misses``)."""
        if self._misses is None:
            return np.zeros(int(self._actions.max()) + 1, dtype=np.int64)
        return context.get_discrete_state(self._misses).get_value()[1:].astype(np.int64)

    def _count_miss(self, context: Context, command: np.ndarray,
                    state: DiscreteValues) -> np.ndarray | None:
        """The candidates allowed after counting the last commanded grasp's miss, once it
        has been read (None: all)."""
        tally = context.get_discrete_state(self._misses).get_value().copy()
        commanded = command[2]
        if (commanded > tally[0] and self._read_count.HasValue(context)
                and self._contacts.HasValue(context)
                and self._read_count.Eval(context)[0] >= commanded):
            tally[0] = commanded  # that grasp is read: its contacts are the latched ones
            if self._contacts.Eval(context).num_valid < 2:
                tally[1 + int(command[3])] += 1
            state.set_value(self._misses, tally)
        allowed = allowed_by_misses(self._actions, tally[1:])
        if self._miss_table is None:
            return allowed
        belief = self._belief.Eval(context)
        risk = self._miss_table @ (belief / belief.sum())
        return allowed_by_risk(risk, self._miss_risk, allowed)

    def _update(self, context: Context, state: DiscreteValues) -> None:
        command = context.get_discrete_state(self._command).get_value()
        commanded = command[2]
        visits = context.get_discrete_state(self._visits).get_value()
        belief = self._belief.Eval(context)
        allowed = (self._count_miss(context, command, state) if self._misses is not None
                   else None)
        rng = np.random.default_rng([self.seed(context), int(commanded), 3])
        if (self._pose_belief is not None and self._pose_belief.HasValue(context)
                and self._strategy != "passive" and visits.sum() > 0):
            from haptic_drake.exploration.pose_aware import choose_under_pose_belief

            joint = self._pose_belief.Eval(context).reshape(belief.size, -1)
            k, yaw = choose_under_pose_belief(self._strategy, belief, self._predictions, visits,
                                              rng, joint, allowed)
        else:
            k = choose_pose(self._strategy, belief, self._predictions, visits, rng, allowed)
            object_yaw = (self._object_yaw.Eval(context)[0]
                          if self._object_yaw.HasValue(context) else 0.0)
            yaw = float(np.mod(self._yaws[k] + object_yaw, 2.0 * np.pi))
        new_visits = visits.copy()
        new_visits[k] += 1
        state.set_value(self._command, np.array([k, yaw, commanded + 1, self._actions[k]]))
        state.set_value(self._visits, new_visits)

    def _calc_yaw(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._command).get_value()[1])

    def _calc_index(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._command).get_value()[0])
