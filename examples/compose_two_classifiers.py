"""Compose the project's systems in your own diagram: one grasp station feeds a PN and a
P classifier side by side, and a VectorLogSink records both beliefs.

The station (`haptic_drake.sim.station`) is the robot's side in one sub-diagram: plant,
hand, wrist, table, object, hand driver, grasp cycler, contact extractor, yaw sensor.
The recognition side connects to its ports (`contacts`, `grasp_count`, `object_yaw`,
`wrist.yaw_command`); `--replay` swaps the live station for recorded grasps of the ring
database, one line, same ports.

    python examples/compose_two_classifiers.py --object bowl --grasps 4
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from haptic_drake.catalog import column_names, resolve_object
from haptic_drake.data import load
from haptic_drake.data.defaults import PAPER5_RING as RING, default_path
from haptic_drake.diagrams import ReplayStation
from haptic_drake.diagrams.compose import add_classifier, add_controller
from haptic_drake.errors import UsageError
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.sim.station import GraspStation, initialize


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--object", default="bowl", help="YCB id or alias (default: bowl)")
    parser.add_argument("--grasps", type=int, default=3, help="how many grasps (default 3)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--replay", action="store_true", help="recorded grasps, no physics")
    args = parser.parse_args(argv)
    if args.grasps < 1:
        raise UsageError(f"--grasps must be >= 1, got {args.grasps}")

    ring = load(default_path(RING), check=False)
    base = RecognitionConfig()
    recognizers = {m: Recognizer.train(ring, replace(base, features=replace(base.features, method=m)))
                   for m in ("PN", "P")}

    builder = DiagramBuilder()
    station = builder.AddNamedSystem(  # the one line that picks live or recorded grasps
        "station", ReplayStation(ring, args.object) if args.replay else GraspStation(args.object))
    classifiers = {m: add_classifier(builder, station, r, threshold=0.999, name=f"classifier_{m}")
                   for m, r in recognizers.items()}
    add_controller(builder, station, classifiers["PN"])  # passive, following the PN belief
    period = station.schedule.period  # log each belief once per grasp, after its update
    loggers = {m: LogVectorOutput(c.GetOutputPort("belief"), builder, publish_period=period)
               for m, c in classifiers.items()}
    diagram = builder.Build()

    simulator = Simulator(diagram)  # its default Context is the start of a run
    context = simulator.get_mutable_context()
    initialize(diagram, context, args.seed)
    simulator.AdvanceTo(args.grasps * period + 1e-9)

    short = column_names(ring.objects)
    widths = [max(10, len(s)) for s in short]
    print(f"{resolve_object(args.object).ycb_id}: belief after each grasp, PN and P side by side")
    print("grasp  method " + " ".join(f"{s:>{w}}" for s, w in zip(short, widths)))
    logs = {m: lg.FindLog(context) for m, lg in loggers.items()}
    for k in range(1, args.grasps + 1):  # the sample at k * period follows grasp k
        for m, log in logs.items():
            column = int(np.argmin(np.abs(log.sample_times() - k * period)))
            row = log.data()[:, column]
            print(f"{k:5d}  {m:>6} " + " ".join(f"{b:{w}.4f}" for b, w in zip(row, widths)))
    return 0


if __name__ == "__main__":  # bad input: one line and exit 2, as the haptic-drake CLI
    from haptic_drake.reporting import run_main

    raise SystemExit(run_main(main))
