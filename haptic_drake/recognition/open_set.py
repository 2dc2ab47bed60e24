"""The reject option: a hypothesis "unknown" beside the known objects (open-set recognition).

Why: the belief is over the known objects only, so a grasp sequence of an object never
trained on ends with a belief of 0.99 for whichever known object comes closest. Here each
grasp also weighs "none of these" against the known objects, from the same key table.

The background model (measured against pooled key frequencies and the rate of unseen
keys, ``docs/recognition.md``, "Open set"): a known object ``o`` makes keys whose mean
log-probability under its own table is, typically, ``mu_o`` (the cross-entropy of its
training keys under its smoothed table: ``-log`` of its effective number of keys). The
unknown is a flat key density ``margin`` nats per key below that level: an object that
spreads its keys over ``e**margin`` times as many keys as ``o`` does, none of them ``o``'s
in particular. For one grasp with ``n`` keys whose per-key mean log-probability under
``o`` is ``m_o``, ``log P(Z | o) - log P(Z | unknown) = w (m_o - mu_o + margin)``, with
``w = evidence_per_grasp * n / samples`` (the tempering of the naive Bayes likelihood:
the noisy samples of one grasp are copies of one measurement). The unknown's ratio to the
known set takes the typical level of the objects that explain the grasp:
``log P(Z | unknown) = w (sum_o pi_o mu_o - margin)``, ``pi`` the posterior over the known
objects after the grasp (a flat level averaged under the prior instead favours "unknown"
for every box at the first grasp: the boxes' keys are spread, their ``mu`` is low). The evidence is computed from the table's smoothed key frequencies
whatever likelihood drives the belief (``votes`` or ``naive_bayes``), on its own noisy
samples of the grasp, so the belief over the known objects is bit for bit the one without
the reject option.

Summed over grasps it is ``A - margin * W`` (``A`` the ratios at margin 0, ``W`` the sum of
the weights), so the whole trajectory of ``P(unknown)`` at any margin follows from
``(A, W)``: the leave-one-out protocol draws its ROC from one run.

Decision (:func:`open_set_decision`): ``unknown`` (-2) once ``P(unknown)`` passes the
threshold; an object once its belief passes the threshold while ``P(unknown) < 1/2``;
else undecided (-1). The prior of "unknown" is that of one more object, ``1 / (M + 1)``.

No ``from __future__ import annotations`` here: pydrake's YAML reads :class:`OpenSetConfig`'s
real field types.
"""

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from haptic_drake.config_checks import check_fields
from haptic_drake.errors import ConfigError

if TYPE_CHECKING:
    from haptic_drake.recognition.tables import KeyTable

UNKNOWN = -2
"""The ``decision`` port's value for "none of the known objects"."""
UNDECIDED = -1
NAME_GATE = 0.5
"""An object is named only while "unknown" is not the more likely: ``P(unknown) < 1/2``."""
OPEN_SET_STREAM = 0x0BE25E7
"""Third word of the seed of the reject option's own noisy samples of a grasp (seed,
grasp number, this): the belief's samples stay what they are without it."""


@dataclass
class OpenSetConfig:
    """The reject option (off by default: measured in ``docs/recognition.md``)."""

    enabled: bool = False
    margin: float = 1.0
    """Nats per key (measured: docs/recognition.md) by which a grasp's mean key log-probability must fall below the best
    object's typical level to count for "unknown" (the reject threshold the ROC sweeps;
    larger: fewer rejects)."""
    evidence_per_grasp: float = 0.25
    """The tempering of one grasp's keys, as the naive Bayes likelihood's."""

    def validate(self) -> None:
        check_fields(self, "open_set")
        if not self.evidence_per_grasp > 0:
            raise ConfigError(
                f"open_set: evidence_per_grasp must be > 0, got {self.evidence_per_grasp}")


