"""The cheap levers of issue 18 (section 2), against today's defaults, in one interleaved run.

Variants (each a change of today's config, ``--list``): the rigid table with feet under
the rigid objects (compliant ones keep their own geometry), the plant step 1/256 s (and
the hand driver with it), the settled read, the fingers' hydroelastic resolution, and
their combinations. For every object and yaw the variants' grasps run back to back in an
order shuffled with ``--seed`` (the same machine load for all); per variant: the median
wall time, its ratio to ``today``, how far the contacts moved from today's (mm / deg),
the contacts on the surface and all three fingers touching. Convergence: a variant at the
1/256 s step is compared with the same variant at today's 1/512 s (its step halved), run
in the same loop; ``--halved`` also reruns the 1/512 s variants at 1/1024 s (untimed).

Then, per object (``--costs``): the diagram build time (a ``GraspRunner``: once per object
per worker in a sweep), and what one grasp spends outside the physics: the Context reset
and ``Simulator.Initialize`` (timed alone, 20 times).

    python -m benchmarks.bench_cheap_levers                              # ycb20, yaws 0,120,240
    python -m benchmarks.bench_cheap_levers --objects mug,foam_brick --yaws 0 --variants today,step256
    python -m benchmarks.bench_cheap_levers --list

Run from the repository root. Prints Markdown tables (copied into benchmarks/README.md
with the machine, date and load).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import os
import platform
import random
import statistics
import time
from collections.abc import Callable

import numpy as np

from haptic_drake.catalog import resolve_objects
from haptic_drake.config import GraspConfig, SettleConfig
from haptic_drake.contact_types import GraspPose
from haptic_drake.sim.grasp import GraspRunner

from tests.support.grasp_compare import contact_differences, on_surface

from benchmarks.bench_physics_levers import Cell, interleaved_cells
from benchmarks.bench_physics_levers import _combined as _both


def _rigid_table(c: GraspConfig) -> None:
    """rigid table; the feet (on by default) under the rigid objects"""
    c.scene.table.hydroelastic_modulus = math.inf


def _step256(c: GraspConfig) -> None:
    """plant step and hand driver period 1/256 s (today 1/512 s)"""
    c.scene.plant.time_step = 1.0 / 256.0
    c.scene.hand.period = 1.0 / 256.0


def _settle(c: GraspConfig) -> None:
    """the settled read (cycle.settle defaults), 0.6875 s at the latest"""
    c.cycle.settle = SettleConfig()


def _hand_hint(c: GraspConfig) -> None:
    """the hand's compliant cylinders at a 20 mm resolution hint"""
    c.scene.hand_resolution_hint = 0.02


VARIANTS: dict[str, Callable[[GraspConfig], None]] = {
    "today": lambda c: None,
    "rigid_table": _rigid_table,
    "step256": _step256,
    "settle": _settle,
    "hand_hint": _hand_hint,
    "rigid_table+step256": _both(_rigid_table, _step256),
    "step256+settle": _both(_step256, _settle),
    "rigid_table+step256+settle": _both(_rigid_table, _step256, _settle),
}
VARIANTS["today"].__doc__ = "today's defaults (feet on the compliant table, step 1/512 s, fixed read)"
DEFAULT_VARIANTS = ("today", "rigid_table", "step256", "settle", "rigid_table+step256",
                    "step256+settle", "rigid_table+step256+settle")
HALVED_BY = {"step256": "today", "rigid_table+step256": "rigid_table",
             "step256+settle": "settle", "rigid_table+step256+settle": "rigid_table+settle"}
"""A 1/256 s variant -> the variant that is it with the step halved (run in the loop)."""
VARIANTS["rigid_table+settle"] = _both(_rigid_table, _settle)


def variant_config(name: str, step_scale: float = 1.0) -> GraspConfig:
    config = GraspConfig()
    VARIANTS[name](config)
    config.scene.plant.time_step *= step_scale
    config.scene.hand.period *= step_scale
    return config


def _max(a: np.ndarray) -> float:
    return float(a.max()) if a.size else float("nan")


def _pair(a: Cell, b: Cell) -> str:
    s, t = contact_differences(a.outcomes, b.outcomes)
    return f"{_max(s):.2f} / {_max(t):.2f}"


