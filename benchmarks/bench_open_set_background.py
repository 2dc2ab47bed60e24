"""Which background model for the reject option: measured leave-one-out, offline.

For every object k: the table without k, k's held-out grasps presented in seeded random
order (passive); beside it the full table and every object presented (the closed set).
Three models of "unknown" per grasp, each in the same sequential rule as the classifier
(``haptic_drake.recognition.open_set``: prior 1/(M+1), "unknown" once P > beta, an object
once its belief passes beta while P(unknown) < 1/2; the belief naive Bayes):

- ``pooled``: key frequencies pooled over all known objects (a universal background
  model), smoothed like the objects';
- ``unseen``: the pooled model plus a flat share for keys no table holds (the rate of
  unseen keys), ``P(k | U) = (1 - eps) pooled(k) + eps / V`` with V the keys' bins;
- ``typical`` (the one the classifier uses): a flat density ``margin`` nats per key below
  the typical key log-probability of the objects that explain the grasp.

    python benchmarks/bench_open_set_background.py --objects ycb20
    python benchmarks/bench_open_set_background.py --objects paper5
"""

from __future__ import annotations

import argparse

import numpy as np

from haptic_drake.data import load
from haptic_drake.data.defaults import test_paths_for, train_paths_for
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.open_set import open_set_decision, unknown_probability


def grasp_stats(recognizer, test, objects, seed=0):
    """Per object: per held-out grasp, the counts of one noisy sample's keys (n, M)."""
    rng = np.random.default_rng(seed)
    out = {}
    for o in objects:
        out[o] = [recognizer.table.lookup(recognizer.sample_keys(test.position[i], test.normal[i],
                                                                 test.valid[i], rng))
                  for i in test.rows_of(o)]
    return out


def log_unknown(kind, c, t, s, K, w, mu, post, margin, eps=0.1, bins=1e5):
    """log P(Z | unknown) of one grasp (counts c (n, M) of the kept objects)."""
    if kind == "typical":
        return w * (post @ mu - margin)
    pooled = (c.sum(1) + s) / (t.sum() + s * (K + 1))
    if kind == "unseen":
        pooled = (1 - eps) * pooled + eps / bins
    return w * np.log(pooled).mean()


def run(kind, margin, stats, table, s, samples, per_grasp, sequences, horizon, beta):
    objects = table.objects
    M = len(objects)
    res = {"loo": [], "known": []}
    for mode in ("known", "loo"):
        for k, o in enumerate(objects):
            keep = np.ones(M, bool)
            if mode == "loo":
                keep[k] = False
            c_all = table.counts[:, keep].astype(float)
            K = int((c_all.sum(1) > 0).sum())
            t = c_all.sum(0)
            den = t + s * (K + 1)
            mu = ((c_all / t) * np.log((c_all + s) / den)).sum(0)
            names = np.array(objects)[keep]
            for q in range(sequences):
                order = np.random.default_rng([q, k]).integers(0, len(stats[o]), horizon)
                b = np.full(keep.sum(), 1.0 / keep.sum())
                a = 0.0
                outcome, used = None, horizon
                for g, i in enumerate(order, start=1):
                    c = stats[o][i][:, keep].astype(float)
                    w = per_grasp * c.shape[0] / samples
                    m = np.log((c + s) / den).mean(0)
                    joint = np.log(b) + w * m
                    log_known = joint.max() + np.log(np.exp(joint - joint.max()).sum())
                    post = np.exp(joint - log_known)
                    a += log_unknown(kind, c, t, s, K, w, mu, post, margin) - log_known
                    b = post
                    d = open_set_decision(b, unknown_probability(a, 0.0, 0.0, keep.sum()), beta)
                    if d != -1:
                        outcome, used = ("unknown" if d == -2 else names[d]), g
                        break
                res[mode].append((o, outcome, used))
    return res


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--objects", default="paper5")
    p.add_argument("--sequences", type=int, default=20)
    p.add_argument("--horizon", type=int, default=60)
    args = p.parse_args()
    train = [load(x, check=False) for x in train_paths_for([args.objects])]
    test = load(test_paths_for([args.objects])["heldout"], check=False)
    recognizer = Recognizer.train(train)
    cfg = recognizer.config
    stats = grasp_stats(recognizer, test, recognizer.objects)
    print(f"{args.objects}: {args.sequences} sequences of up to {args.horizon} held-out grasps")
    print("| background | margin | left-out rejected | known rejected | known correct | "
          "known grasps |")
    print("|---|---|---|---|---|---|")
    for kind, margins in (("pooled", (0.0,)), ("unseen", (0.0,)),
                          ("typical", (0.5, 0.75, 1.0, 1.5))):
        for margin in margins:
            r = run(kind, margin, stats, recognizer.table, cfg.likelihood.smoothing,
                    cfg.noise.samples, cfg.open_set.evidence_per_grasp, args.sequences,
                    args.horizon, cfg.threshold)
            loo = np.mean([x == "unknown" for _, x, _ in r["loo"]])
            rej = np.mean([x == "unknown" for _, x, _ in r["known"]])
            ok = np.mean([x == o for o, x, _ in r["known"]])
            grasps = np.mean([g for _, _, g in r["known"]])
            print(f"| {kind} | {margin if kind == 'typical' else '-'} | {100 * loo:.1f} % | "
                  f"{100 * rej:.1f} % | {100 * ok:.1f} % | {grasps:.2f} |")


if __name__ == "__main__":
    main()
