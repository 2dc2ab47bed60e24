"""When a recognition run stops: a decision or the grasp budget, one rule for every loop.

The replay runner, the physics runner and a user's own diagram stop on the same rule: after
each grasp the classifier has used, the run ends when it has decided (or, for the open-set
protocol, when ``until`` says) or when ``budget`` grasps are spent. :meth:`StopRule.monitor`
is the rule as a Simulator monitor for a diagram built by hand:

    simulator.set_monitor(StopRule(budget=30).monitor(loop.classifier))
    simulator.AdvanceTo(31 * station.schedule.period)   # returns early once decided
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pydrake.systems.framework import Context, EventStatus

from haptic_drake.errors import ConfigError
from haptic_drake.recognition.classifier import PPFClassifier


@dataclass(frozen=True)
class StopRule:
    """Stop on a decision (or ``until(classifier, its context)``) or after ``budget``
    grasps."""

    budget: int
    until: Callable[[PPFClassifier, Context], bool] | None = None

    def __post_init__(self) -> None:
        if self.budget < 1:
            raise ConfigError(f"budget must be >= 1 grasp, got {self.budget}")

    def done(self, classifier: PPFClassifier, context: Context) -> bool:
        """Whether the run ends now (``context``: the classifier's)."""
        decided = (classifier.decision(context) != -1 if self.until is None
                   else self.until(classifier, context))
        return bool(decided) or classifier.grasps_used(context) >= self.budget

    def monitor(self, classifier: PPFClassifier) -> Callable[[Context], EventStatus]:
        """The rule as a Simulator monitor on a root Context holding ``classifier``."""

        def stop(root_context: Context) -> EventStatus:
            if self.done(classifier, classifier.GetMyContextFromRoot(root_context)):
                return EventStatus.ReachedTermination(classifier, "decided or budget spent")
            return EventStatus.Succeeded()

        return stop
