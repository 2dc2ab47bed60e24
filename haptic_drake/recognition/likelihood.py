"""From one grasp's keys to P(Z | o), and the sequential Bayes update (paper Eq. 2-3).

Two likelihoods, selectable by name (``LikelihoodConfig.name``):

``votes``
    The paper's Eq. 2: ``P(Z|o) = votes_o / sum_i votes_i``, where ``votes_o`` adds up
    the training counts of the grasp's keys in object o's table. Mixed with a small
    uniform share (``floor``): one grasp with no vote for the true object must not zero
    its belief for ever.
``naive_bayes``
    Calibrated: each key is an observation with ``P(key|o) = (count_o(key) + s) /
    (total_o + s * (K + 1))`` (Laplace smoothing ``s`` over the K known keys plus one
    "unseen" key), so an unseen key costs every object the same small probability. The
    N samples of one grasp are noisy copies of one measurement, so their log-likelihood
    is tempered by ``evidence_per_grasp / N``: one grasp weighs as one observation, not N.

A method of several feature families (``PN+height``) has one key table per family, and
the families are taken as independent given the object: their likelihoods multiply
(:func:`combine_likelihoods`). With ``votes`` that is the product of the per-family vote
ratios, renormalised; with ``naive_bayes`` the sum of the per-family tempered
log-likelihoods (each family tempered on its own), normalised. A family without
evidence in a grasp (no usable key, no vote) is left out of the product.
"""

from __future__ import annotations

import numpy as np

from haptic_drake.recognition.config import LikelihoodConfig
from haptic_drake.recognition.tables import KeyTable


def vote_ratio(votes: np.ndarray, floor: float) -> np.ndarray | None:
    """The paper's Eq. 2 mixed with ``floor`` of uniform; None when nothing voted."""
    votes = np.asarray(votes, dtype=float)
    total = votes.sum()
    if total <= 0:
        return None
    return (1.0 - floor) * votes / total + floor / votes.size


def naive_bayes_log_likelihood(
    table: KeyTable, keys: np.ndarray, smoothing: float
) -> np.ndarray:
    """``(M,)`` sum over ``keys`` of log P(key | o), Laplace-smoothed."""
    counts = table.lookup(keys)
    denominator = table.totals + smoothing * (table.keys.size + 1)
    return np.log(counts + smoothing).sum(axis=0) - keys.size * np.log(denominator)


def grasp_likelihood(
    table: KeyTable, keys: np.ndarray, config: LikelihoodConfig, samples: int
) -> np.ndarray | None:
    """P(Z | o) over the table's objects for one grasp's usable ``keys`` (flat), summing
    to 1; None when the grasp carries no evidence (no usable key, or no vote at all)."""
    keys = np.asarray(keys, dtype=np.int64).ravel()
    if keys.size == 0:
        return None
    if config.name == "votes":
        return vote_ratio(table.votes(keys), config.floor)
    log_l = naive_bayes_log_likelihood(table, keys, config.smoothing)
    log_l *= config.evidence_per_grasp / max(samples, 1)
    p = np.exp(log_l - log_l.max())
    return p / p.sum()


def bayes_update(belief: np.ndarray, likelihood: np.ndarray | None) -> np.ndarray:
    """Paper Eq. 3: ``P(o|Z_t) = P(Z_t|o) P(o|Z_t-1) / normaliser``.

    A grasp without evidence (``None``), or one whose product vanishes or is not finite,
    leaves the belief as it was: the belief always sums to 1 and is never NaN.
    """
    belief = np.asarray(belief, dtype=float)
    if likelihood is None:
        return belief.copy()
    posterior = belief * np.asarray(likelihood, dtype=float)
    total = posterior.sum()
    if not np.isfinite(total) or total <= 0:
        return belief.copy()
    return posterior / total


def combine_likelihoods(likelihoods: list[np.ndarray | None]) -> np.ndarray | None:
    """The product of the families' P(Z | o) (each summing to 1), renormalised; families
    without evidence (None) are left out, None when none has any. One family is returned
    as it is. The product is taken in logs, so that many small factors cannot underflow."""
    present = [np.asarray(p, dtype=float) for p in likelihoods if p is not None]
    if not present:
        return None
    if len(present) == 1:
        return present[0]
    with np.errstate(divide="ignore"):
        log_l = np.sum([np.log(p) for p in present], axis=0)
    top = log_l.max()
    if not np.isfinite(top):
        return None  # every object ruled out by some family: no usable evidence
    p = np.exp(log_l - top)
    return p / p.sum()