@dataclass(frozen=True)
class OpenSetModel:
    """What the reject option knows of a trained table: each object's typical per-key
    log-probability ``mu`` (M,), and the smoothing it is computed with."""

    mu: np.ndarray
    smoothing: float
    config: OpenSetConfig

    @classmethod
    def from_table(cls, table: "KeyTable", smoothing: float,
                   config: "OpenSetConfig | None" = None) -> "OpenSetModel":
        counts = table.counts.astype(float)
        totals = counts.sum(axis=0)
        log_p = np.log((counts + smoothing) / (totals + smoothing * (table.keys.size + 1)))
        mu = (counts / np.maximum(totals, 1.0) * log_p).sum(axis=0)
        return cls(mu, float(smoothing), config or OpenSetConfig(enabled=True))

    def evidence(self, table: "KeyTable", keys: np.ndarray, belief: np.ndarray,
                 samples: int) -> tuple[float, float] | None:
        """One grasp's ``(a, w)``: its log ratio of "unknown" to the known objects at
        margin 0, and its weight (the ratio at margin ``d`` is ``a - d * w``); None when
        the grasp has no usable key."""
        return combined_evidence([(self, table, keys)], belief, samples)

    def terms(self, table: "KeyTable", keys: np.ndarray,
              samples: int) -> tuple[np.ndarray, np.ndarray, float] | None:
        """One table's share of a grasp: ``w m`` (M,) (its tempered log P(Z | o)), ``w mu``
        (M,) and ``w``; None without a usable key."""
        keys = np.asarray(keys, dtype=np.int64).ravel()
        if keys.size == 0:
            return None
        counts = table.lookup(keys)
        denominator = table.totals + self.smoothing * (table.keys.size + 1)
        m = np.log(counts + self.smoothing).mean(axis=0) - np.log(denominator)
        w = self.config.evidence_per_grasp * keys.size / max(samples, 1)
        return w * m, w * self.mu, w


def combined_evidence(parts: "Sequence[tuple[OpenSetModel, KeyTable, np.ndarray]]",
                      belief: np.ndarray, samples: int) -> tuple[float, float] | None:
    """One grasp's ``(a, w)`` over several key tables (feature families, whose likelihoods
    multiply): ``log P(Z | o)`` and the background level add up over the parts, each
    part's model over its own table; None when no part has a usable key."""
    found = [t for t in (model.terms(table, keys, samples) for model, table, keys in parts)
             if t is not None]
    if not found:
        return None
    log_l = sum(t[0] for t in found)
    level = sum(t[1] for t in found)
    w = float(sum(t[2] for t in found))
    with np.errstate(divide="ignore"):
        joint = np.log(np.asarray(belief, dtype=float)) + log_l  # log b_o P(Z | o)
    top = joint.max()
    log_known = top + np.log(np.exp(joint - top).sum())  # log P(Z | known)
    posterior = np.exp(joint - log_known)
    return float(posterior @ level - log_known), w


def unknown_probability(evidence: float, weight: float, margin: float, objects: int) -> float:
    """``P(unknown | Z)`` from the summed evidence ``A`` and weight ``W`` at a margin,
    with the prior of one more object, ``1 / (objects + 1)``."""
    log_odds = -np.log(max(objects, 1)) + evidence - margin * weight
    return float(1.0 / (1.0 + np.exp(-log_odds))) if log_odds > -700 else 0.0


def open_set_decision(belief: np.ndarray, p_unknown: float, threshold: float) -> int:
    """-2 unknown once ``p_unknown`` passes the threshold; the most likely object once its
    belief passes the threshold while ``p_unknown < 1/2``; else -1."""
    if p_unknown > threshold:
        return UNKNOWN
    best = int(np.argmax(belief))
    return best if belief[best] > threshold and p_unknown < NAME_GATE else UNDECIDED


def decision_name(decision: int, objects: tuple[str, ...] | list[str]) -> str | None:
    """The decision as JSON gives it: an object id, ``"unknown"``, or None (undecided)."""
    if decision == UNKNOWN:
        return "unknown"
    return objects[decision] if decision >= 0 else None
