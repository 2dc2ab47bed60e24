"""Wall time per grasp cycle per object (median over yaws) and real-time factor with
hydroelastic contact and with point contact, their three-finger rates, how far point
contact moves the contacts from the hydroelastic ones, the share of contacts on the
object's surface (the rules of tests/support/surface.py), and (optionally) the contact
change when the plant step is halved.

    python -m benchmarks.bench_grasp                          # all objects, 8 yaws
    python -m benchmarks.bench_grasp --objects mug --yaws 0,90 --step-halved

Run from the repository root, as a module (it uses the tests' surface check).

Prints a Markdown table (copied into benchmarks/README.md with the machine and date).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import platform
import statistics
import time

import numpy as np

from haptic_drake.catalog import OBJECT_SET_HELP, ObjectInfo, resolve_objects
from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import GraspOutcome, GraspPose
from haptic_drake.sim.grasp import GraspRunner

from tests.support.grasp_compare import contact_differences, on_surface

HYDROELASTIC = GraspConfig().scene.plant.contact_model


def _config(contact_model: str = HYDROELASTIC, step_scale: float = 1.0) -> GraspConfig:
    config = GraspConfig()
    config.scene.plant.contact_model = contact_model
    config.scene.plant.time_step *= step_scale
    config.scene.hand.period *= step_scale
    return config


def _time_cycles(runner: GraspRunner, yaws: list[float]) -> tuple[list[float], list[GraspOutcome]]:
    walls, outcomes = [], []
    for yaw in yaws:
        outcomes.append(runner.run(GraspPose(yaw_deg=yaw), full_cycle=True))
        walls.append(runner.last_wall_time)
    return walls, outcomes




def _median_max(values: np.ndarray) -> str:
    return f"{np.median(values):.1f} / {values.max():.1f}" if values.size else "-"


def _row(info: ObjectInfo, yaws: list[float], step_halved: bool) -> str:
    start = time.perf_counter()
    hydro = GraspRunner(info.ycb_id, _config())
    build = time.perf_counter() - start
    walls, outcomes = _time_cycles(hydro, yaws)
    point_walls, point_outcomes = _time_cycles(GraspRunner(info.ycb_id, _config("point")), yaws)
    wall, point_wall = statistics.median(walls), statistics.median(point_walls)
    ok = sum(o.status == "ok" for o in outcomes)
    point_ok = sum(o.status == "ok" for o in point_outcomes)
    shift, turn = contact_differences(outcomes, point_outcomes)
    row = (f"| {info.ycb_id} | {build:.2f} | {wall:.2f} | {hydro.config.cycle.duration / wall:.2f} | "
           f"{ok}/{len(yaws)} | {point_wall:.2f} | {wall / point_wall:.1f}x | {point_ok}/{len(yaws)} | "
           f"{_median_max(shift)} | {_median_max(turn)} | {on_surface(info.ycb_id, outcomes)} | "
           f"{on_surface(info.ycb_id, point_outcomes)} |")
    if step_halved:
        halved = GraspRunner(info.ycb_id, _config(step_scale=0.5))
        fine = [halved.run(GraspPose(yaw_deg=y), full_cycle=False) for y in yaws]
        h_shift, h_turn = contact_differences(outcomes, fine)
        row += f" {h_shift.max():.2f} / {h_turn.max():.2f} |"
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", default="paper5", help=OBJECT_SET_HELP)
    parser.add_argument("--yaws", default="0,45,90,135,180,225,270,315")
    parser.add_argument("--step-halved", action="store_true",
                        help="also rerun at half the plant step and report the contact change")
    args = parser.parse_args()
    yaws = [float(y) for y in args.yaws.split(",")]
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, python "
          f"{platform.python_version()}, drake {importlib.metadata.version('drake')}")
    print(f"yaws: {yaws}; full cycle {GraspConfig().cycle.duration:.3f} s simulated; "
          f"plant step {GraspConfig().scene.plant.time_step:g} s\n")
    header = ("| object | build s | hydroelastic wall s / cycle (median) | real-time factor | "
              "all 3 fingers | point wall s / cycle | speed-up | point all 3 fingers | "
              "point vs hydroelastic shift mm, median / max | turn deg, median / max | "
              "on surface: hydroelastic | point |")
    rule = "|---" * 12 + "|"
    if args.step_halved:
        header += " step halved: max shift mm / max turn deg |"
        rule += "---|"
    print(header)
    print(rule)
    for info in resolve_objects(args.objects):
        print(_row(info, yaws, args.step_halved), flush=True)


if __name__ == "__main__":
    main()
