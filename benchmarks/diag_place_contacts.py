"""Who pushes the object during a keep grasp's place/open/retract: per time slice, each
contact on the object (the body it touches, the force on the object in W, where), the
hand's finger joints and the wrist, and the object's pose and speed.

    nice -n 10 python benchmarks/diag_place_contacts.py golf_ball --yaw 0.3 --from 0.85 --to 2.2
"""
from __future__ import annotations

import argparse
import math

import numpy as np
from pydrake.systems.analysis import Simulator

from haptic_drake.config import GraspConfig
from haptic_drake.sim.cycle import LoopCycleConfig
from haptic_drake.sim.station import GraspStation


def contacts_on(plant, pc, body, inspector):
    """[(other body name, force on the object in W (N), point in W (m))]."""
    res = plant.get_contact_results_output_port().Eval(pc)
    out = []
    for i in range(res.num_hydroelastic_contacts()):
        info = res.hydroelastic_contact_info(i)
        s = info.contact_surface()
        bm = plant.GetBodyFromFrameId(inspector.GetFrameId(s.id_M()))
        bn = plant.GetBodyFromFrameId(inspector.GetFrameId(s.id_N()))
        F = info.F_Ac_W().translational()  # on body A (M's body), at the centroid
        if bm.index() == body.index():
            out.append((bn.name(), F.copy(), s.centroid().copy()))
        elif bn.index() == body.index():
            out.append((bm.name(), -F, s.centroid().copy()))
    for i in range(res.num_point_pair_contacts()):
        info = res.point_pair_contact_info(i)
        a, b = plant.get_body(info.bodyA_index()), plant.get_body(info.bodyB_index())
        f = info.contact_force()  # on B
        if b.index() == body.index():
            out.append((a.name(), f.copy(), info.contact_point().copy()))
        elif a.index() == body.index():
            out.append((b.name(), -f, info.contact_point().copy()))
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("object")
    p.add_argument("--yaw", type=float, default=0.3)
    p.add_argument("--grasps", type=int, default=1)
    p.add_argument("--from", dest="t_from", type=float, default=0.85, help="u of the last grasp")
    p.add_argument("--to", dest="t_to", type=float, default=2.2)
    p.add_argument("--dt", type=float, default=1 / 128)
    p.add_argument("--no-feet", action="store_true")
    p.add_argument("--variant", default=None,
                   help="an open-phase variant of benchmarks/diag_place_open.py (slow, rise, co)")
    args = p.parse_args()
    if args.variant:
        import diag_place_open as patchmod  # patches cycle.place_setpoints
        patchmod.M["variant"] = args.variant
    config = GraspConfig()
    if args.no_feet:
        config.scene.table.object_feet = None
    station = GraspStation(args.object, config=config, loop=LoopCycleConfig(place=True, follow=True))
    sim = Simulator(station)
    sim.set_target_realtime_rate(0)
    ctx = sim.get_mutable_context()
    plant, body = station.scene.plant, station.scene.object_body
    inspector = station.scene.scene_graph.model_inspector()
    t = station.cycler.timing
    P = t.period
    print(f"period {P} read {t.read} open {t.read + t.loop.place_lower_time} "
          f"retreat {t.retreat_start} rise {t.rise_start}")
    rng = np.random.default_rng(0)
    yaw = station.GetInputPort("wrist.yaw_command")
    hand = station.scene.hand
    joints = {f: (plant.GetJointByName(f"{f}_proximal_joint", hand),
                  plant.GetJointByName(f"{f}_distal_joint", hand)) for f in ("F1", "F2", "F3")}
    dctx = station.driver.GetMyContextFromRoot(ctx)
    for k in range(args.grasps):
        yaw.FixValue(ctx, [args.yaw if k == args.grasps - 1 and args.grasps == 1
                           else rng.uniform(0, 2 * math.pi)])
        if k < args.grasps - 1:
            sim.AdvanceTo((k + 1) * P)
            continue
        latch = k * P + t.first_latch
        u = args.t_from
        if args.variant:
            sim.AdvanceTo(latch + t.read + t.loop.place_lower_time)
            patchmod.M["m"] = dctx.get_discrete_state(0).get_value()[0:3].copy()
        while u < args.t_to:
            sim.AdvanceTo(latch + u)
            pc = plant.GetMyContextFromRoot(ctx)
            X = plant.GetFreeBodyPose(pc, body)
            V = plant.EvalBodySpatialVelocityInWorld(pc, body)
            palm = plant.EvalBodyPoseInWorld(pc, station.scene.palm)
            q = " ".join(f"{f}:{joints[f][0].get_angle(pc):.2f}/{joints[f][1].get_angle(pc):.2f}"
                         for f in joints)
            x = dctx.get_discrete_state(0).get_value()
            print(f"u={u:.4f} obj p={np.round(X.translation() * 1000, 1)} v={np.round(V.translational() * 1000)} "
                  f"|w|={np.linalg.norm(V.rotational()):.1f} palm z={palm.translation()[2] * 1000:.1f} "
                  f"xy={np.round(palm.translation()[:2] * 1000, 1)} {q} motor={np.round(x[0:3], 2)} "
                  f"blk={x[8:11].astype(int)}")
            for f in joints:
                d = plant.GetBodyByName(f"{f}_distal", hand) if plant.HasBodyNamed(f"{f}_distal", hand) else None
                if d is not None:
                    Xd = plant.EvalBodyPoseInWorld(pc, d)
                    print(f"    {f} distal joint rel={np.round((Xd.translation() - X.translation()) * 1000, 1)} "
                          f"z-axis={np.round(Xd.rotation().matrix()[:, 2], 2)} x-axis={np.round(Xd.rotation().matrix()[:, 0], 2)}")
            for name, F, at in contacts_on(plant, pc, body, inspector):
                rel = (at - X.translation()) * 1000
                print(f"    {name:18s} F={np.round(F, 2)} at rel={np.round(rel, 1)}")
            u += args.dt


if __name__ == "__main__":
    main()
