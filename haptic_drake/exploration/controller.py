"""ExplorationController: belief in, the next grasp's hand yaw and action out."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from haptic_drake.exploration.strategies import (
    GraspCandidates,
    PosePredictions,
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
    Output ports:
        grasp_yaw (1): hand yaw for the next grasp, world frame (rad).
        pose_index (1): the trained pose chosen (index into the ring; with several
            actions, into the candidates, action-major).
        grasp_action (1): the action of the next grasp (an index into the action set, as
            a double; 0 when there is one action).
    State (discrete): [pose index, grasp yaw, grasps commanded, action]; visits (L) per
        candidate (indices and counts: exact in doubles, as they stay far below 2**53).
    Context parameter (abstract): the seed, a Python int (exact at any size).
    Events: periodic discrete update every ``period`` s at ``offset``: choose the next
        pose (the first one at random). Also forced.
    Parameters: strategy name, the ring's relative yaws (L) or :class:`GraspCandidates`
        (yaws with actions) or full :class:`PosePredictions` (required by active and
        infogain). Every candidate (yaw, action) is a pose to the strategies: passive
        draws one uniformly, active and infogain score each.
    """

    def __init__(
        self, strategy: str, num_objects: int,
        yaws: np.ndarray | GraspCandidates | None = None,
        predictions: PosePredictions | None = None, period: float = 1.0, offset: float = 0.0,
        yaw_classes: int = 0,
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

    def _update(self, context: Context, state: DiscreteValues) -> None:
        commanded = context.get_discrete_state(self._command).get_value()[2]
        visits = context.get_discrete_state(self._visits).get_value()
        belief = self._belief.Eval(context)
        rng = np.random.default_rng([self.seed(context), int(commanded), 3])
        if (self._pose_belief is not None and self._pose_belief.HasValue(context)
                and self._strategy != "passive" and visits.sum() > 0):
            from haptic_drake.exploration.pose_aware import choose_under_pose_belief

            joint = self._pose_belief.Eval(context).reshape(belief.size, -1)
            k, yaw = choose_under_pose_belief(self._strategy, belief, self._predictions, visits,
                                              rng, joint)
        else:
            k = choose_pose(self._strategy, belief, self._predictions, visits, rng)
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
