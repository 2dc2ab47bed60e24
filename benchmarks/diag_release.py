"""Keep grasps exactly as ``bench_place.py --as-keep`` runs them (same yaws), with the
library's place phase: per grasp the peak planar speed of the object (mm/s) and when
(s after the latch; the read is at ``timing.read``, the open at ``read +
place_lower_time``), its distance from home at the end of the cycle and its speed then,
the number of fingers on it at the read, and the motors and slow times at the open.

    nice -n 10 python benchmarks/diag_release.py OBJECTS [GRASPS] [--set=NAME=VALUE,...] [--stop]

``--stop`` (diagnosis only, not a robot): the object is stopped dead at each latch.
"""
import math, sys
import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.multibody.math import SpatialVelocity
STOP = "--stop" in sys.argv
from haptic_drake.config import GraspConfig
from haptic_drake.sim.cycle import LoopCycleConfig, loop_for
from haptic_drake.sim.placement import grasp_config_for
from haptic_drake.sim.station import GraspStation


def run(obj, grasps, loop=None):
    station = GraspStation(obj, config=grasp_config_for(GraspConfig(), "keep"),
                           loop=loop or loop_for(LoopCycleConfig(), "keep"))
    sim = Simulator(station); sim.set_target_realtime_rate(0); ctx = sim.get_mutable_context()
    plant, body = station.scene.plant, station.scene.object_body
    t = station.cycler.timing; P = station.schedule.period
    print(f"{obj}: period {P:.4f} s, latch at {t.first_latch:.4f}, read at u = {t.read:.4f}, "
          f"open at u = {t.read + t.loop.place_lower_time:.4f}")
    rng = np.random.default_rng(0)
    for k in range(grasps):
        station.GetInputPort("wrist.yaw_command").FixValue(ctx, [rng.uniform(0, 2 * math.pi)])
        latch = k * P + t.first_latch
        if STOP and k:  # diagnosis only: the ball stopped dead at the latch
            pc = plant.GetMyMutableContextFromRoot(ctx)
            plant.SetFreeBodySpatialVelocity(pc, body, SpatialVelocity(np.zeros(3), np.zeros(3)))
        vmax, umax, opened = 0.0, 0.0, None
        while ctx.get_time() < (k + 1) * P - 1e-9:
            sim.AdvanceTo(min(ctx.get_time() + 1 / 128, (k + 1) * P))
            pc = plant.GetMyContextFromRoot(ctx)
            v = plant.EvalBodySpatialVelocityInWorld(pc, body).translational()
            if math.hypot(v[0], v[1]) > vmax:
                vmax, umax = math.hypot(v[0], v[1]), ctx.get_time() - latch
            if opened is None and ctx.get_time() - latch > t.read + t.loop.place_lower_time:
                cc = station.cycler.GetMyContextFromRoot(ctx)
                opened = station.cycler.release_state(cc).to_vector()
        pc = plant.GetMyContextFromRoot(ctx)
        X = plant.GetFreeBodyPose(pc, body).translation()
        v = plant.EvalBodySpatialVelocityInWorld(pc, body).translational()
        n = station.GetOutputPort("contacts").Eval(ctx).num_valid
        print(f"  {k}: peak {vmax*1000:.0f} mm/s at u {umax:.3f}, end {math.hypot(X[0], X[1])*1000:.0f} mm "
              f"{np.linalg.norm(v)*1000:.0f} mm/s, fingers {n}, open {np.round(opened, 2)}", flush=True)


if __name__ == "__main__":
    # --set NAME=VALUE,...: LoopCycleConfig fields over loop_for(LoopCycleConfig(), "keep")
    sets = [a[6:] for a in sys.argv if a.startswith("--set=")]
    fields = dict(kv.split("=") for kv in sets[0].split(",")) if sets else {}
    from dataclasses import replace
    loop = replace(loop_for(LoopCycleConfig(), "keep"), **{k: float(v) for k, v in fields.items()})
    for obj in sys.argv[1].split(","):
        run(obj, int(sys.argv[2]) if len(sys.argv) > 2 else 5, loop)
