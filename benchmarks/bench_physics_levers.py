"""Physics levers for a faster database grasp (issue 10, "physics twice as fast").

A database grasp runs the cycle up to the contact read (``GraspRunner.run(...,
full_cycle=False)``: 0.875 s simulated by default). For each lever (a config variant,
see ``VARIANTS``) and object, at every yaw: the wall time of that grasp, whether all
three fingers touch, the largest change of any finger's contact when the plant step (and
the hand driver's period) is halved (the convergence bar: 1 mm / 3 deg), the share of
contacts passing the surface check of the tests (``tests/support/surface.py``), and how
far the contacts moved from ``default`` (the physics before these levers, which every
variant starts from; ``today`` is the current defaults: feet on the compliant table, a
10 mm hint, the read at 0.6875 s).

The variants' grasps are interleaved (yaw by yaw, in an order shuffled with ``--seed``)
so that every variant sees the same machine load; the step-halved reruns are not timed.

    python -m benchmarks.bench_physics_levers                       # DEFAULT_VARIANTS, 5 objects, 8 yaws
    python -m benchmarks.bench_physics_levers --variants default,feet --objects mug --yaws 0,90
    python -m benchmarks.bench_physics_levers --variants default,today --objects ycb20 --yaws 0,90,180,270 --no-halved
    python -m benchmarks.bench_physics_levers --list

Run from the repository root, as a module (it uses the tests' surface check). Prints Markdown tables
(copied into benchmarks/README.md with the machine, date and load).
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
from dataclasses import dataclass, field

import numpy as np

from haptic_drake.catalog import resolve_objects
from haptic_drake.config import FeetConfig, GraspConfig
from haptic_drake.contact_types import GraspOutcome, GraspPose
from haptic_drake.sim.grasp import GraspRunner

from tests.support.grasp_compare import contact_differences, on_surface


def _feet(c: GraspConfig) -> None:
    """(a) rigid table, three 6 x 6 x 1.5 mm compliant feet under the rigid objects."""
    c.scene.table.hydroelastic_modulus = math.inf
    c.scene.table.object_feet = FeetConfig()


def _feet_compliant_table(c: GraspConfig) -> None:
    """(a') the compliant table, the same feet (compliant on compliant)."""
    c.scene.table.object_feet = FeetConfig()


def _point(c: GraspConfig) -> None:
    """(b) point contact everywhere."""
    c.scene.plant.contact_model = "point"


def _hand_hint(c: GraspConfig) -> None:
    """(c) the hand's compliant cylinders (fingertip caps 10 mm, palm 15 mm) at 20 mm."""
    c.scene.hand_resolution_hint = 0.02


def _object_hint(c: GraspConfig) -> None:
    """(c) a compliant object's hint at 10 mm (the baseball's tet mesh: 5 mm)."""
    c.scene.object_resolution_hint = 0.01


def _read(c: GraspConfig) -> None:
    """(d) read at 0.6875 s: close 0.625 s (was 0.75), hold 0.0625 s (was 0.125)."""
    c.cycle.close_time = 0.625
    c.cycle.hold_time = 0.0625


def _read_656(c: GraspConfig) -> None:
    """(d) read at 0.65625 s: close 0.625 s, hold 0.03125 s."""
    c.cycle.close_time = 0.625
    c.cycle.hold_time = 0.03125


def _read_625(c: GraspConfig) -> None:
    """(d) read at 0.625 s: close 0.5625 s, hold 0.0625 s."""
    c.cycle.close_time = 0.5625
    c.cycle.hold_time = 0.0625


def _period(c: GraspConfig) -> None:
    """(e) hand driver at 2 plant steps (halves the Python callbacks per step)."""
    c.scene.hand.period = 2 * c.scene.plant.time_step


def _combined(*levers: Callable[[GraspConfig], None]) -> Callable[[GraspConfig], None]:
    def apply(c: GraspConfig) -> None:
        for lever in levers:
            lever(c)
    apply.__doc__ = " + ".join(lever.__name__.strip("_") for lever in levers)
    return apply


VARIANTS: dict[str, Callable[[GraspConfig], None]] = {
    "default": lambda c: None,
    "feet": _feet,
    "feet_compliant_table": _feet_compliant_table,
    "point": _point,
    "hand_hint": _hand_hint,
    "object_hint": _object_hint,
    "read": _read,
    "period": _period,
    "feet+read": _combined(_feet, _read),
    "feet+object_hint": _combined(_feet, _object_hint),
    "feet+object_hint+read": _combined(_feet, _object_hint, _read),
    "feet_compliant_table+object_hint+read": _combined(_feet_compliant_table, _object_hint, _read),
    "feet_compliant_table+object_hint+read_656": _combined(_feet_compliant_table, _object_hint, _read_656),
    "feet_compliant_table+object_hint+read_625": _combined(_feet_compliant_table, _object_hint, _read_625),
}
DEFAULT_VARIANTS = ("default", "feet", "feet_compliant_table", "point", "object_hint", "read",
                    "feet+object_hint", "feet+object_hint+read", "feet_compliant_table+object_hint+read")
"""What a run measures unless told (hand_hint and period cost time and gain nothing:
docs/grasp_tuning.md, "Speed levers")."""
VARIANTS["default"].__doc__ = "the physics before the levers (defaults before issue 10)"
VARIANTS["today"] = lambda c: None
VARIANTS["today"].__doc__ = "today's defaults (feet on the compliant table, 10 mm hint, read at 0.6875 s)"


def _before_levers(c: GraspConfig) -> None:
    """The physics these levers were measured against (the defaults before issue 10):
    no feet, the models' own hints, the read at 0.875 s. Every variant starts from it,
    so ``default`` stays the 'before' and the figure in docs/grasp_tuning.md reruns."""
    c.scene.table.object_feet = None
    c.scene.object_resolution_hint = None
    c.cycle.close_time = 0.75
    c.cycle.hold_time = 0.125


def variant_config(name: str, step_scale: float = 1.0) -> GraspConfig:
    config = GraspConfig()
    if name != "today":
        _before_levers(config)
    VARIANTS[name](config)
    config.scene.plant.time_step *= step_scale
    config.scene.hand.period *= step_scale
    return config


@dataclass
class Cell:
    walls: list[float] = field(default_factory=list)
    outcomes: list[GraspOutcome] = field(default_factory=list)
    halved: list[GraspOutcome] = field(default_factory=list)


def interleaved_cells(obj: str, names: list[str], yaws: list[float], rng: random.Random,
                      make_config: Callable[[str], GraspConfig]) -> dict[str, Cell]:
    """Every variant of ``obj`` at every yaw, in a fresh random order per yaw, timed: the
    variants share the machine's load, so their ratios compare even on a busy machine."""
    runners = {n: GraspRunner(obj, make_config(n)) for n in names}
    cells = {n: Cell() for n in names}
    for yaw in yaws:
        order = names[:]
        rng.shuffle(order)
        for n in order:
            start = time.perf_counter()
            outcome = runners[n].run(GraspPose(yaw_deg=yaw), full_cycle=False)
            cells[n].walls.append(time.perf_counter() - start)
            cells[n].outcomes.append(outcome)
    return cells




def _max(values: np.ndarray) -> float:
    return float(values.max()) if values.size else float("nan")


def _row(obj: str, name: str, cell: Cell, base: Cell | None) -> str:
    wall = statistics.median(cell.walls)
    ok = sum(o.status == "ok" for o in cell.outcomes)
    ratio = f"{statistics.median(base.walls) / wall:.2f}x" if base else "-"
    halved = "-"
    if cell.halved:
        s, t = contact_differences(cell.outcomes, cell.halved)
        halved = f"{_max(s):.2f} / {_max(t):.2f}"
    moved = "-"
    if base and name != "default":
        s, t = contact_differences(base.outcomes, cell.outcomes)
        moved = f"{_max(s):.1f} / {_max(t):.1f}"
    return (f"| {obj} | {name} | {wall:.3f} | {ratio} | {ok}/{len(cell.outcomes)} | {halved} | "
            f"{on_surface(obj, cell.outcomes)} | {moved} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", default="all", help="object names or 'all' (default)")
    parser.add_argument("--yaws", default="0,45,90,135,180,225,270,315")
    parser.add_argument("--variants", default=",".join(DEFAULT_VARIANTS),
                        help="comma-separated variant names (--list shows them); default: "
                        + ",".join(DEFAULT_VARIANTS))
    parser.add_argument("--no-halved", action="store_true", help="skip the step-halved reruns")
    parser.add_argument("--seed", type=int, default=0, help="seed of the interleaving order")
    parser.add_argument("--list", action="store_true", help="list the variants and exit")
    args = parser.parse_args()
    if args.list:
        for name, fn in VARIANTS.items():
            print(f"{name:28s} {fn.__doc__.strip()}")
        return
    names = args.variants.split(",")
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {unknown}; --list shows them")
    yaws = [float(y) for y in args.yaws.split(",")]
    rng = random.Random(args.seed)
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python {platform.python_version()}, "
          f"drake {importlib.metadata.version('drake')}; load average {os.getloadavg()[0]:.2f} at start")
    print(f"yaws: {yaws}; seed {args.seed}; default read at {GraspConfig().cycle.read_time:g} s, "
          f"plant step {GraspConfig().scene.plant.time_step:g} s\n", flush=True)
    objects = [info.ycb_id for info in resolve_objects(args.objects)]
    cells: dict[tuple[str, str], Cell] = {}
    loads = []
    print("| object | variant | wall s / grasp (median) | speed-up vs default | all 3 fingers | "
          "step halved: max shift mm / turn deg | on surface | vs default: max shift mm / turn deg |")
    print("|---" * 8 + "|", flush=True)
    for obj in objects:
        for n, cell in interleaved_cells(obj, names, yaws, rng, variant_config).items():
            cells[n, obj] = cell
        loads.append(os.getloadavg()[0])
        if not args.no_halved:
            for n in names:
                halved = GraspRunner(obj, variant_config(n, step_scale=0.5))
                cells[n, obj].halved = [halved.run(GraspPose(yaw_deg=y), full_cycle=False) for y in yaws]
        for n in names:
            print(_row(obj, n, cells[n, obj], cells.get(("default", obj))), flush=True)
    totals = {n: sum(sum(cells[n, obj].walls) for obj in objects) for n in names}
    print("\n| variant | what | mean wall s / grasp, all objects | speed-up vs default |")
    print("|---|---|---|---|")
    count = len(objects) * len(yaws)
    for n in names:
        speed = f"{totals['default'] / totals[n]:.2f}x" if "default" in totals else "-"
        print(f"| {n} | {VARIANTS[n].__doc__.strip()} | {totals[n] / count:.3f} | {speed} |")
    print(f"\nload average after each object: {', '.join(f'{x:.2f}' for x in loads)}")


if __name__ == "__main__":
    main()
