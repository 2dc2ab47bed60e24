"""Sweep the top-approach palm height per object: fraction of grasps with all three fingers
on the object, and how far the grasp moves the object (the evidence behind the default
``ApproachConfig`` heights, recorded in docs/grasp_tuning.md).

    python benchmarks/tune_approach.py --objects all --heights 0.12,0.13,0.14 --yaw-step 30
    python benchmarks/tune_approach.py --objects ycb20 --above 0.02,0.04 --yaw-step 45

An object without an entry in the config's ``approaches`` (a new object, before
``_default_approaches`` has it) starts from ``ApproachConfig()``: the grasp scene itself
refuses an object with no approach, so this script supplies one.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from haptic_drake.catalog import OBJECT_SET_HELP, resolve_objects
from haptic_drake.config import ApproachConfig, GraspConfig, load_config
from haptic_drake.contact_types import GraspPose
from haptic_drake.sim.grasp import GraspRunner


def _yaw_range(text: str) -> tuple[float, float]:
    """``START,STOP`` in degrees, START < STOP."""
    try:
        start, stop = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START,STOP in degrees, got {text!r}") from None
    if not start < stop:
        raise argparse.ArgumentTypeError(f"START must be below STOP, got {text!r}")
    return start, stop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", default="paper5", help=OBJECT_SET_HELP)
    parser.add_argument("--heights", default=None,
                        help="palm-surface heights (m) (default: each object's configured one)")
    parser.add_argument("--above", default=None,
                        help="instead of --heights: palm-surface heights above each object's top (m)")
    parser.add_argument("--palm-offset", type=float, default=None, help="palm offset toward F3 (m)")
    parser.add_argument("--config", default=None, help="GraspConfig YAML file to start from")
    parser.add_argument("--yaw-step", type=float, default=30.0)
    parser.add_argument("--yaw-range", default=(0.0, 360.0), type=_yaw_range,
                        help="START,STOP yaws (deg, STOP excluded): e.g. 30,61 for the diagonal "
                        "yaws of a box, which repeat every 90 deg")
    parser.add_argument("--spread-deg", type=float, default=None)
    args = parser.parse_args()
    yaw_start, yaw_stop = args.yaw_range
    yaws = np.arange(yaw_start, yaw_stop, args.yaw_step)
    print("| object | height (m) | spread (deg) | palm offset (m) | all 3 fingers | yaws missing a finger "
          "| object moved, mean / max (mm) | wall s per grasp |")
    print("|---|---|---|---|---|---|---|---|")
    for info in resolve_objects(args.objects):
        start = load_config(GraspConfig, path=args.config) if args.config else GraspConfig()
        base = start.scene.approaches.get(info.ycb_id, ApproachConfig())
        if args.above:
            heights = [round(info.height + float(a), 4) for a in args.above.split(",")]
        elif args.heights:
            heights = [float(h) for h in args.heights.split(",")]
        else:
            heights = [base.height]
        for height in heights:
            config = start
            approach = dataclasses.replace(base, height=height)
            if args.palm_offset is not None:
                approach = dataclasses.replace(approach, palm_offset=args.palm_offset)
            if args.spread_deg is not None:
                approach = dataclasses.replace(approach, spread_deg=args.spread_deg)
            approaches = dict(config.scene.approaches, **{info.ycb_id: approach})
            config = dataclasses.replace(
                config, scene=dataclasses.replace(config.scene, approaches=approaches))
            runner = GraspRunner(info.ycb_id, config)
            ok, missed, moved, walls = 0, [], [], []
            for yaw in yaws:
                outcome = runner.run(GraspPose(float(yaw)), full_cycle=False)
                walls.append(runner.last_wall_time)
                ok += outcome.status == "ok"
                if outcome.status != "ok":
                    missed.append(f"{yaw:g}")
                X_WO = runner.parts.scene.plant.EvalBodyPoseInWorld(
                    runner.parts.scene.plant.GetMyContextFromRoot(runner.simulator.get_context()),
                    runner.parts.scene.object_body)
                moved.append(1000 * np.linalg.norm(X_WO.translation()))
            print(f"| {info.ycb_id} | {height:.3f} | {approach.spread_deg:g} | {approach.palm_offset:g} "
                  f"| {ok}/{len(yaws)} | {' '.join(missed) or '-'} | "
                  f"{np.mean(moved):.1f} / {np.max(moved):.1f} | {np.median(walls):.2f} |", flush=True)


if __name__ == "__main__":
    main()
