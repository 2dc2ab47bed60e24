"""PoseBeliefClassifier: the object's yaw from touch, beside the PPFClassifier.

It keeps the belief over (object, object yaw) of :mod:`haptic_drake.recognition.pose_belief`
as discrete state and updates it once per finished grasp, with the same noisy samples
as the PPFClassifier (the same recognizer and seed stream) and the hand's yaw of that
grasp (the wrist's, which the robot knows). Its ``object_yaw`` output can take the place
of the :class:`~haptic_drake.sim.pose_sensor.ObjectYawSensor` at the
ExplorationController's ``object_yaw`` input (``--pose-source touch``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiscreteValues,
    EventStatus,
    LeafSystem,
)

from haptic_drake.contact_types import FingerContacts
from haptic_drake.recognition.classifier import DEFAULT_POLL_PERIOD, GraspCountError
from haptic_drake.recognition.pose_belief import (
    PoseBeliefConfig,
    predict,
    uniform_belief,
    update,
    yaw_estimates,
)
from haptic_drake.recognition.pose_tables import PoseTable, build_pose_table
from haptic_drake.recognition.recognizer import Recognizer, check_contacts
from haptic_drake.seeds import validate_seed

POSE_SOURCES = ("touch", "sensor")
"""Where the active strategies take the object's yaw from: the PoseBeliefClassifier
(``touch``) or the ObjectYawSensor / the replay's recorded yaw (``sensor``)."""


def validate_pose_source(name: str) -> None:
    from haptic_drake.errors import ConfigError

    if name not in POSE_SOURCES:
        raise ConfigError(f"unknown pose source {name!r}; choose one of {', '.join(POSE_SOURCES)}")


def train_pose_table(recognizer: Recognizer, train_dbs: Sequence[Any], seed: int = 0,
                     config: PoseBeliefConfig | None = None) -> PoseTable:
    """The pose table of ``recognizer``'s objects from the training databases (its keys
    and noise), as :func:`~haptic_drake.diagrams.training.train_recognition` trains the
    object table."""
    config = config or PoseBeliefConfig()
    c = recognizer.config
    return build_pose_table(train_dbs, recognizer.objects, c.features, c.noise, seed, config.table)


