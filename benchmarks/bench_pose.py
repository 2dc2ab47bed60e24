"""The pose belief's cost: one Bayes update over (object, object yaw) and the estimates.

    nice python benchmarks/bench_pose.py [--train data/grasps_ycb20_ring360.npz] [--grasps 200]

Trains the pose table on the ring (timed), then times, over ``--grasps`` held-out grasps
(keys sampled as the classifier samples them, not timed): the look-up and scatter of one
grasp's keys (``PoseTable.log_likelihood``), the whole update (predict, gather at the
hand yaw, multiply, normalise) and the yaw estimates of every object. Times are CPU times of this process (the machine is shared). Prints medians and
90th percentiles in ms.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from haptic_drake.data import load
from haptic_drake.data.defaults import YCB20_HELDOUT, YCB20_RING, default_path
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.recognition.pose_belief import (
    PoseBeliefConfig,
    uniform_belief,
    update,
    yaw_estimates,
)
from haptic_drake.recognition.pose_classifier import train_pose_table
from haptic_drake.recognition.recognizer import Recognizer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", type=Path, default=default_path(YCB20_RING))
    ap.add_argument("--test", type=Path, default=default_path(YCB20_HELDOUT))
    ap.add_argument("--grasps", type=int, default=200)
    args = ap.parse_args()
    ring, test = load(args.train, check=False), load(args.test, check=False)
    recognizer = Recognizer.train(ring, RecognitionConfig())
    start = time.process_time()
    table = train_pose_table(recognizer, [ring])
    build = time.process_time() - start
    M, Y = len(table.objects), table.num_bins
    print(f"pose table: {M} objects x {Y} yaw classes, {table.keys.size} keys, "
          f"{table.weights.size} entries; built in {build:.2f} s")
    rng = np.random.default_rng(0)
    config = PoseBeliefConfig()
    belief = uniform_belief(table)
    times: dict[str, list[float]] = {"look-up": [], "update": [], "estimates": []}
    for g in range(args.grasps):
        r = int(rng.integers(len(test)))
        keys = recognizer.sample_keys(test.position[r], test.normal[r], test.valid[r], rng)
        psi = float(rng.uniform(0.0, 2.0 * np.pi))
        t0 = time.process_time()
        table.log_likelihood(keys)
        t1 = time.process_time()
        belief = update(belief, table, keys, psi, config, first=g % 10 == 0)
        t2 = time.process_time()
        yaw_estimates(belief, table)
        t3 = time.process_time()
        for name, dt in zip(times, (t1 - t0, t2 - t1, t3 - t2)):
            times[name].append(1e3 * dt)
        if g % 10 == 9:
            belief = uniform_belief(table)
    for name, values in times.items():
        print(f"{name:>10}: median {np.median(values):.3f} ms, p90 "
              f"{np.percentile(values, 90):.3f} ms ({len(values)} grasps, {len(keys)} keys each)")


if __name__ == "__main__":
    main()
