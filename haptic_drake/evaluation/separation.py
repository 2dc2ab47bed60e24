"""Which actions separate which near-twins: the evidence one grasp gives, per action.

From the active strategies' predictions (:mod:`haptic_drake.exploration.predictions`:
the likelihood of each hypothesis's recorded grasp at every ring candidate, with fresh
noise), the separation of objects a and b by action x is the mean over the action's yaws
of the log-likelihood ratio one grasp gives for the true object, both ways round::

    S(a, b | x) = mean_phi in x [log P(Z_a(phi)|a) - log P(Z_a(phi)|b)
                                 + log P(Z_b(phi)|b) - log P(Z_b(phi)|a)] / 2

in nats per grasp (0: the action cannot tell them apart; the belief moves by about
``exp(S)`` per grasp). Read from recorded grasps only; ``python -m
haptic_drake.evaluation.separation RING.npz [--method M] [--likelihood L]`` prints it for
every near-twin pair of :mod:`haptic_drake.evaluation.groups` in the ring.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from haptic_drake.exploration.strategies import PosePredictions


def action_separation(predictions: PosePredictions, a: int, b: int) -> dict[int, float]:
    """``{action: S(a, b | action)}`` (nats per grasp) for object indices a and b."""
    L = np.clip(predictions.likelihood, 1e-300, None)
    both = 0.5 * (np.log(L[:, a, a]) - np.log(L[:, a, b]) + np.log(L[:, b, b]) - np.log(L[:, b, a]))
    actions = predictions.candidates.actions
    return {int(x): float(both[actions == x].mean()) for x in np.unique(actions)}


def separation_rows(predictions: PosePredictions, objects: Sequence[str],
                    pairs: Sequence[tuple[str, str]], names: Sequence[str] | None = None
                    ) -> list[list[Any]]:
    """Rows ``[object a, object b, S per action ...]`` for the given pairs."""
    actions = [int(x) for x in np.unique(predictions.candidates.actions)]
    names = list(names) if names else [f"action {x}" for x in actions]
    rows: list[list[Any]] = [["object_a", "object_b", *(names[x] if x < len(names) else
                                                        f"action {x}" for x in actions)]]
    for first, second in pairs:
        s = action_separation(predictions, objects.index(first), objects.index(second))
        rows.append([first, second, *(round(s[x], 4) for x in actions)])
    return rows


def twin_pairs(objects: Sequence[str]) -> list[tuple[str, str]]:
    """Every pair of objects within one near-twin group, once."""
    from haptic_drake.evaluation.groups import groups_in

    pairs: dict[tuple[str, str], None] = {}
    for members in groups_in(objects).values():
        for pair in itertools.combinations(members, 2):
            pairs[pair] = None
    return list(pairs)


def main(argv: list[str] | None = None) -> int:
    from haptic_drake.data import load
    from haptic_drake.recognition import Recognizer
    from haptic_drake.recognition.config import load_recognition_config
    from haptic_drake.exploration.predictions import predict_pose_likelihoods
    from haptic_drake.recognition.observations import action_names

    parser = argparse.ArgumentParser(prog="python -m haptic_drake.evaluation.separation",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("ring", help="a ring grasp database (every object, every action)")
    parser.add_argument("--method", default="PN")
    parser.add_argument("--likelihood", default="naive_bayes")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    db = load(args.ring, check=False)
    config = load_recognition_config(method=args.method, likelihood=args.likelihood)
    recognizer = Recognizer.train(db, config, seed=args.seed)
    predictions = predict_pose_likelihoods(recognizer, db, seed=args.seed)
    rows = separation_rows(predictions, recognizer.objects, twin_pairs(recognizer.objects),
                           action_names(db))
    for row in rows:
        print(",".join(map(str, row)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
