"""The closed loop in physics: its cost per grasp against the plain grasp cycle, and its
recognition against replay on the same settings.

    nice python benchmarks/bench_closed_loop.py --timing --objects mug,foam_brick --grasps 6
    nice python benchmarks/bench_closed_loop.py --trials --seeds 5 --between shuffle
    nice python benchmarks/bench_closed_loop.py --trials --seeds 5 --between keep
    nice python benchmarks/bench_closed_loop.py --keep-balls --seeds 3 --grasps 30

``--timing``: per object, the median wall time of (a) the plain grasp cycle
(``GraspRunner.run``: the cycle's ``duration`` simulated, as benchmarks/bench_grasp.py),
(b) one cycle of the loop (its ``LoopTiming.period``; the header prints both figures,
taken from the configs) without recognition (GraspCycler + hand + extractor fed a constant yaw:
what the physics of back-to-back grasps costs) and (c) one grasp of the full closed loop
(the same plus PPFClassifier, ExplorationController, the yaw sensor and the runner's
monitor), all interleaved in one process so that they share the machine's load.

``--drift``: per object, ``--grasps`` grasps with ``keep`` (passive, no decision): how
far the object wanders from its nominal pose, and how many grasps still touch it with all
three fingers.

``--trials``: objects x seeds in the closed loop (``--between``), and the same seeds in
the replay diagram on the ring (the grasps trained on) and on the held-out database:
grasps to decision, decisions, errors. Each trial is what ``identify --physics`` and
``identify --replay`` run, on their default databases (the policy ring and held-out).
``--keep-balls``: the golf ball, racquetball, tennis ball and softball (``--objects``),
``--seeds`` keep runs each of ``--grasps`` grasps through ``identify --physics``'s own
function (passive, the default databases, the exploration choosing among all three
actions; a run that decides sooner is continued in its own simulator, which goes on
grasping): per run the fingers on every grasp and where the ball went; then per ball and
action the grasps made with it and how many had two and three fingers on the ball.

Prints Markdown tables. (``--timing`` and ``--drift`` build the loop's physics by hand,
on the paper ring, as measured before the station: docs/closed_loop.md, "What the loop
measures".)
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import os
import platform
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from haptic_drake.catalog import OBJECT_SET_HELP, resolve_objects
from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import GraspPose
from haptic_drake.diagrams.from_files import identify_from_files, identify_in_physics_from_files
from haptic_drake.data import load
from haptic_drake.data.defaults import test_paths_for, train_paths_for
from haptic_drake.diagrams import (
    PhysicsLoopRunner,
    build_physics_loop_diagram,
    train_recognition,
)
from haptic_drake.exploration import ExplorationController
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.sim import ContactExtractor
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig, LoopTiming, turn_lift
from haptic_drake.sim.grasp import GraspRunner
from haptic_drake.sim.hand import BarrettHandDriver
from haptic_drake.sim.placement import BETWEEN
from haptic_drake.sim.pose_sensor import ObjectYawSensor
from haptic_drake.sim.scene import add_grasp_scene

DATA = Path(__file__).resolve().parents[1] / "data"


def machine() -> str:
    model = "cpu"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout.splitlines():
            if line.startswith("Model name"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    return (f"{model}, {os.cpu_count()} cores, load average {load}; python "
            f"{platform.python_version()}, drake {importlib.metadata.version('drake')}; "
            f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC")


class BareLoop:
    """The loop's physics alone: GraspCycler + hand + extractor, at a constant yaw or
    (``random_yaws``) at passive yaws from an ExplorationController fed a uniform belief."""

    def __init__(self, object_name: str, yaw: float = 0.7, random_yaws: bool = False):
        config, loop = GraspConfig(), LoopCycleConfig()
        builder = DiagramBuilder()
        scene = add_grasp_scene(builder, object_name, config.scene)
        plant = scene.plant
        driver = builder.AddSystem(BarrettHandDriver(plant, scene.hand, config.scene.hand))
        lift = turn_lift(scene.approach, scene.object_info, loop.clearance)
        self.cycler = builder.AddSystem(GraspCycler(config.cycle, loop, scene.approach, lift,
                                                       time_step=plant.time_step()))
        extractor = builder.AddSystem(ContactExtractor(plant, scene.hand, scene.object_body))
        if random_yaws:
            t = self.cycler.timing
            yaw_source = builder.AddSystem(ExplorationController(
                "passive", 5, np.radians(np.arange(360.0)), period=t.period,
                offset=t.first_latch - loop.choose_lead))
            sensor = builder.AddSystem(ObjectYawSensor(scene.object_body))
            belief = builder.AddSystem(ConstantVectorSource(np.full(5, 0.2)))
            builder.Connect(belief.get_output_port(), yaw_source.GetInputPort("belief"))
            builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
            builder.Connect(sensor.get_output_port(), yaw_source.GetInputPort("object_yaw"))
        else:
            yaw_source = builder.AddSystem(ConstantVectorSource([yaw]))
        self.scene = scene
        builder.Connect(self.cycler.GetOutputPort("grip"), driver.GetInputPort("grip"))
        builder.Connect(plant.get_state_output_port(scene.hand), driver.GetInputPort("hand_state"))
        builder.Connect(driver.GetOutputPort("desired_state"),
                        plant.get_desired_state_input_port(scene.hand))
        builder.Connect(self.cycler.GetOutputPort("wrist_desired_state"),
                        plant.get_desired_state_input_port(scene.wrist))
        builder.Connect(plant.get_contact_results_output_port(),
                        extractor.GetInputPort("contact_results"))
        builder.Connect(plant.get_body_poses_output_port(), extractor.GetInputPort("body_poses"))
        builder.Connect(extractor.GetOutputPort("contacts"), self.cycler.GetInputPort("contacts"))
        builder.Connect(yaw_source.GetOutputPort("grasp_yaw") if random_yaws
                        else yaw_source.get_output_port(), self.cycler.GetInputPort("grasp_yaw"))
        self.simulator = Simulator(builder.Build())
        self.simulator.set_target_realtime_rate(0.0)
        self._lift = lift
        self._default = self.simulator.get_context().Clone()
        self.reset()

    def reset(self) -> None:
        """Back to the start: hand lifted at yaw 0, object at its nominal pose."""
        context = self.simulator.get_mutable_context()
        context.SetTimeStateAndParametersFrom(self._default)
        plant_context = self.scene.plant.GetMyMutableContextFromRoot(context)
        self.scene.approach_joint.set_translation(plant_context, -self._lift)
        self.simulator.Initialize()

    def object_pose(self) -> list[float]:
        """X_WO now: x, y, z (m), roll, pitch, yaw (deg)."""
        plant = self.scene.plant
        X = plant.GetFreeBodyPose(plant.GetMyContextFromRoot(self.simulator.get_context()),
                                  self.scene.object_body)
        return [*X.translation(), *np.degrees(RollPitchYaw(X.rotation()).vector())]

    def valid_fingers(self) -> int:
        """Fingers on the object at the last read."""
        context = self.cycler.GetMyContextFromRoot(self.simulator.get_context())
        return self.cycler.GetOutputPort("read_contacts").Eval(context).num_valid

    def cycle(self) -> float:
        """Wall seconds of the next loop cycle."""
        period = self.cycler.timing.period
        start = time.perf_counter()
        self.simulator.AdvanceTo(self.simulator.get_context().get_time() + period)
        return time.perf_counter() - start


def timing(objects: str, grasps: int, train: list[Path]) -> None:
    dbs = [load(p, check=False) for p in train]
    config = RecognitionConfig()
    recognizer, _, yaws = train_recognition(dbs, config, "passive")
    cycle = GraspConfig().cycle
    period = LoopTiming(LoopCycleConfig(), cycle).period
    print("Median per grasp, wall s and (CPU s of this process, robust to the machine's "
          f"load). plain: GraspRunner.run, {cycle.duration:g} s simulated; physics only: one "
          f"loop cycle without recognition, {period:g} s simulated; closed: one grasp of the "
          f"closed loop, from one classifier update to the next ({period:g} s simulated).\n")
    print("| object | plain wall (CPU) | physics only wall (CPU) | closed wall (CPU) | "
          "closed / plain, wall (CPU) | closed / physics only, wall (CPU) |")
    print("|---|---|---|---|---|---|")
    for info in resolve_objects(objects):
        plain = GraspRunner(info.ycb_id)
        bare = BareLoop(info.ycb_id)
        # The loop without keep's levers (as this table was first measured), on the feet:
        # the cost of the loop itself over a plain grasp.
        closed = PhysicsLoopRunner(build_physics_loop_diagram(
            recognizer, info.ycb_id, "passive", None, 1.0 - 1e-12, yaws, between="reset"))
        walls: dict[str, list[float]] = {"plain": [], "bare": [], "closed": []}
        cpus: dict[str, list[float]] = {"plain": [], "bare": [], "closed": []}
        rng = np.random.default_rng(0)
        for k in range(0, grasps, 2):  # interleaved in rounds of 2: the same load on all three
            for i in range(2):
                wall, cpu = time.perf_counter(), time.process_time()
                plain.run(GraspPose(float(rng.integers(360))))
                walls["plain"].append(time.perf_counter() - wall)
                cpus["plain"].append(time.process_time() - cpu)
                wall, cpu = time.perf_counter(), time.process_time()
                if i == 0:
                    bare.reset()  # like the closed loop's runs: two cycles from the start
                bare.cycle()
                walls["bare"].append(time.perf_counter() - wall)
                cpus["bare"].append(time.process_time() - cpu)
            # Grasps 2 and 3 of a run: each is one whole period between two classifier
            # updates (the first runs from the start, and a run ends at its last update).
            marks = [time.process_time()]
            result = closed.run(seed=k, budget=3,
                                progress=lambda g, r, m=marks: m.append(time.process_time()))
            walls["closed"] += result.wall_times_s[1:]
            cpus["closed"] += list(np.diff(marks))[1:]
        w = {key: statistics.median(v) for key, v in walls.items()}
        c = {key: statistics.median(v) for key, v in cpus.items()}
        print(f"| {info.ycb_id} | {w['plain']:.2f} ({c['plain']:.2f}) | {w['bare']:.2f} "
              f"({c['bare']:.2f}) | {w['closed']:.2f} ({c['closed']:.2f}) | "
              f"{w['closed'] / w['plain']:.2f} ({c['closed'] / c['plain']:.2f}) | "
              f"{w['closed'] / w['bare']:.2f} ({c['closed'] / c['bare']:.2f}) |", flush=True)


def drift(objects: str, grasps: int) -> None:
    marks = sorted({m for m in (5, 10, 20, grasps) if m <= grasps})
    print(f"keep, passive yaws (seed 0), {grasps} grasps: planar distance from the nominal "
          "position (mm) and yaw (deg) of the object before grasp k\n")
    print("| object | " + " | ".join(f"k = {m}: mm / deg" for m in marks)
          + " | largest mm | largest tilt deg | all 3 fingers |")
    print("|---|" + "---|" * (len(marks) + 3))
    for info in resolve_objects(objects):
        loop = BareLoop(info.ycb_id, random_yaws=True)
        poses, valid = [], []
        for _ in range(grasps):
            poses.append(loop.object_pose())  # at k T: as the last grasp left it
            loop.cycle()
            valid.append(loop.valid_fingers())
        poses = np.array(poses)
        dist = 1000 * np.hypot(poses[:, 0], poses[:, 1])
        tilt = np.max(np.abs(poses[:, 3:5]))
        cells = [f"{dist[m - 1]:.1f} / {poses[m - 1, 5]:.1f}" for m in marks]
        print(f"| {info.ycb_id} | " + " | ".join(cells) + f" | {dist.max():.1f} | {tilt:.1f} | "
              f"{sum(v == 3 for v in valid)}/{len(valid)} |", flush=True)


def trials(objects: str, seeds: int, between: str, budget: int, threshold: float,
           method: str, explorations: str, train: list[Path] | None) -> None:
    """Each trial through the functions ``identify`` runs (``identify --physics`` and
    ``identify --replay``), so the physics side gets what the verb gives ``--between``
    (for ``keep``: the place, the following wrist, no object feet) and the replay side
    the default test databases."""
    names = [info.ycb_id for info in resolve_objects(objects)]
    train = train or train_paths_for(names)
    tests = test_paths_for(names)
    print(f"method {method}, threshold {threshold}, budget {budget}, seeds 0..{seeds - 1}, "
          f"train {[p.name for p in train]}, physics between grasps: {between}\n")
    print("| object | exploration | physics: grasps (median, mean) | decided / correct | "
          "replay ring: grasps / correct | replay held-out: grasps / correct | "
          "physics grasps with < 2 fingers | physics s / grasp |")
    print("|---|---|---|---|---|---|---|---|")
    totals: dict[str, list] = {}
    for strategy in explorations.split(","):
        for name in names:
            common = dict(method=method, exploration=strategy, threshold=threshold,
                          budget=budget, train=train)
            phys = [identify_in_physics_from_files(name, seed=s, between=between, **common)[0]
                    for s in range(seeds)]
            rep = {k: [identify_from_files(name, seed=s, replay=path, **common)[0]
                       for s in range(seeds)] for k, path in tests.items()}
            g = [t.grasps for t in phys]
            walls = [w for t in phys for w in t.wall_times_s]
            ignored = sum(t.grasps_ignored for t in phys)
            cell = {k: f"{statistics.mean(t.grasps for t in v):.1f} / "
                       f"{sum(t.correct for t in v)} of {seeds}" for k, v in rep.items()}
            print(f"| {name} | {strategy} | {statistics.median(g):.0f}, "
                  f"{statistics.mean(g):.1f} | {sum(t.decided for t in phys)} / "
                  f"{sum(t.correct for t in phys)} of {seeds} | {cell['ring']} | "
                  f"{cell['heldout']} | {ignored}/{sum(g)} | {statistics.median(walls):.2f} |",
                  flush=True)
            for key, runs in (("physics", phys), ("ring", rep["ring"]), ("heldout", rep["heldout"])):
                totals.setdefault(f"{strategy} {key}", []).extend(runs)
    print("\n| exploration, source | trials | mean grasps | decided | errors (decided wrong) |")
    print("|---|---|---|---|---|")
    for key, runs in totals.items():
        wrong = sum(t.decided and not t.correct for t in runs)
        print(f"| {key} | {len(runs)} | {statistics.mean(t.grasps for t in runs):.1f} | "
              f"{sum(t.decided for t in runs)} | {wrong} |")


BALLS = "golf_ball,racquetball,tennis_ball,softball"
ACTION_NAMES = ("spread0", "spread30", "tripod")


def continued(setup, result, grasps: int) -> tuple[list[int], list[int], list[np.ndarray]]:
    """Fingers and action of each of ``grasps`` grasps, and the object's centre before
    each and after the last (put down and let go): the run's own, and for a run that
    decided sooner the grasps its diagram goes on making (only the runner's stop is gone)."""
    runner = setup.runner
    cycler, sim = runner.parts.cycler, runner.simulator
    t = cycler.timing
    fingers, actions = list(result.fingers), list(result.actions)
    centres = [centre_of(runner, pose) for pose in result.object_poses]
    cycler_context = cycler.GetMyContextFromRoot(sim.get_context())
    while len(fingers) < grasps:
        latch = len(fingers) * t.period + t.first_latch
        sim.AdvanceTo(latch + 1.0 / 512)
        centres.append(runner.object_centre())
        actions.append(cycler.action(cycler_context))
        sim.AdvanceTo(latch + t.read + 1.0 / 512)
        fingers.append(cycler.GetOutputPort("read_contacts").Eval(cycler_context).num_valid)
    sim.AdvanceTo(grasps * t.period)
    return fingers, actions, [*centres, runner.object_centre()]


def centre_of(runner, pose: list[float]) -> np.ndarray:
    """The object's centre (W, m) with it at ``pose`` (a ``TrialResult.object_poses`` row)."""
    from haptic_drake.sim.pose_sensor import object_axis_point

    scene = runner.parts.scene
    R = RollPitchYaw(np.radians(pose[3:])).ToRotationMatrix().matrix()
    point = object_axis_point(scene.plant, scene.scene_graph, scene.object_body)
    return np.asarray(pose[:3]) + R @ point


def keep_balls(objects: str, seeds: int, grasps: int) -> None:
    """Keep runs of the balls through ``identify --physics``: two fingers on every grasp?"""
    half = 0.5 * GraspConfig().scene.table.size_x
    print(f"keep, passive, threshold 0.999999, {grasps} grasps, seeds 0..{seeds - 1}\n")
    print("| object | seed | grasps per action (spread0, spread30, tripod) | >= 2 fingers | "
          "3 fingers | decided at | largest / last distance from home mm | on the table |")
    print("|---|---|---|---|---|---|---|---|")
    per_action: dict[tuple[str, int], list[int]] = {}
    for info in resolve_objects(objects):
        for seed in range(seeds):
            result, setup = identify_in_physics_from_files(
                info.ycb_id, seed=seed, budget=grasps, threshold=0.999999, between="keep")
            fingers, actions, centres = continued(setup, result, grasps)
            for a, n in zip(actions, fingers):
                per_action.setdefault((info.ycb_id, a), []).append(n)
            far = [1000.0 * float(np.hypot(*c[:2])) for c in centres]
            last = centres[-1]
            on = 0.0 < last[2] < info.height and bool(np.all(np.abs(last[:2]) < half))
            counts = ", ".join(str(actions.count(a)) for a in range(len(ACTION_NAMES)))
            decided = result.grasps if result.decided else "-"
            print(f"| {info.ycb_id} | {seed} | {counts} | {sum(n >= 2 for n in fingers)}/{grasps} | "
                  f"{sum(n == 3 for n in fingers)}/{grasps} | {decided} | {max(far):.0f} / "
                  f"{far[-1]:.0f} | {'yes' if on else 'no'} |", flush=True)
    print("\n| object | action | grasps | >= 2 fingers | 3 fingers |")
    print("|---|---|---|---|---|")
    for info in resolve_objects(objects):
        for a, name in enumerate(ACTION_NAMES):
            n = per_action.get((info.ycb_id, a), [])
            print(f"| {info.ycb_id} | {name} | {len(n)} | {sum(x >= 2 for x in n)} | "
                  f"{sum(x == 3 for x in n)} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timing", action="store_true")
    parser.add_argument("--trials", action="store_true")
    parser.add_argument("--drift", action="store_true")
    parser.add_argument("--keep-balls", action="store_true")
    parser.add_argument("--objects", default=None, help=OBJECT_SET_HELP + " (default paper5; "
                        "--keep-balls: the four small balls)")
    parser.add_argument("--grasps", type=int, default=None,
                        help="grasps per object (--timing: default 6; --keep-balls: 30)")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--between", default="keep", choices=BETWEEN,
                        help="--trials: the object between grasps (default keep: with its "
                        "levers every object holds for 30 grasps, docs/closed_loop.md)")
    parser.add_argument("--budget", type=int, default=30)
    parser.add_argument("--threshold", type=float, default=0.95)
    parser.add_argument("--method", default="PN")
    parser.add_argument("--explorations", default="passive")
    parser.add_argument("--train", type=Path, action="append",
                        help="training database (repeatable; --trials: default the one "
                        "identify uses for the objects; --timing: the paper ring)")
    args = parser.parse_args()
    objects, grasps = args.objects or "paper5", args.grasps or 6
    print(f"machine: {machine()}\n")
    if args.timing:
        timing(objects, grasps, args.train or [DATA / "grasps_ring360.npz"])
    if args.drift:
        drift(objects, grasps)
    if args.keep_balls:
        keep_balls(args.objects or BALLS, args.seeds, args.grasps or 30)
    if args.trials:
        trials(objects, args.seeds, args.between, args.budget, args.threshold,
               args.method, args.explorations, args.train)


if __name__ == "__main__":
    main()
