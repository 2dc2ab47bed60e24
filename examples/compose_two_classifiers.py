"""Compose the project's systems in your own diagram: one ContactExtractor feeds a PN and
a P classifier side by side, and a VectorLogSink records both beliefs.

No project builder is used: the plant comes from `add_grasp_scene`, and the hand driver,
grasp cycler, contact extractor, yaw sensor, the two PPFClassifiers and the
ExplorationController (passive, following the PN belief) are wired here by port name.

    python examples/compose_two_classifiers.py --object bowl --grasps 4
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from haptic_drake.cli.identify import belief_columns
from haptic_drake.config import GraspConfig
from haptic_drake.data import load
from haptic_drake.data.defaults import RING, default_path
from haptic_drake.exploration import ExplorationController
from haptic_drake.recognition import PPFClassifier, Recognizer
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.sim import BarrettHandDriver, ContactExtractor, add_grasp_scene
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig, turn_lift
from haptic_drake.sim.pose_sensor import ObjectYawSensor


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--object", default="bowl", help="YCB id or alias (default: bowl)")
    parser.add_argument("--grasps", type=int, default=3, help="how many grasps (default 3)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    ring = load(default_path(RING), check=False)
    base = RecognitionConfig()
    recognizers = {m: Recognizer.train(ring, replace(base, features=replace(base.features, method=m)))
                   for m in ("PN", "P")}

    config, loop = GraspConfig(), LoopCycleConfig()
    builder = DiagramBuilder()
    scene = add_grasp_scene(builder, args.object, config.scene)
    plant = scene.plant
    driver = builder.AddNamedSystem("hand_driver", BarrettHandDriver(plant, scene.hand, config.scene.hand))
    lift = turn_lift(scene.approach, scene.object_info, loop.clearance)
    cycler = builder.AddNamedSystem("grasp_cycler", GraspCycler(config.cycle, loop, scene.approach, lift,
                                                                    time_step=plant.time_step()))
    extractor = builder.AddNamedSystem(
        "contact_extractor", ContactExtractor(plant, scene.hand, scene.object_body, config.contacts))
    sensor = builder.AddNamedSystem("object_yaw_sensor", ObjectYawSensor(scene.object_body))
    t = cycler.timing
    # Each classifier polls once per loop cycle, 1/64 s after the read.
    classifiers = {m: builder.AddNamedSystem(f"classifier_{m}", PPFClassifier(
        r, threshold=0.999, poll_period=t.period, poll_offset=t.first_latch + t.read + 1 / 64))
        for m, r in recognizers.items()}
    controller = builder.AddNamedSystem("controller", ExplorationController(
        "passive", len(ring.objects), np.radians(np.arange(360.0)),
        period=t.period, offset=t.first_latch - loop.choose_lead))

    builder.Connect(cycler.GetOutputPort("grip"), driver.GetInputPort("grip"))
    builder.Connect(plant.get_state_output_port(scene.hand), driver.GetInputPort("hand_state"))
    builder.Connect(driver.GetOutputPort("desired_state"), plant.get_desired_state_input_port(scene.hand))
    builder.Connect(cycler.GetOutputPort("wrist_desired_state"),
                    plant.get_desired_state_input_port(scene.wrist))
    builder.Connect(plant.get_contact_results_output_port(), extractor.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), extractor.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    builder.Connect(extractor.GetOutputPort("contacts"), cycler.GetInputPort("contacts"))
    for classifier in classifiers.values():  # one extractor (latched at the read), two classifiers
        builder.Connect(cycler.GetOutputPort("read_contacts"), classifier.GetInputPort("contacts"))
        builder.Connect(cycler.GetOutputPort("grasp_count"), classifier.GetInputPort("grasp_count"))
    builder.Connect(classifiers["PN"].GetOutputPort("belief"), controller.GetInputPort("belief"))
    builder.Connect(sensor.GetOutputPort("object_yaw"), controller.GetInputPort("object_yaw"))
    builder.Connect(controller.GetOutputPort("grasp_yaw"), cycler.GetInputPort("grasp_yaw"))
    # Log each belief once per loop cycle, at its end (after that cycle's update).
    loggers = {m: LogVectorOutput(c.GetOutputPort("belief"), builder, publish_period=t.period)
               for m, c in classifiers.items()}
    diagram = builder.Build()

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    scene.approach_joint.set_translation(plant.GetMyMutableContextFromRoot(context), -lift)
    for classifier in classifiers.values():
        classifier.set_seed(classifier.GetMyMutableContextFromRoot(context), args.seed)
    controller.set_seed(controller.GetMyMutableContextFromRoot(context), args.seed)
    simulator.Initialize()
    simulator.AdvanceTo(args.grasps * t.period + 1e-9)

    short = belief_columns(ring.objects)
    widths = [max(10, len(s)) for s in short]
    print(f"{scene.object_info.ycb_id}: belief after each grasp, PN and P side by side")
    print("grasp  method " + " ".join(f"{s:>{w}}" for s, w in zip(short, widths)))
    logs = {m: lg.FindLog(context) for m, lg in loggers.items()}
    for k in range(1, args.grasps + 1):  # the sample at k * period follows grasp k
        for m, log in logs.items():
            column = int(np.argmin(np.abs(log.sample_times() - k * t.period)))
            row = log.data()[:, column]
            print(f"{k:5d}  {m:>6} " + " ".join(f"{b:{w}.4f}" for b, w in zip(row, widths)))
    return 0


if __name__ == "__main__":  # bad input: one line and exit 2, as the haptic-drake CLI
    from haptic_drake.cli.reporting import run_main

    raise SystemExit(run_main(main))
