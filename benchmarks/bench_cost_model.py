"""The cost model's coefficients (docs/scaling.md, issue 18 section 5).

Measured here, on synthetic training sets of N objects (N = 20, 100, 1000 by default):
the key-table build time and its memory, one Bayes update (the likelihood of one grasp
and the product) and one replay grasp through the Drake replay diagram. The synthetic
objects are the committed ycb20 ring's 20 objects at ``--yaws`` yaws each, copied with
their contacts scaled by 1 + 1 % per copy about the palm origin (so every copy makes its
own keys, with the real key statistics); the first 20 keep their names, so a trial on
the mug runs among N - 1 other objects. Also: the database bytes per grasp of the
committed files.

    python benchmarks/bench_cost_model.py                     # N = 20,100,1000; 36 yaws
    python benchmarks/bench_cost_model.py --objects 20,100 --yaws 72

Run from the repository root. Prints Markdown tables (docs/scaling.md has them with the
machine and load).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from haptic_drake.data import GraspDatabase, load
from haptic_drake.data.database import ARRAY_FIELDS
from haptic_drake.data.defaults import YCB20_RING, default_path
from haptic_drake.diagrams import make_replay
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.recognition.likelihood import bayes_update

from bench_recognition import median_time  # benchmarks/ is on the path when run as a script

ROOT = Path(__file__).resolve().parents[1]


def synthetic_ring(base: GraspDatabase, num_objects: int, num_yaws: int) -> GraspDatabase:
    """``num_objects`` objects from the 20 of ``base``, ``num_yaws`` yaws each (a ring)."""
    step = len(base.rows_of(base.objects[0])) // num_yaws
    parts, names = [], []
    for k in range(num_objects):
        source = base.objects[k % len(base.objects)]
        copy = k // len(base.objects)
        names.append(source if copy == 0 else f"syn{k:05d}_{source}")
        rows = base.rows_of(source)[::step][:num_yaws]
        fields = {f: getattr(base, f)[rows].copy() for f in ARRAY_FIELDS}
        fields["position"] *= 1.0 + 0.01 * copy
        fields["object_index"][:] = k
        parts.append(fields)
    joined = {f: np.concatenate([p[f] for p in parts]) for f in ARRAY_FIELDS}
    meta = {**base.metadata, "pose_set": f"ring:{num_yaws}"}
    return GraspDatabase(objects=tuple(names), metadata=meta, **joined)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", default="20,100,1000")
    parser.add_argument("--yaws", type=int, default=36)
    parser.add_argument("--trials", type=int, default=3, help="replay trials (budget 50 each)")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
          f"{platform.python_version()}; load average {os.getloadavg()[0]:.2f} at start\n")

    print("| database | grasps | bytes on disk | bytes / grasp |")
    print("|---|---|---|---|")
    for path in sorted((ROOT / "data").glob("*.npz")):
        n = len(load(path, check=False))
        size = path.stat().st_size
        print(f"| {path.name} | {n} | {size} | {size / n:.0f} |")

    base = load(default_path(YCB20_RING), check=False)
    config = RecognitionConfig()
    print(f"\nrecognition config: method {config.features.method}, likelihood "
          f"{config.likelihood.name}, {config.noise.samples} noisy samples per grasp; "
          f"{args.yaws} yaws per object\n")
    print("| objects | grasps | table build s | build / grasp | keys | table MB (keys + counts) | "
          "peak Python MB while building | Bayes update ms | replay grasp ms (passive) |")
    print("|---|---|---|---|---|---|---|---|---|", flush=True)
    row = int(base.rows_of("025_mug")[0])
    for num in (int(x) for x in args.objects.split(",")):
        db = synthetic_ring(base, num, args.yaws)
        tracemalloc.start()
        start = time.perf_counter()
        recognizer = Recognizer.train(db, config)
        build = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        table = recognizer.table
        mb = (table.keys.nbytes + table.counts.nbytes) / 1e6
        contacts = base.outcome(row).contacts
        rng = np.random.default_rng(0)
        belief = np.full(num, 1.0 / num)
        update = median_time(lambda: bayes_update(belief, recognizer.likelihood(contacts, rng)), 50)
        replay = make_replay([db], db, config, "passive", threshold=1 - 1e-15).runner
        grasps, start = 0, time.perf_counter()
        for seed in range(args.trials):
            grasps += replay.run("mug", seed=seed, budget=50).grasps
        per_grasp = (time.perf_counter() - start) / grasps
        print(f"| {num} | {len(db)} | {build:.2f} | {1e3 * build / len(db):.3f} ms | "
              f"{table.keys.size} | {mb:.1f} | {peak:.0f} | {1e3 * update:.3f} | "
              f"{1e3 * per_grasp:.2f} |", flush=True)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    print(f"\nmax RSS of the run {rss:.0f} MB; load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    sys.exit(main())
