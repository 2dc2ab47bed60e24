"""The pose from touch in the physics loop: grasps, errors and the yaw error of passive,
active and infogain with the object's yaw from the pose sensor and from touch.

    nice python benchmarks/bench_pose_physics.py --seeds 3 --between shuffle keep \\
        --out docs/results/pose_physics/results.json

One training (the recognizer, the pose predictions and the pose table, from ``--train``,
default the committed ycb20 ring) serves every loop; per (between, pose source, strategy,
object) one physics loop is built (``touch``: without the ObjectYawSensor) and run for
each seed with ``--between``. ``shuffle`` puts the object down at a new random yaw
before every grasp, so the pose belief expects that (``moved`` 1); ``keep`` leaves it
where the last grasp left it. Writes every trial and a summary per cell as JSON and
prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from haptic_drake.catalog import resolve_object
from haptic_drake.diagrams.from_files import pose_config_for
from haptic_drake.data import load
from haptic_drake.data.defaults import default_path, YCB20_RING
from haptic_drake.diagrams.physics import PhysicsLoopRunner, build_physics_loop_diagram
from haptic_drake.diagrams.training import train_recognition
from haptic_drake.fileio import atomic_write_text
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.recognition.pose_classifier import train_pose_table
from haptic_drake.recognition.pose_stats import error_stats

STRATEGIES = ("passive", "active", "infogain")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", nargs="+", default=["mug", "foam_brick", "sugar_box"])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--budget", type=int, default=10)
    ap.add_argument("--between", nargs="+", default=["shuffle"])
    ap.add_argument("--sources", nargs="+", default=["sensor", "touch"])
    ap.add_argument("--strategies", nargs="+", default=list(STRATEGIES))
    ap.add_argument("--train", type=Path, action="append")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    train = args.train or [default_path(YCB20_RING)]
    dbs = [load(p, check=False) for p in train]
    config = RecognitionConfig()
    recognizer, predictions, yaws = train_recognition(dbs, config, "active")
    table = train_pose_table(recognizer, dbs)
    objects = [resolve_object(o).ycb_id for o in args.objects]
    trials, cells = [], []
    for between in args.between:
        pose_config = pose_config_for(between)
        for source in args.sources:
            for strategy in args.strategies:
                rows = []
                for obj in objects:
                    parts = build_physics_loop_diagram(
                        recognizer, obj, strategy, None if strategy == "passive" else predictions,
                        config.threshold, yaws, pose_table=table, pose_source=source,
                        pose_config=pose_config, between=between)
                    runner = PhysicsLoopRunner(parts)
                    for seed in range(args.seeds):
                        start = time.perf_counter()
                        t = runner.run(seed=seed, budget=args.budget)
                        row = {"between": between, "source": source, "strategy": strategy,
                               "object": obj, "seed": seed, "grasps": t.grasps,
                               "decision": t.decided_object, "correct": t.correct,
                               "yaw_estimate_deg": t.yaw_estimate_deg,
                               "object_yaw_deg": t.object_yaw_deg,
                               "yaw_period_deg": t.yaw_period_deg,
                               "yaw_error_deg": t.yaw_error_deg,
                               "wall_s": round(time.perf_counter() - start, 2)}
                        rows.append(row)
                        print(json.dumps(row), flush=True)
                trials += rows
                n = len(rows)
                cells.append({"between": between, "source": source, "strategy": strategy,
                              "trials": n,
                              "avg_grasps": round(float(np.mean([r["grasps"] for r in rows])), 3),
                              "error_pct": round(100.0 * sum(not r["correct"] for r in rows) / n, 1),
                              "yaw_error_deg": error_stats([r["yaw_error_deg"] for r in rows])})
    print("\n| between | pose | strategy | trials | avg grasps | error % | yaw err median / p90 deg |")
    print("|---|---|---|---|---|---|---|")
    for c in cells:
        y = c["yaw_error_deg"]
        print(f"| {c['between']} | {c['source']} | {c['strategy']} | {c['trials']} | "
              f"{c['avg_grasps']:.2f} | {c['error_pct']:.1f} | {y['median']} / {y['p90']} |")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out, json.dumps({
            "command": "python benchmarks/bench_pose_physics.py " + " ".join(
                [f"--objects {' '.join(args.objects)}", f"--seeds {args.seeds}",
                 f"--budget {args.budget}", f"--between {' '.join(args.between)}",
                 f"--sources {' '.join(args.sources)}",
                 f"--strategies {' '.join(args.strategies)}",
                 *[f"--train {p}" for p in (args.train or [])]]),
            "train": [str(Path(p).name) for p in train], "cells": cells, "trials": trials},
            indent=1) + "\n")


if __name__ == "__main__":
    main()
