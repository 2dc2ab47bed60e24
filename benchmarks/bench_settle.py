"""Settle, then read (issue 18, section 1): the settled read against the fixed read.

For every object and yaw, the same grasp twice, interleaved (fixed first or settled
first, shuffled with ``--seed``) so that both see the same machine load: with the
default fixed read (``cycle.read_time``) and with ``cycle.settle`` (the read when the
hand's joints and the finger forces have come to rest, the fixed time the upper bound).
Per object: the settled read times, the largest contact shift (mm) and normal turn (deg)
between the two reads (the convergence bar is 1 mm / 1 deg), and the wall times.

    python -m benchmarks.bench_settle                            # ycb20, yaws 0,90,180,270
    python -m benchmarks.bench_settle --objects mug,foam_brick --yaws 0,45
    python -m benchmarks.bench_settle --joint-speed 0.1 --force-rate 20 --checks 2
    python -m benchmarks.bench_settle --hold-time 0.125 --yaws 0,180   # fixed read at 0.75 s

Run from the repository root. Prints a Markdown table (copied into benchmarks/README.md
with the machine, date and load).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import platform
import random
import statistics
import time

import numpy as np

from haptic_drake.catalog import resolve_objects
from haptic_drake.config import GraspConfig, SettleConfig
from haptic_drake.contact_types import GraspPose
from haptic_drake.sim.grasp import GraspRunner

from tests.support.grasp_compare import contact_differences


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", default="ycb20")
    parser.add_argument("--yaws", default="0,90,180,270")
    parser.add_argument("--seed", type=int, default=0)
    d = SettleConfig()
    parser.add_argument("--joint-speed", type=float, default=d.joint_speed)
    parser.add_argument("--force-rate", type=float, default=d.force_rate)
    parser.add_argument("--checks", type=int, default=d.checks)
    parser.add_argument("--hold-time", type=float, default=None,
                        help="cycle.hold_time of both configs (s; a later fixed read, and the "
                        "settled read's upper bound)")
    args = parser.parse_args()
    settle = SettleConfig(joint_speed=args.joint_speed, force_rate=args.force_rate,
                          checks=args.checks)
    yaws = [float(y) for y in args.yaws.split(",")]
    rng = random.Random(args.seed)
    def base() -> GraspConfig:
        c = GraspConfig()
        if args.hold_time is not None:
            c.cycle.hold_time = args.hold_time
        return c

    fixed_time = base().cycle.read_time
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
          f"{platform.python_version()}, drake {importlib.metadata.version('drake')}; load "
          f"average {os.getloadavg()[0]:.2f} at start")
    print(f"yaws {yaws}; fixed read at {fixed_time:g} s; settle {settle}\n")
    print("| object | settled read s (min-max) | max shift mm / turn deg | wall fixed s | "
          "wall settled s | saved |")
    print("|---|---|---|---|---|---|", flush=True)
    totals = {"fixed": 0.0, "settled": 0.0}
    worst = (0.0, 0.0)
    reads: list[float] = []
    for info in resolve_objects(args.objects):
        settled_config = base()
        settled_config.cycle.settle = settle
        runners = {"fixed": GraspRunner(info.ycb_id, base()),
                   "settled": GraspRunner(info.ycb_id, settled_config)}
        outcomes = {k: [] for k in runners}
        walls = {k: [] for k in runners}
        for yaw in yaws:
            order = list(runners)
            rng.shuffle(order)
            for k in order:
                start = time.perf_counter()
                outcomes[k].append(runners[k].run(GraspPose(yaw_deg=yaw), full_cycle=False))
                walls[k].append(time.perf_counter() - start)
        shift, turn = contact_differences(outcomes["fixed"], outcomes["settled"])
        times = [o.read_time for o in outcomes["settled"]]
        reads += times
        s, t = (float(shift.max()) if shift.size else 0.0), (float(turn.max()) if turn.size else 0.0)
        worst = (max(worst[0], s), max(worst[1], t))
        for k in walls:
            totals[k] += sum(walls[k])
        wf, ws = statistics.median(walls["fixed"]), statistics.median(walls["settled"])
        statuses = "" if all(a.status == b.status for a, b in zip(*outcomes.values())) else " (status differs)"
        print(f"| {info.ycb_id} | {min(times):.4f}-{max(times):.4f} | {s:.2f} / {t:.2f}{statuses} | "
              f"{wf:.3f} | {ws:.3f} | {1 - ws / wf:+.0%} |", flush=True)
    n = len(reads)
    print(f"\nall: settled read mean {np.mean(reads):.4f} s (fixed {fixed_time:g} s), "
          f"{sum(r < fixed_time for r in reads)}/{n} before the fixed time; worst shift "
          f"{worst[0]:.2f} mm, turn {worst[1]:.2f} deg; wall {totals['fixed'] / n:.3f} -> "
          f"{totals['settled'] / n:.3f} s/grasp ({totals['fixed'] / totals['settled']:.2f}x); "
          f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
