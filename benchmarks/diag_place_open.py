"""Diagnosis experiments (not a fix): one or more keep grasps (place + follow, no object
feet) per yaw with the place's open phase changed by monkeypatching
``cycle.place_setpoints``; prints per object the peak planar speed of the object after
the open starts, where it ends (mm from the axis), its end speed and the three-finger
grasps. The motor angles at the open's start are read off the driver's state there (a
robot reads its motor encoders), so this script steps the simulator itself.

    nice -n 10 python benchmarks/diag_place_open.py VARIANT OBJECTS [YAWS [GRASPS]]

VARIANT: ``base`` or parts joined with ``+``:
  ``slowV[_T]``  fingers open from the motor angle at V rad/s (for T s, then at once)
  ``riseH_T``    the wrist rises H mm (smoothstep over T s) at the open's start
  ``relaxD_T``   the motor command D rad below the motor angle for T s, then open
  ``coC_V_T``    slowV_T and the wrist rising at C*V m/s meanwhile (C m per rad)
  ``fkCAP_T+apply`` the wrist rises by the fingertips' mean descent in the palm frame
                 (forward kinematics of the measured joints, every plant step, capped
                 at CAP m, for T s): the tips move outward, not down the object
  ``complyG_VMAX_T+apply`` the wrist yields to the support's push (G m/s per N)
"""
import sys, math, numpy as np
from pydrake.systems.analysis import Simulator
import haptic_drake.sim.loop_timing as cyc  # loop_setpoints calls place_setpoints there
from haptic_drake.sim.cycle import LoopCycleConfig
from haptic_drake.sim.station import GraspStation
from haptic_drake.sim.grasp import grip_setpoint
from haptic_drake.config import GraspConfig

M = {"m": None, "h": 0.0, "hd": 0.0, "variant": "base"}
orig = cyc.place_setpoints
def patched(s, timing, approach, yaw, depth, offset=0.0, bound=None, open_from=None):
    # open_from: the library's gentle release (the station measures the motors); these
    # variants are of the open at once, so it is dropped.
    grip, wrist = orig(s, timing, approach, yaw, depth, offset, bound)
    loop = timing.loop
    so = s - loop.place_lower_time
    from haptic_drake.sim.grasp import smoothstep
    for part in M["variant"].split("+"):
        if part.startswith("slow") and so >= 0 and M["m"] is not None:
            v, Ts = (list(map(float, part[4:].split("_"))) + [99.0])[:2]
            grip = grip.copy(); grip[:3] = np.maximum(0.0, M["m"] - v * so) if so < Ts else 0.0
        if part.startswith("relax") and so >= 0 and M["m"] is not None:
            d, T = map(float, part[5:].split("_"))
            if so < T:
                grip = grip.copy(); grip[:3] = M["m"] - d
        if part == "apply" and so >= 0:
            wrist = wrist.copy(); wrist[1] -= M["h"]; wrist[3] -= M["hd"]
        if part.startswith("co") and not part.startswith("comply") and so >= 0 and M["m"] is not None:
            c, v, T = map(float, part[2:].split("_"))
            grip = grip.copy(); grip[:3] = np.maximum(0.0, M["m"] - v * so) if so < T else 0.0
            if so < loop.place_open_time:
                wrist = wrist.copy(); wrist[1] -= c * v * min(so, T); wrist[3] = -c * v if so < T else 0.0
        if part.startswith("rise") and so >= 0 and so < loop.place_open_time:
            h, T = map(float, part[4:].split("_"))
            k, dk = smoothstep(min(so / T, 1.0))
            wrist = wrist.copy(); wrist[1] -= h / 1000 * k; wrist[3] = -h / 1000 * dk / T if so < T else 0.0
    return grip, wrist
cyc.place_setpoints = patched


