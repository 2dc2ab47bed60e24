"""Where to grasp next: passive, active (paper Eq. 6-7) and information gain (pure numpy).

The trained poses are the L hand yaws of the training ring, relative to the object (with
several actions, every (yaw, action) pair of the ring is a candidate, and the strategies
score the candidates exactly as they score yaws).
Active strategies need to know that relative yaw (the hand-object pose), and a
prediction of what each pose would show: :class:`PosePredictions` holds, for every pose
phi, every hypothesis h (the object that might be in the hand) and every object o, the
likelihood P(Z(phi) | o) of the grasp Z(phi) that h gives at phi, computed from h's
recorded training grasp at phi with fresh noise.

Reading of the paper's Eq. 6-7: with o' and o'' the two most likely objects,
``phi' = argmax_phi P(Z(phi)|o') - P(Z(phi)|o'')`` where Z(phi) is the grasp predicted
under the leading hypothesis o' (the paper grasps to confirm its best guess): the pose
at which o''s own grasp would best tell o' from o''.

Greedy-trap guard: a pose already visited is not chosen again until every pose has been
(with the vote-ratio likelihood at high noise, a greedy rule can otherwise keep choosing
the one pose whose evidence misleads, and march to a wrong object or run out of budget).

Misses (``allowed``, from :func:`allowed_by_misses` and :func:`allowed_by_risk`): where a
run counts the grasps each action gave with fewer than two fingers on the object, only
the candidates of the least-missed actions are chosen from, and among those only the
ones the training grasps do not predict to miss the likely objects (every candidate
while nothing rules one out, so the draws are the same as without).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from haptic_drake.errors import ConfigError

STRATEGIES = ("passive", "active", "infogain")


def validate_strategy(name: str) -> None:
    if name not in STRATEGIES:
        raise ConfigError(f"unknown exploration {name!r}; choose one of {', '.join(STRATEGIES)}")


@dataclass(frozen=True)
class GraspCandidates:
    """The grasps a strategy chooses among: candidate c is hand yaw ``yaws[c]`` (relative
    to the object, rad) with action ``actions[c]`` (an index into the action set shared
    by every object). A ring database of A actions gives A x L candidates, action-major."""

    yaws: np.ndarray
    actions: np.ndarray

    def __post_init__(self) -> None:
        if np.shape(self.yaws) != np.shape(self.actions) or np.ndim(self.yaws) != 1:
            raise ValueError(f"grasp candidates: yaws {np.shape(self.yaws)} and actions "
                             f"{np.shape(self.actions)} must be one flat list each")


@dataclass(frozen=True)
class PosePredictions:
    """``likelihood[phi, h, o]``: P(Z(phi) | o) for the grasp hypothesis h gives at
    candidate phi (a yaw, and an action: ``actions[phi]``, all 0 when None)."""

    yaws: np.ndarray
    """(L,) trained hand yaws relative to the object, radians."""
    likelihood: np.ndarray
    """(L, M, M), each ``likelihood[phi, h]`` summing to 1 over o."""
    actions: np.ndarray | None = None
    """(L,) action index of each candidate; None: every candidate is action 0."""

    def __post_init__(self) -> None:
        L, M = self.yaws.size, self.likelihood.shape[1]
        if self.likelihood.shape != (L, M, M):
            raise ValueError(f"pose predictions: likelihood {self.likelihood.shape}, "
                             f"expected ({L}, {M}, {M})")
        if self.actions is not None and np.shape(self.actions) != (L,):
            raise ValueError(f"pose predictions: actions {np.shape(self.actions)}, expected ({L},)")

    @property
    def candidates(self) -> GraspCandidates:
        actions = np.zeros(self.yaws.size, dtype=np.int64) if self.actions is None else (
            np.asarray(self.actions, dtype=np.int64))
        return GraspCandidates(np.asarray(self.yaws, dtype=float), actions)


def allowed_by_misses(actions: np.ndarray, misses: np.ndarray) -> np.ndarray | None:
    """The candidates a run may choose from after ``misses[a]`` grasps of action ``a``
    gave fewer than two fingers on the object: those of the least-missed actions (an
    action that missed is not chosen again while another missed less; when every action
    has missed as often, all are tried again). None: all of them (nothing missed more)."""
    misses = np.asarray(misses, dtype=float)
    fewest = misses[np.asarray(actions, dtype=np.int64)] == misses.min()
    return None if fewest.all() else fewest


def allowed_by_risk(risk: np.ndarray, bound: float,
                    allowed: np.ndarray | None = None) -> np.ndarray | None:
    """Among ``allowed`` (None: all), the candidates whose predicted chance of a miss
    ``risk`` (the belief-weighted share of trained objects whose recorded grasp there
    had fewer than two fingers) is at most ``bound``; when none is, the least risky.
    None: all of them."""
    pool = np.ones(np.size(risk), dtype=bool) if allowed is None else np.asarray(allowed, bool)
    risk = np.asarray(risk, dtype=float)
    ok = pool & (risk <= max(bound, float(risk[pool].min())) + 1e-12)
    return None if ok.all() else ok


def candidates(visits: np.ndarray, allowed: np.ndarray | None = None) -> np.ndarray:
    """Poses allowed next: the least-visited ones (no pose twice before all once) among
    ``allowed`` (a boolean mask; None: every pose)."""
    pool = np.arange(visits.size) if allowed is None else np.flatnonzero(allowed)
    seen = visits[pool]
    return pool[seen == seen.min()]


def passive(visits: np.ndarray, rng: np.random.Generator,
            allowed: np.ndarray | None = None) -> int:
    """Paper Eq. 5: a trained pose uniformly at random (repeats allowed, as the paper),
    among ``allowed`` (None: every pose; one draw either way)."""
    if allowed is None:
        return int(rng.integers(visits.size))
    pool = np.flatnonzero(allowed)
    return int(pool[rng.integers(pool.size)])


def _best(score: np.ndarray, allowed: np.ndarray, rng: np.random.Generator) -> int:
    """Highest score among allowed poses; ties broken at random (symmetric objects)."""
    s = score[allowed]
    ties = allowed[np.flatnonzero(s >= s.max() - 1e-12)]
    return int(ties[rng.integers(ties.size)])


def active(
    belief: np.ndarray, predictions: PosePredictions, visits: np.ndarray,
    rng: np.random.Generator, allowed: np.ndarray | None = None,
) -> int:
    """Paper Eq. 6-7: maximise P(Z(phi)|o') - P(Z(phi)|o'') under hypothesis o'."""
    top, second = np.argsort(-np.asarray(belief), kind="stable")[:2]
    L = predictions.likelihood
    score = L[:, top, top] - L[:, top, second]
    return _best(score, candidates(visits, allowed), rng)


def expected_entropy(belief: np.ndarray, likelihood: np.ndarray) -> np.ndarray:
    """``(L,)`` expected entropy of the posterior after a grasp at each pose, the
    hypothesis h drawn from the belief: sum_h b_h H(b * P(Z(phi)_h | .))."""
    posterior = belief[None, None, :] * likelihood  # (L, h, o)
    posterior /= posterior.sum(axis=2, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -np.nansum(np.where(posterior > 0, posterior * np.log(posterior), 0.0), axis=2)
    return h @ belief


def infogain(
    belief: np.ndarray, predictions: PosePredictions, visits: np.ndarray,
    rng: np.random.Generator, allowed: np.ndarray | None = None,
) -> int:
    """The pose with the largest expected information gain (least expected entropy)."""
    belief = np.asarray(belief, dtype=float)
    return _best(-expected_entropy(belief, predictions.likelihood), candidates(visits, allowed),
                 rng)


def choose_pose(
    strategy: str, belief: np.ndarray, predictions: PosePredictions | None,
    visits: np.ndarray, rng: np.random.Generator, allowed: np.ndarray | None = None,
) -> int:
    """The next trained pose index, among ``allowed`` (None: any). The first grasp is
    always random (paper IV-C)."""
    if strategy == "passive" or visits.sum() == 0:
        return passive(visits, rng, allowed)
    if predictions is None:
        raise ConfigError(f"exploration {strategy!r} needs pose predictions")
    rule = active if strategy == "active" else infogain
    return rule(belief, predictions, visits, rng, allowed)