class PoseBeliefClassifier(LeafSystem):
    """Turns each finished grasp's contacts and hand yaw into an update of the belief over
    (object, object yaw).

    Input ports:
        contacts: :class:`FingerContacts` of the last grasp (as the PPFClassifier's).
        grasp_count (1): grasps finished; the belief updates once each time it grows by
            one (:class:`~haptic_drake.recognition.classifier.GraspCountError` otherwise).
        hand_yaw (1): the hand's yaw of that grasp (rad, world): the wrist's command, e.g.
            the ExplorationController's ``grasp_yaw``.
        grasp_action (1): optional; the action index of that grasp (as the
            PPFClassifier's ``grasp_action``: its keys carry it, as the pose table's
            training rows' do); unconnected: action 0.
        object_belief (M): optional; which object's yaw ``object_yaw`` gives (the most
            likely of this belief, e.g. the PPFClassifier's; unconnected: of this
            system's own marginal).
    Output ports:
        belief (M): the object marginal P(o | Z).
        object_yaw_estimate (M): per object the yaw estimate (rad, in [0, its symmetry
            period)); NaN for an object with one yaw class (a ball, a can).
        object_yaw_spread (M): per object the circular standard deviation of its yaw
            (rad, modulo the period); NaN where the estimate is.
        object_yaw (1): for the next grasp, the estimate of the most likely object (0
            where it has none), for the ExplorationController's ``object_yaw``.
        pose_belief (M * Y): for the next grasp, the belief over (object, yaw class t:
            yaw 2 pi t / Y), row-major, for the ExplorationController's ``pose_belief``.
        Both "for the next grasp": the belief mixed with a uniform yaw by ``moved`` (with
        ``moved`` 1 the yaw is unknown again; the 1-degree drift is left out, below what
        the choice of a ring pose resolves), where the estimate and spread ports say where
        the object lay at the last grasp.
        grasps_used (1): grasps the belief has consumed.
    State (discrete): the belief (M * Y, row-major over objects then yaw classes);
        [grasps consumed].
    Context parameter (abstract): the noise seed (a Python int), the PPFClassifier's.
    Events: periodic discrete update every ``poll_period`` s at ``poll_offset``; forced.
    Parameters: the recognizer (keys, noise), the :class:`PoseTable`, the
        :class:`PoseBeliefConfig`.
    """

    def __init__(self, recognizer: Recognizer, table: PoseTable,
                 config: PoseBeliefConfig | None = None,
                 poll_period: float = DEFAULT_POLL_PERIOD, poll_offset: float = 0.0):
        super().__init__()
        self._recognizer, self._table = recognizer, table
        self._config = config or PoseBeliefConfig()
        self._config.validate()
        if tuple(table.objects) != tuple(recognizer.objects):
            raise ValueError("pose table and recognizer know other objects")
        M, Y = len(table.objects), table.num_bins
        self._shape = (M, Y)
        self._contacts = self.DeclareAbstractInputPort(
            "contacts", AbstractValue.Make(FingerContacts()))
        self._grasp_count = self.DeclareVectorInputPort("grasp_count", 1)
        self._hand_yaw = self.DeclareVectorInputPort("hand_yaw", 1)
        self._action = self.DeclareVectorInputPort("grasp_action", 1)
        self._object_belief = self.DeclareVectorInputPort("object_belief", M)
        self._belief = self.DeclareDiscreteState(uniform_belief(table).ravel())
        self._counters = self.DeclareDiscreteState(np.zeros(1))
        self._seed = self.DeclareAbstractParameter(AbstractValue.Make(0))
        deps = {self.discrete_state_ticket(self._belief)}
        self.DeclareVectorOutputPort("belief", M, self._calc_marginal, prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("object_yaw_estimate", M, self._calc_estimate,
                                     prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("object_yaw_spread", M, self._calc_spread,
                                     prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "object_yaw", 1, self._calc_object_yaw,
            prerequisites_of_calc={*deps, self.discrete_state_ticket(self._counters),
                                   self._object_belief.ticket()})
        counted = {*deps, self.discrete_state_ticket(self._counters)}
        self.DeclareVectorOutputPort("pose_belief", M * Y, self._calc_next_belief,
                                     prerequisites_of_calc=counted)
        self.DeclareVectorOutputPort(
            "grasps_used", 1, lambda c, out: out.SetAtIndex(0, self.grasps_used(c)),
            prerequisites_of_calc={self.discrete_state_ticket(self._counters)})
        self.DeclarePeriodicDiscreteUpdateEvent(poll_period, poll_offset, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)

    @property
    def objects(self) -> tuple[str, ...]:
        return self._table.objects

    @property
    def table(self) -> PoseTable:
        return self._table

    @property
    def config(self) -> PoseBeliefConfig:
        return self._config

    def set_seed(self, context: Context, seed: int) -> None:
        context.get_mutable_abstract_parameter(self._seed).set_value(validate_seed(seed))

    def seed(self, context: Context) -> int:
        return context.get_abstract_parameter(self._seed).get_value()

    def joint_belief(self, context: Context) -> np.ndarray:
        """(M, Y) P(o, object yaw class | Z)."""
        return context.get_discrete_state(self._belief).get_value().reshape(self._shape).copy()

    def grasps_used(self, context: Context) -> int:
        return int(context.get_discrete_state(self._counters).get_value()[0])

    def next_belief(self, context: Context) -> np.ndarray:
        """(M, Y) the belief before the next grasp: mixed with a uniform yaw by ``moved``."""
        belief = self.joint_belief(context)
        if self._config.moved <= 0 or not self.grasps_used(context):
            return belief
        return predict(belief, self._table, replace(self._config, drift_deg=0.0))

    def estimates(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """(estimate (M,), spread (M,)) rad, as the output ports give them."""
        return yaw_estimates(self.joint_belief(context), self._table)

    def _update(self, context: Context, state: DiscreteValues) -> EventStatus:
        used = self.grasps_used(context)
        count = float(self._grasp_count.Eval(context)[0])
        if not count.is_integer() or count < used or count > used + 1:
            raise GraspCountError(
                f"PoseBeliefClassifier: grasp_count went from {used} to {count!r}: it must "
                "grow by one whole grasp between two polls")
        finished = int(count)
        if finished == used:
            return EventStatus.DidNothing()
        contacts = self._contacts.Eval(context)
        check_contacts(contacts)
        rng = np.random.default_rng([self.seed(context), finished])  # the PPFClassifier's
        action = (int(self._action.Eval(context)[0]) if self._action.HasValue(context)
                  else 0)
        keys = self._recognizer.sample_keys(contacts.position, contacts.normal,
                                            contacts.valid, rng, action)
        belief = update(self.joint_belief(context), self._table, keys,
                        float(self._hand_yaw.Eval(context)[0]), self._config, first=used == 0)
        state.set_value(self._belief, belief.ravel())
        state.set_value(self._counters, np.array([float(finished)]))
        return EventStatus.Succeeded()

    def _calc_marginal(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.joint_belief(context).sum(axis=1))

    def _calc_estimate(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.estimates(context)[0])

    def _calc_spread(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.estimates(context)[1])

    def _most_likely(self, context: Context) -> int:
        if self._object_belief.HasValue(context):
            return int(np.argmax(self._object_belief.Eval(context)))
        return int(np.argmax(self.joint_belief(context).sum(axis=1)))

    def _calc_next_belief(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.next_belief(context).ravel())

    def _calc_object_yaw(self, context: Context, output: BasicVector) -> None:
        best = self._most_likely(context)
        estimate = yaw_estimates(self.next_belief(context), self._table)[0][best]
        output.SetAtIndex(0, 0.0 if np.isnan(estimate) else float(estimate))