def main() -> None:
    M["variant"] = sys.argv[1]
    objs = sys.argv[2].split(",")
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 2
    grasps = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    cfg = GraspConfig(); cfg.scene.table.object_feet = None
    for obj in objs:
        res = []
        for j in range(n):
            station = GraspStation(obj, config=cfg, loop=LoopCycleConfig(place=True, follow=True))
            sim = Simulator(station); sim.set_target_realtime_rate(0); ctx = sim.get_mutable_context()
            plant, body = station.scene.plant, station.scene.object_body
            t = station.cycler.timing; P = t.period
            dctx = station.driver.GetMyContextFromRoot(ctx)
            rng = np.random.default_rng(j)
            vmax = 0.0; nv3 = 0
            for k in range(grasps):
                station.GetInputPort("wrist.yaw_command").FixValue(ctx, [j * 2 * math.pi / n + 0.3 if k == 0 else rng.uniform(0, 2*math.pi)])
                M["m"] = None; M["h"] = 0.0; M["hd"] = 0.0
                t_open = k * P + t.first_latch + t.read + t.loop.place_lower_time
                sim.AdvanceTo(t_open)
                M["m"] = dctx.get_discrete_state(0).get_value()[0:3].copy()
                cctx = station.cycler.GetMyContextFromRoot(ctx)
                comply = [pp for pp in M["variant"].split("+") if pp.startswith("comply")]
                fk = [pp for pp in M["variant"].split("+") if pp.startswith("fk")]
                if fk:
                    cap, T = map(float, fk[0][2:].split("_"))
                    hand = station.scene.hand; palm = station.scene.palm
                    dists = [plant.GetBodyByName(f"{f}_distal", hand) for f in ("F1", "F2", "F3")]
                    def tip_h():
                        pc = plant.GetMyContextFromRoot(ctx)
                        Xp = plant.EvalBodyPoseInWorld(pc, palm)
                        return np.mean([(Xp.inverse() @ plant.EvalBodyPoseInWorld(pc, d)).multiply(np.array([0.048, 0.0, 0.0]))[2] for d in dists])
                    h0 = tip_h()
                    while ctx.get_time() < t_open + T - 1e-9:
                        # palm z axis points down (top approach): tip depth along palm z
                        target = min(cap, max(0.0, tip_h() - h0))
                        M["h"] = target
                        sim.AdvanceTo(ctx.get_time() + 1/512)
                        vv = plant.EvalBodySpatialVelocityInWorld(plant.GetMyContextFromRoot(ctx), body).translational()
                        vmax = max(vmax, np.hypot(vv[0], vv[1]))
                    print(f"   fk rose {M['h']*1000:.1f} mm", flush=True)
                if comply:
                    G, rate_max, T = map(float, comply[0][6:].split("_"))
                    while ctx.get_time() < t_open + T - 1e-9:
                        load = station.cycler.place_load(cctx)
                        M["hd"] = min(rate_max, G * max(0.0, -load))
                        M["h"] += M["hd"] / 512
                        sim.AdvanceTo(ctx.get_time() + 1/512)
                    M["hd"] = 0.0
                    print(f"   comply rose {M['h']*1000:.1f} mm", flush=True)
                while ctx.get_time() < (k + 1) * P - 1e-9:
                    sim.AdvanceTo(ctx.get_time() + 1/128)
                    pc = plant.GetMyContextFromRoot(ctx)
                    v = plant.EvalBodySpatialVelocityInWorld(pc, body).translational()
                    vmax = max(vmax, np.hypot(v[0], v[1]))
                nv3 += station.GetOutputPort("contacts").Eval(ctx).num_valid == 3
            pc = plant.GetMyContextFromRoot(ctx)
            X = plant.GetFreeBodyPose(pc, body)
            v = plant.EvalBodySpatialVelocityInWorld(pc, body)
            res.append((vmax*1000, np.hypot(*X.translation()[:2])*1000, np.linalg.norm(v.translational())*1000, nv3))
        r = np.array(res)
        print(f"{M['variant']} {obj}: peak planar mm/s {r[:,0].round(0)} end dist mm {r[:,1].round(0)} end speed {r[:,2].round(0)} 3f {r[:,3]}", flush=True)


if __name__ == "__main__":
    main()
