"""The measured approach policy against the per-object approaches (issue 19 §1-2).

For every object of a set (default ycb20) and every variant, grasps at ``--yaws`` hand
yaws (0, 45, ...): the three-finger and two-finger rates and the wall time per grasp
(database grasp: read, no release). Variants:

- ``per-object``: today's approaches keyed by YCB id (``config._default_approaches``),
  the fixed read;
- ``NAME``: the measured policy with one candidate action (spread, above_top), the
  fixed read;
- ``NAME+settle``: the same with the settled read (``cycle: {hold_time: 0.125,
  settle: {}}``).

Work goes to ``--workers`` processes, one task per (object, variant), interleaved so
that machine load falls on every variant alike.

    python benchmarks/bench_approach_policy.py --workers 2 --yaws 8
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

CANDIDATES = {  # name: (spread_deg, above_top m)
    "spread0": (0.0, 0.045),
    "spread30": (30.0, 0.045),
    "tripod": (60.0, 0.045),
    "low": (0.0, 0.025),
    "low30": (30.0, 0.025),
}
SETTLED = ("spread0", "tripod")


def variant_config(variant: str):
    from haptic_drake.config import GraspAction, GraspConfig, SettleConfig, per_object_approaches

    config = GraspConfig()
    name, _, read = variant.partition("+")
    if name == "per-object":
        scene = dataclasses.replace(config.scene, approaches=per_object_approaches())
    else:
        spread, above = CANDIDATES[name]
        scene = dataclasses.replace(config.scene, actions=[GraspAction(name, spread, above)])
    cycle = config.cycle
    if read == "settle":
        cycle = dataclasses.replace(cycle, hold_time=0.125, settle=SettleConfig())
    return dataclasses.replace(config, scene=scene, cycle=cycle)


def run_task(object_id: str, variant: str, yaws: int) -> dict:
    from haptic_drake.contact_types import GraspPose
    from haptic_drake.sim.grasp import GraspRunner

    runner = GraspRunner(object_id, variant_config(variant))
    valid, walls, reads = [], [], []
    for k in range(yaws):
        outcome = runner.run(GraspPose(360.0 * k / yaws), full_cycle=False)
        valid.append(int(outcome.contacts.num_valid))
        walls.append(runner.last_wall_time)
        reads.append(outcome.read_time if outcome.read_time is not None
                     else runner.config.cycle.read_time)
    valid = np.array(valid)
    return {"object": object_id, "variant": variant, "three": int(np.sum(valid == 3)),
            "two": int(np.sum(valid == 2)), "n": yaws, "wall": float(np.mean(walls)),
            "read": float(np.mean(reads))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="ycb20")
    parser.add_argument("--yaws", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--variants", default=",".join(
        ["per-object", *CANDIDATES, *(f"{v}+settle" for v in SETTLED)]))
    parser.add_argument("--json", help="write the rows here too")
    args = parser.parse_args()
    from haptic_drake.catalog import resolve_objects

    objects = [o.ycb_id for o in resolve_objects(args.objects)]
    variants = args.variants.split(",")
    tasks = [(o, v) for o in objects for v in variants]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
        rows = list(pool.map(run_task, *zip(*tasks), [args.yaws] * len(tasks)))
    elapsed = time.perf_counter() - start
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    by = {(r["object"], r["variant"]): r for r in rows}
    print("| object | " + " | ".join(variants) + " |")
    print("|---|" + "---|" * len(variants))
    for o in objects:
        cells = [f"{by[o, v]['three']}/{by[o, v]['two']}" for v in variants]
        print(f"| {o} | " + " | ".join(cells) + " |")
    n = args.yaws * len(objects)
    print("| **3-finger / 2-finger of %d** | " % n + " | ".join(
        f"{sum(by[o, v]['three'] for o in objects)}/{sum(by[o, v]['two'] for o in objects)}"
        for v in variants) + " |")
    print("| wall s / grasp (mean) | " + " | ".join(
        f"{np.mean([by[o, v]['wall'] for o in objects]):.3f}" for v in variants) + " |")
    print("| read s (mean) | " + " | ".join(
        f"{np.mean([by[o, v]['read'] for o in objects]):.3f}" for v in variants) + " |")
    print(f"total {elapsed:.0f} s on {args.workers} workers, {len(tasks) * args.yaws} grasps")


if __name__ == "__main__":
    main()
