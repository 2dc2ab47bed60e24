"""``keep`` over a long sequence, with and without the place phase and the following
wrist: how far each object drifts per grasp and in all, and how many grasps still have
three fingers on it.

    nice -n 19 python benchmarks/bench_place.py --objects ycb20 --grasps 30 --no-place --no-follow
    nice -n 19 python benchmarks/bench_place.py --objects ycb20 --grasps 30 --place --follow
    nice -n 19 python benchmarks/bench_place.py --objects ycb20 --grasps 30 --as-keep

``--as-keep``: exactly what ``identify --physics --between keep`` runs (``loop_for`` and
``grasp_config_for``: the place, the following wrist, the place at home, no object
feet); the other flags are then ignored. Otherwise: ``--no-feet``:
``scene.table.object_feet = None`` (rigid objects rest on their own geometry, as keep
runs do); ``--place``: ``loop.place`` (in the GraspStation the lowering stops when the
wrist feels the support take the load); ``--follow``: ``loop.follow`` (the hand
re-centres over the object at each latch); ``--home``: ``loop.place_home`` (the place
carries the object back home; needs both). ``--trace OBJECT`` prints one grasp's
lowering (load, depth, object height per plant step), the measurement behind
``loop.place_release``.

The GraspStation (plant, hand, driver, GraspCycler, extractor, sensors) with ``keep``
(nothing puts the object back) and seeded random yaws, ``--grasps`` loop cycles; before
each grasp the object's pose is taken. Per object: mean drift per grasp (planar mm and
|yaw| deg between successive grasps), the planar distance from the nominal position
(mm) and yaw after the last grasp, the largest distance and tilt, the grasps with
all three fingers on the object and with at least two (what recognition can use), and
for reference the three-finger grasps of the committed ycb20 ring at the same hand yaws
relative to the object (action 0, nearest ring yaw): what the object gives at its
nominal pose, so a shortfall against it is the drift's. Tilt: the angle of the
object's z axis from the vertical (180: upside down). Prints a Markdown table, one row
per object as it finishes.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator

from haptic_drake.catalog import OBJECT_SET_HELP, resolve_objects
from haptic_drake.config import GraspConfig
from haptic_drake.data import load
from haptic_drake.data.defaults import YCB20_POLICY_RING, default_path
from haptic_drake.sim.cycle import LoopCycleConfig, loop_for
from haptic_drake.sim.placement import grasp_config_for
from haptic_drake.sim.station import GraspStation


def run(object_id: str, grasps: int, place: bool, seed: int = 0,
        margin: float = LoopCycleConfig.place_margin,
        follow: bool = False, feet: bool = True, home: bool = False,
        as_keep: bool = False) -> tuple[np.ndarray, list[int], list[float]]:
    if as_keep:
        config = grasp_config_for(GraspConfig(), "keep")
        loop = loop_for(LoopCycleConfig(), "keep")
    else:
        config = GraspConfig()
        if not feet:  # rigid objects rest on their own geometry (no scene.table.object_feet)
            config.scene.table.object_feet = None
        loop = LoopCycleConfig(place=place, place_margin=margin, follow=follow, place_home=home)
    station = GraspStation(object_id, config=config, loop=loop)
    simulator = Simulator(station)
    simulator.set_target_realtime_rate(0.0)
    context = simulator.get_mutable_context()  # the default Context: the start state
    yaw = station.GetInputPort("wrist.yaw_command")
    plant, body = station.scene.plant, station.scene.object_body
    period = station.schedule.period
    rng = np.random.default_rng(seed)
    poses, valid, yaws = [], [], []
    for k in range(grasps):
        X = plant.GetFreeBodyPose(plant.GetMyContextFromRoot(context), body)
        poses.append(_pose(X))
        yaws.append(rng.uniform(0.0, 2.0 * np.pi))
        yaw.FixValue(context, [yaws[-1]])
        simulator.AdvanceTo((k + 1) * period)  # latched, grasped, read, back up
        valid.append(station.GetOutputPort("contacts").Eval(context).num_valid)
    X = plant.GetFreeBodyPose(plant.GetMyContextFromRoot(context), body)  # after the last
    poses.append(_pose(X))
    return np.array(poses), valid, yaws


def ring_three_fingers(ring, object_id: str, relative_yaws_deg: np.ndarray) -> int:
    """Three-finger grasps of the ring (action 0) at the nearest ring yaw to each of
    ``relative_yaws_deg`` (hand yaw minus object yaw)."""
    rows = np.flatnonzero((ring.object_index == ring.objects.index(object_id))
                          & (ring.action_index == 0))
    gap = np.abs((ring.yaw_deg[rows][None, :] - relative_yaws_deg[:, None] + 180.0) % 360.0
                 - 180.0)
    nearest = rows[np.argmin(gap, axis=1)]
    return int(np.sum(ring.valid[nearest].sum(axis=1) == 3))


def _pose(X) -> list[float]:
    """x, y, z (m), tilt (deg from upright), yaw (deg)."""
    R = X.rotation().matrix()
    tilt = np.degrees(np.arccos(np.clip(R[2, 2], -1.0, 1.0)))
    return [*X.translation(), tilt, np.degrees(RollPitchYaw(X.rotation()).yaw_angle())]


def trace(object_id: str, yaw: float = 0.3) -> None:
    """One grasp's place phase, step by step (with the force reading)."""
    station = GraspStation(object_id, loop=LoopCycleConfig(place=True))
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("wrist.yaw_command").FixValue(context, [yaw])
    cycler, plant = station.cycler, station.scene.plant
    t = cycler.timing
    cycler_context = cycler.GetMyContextFromRoot(context)
    start = t.first_latch + t.read
    simulator.AdvanceTo(start)
    print("| s after the read | load N | held N | stop depth mm | object z mm |")
    print("|---|---|---|---|---|")
    for i in range(int(t.loop.place_lower_time * 512) + 1):
        simulator.AdvanceTo(start + i / 512)
        place = cycler.place_state(cycler_context)
        stop, held = place.stop, place.held
        z = plant.GetFreeBodyPose(plant.GetMyContextFromRoot(context),
                                  station.scene.object_body).translation()[2]
        print(f"| {i / 512:.4f} | {cycler.place_load(cycler_context):.3f} | {held:.3f} | "
              f"{stop * 1000:.1f} | {z * 1000:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", default="paper5", help=OBJECT_SET_HELP)
    parser.add_argument("--grasps", type=int, default=30)
    parser.add_argument("--place", action=argparse.BooleanOptionalAction, default=True,
                        help="with the place phase (loop.place; --no-place: without)")
    parser.add_argument("--margin", type=float, default=LoopCycleConfig.place_margin,
                        help="loop.place_margin, m (how far above the support the object "
                        "is let go, without a force reading)")
    parser.add_argument("--follow", action=argparse.BooleanOptionalAction, default=False,
                        help="loop.follow: re-centre the hand over the object at each latch")
    parser.add_argument("--home", action=argparse.BooleanOptionalAction, default=False,
                        help="loop.place_home: the place carries the object back home (needs "
                        "--place --follow)")
    parser.add_argument("--as-keep", action="store_true",
                        help="exactly what identify --physics --between keep runs (the other "
                        "levers are then ignored)")
    parser.add_argument("--no-feet", action="store_true",
                        help="scene.table.object_feet = None: rigid objects rest on their own "
                        "geometry (balls never get feet)")
    parser.add_argument("--trace", metavar="OBJECT", help="print one grasp's lowering and stop")
    args = parser.parse_args()
    if args.trace:
        trace(args.trace)
        return
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load {' '.join(f'{x:.1f}' for x in os.getloadavg())}, "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
          + ("as keep (identify --physics --between keep)\n" if args.as_keep else
             f"place {args.place}, margin {args.margin:g} m, follow {args.follow}, "
             f"home {args.home}, feet {not args.no_feet}\n"))
    print("| object | drift per grasp mm / deg | after the last grasp mm / deg | largest mm | "
          "largest tilt deg | all 3 fingers | >= 2 fingers | ring, 3 fingers at these yaws |")
    print("|---|---|---|---|---|---|---|---|")
    ring = load(default_path(YCB20_POLICY_RING), check=False)
    for info in resolve_objects(args.objects):
        poses, valid, yaws = run(info.ycb_id, args.grasps, args.place, margin=args.margin,
                                 follow=args.follow, feet=not args.no_feet, home=args.home,
                                 as_keep=args.as_keep)
        relative = (np.degrees(yaws) - poses[:-1, 4]) % 360.0
        reference = (f"{ring_three_fingers(ring, info.ycb_id, relative)}/{len(valid)}"
                     if info.ycb_id in ring.objects else "-")
        planar = np.hypot(poses[:, 0], poses[:, 1]) * 1000
        step = np.hypot(*np.diff(poses[:, :2], axis=0).T) * 1000
        turn = np.abs((np.diff(poses[:, 4]) + 180.0) % 360.0 - 180.0)
        tilt = np.max(poses[:, 3])
        print(f"| {info.ycb_id} | {step.mean():.1f} / {turn.mean():.1f} | {planar[-1]:.1f} / "
              f"{poses[-1, 4]:.1f} | {planar.max():.1f} | {tilt:.1f} | "
              f"{sum(v == 3 for v in valid)}/{len(valid)} | {sum(v >= 2 for v in valid)}/"
              f"{len(valid)} | {reference} |", flush=True)


if __name__ == "__main__":
    main()