def _costs(objects: list[str], repeats: int) -> None:
    print("\n| object | build GraspRunner s | Context reset ms | Simulator.Initialize ms | "
          "grasp s (today) |")
    print("|---|---|---|---|---|", flush=True)
    for obj in objects:
        start = time.perf_counter()
        runner = GraspRunner(obj)
        build = time.perf_counter() - start
        resets, inits = [], []
        for k in range(repeats):
            pose = GraspPose(yaw_deg=float(k))
            start = time.perf_counter()
            runner._reset(pose)
            resets.append(time.perf_counter() - start)
            start = time.perf_counter()
            runner.simulator.Initialize()
            inits.append(time.perf_counter() - start)
        runner.run(GraspPose(yaw_deg=0.0), full_cycle=False)
        print(f"| {obj} | {build:.3f} | {1e3 * statistics.median(resets):.2f} | "
              f"{1e3 * statistics.median(inits):.2f} | {runner.last_wall_time:.3f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", default="ycb20")
    parser.add_argument("--yaws", default="0,120,240")
    parser.add_argument("--variants", default=",".join(DEFAULT_VARIANTS))
    parser.add_argument("--halved", action="store_true",
                        help="also rerun the 1/512 s variants at 1/1024 s (untimed)")
    parser.add_argument("--costs", action="store_true",
                        help="also time the diagram build, Context reset and Initialize")
    parser.add_argument("--no-levers", action="store_true", help="only --costs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--list", action="store_true")
    args = parser.parse_args()
    if args.list:
        for name, fn in VARIANTS.items():
            print(f"{name:28s} {fn.__doc__.strip()}")
        return
    names = args.variants.split(",")
    for n in names:
        if n not in VARIANTS:
            parser.error(f"unknown variant {n}; --list shows them")
    for n in list(names):  # the halved twins of the 1/256 s variants run in the loop too
        twin = HALVED_BY.get(n)
        if twin and twin not in names:
            names.append(twin)
    yaws = [float(y) for y in args.yaws.split(",")]
    objects = [info.ycb_id for info in resolve_objects(args.objects)]
    rng = random.Random(args.seed)
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
          f"{platform.python_version()}, drake {importlib.metadata.version('drake')}; load "
          f"average {os.getloadavg()[0]:.2f} at start; yaws {yaws}; seed {args.seed}\n")
    if not args.no_levers:
        _levers(objects, names, yaws, rng, args.halved)
    if args.costs:
        _costs(objects, 20)
    print(f"\nload average {os.getloadavg()[0]:.2f} at the end")


def _levers(objects: list[str], names: list[str], yaws: list[float], rng: random.Random,
            halved: bool) -> None:
    cells: dict[tuple[str, str], Cell] = {}
    print("| object | variant | wall s (median) | vs today | all 3 | on surface | "
          "vs today mm / deg | step halved mm / deg |")
    print("|---" * 8 + "|", flush=True)
    for obj in objects:
        for n, cell in interleaved_cells(obj, names, yaws, rng, variant_config).items():
            cells[n, obj] = cell
        twins: dict[str, Cell] = {}
        if halved:
            for n in names:
                if variant_config(n).scene.plant.time_step == 1.0 / 512.0:
                    r = GraspRunner(obj, variant_config(n, step_scale=0.5))
                    twins[n] = Cell(outcomes=[r.run(GraspPose(yaw_deg=y), full_cycle=False)
                                              for y in yaws])
        base = cells["today", obj]
        for n in names:
            c = cells[n, obj]
            wall = statistics.median(c.walls)
            twin = cells.get((HALVED_BY.get(n, ""), obj)) or twins.get(n)
            ok = sum(o.status == "ok" for o in c.outcomes)
            print(f"| {obj} | {n} | {wall:.3f} | {statistics.median(base.walls) / wall:.2f}x | "
                  f"{ok}/{len(c.outcomes)} | {on_surface(obj, c.outcomes)} | "
                  f"{_pair(base, c) if n != 'today' else '-'} | "
                  f"{_pair(c, twin) if twin else '-'} |", flush=True)
    count = len(objects) * len(yaws)
    totals = {n: sum(sum(cells[n, o].walls) for o in objects) for n in names}
    print("\n| variant | what | mean wall s / grasp | vs today | worst vs today mm / deg | "
          "worst step halved mm / deg |")
    print("|---|---|---|---|---|---|")
    for n in names:
        moved = [contact_differences(cells["today", o].outcomes, cells[n, o].outcomes) for o in objects]
        worst = (max(_max(s) for s, _ in moved), max(_max(t) for _, t in moved))
        halved_txt = "-"
        if n in HALVED_BY and HALVED_BY[n] in names:
            h = [contact_differences(cells[n, o].outcomes, cells[HALVED_BY[n], o].outcomes)
                 for o in objects]
            halved_txt = f"{max(_max(s) for s, _ in h):.2f} / {max(_max(t) for _, t in h):.2f}"
        print(f"| {n} | {VARIANTS[n].__doc__.strip()} | {totals[n] / count:.3f} | "
              f"{totals['today'] / totals[n]:.2f}x | "
              f"{'-' if n == 'today' else f'{worst[0]:.2f} / {worst[1]:.2f}'} | {halved_txt} |")


if __name__ == "__main__":
    main()
