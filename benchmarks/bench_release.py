"""Where ``keep``'s place and release leave an object, per action: a GraspStation alone
(touch only, as ``identify --physics`` runs it) grasping with one fixed action at hand
yaw 0, two loop cycles under one plain ``AdvanceTo`` each.

    python benchmarks/bench_release.py --objects golf_ball,racquetball,tennis_ball,softball

Per object and action: where the object lies (x, y, z of its frame, mm) at the second
and the third latch, and how many fingers the second grasp had on it. An object the
release carried or flung lies far off or in the air at the second latch, and the
touch-only loop, which feels nothing between a release and the next touch, grasps air
there. ``--variant`` takes the weigh and the squeeze out (``noprocedures``) or gives the
loop its camera (``vision``), to tell which part of the cycle loses it.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from haptic_drake.catalog import OBJECT_SET_HELP, resolve_objects
from haptic_drake.config import GraspConfig
from haptic_drake.sim.loop_config import LoopCycleConfig
from haptic_drake.sim.station import GraspStation, initialize

VARIANTS = ("default", "noprocedures", "vision")


def released(object_id: str, action: int, variant: str = "default", seed: int = 0):
    """(the object's position at latches 2 and 3 in mm, the fingers of grasp 2)."""
    config, loop = GraspConfig(), LoopCycleConfig(vision=variant == "vision")
    if variant == "noprocedures":
        config = replace(config, weigh=None, squeeze=None)
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", GraspStation(object_id, config, loop,
                                                             between="keep", yaw_sensor=False))
    for port, value in (("wrist.yaw_command", 0.0), ("hand.action_command", float(action))):
        source = builder.AddSystem(ConstantVectorSource([value]))
        builder.Connect(source.get_output_port(), station.GetInputPort(port))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    initialize(simulator.get_system(), context, seed)
    timing, plant, body = station.cycler.timing, station.scene.plant, station.scene.object_body
    where = []
    for k in (1, 2):
        simulator.AdvanceTo(k * timing.period + timing.first_latch)
        X = plant.GetFreeBodyPose(plant.GetMyContextFromRoot(context), body)
        where.append(np.round(1e3 * X.translation(), 1).tolist())
    fingers = station.GetOutputPort("contacts").Eval(station.GetMyContextFromRoot(context)).num_valid
    return where, int(fingers)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--objects", default="golf_ball,racquetball,tennis_ball,softball",
                        help=OBJECT_SET_HELP)
    parser.add_argument("--actions", default="0,1,2", help="action indices (scene.actions)")
    parser.add_argument("--variant", choices=VARIANTS, default="default")
    args = parser.parse_args()
    print("| object | action | at latch 2 (mm) | at latch 3 (mm) | fingers, grasp 2 |")
    print("|---|---|---|---|---|")
    for info in resolve_objects(args.objects):
        for action in (int(a) for a in args.actions.split(",")):
            (second, third), fingers = released(info.ycb_id, action, args.variant)
            print(f"| {info.ycb_id} | {action} | {second} | {third} | {fingers} |", flush=True)


if __name__ == "__main__":
    main()
