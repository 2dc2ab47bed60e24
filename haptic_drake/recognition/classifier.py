"""PPFClassifier: the belief over the known objects as discrete state (paper Eq. 3)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiscreteValues,
    EventStatus,
    LeafSystem,
)

from haptic_drake.contact_types import FingerContacts, HandReading
from haptic_drake.errors import HapticDrakeError
from haptic_drake.recognition.config import validate_threshold
from haptic_drake.recognition.features import MAX_ACTIONS
from haptic_drake.recognition.likelihood import bayes_update
from haptic_drake.recognition.open_set import (
    OPEN_SET_STREAM,
    OpenSetModel,
    combined_evidence,
    open_set_decision,
    unknown_probability,
)
from haptic_drake.recognition.recognizer import Recognizer
from haptic_drake.seeds import validate_seed

DEFAULT_POLL_PERIOD = 1.0 / 64.0
"""How often the classifier looks for a finished grasp (s): a multiple of the plant step."""


class GraspCountError(HapticDrakeError, RuntimeError):
    """The diagram around a :class:`PPFClassifier` breaks its contract: ``grasp_count``
    grew by more than one between two polls (the contacts of a grasp were replaced before
    the classifier could read them), went down, or is not a whole count."""


def decide(belief: np.ndarray, threshold: float) -> int:
    """Paper Eq. 4: the most likely object once its belief passes the threshold, else -1."""
    best = int(np.argmax(belief))
    return best if belief[best] > threshold else -1


class PPFClassifier(LeafSystem):
    """Turns each finished grasp's contacts into a Bayes update of the belief.

    Input ports:
        contacts: :class:`FingerContacts` (the ContactExtractor's or RecordedGraspSource's
            output), read only when a new grasp is reported.
        grasp_count (1): how many grasps the source has finished; the classifier updates
            once each time it grows. It must grow by one at a time between two polls (the
            contacts port holds only the last grasp's contacts): a jump by more, a count
            that goes down or one that is not whole raises :class:`GraspCountError`,
            naming the counts, instead of losing grasps.
        hand_reading: :class:`HandReading` of the grasp (what the hand knows beyond its
            contacts). Optional: required only when the method uses a hand-state family
            (``height``, ``joints``, ``palm``); an update without it then raises.
        grasp_action (1): the action index of the grasp (its keys carry it). Optional:
            unconnected means action 0.
    Output ports:
        belief (M): P(o | Z_1..t) over ``recognizer.objects`` (uniform before any grasp).
        decision (1): index of the decided object, -1 while no belief passes the threshold,
            -2 "unknown" (only with the reject option, ``config.open_set.enabled``: see
            :mod:`haptic_drake.recognition.open_set`).
        confidence (1): the largest belief.
        grasps_used (1): how many grasps the belief has consumed.
        grasps_ignored (1): how many of them had fewer than two valid fingers (no finger
            pair: the belief was left unchanged, whatever the method).
    State (discrete): belief (M); [grasps consumed, grasps ignored] (counts, exact in
        doubles).
    Context parameter (abstract): the noise seed, a Python int (exact at any size).
    Events: a periodic discrete update every ``poll_period`` s at ``poll_offset``: when
        ``grasp_count`` grew, draw N noisy samples of the contacts (seeded by the seed and
        the grasp number; the hand reading's from a stream of its own), key them per
        feature family, look them up, and apply Eq. 3. Also forced.
    Parameters: the trained :class:`Recognizer` and the threshold beta.
    Reject option (``recognizer.config.open_set``): a further output port
        unknown_belief (1), P(unknown | Z_1..t) (0 without the option), and discrete state
        [open-set evidence A, weight W] (zeros without it), summed from each grasp's own
        noisy samples (:mod:`haptic_drake.recognition.open_set`).
    """

    def __init__(
        self, recognizer: Recognizer, threshold: float | None = None,
        poll_period: float = DEFAULT_POLL_PERIOD, poll_offset: float = 0.0,
    ):
        super().__init__()
        self._recognizer = recognizer
        self._threshold = recognizer.config.threshold if threshold is None else float(threshold)
        validate_threshold(self._threshold)
        M = len(recognizer.objects)
        self._contacts = self.DeclareAbstractInputPort(
            "contacts", AbstractValue.Make(FingerContacts())
        )
        self._grasp_count = self.DeclareVectorInputPort("grasp_count", 1)
        self._hand = self.DeclareAbstractInputPort(
            "hand_reading", AbstractValue.Make(HandReading())
        )
        self._action = self.DeclareVectorInputPort("grasp_action", 1)
        self._belief = self.DeclareDiscreteState(np.full(M, 1.0 / M))
        self._counters = self.DeclareDiscreteState(np.zeros(2))  # [grasps used, ignored]
        self._seed = self.DeclareAbstractParameter(AbstractValue.Make(0))
        self.DeclareStateOutputPort("belief", self._belief)
        deps = {self.discrete_state_ticket(self._belief)}
        self.DeclareVectorOutputPort("decision", 1, self._calc_decision,
                                     prerequisites_of_calc={self.xd_ticket()})  # and open set
        self.DeclareVectorOutputPort(
            "confidence", 1, self._calc_confidence, prerequisites_of_calc=deps
        )
        self.DeclareVectorOutputPort(
            "grasps_used", 1, self._calc_grasps_used,
            prerequisites_of_calc={self.discrete_state_ticket(self._counters)},
        )
        self.DeclareVectorOutputPort(
            "grasps_ignored", 1,
            lambda c, out: out.SetAtIndex(0, self.grasps_ignored(c)),
            prerequisites_of_calc={self.discrete_state_ticket(self._counters)},
        )
        self.DeclarePeriodicDiscreteUpdateEvent(poll_period, poll_offset, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)
        self._declare_open_set(recognizer)

    @property
    def objects(self) -> tuple[str, ...]:
        return self._recognizer.objects

    @property
    def threshold(self) -> float:
        return self._threshold

    def set_seed(self, context: Context, seed: int) -> None:
        """Seed the recognition noise of this run (kept in the Context, as an exact int)."""
        context.get_mutable_abstract_parameter(self._seed).set_value(validate_seed(seed))

    def seed(self, context: Context) -> int:
        return context.get_abstract_parameter(self._seed).get_value()

    def belief(self, context: Context) -> np.ndarray:
        return context.get_discrete_state(self._belief).get_value().copy()

    def grasps_used(self, context: Context) -> int:
        return int(context.get_discrete_state(self._counters).get_value()[0])

    def grasps_ignored(self, context: Context) -> int:
        """Grasps consumed that had fewer than two valid fingers (belief unchanged)."""
        return int(context.get_discrete_state(self._counters).get_value()[1])

    def decision(self, context: Context) -> int:
        belief = context.get_discrete_state(self._belief).get_value()
        if self._open_set is None:
            return decide(belief, self._threshold)
        return open_set_decision(belief, self.unknown_belief(context), self._threshold)

    def _declare_open_set(self, recognizer: Recognizer) -> None:
        """The reject option's model (None when off), state and port."""
        open_set, smoothing = recognizer.config.open_set, recognizer.config.likelihood.smoothing
        self._open_set = {
            family: OpenSetModel.from_table(recognizer.family_table(family), smoothing, open_set)
            for family in recognizer.families
        } if open_set.enabled else None
        self._unknown = self.DeclareDiscreteState(np.zeros(2))  # [evidence A, weight W]
        self.DeclareVectorOutputPort(
            "unknown_belief", 1, self._calc_unknown,
            prerequisites_of_calc={self.discrete_state_ticket(self._unknown)})

    @property
    def open_set(self) -> dict[str, OpenSetModel] | None:
        """The reject option's background model of each feature family of the method (each
        over its own key table), None when the option is off."""
        return self._open_set

    def open_set_evidence(self, context: Context) -> tuple[float, float]:
        """The summed open-set evidence and weight ``(A, W)`` (zeros when off)."""
        a, w = context.get_discrete_state(self._unknown).get_value()
        return float(a), float(w)

    def unknown_belief(self, context: Context) -> float:
        """P(unknown | Z_1..t) at the configured margin; 0 without the reject option."""
        if self._open_set is None:
            return 0.0
        a, w = self.open_set_evidence(context)
        return unknown_probability(a, w, self._recognizer.config.open_set.margin, len(self.objects))

    def _update(self, context: Context, state: DiscreteValues) -> EventStatus:
        used = self.grasps_used(context)
        count = float(self._grasp_count.Eval(context)[0])
        if not count.is_integer():
            raise GraspCountError(f"PPFClassifier: grasp_count must be a whole number, got {count!r}")
        finished = int(count)
        if finished == used:
            return EventStatus.DidNothing()
        if finished < used:
            raise GraspCountError(
                f"PPFClassifier: grasp_count went down from {used} to {finished}: the source "
                "started over without the classifier (start both from one fresh Context)"
            )
        if finished > used + 1:
            raise GraspCountError(
                f"PPFClassifier: grasp_count went from {used} to {finished} between two "
                f"polls: the contacts of {finished - used - 1} grasp(s) before grasp "
                f"{finished} were never seen. "
                "Poll at least once per grasp (poll_period no longer than the source's "
                "grasp period, offset after its update)"
            )
        contacts = self._contacts.Eval(context)
        seed = self.seed(context)
        rng = np.random.default_rng([seed, finished])
        hand = None
        if self._recognizer.needs_hand:
            if not self._hand.HasValue(context):
                raise HapticDrakeError(
                    f"PPFClassifier: method {self._recognizer.config.features.method} needs "
                    "its hand_reading input port connected (a HandStateExtractor's, or the "
                    "station's hand.reading)")
            hand = self._hand.Eval(context)
        action = self._action_of(context)
        likelihood = self._recognizer.likelihood(
            contacts, rng, hand, action, np.random.default_rng([seed, finished, 1]))
        belief = context.get_discrete_state(self._belief).get_value()
        if self._open_set is not None:
            self._update_open_set(context, state, contacts, hand, finished, belief, action)
        state.set_value(self._belief, bayes_update(belief, likelihood))
        ignored = self.grasps_ignored(context) + int(np.count_nonzero(contacts.valid) < 2)
        state.set_value(self._counters, np.array([float(finished), float(ignored)]))
        return EventStatus.Succeeded()

    def _action_of(self, context: Context) -> int:
        if not self._action.HasValue(context):
            return 0
        value = float(self._action.Eval(context)[0])
        if not (value.is_integer() and 0 <= value < MAX_ACTIONS):
            raise HapticDrakeError(f"PPFClassifier: grasp_action must be a whole action index in "
                                   f"0..{MAX_ACTIONS - 1}, got {value!r}")
        return int(value)

    def _update_open_set(self, context: Context, state: DiscreteValues, contacts: FingerContacts,
                         hand: HandReading | None, finished: int, belief: np.ndarray,
                         action: int = 0) -> None:
        """Add the grasp's open-set evidence, from its own noisy samples (keyed by the
        grasp's action, as the tables are): each family's keys scored against that
        family's own background, the parts combined as the likelihoods are."""
        seed, r = self.seed(context), self._recognizer
        keys = r.family_keys(contacts, np.random.default_rng([seed, finished, OPEN_SET_STREAM]),
                             hand, action, np.random.default_rng([seed, finished, OPEN_SET_STREAM, 1]))
        found = combined_evidence(
            [(self._open_set[f], r.family_table(f), k) for f, k in keys.items()],
            belief, r.config.noise.samples)
        if found is not None:
            a, w = context.get_discrete_state(self._unknown).get_value()
            state.set_value(self._unknown, np.array([a + found[0], w + found[1]]))

    def _calc_unknown(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self.unknown_belief(context))

    def _calc_decision(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self.decision(context))

    def _calc_confidence(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._belief).get_value().max())

    def _calc_grasps_used(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self.grasps_used(context))
