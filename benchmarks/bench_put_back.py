"""How exactly the ObjectPlacer puts the object back (``reset``, ``shuffle``), and what
it costs: a GraspStation alone (no recognition; the yaw steps by ``--yaw-step`` each
grasp), run with one plain ``AdvanceTo`` over ``--grasps`` grasps, as a user's diagram
runs it.

    python benchmarks/bench_put_back.py --objects ycb20 --grasps 4
    python benchmarks/bench_put_back.py --objects mug,foam_brick --tipped

Per object and ``between``: the largest distance of the object's pose at each latch from
where ``placement(between, seed, k)`` puts it (planar and height, um; rotation, mrad) and
its largest speed there (mm/s), over grasps 1..N (grasp 0 is placed by ``initialize``);
the wall time per grasp. ``--tipped``: before the first put-back the object is laid on
its side (the worst a grasp does to it), to check that the placer stands it up.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from haptic_drake.catalog import OBJECT_SET_HELP, resolve_objects
from haptic_drake.sim.placement import placement
from haptic_drake.sim.scene import object_pose
from haptic_drake.sim.station import GraspStation, initialize


def put_back_errors(object_id: str, between: str, grasps: int, seed: int = 0,
                    yaw_step_deg: float = 37.0, tipped: bool = False) -> dict[str, float]:
    """The largest pose error and speed at the latches of grasps 1..``grasps``."""
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", GraspStation(object_id, between=between,
                                                             yaw_sensor=False))
    yaw = builder.AddSystem(ConstantVectorSource([math.radians(yaw_step_deg)]))
    builder.Connect(yaw.get_output_port(), station.GetInputPort("wrist.yaw_command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    initialize(diagram, context, seed)
    timing = station.cycler.timing
    plant, body = station.scene.plant, station.scene.object_body
    worst = {"planar_um": 0.0, "height_um": 0.0, "rotation_mrad": 0.0, "speed_mm_s": 0.0}
    start = time.perf_counter()
    for k in range(1, grasps + 1):
        if tipped and k == 1:  # lay it on its side where it stands, before the put-back
            simulator.AdvanceTo(k * timing.period)
            plant_context = plant.GetMyMutableContextFromRoot(context)
            X = plant.GetFreeBodyPose(plant_context, body)
            half = 0.5 * station.scene.object_info.size[0]
            plant.SetFreeBodyPose(plant_context, body, RigidTransform(
                RollPitchYaw(0.0, math.pi / 2, 0.0), X.translation() + [0.0, 0.0, half]))
        simulator.AdvanceTo(k * timing.period + timing.first_latch)
        plant_context = plant.GetMyContextFromRoot(context)
        X = plant.GetFreeBodyPose(plant_context, body)
        goal = placement(between, seed, k)
        X_goal = object_pose(goal.object_dx, goal.object_dy, goal.object_yaw_deg)
        d = X.translation() - X_goal.translation()
        angle = X_goal.rotation().multiply(X.rotation().inverse()).ToAngleAxis().angle()
        v = plant.EvalBodySpatialVelocityInWorld(plant_context, body).translational()
        for key, value in (("planar_um", 1e6 * math.hypot(d[0], d[1])),
                           ("height_um", 1e6 * abs(d[2])), ("rotation_mrad", 1e3 * angle),
                           ("speed_mm_s", 1e3 * float(np.linalg.norm(v)))):
            worst[key] = max(worst[key], value)
    worst["wall_s_per_grasp"] = (time.perf_counter() - start) / grasps
    return worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--objects", default="paper5", help=OBJECT_SET_HELP)
    parser.add_argument("--grasps", type=int, default=3)
    parser.add_argument("--between", default="reset,shuffle")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tipped", action="store_true",
                        help="lay the object on its side before the first put-back")
    args = parser.parse_args()
    print("| object | between | planar (um) | height (um) | rotation (mrad) | speed (mm/s) "
          "| wall per grasp (s) |")
    print("|---|---|---|---|---|---|---|")
    for info in resolve_objects(args.objects):
        object_id = info.ycb_id
        for between in args.between.split(","):
            w = put_back_errors(object_id, between, args.grasps, args.seed, tipped=args.tipped)
            print(f"| {object_id} | {between} | {w['planar_um']:.3f} | {w['height_um']:.3f} | "
                  f"{w['rotation_mrad']:.4f} | {w['speed_mm_s']:.4f} | "
                  f"{w['wall_s_per_grasp']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
