"""One scenario, one station, one loop: what a Drake user composes from
``make_station``, ``train`` and ``make_recognition_loop`` under a plain ``AdvanceTo`` is
what ``identify`` runs, grasp for grasp."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from haptic_drake.diagrams import make_recognition_loop, make_station, train
from haptic_drake.diagrams.from_files import identify_from_files, identify_in_physics_from_files
from haptic_drake.errors import ConfigError
from haptic_drake.scenario import DEFAULT_POSE_SOURCE, Scenario
from haptic_drake.diagrams import ReplayStation
from haptic_drake.sim.station import GraspStation, initialize

RING = Path(__file__).resolve().parents[1] / "data" / "grasps_paper5_ring120x3.npz"
SURE = 1.0 - 1e-12


def _scenario(**fields) -> Scenario:
    scenario = Scenario(object="foam_brick", train=[str(RING)], seed=2, **fields)
    return replace(scenario, recognition=replace(scenario.recognition, threshold=SURE))


def _beliefs(loop, station, grasps: int, seed: int) -> list[list[float]]:
    """The classifier's belief after each of ``grasps`` grasps, under plain AdvanceTo."""
    simulator = Simulator(loop.diagram)
    context = simulator.get_mutable_context()
    initialize(loop.diagram, context, seed)
    s, out = station.schedule, []
    for k in range(grasps):
        simulator.AdvanceTo(k * s.period + s.classify_offset + 1e-9)
        out.append(loop.classifier.belief(loop.classifier.GetMyContextFromRoot(context)).tolist())
    return out


@pytest.mark.slow
def test_the_four_calls_run_what_identify_physics_runs():
    scenario = _scenario()
    station = make_station(scenario)
    assert isinstance(station, GraspStation) and station.between == "keep"
    loop = make_recognition_loop(station, train(scenario), scenario)
    mine = _beliefs(loop, station, 3, scenario.seed)
    assert not station.HasOutputPort("object_yaw")  # the CLI's default: the pose from touch
    cli, _ = identify_in_physics_from_files("foam_brick", train=[RING], seed=2, budget=3,
                                            threshold=SURE, pose_source=DEFAULT_POSE_SOURCE)
    assert mine == cli.beliefs


def test_the_replay_scenario_runs_what_identify_runs():
    scenario = _scenario(replay=str(RING))
    station = make_station(scenario)
    assert isinstance(station, ReplayStation)
    loop = make_recognition_loop(station, train(scenario), scenario)
    assert station.still  # the pose belief follows the object where it lies
    cli, _ = identify_from_files("foam_brick", train=[RING], seed=2, budget=4, threshold=SURE,
                                 pose_source=DEFAULT_POSE_SOURCE)
    # (the default naive Bayes may pass even SURE before the budget: compare what it ran)
    assert len(cli.beliefs) >= 2
    assert _beliefs(loop, station, len(cli.beliefs), scenario.seed) == cli.beliefs


def test_into_a_users_own_builder():
    scenario = _scenario(replay=str(RING))
    builder = DiagramBuilder()
    station = make_station(scenario, builder)
    loop = make_recognition_loop(station, train(scenario), scenario, builder)
    assert loop.diagram is None  # the user builds
    names = [s.get_name() for s in builder.Build().GetSystems()]
    assert names == ["station", "ppf_classifier", "exploration_controller", "pose_classifier"]


def test_a_scenario_without_an_object_is_one_error():
    with pytest.raises(ConfigError, match="names no object"):
        make_station(Scenario())


@pytest.mark.slow
def test_the_readme_screenful_runs_and_names_the_bowl():
    """The README's composition example, as it stands there (three grasps of the bowl)."""
    import re

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    (block,) = [b for b in re.findall(r"^```python\n(.*?)^```", readme, flags=re.M | re.S)
                if "make_station" in b]
    space: dict = {}
    exec(compile(block, "README.md", "exec"), space)
    loop, simulator = space["loop"], space["simulator"]
    classifier = loop.classifier
    belief = classifier.belief(classifier.GetMyContextFromRoot(simulator.get_context()))
    assert classifier.objects[int(belief.argmax())] == "024_bowl"
    assert classifier.grasps_used(classifier.GetMyContextFromRoot(simulator.get_context())) >= 2


@pytest.mark.slow
def test_with_the_pose_from_touch_the_four_calls_run_what_identify_physics_runs():
    """``pose_source: touch``: the station has no pose sensor, the pose belief gives the
    controller the object's yaw, and the beliefs are identify's, grasp for grasp."""
    # keep: the object stays where the grasps leave it (reset and shuffle: the battery).
    scenario = replace(_scenario(exploration="active", pose_source="touch", between="keep"))
    station = make_station(scenario)
    assert not station.HasOutputPort("object_yaw")
    loop = make_recognition_loop(station, train(scenario), scenario)
    assert loop.pose is not None
    cli, _ = identify_in_physics_from_files(
        "foam_brick", exploration="active", train=[RING], seed=2, budget=2, threshold=SURE,
        between="keep", pose_source="touch")
    mine = _beliefs(loop, station, 2, scenario.seed)
    assert mine == cli.beliefs  # bit for bit


def test_the_stop_rule_ends_a_users_run_where_identify_ends():
    """``StopRule`` is the runners' stop (a decision or the budget) as a monitor for a
    diagram built by hand: it stops the four calls' run at identify's decision."""
    from haptic_drake.diagrams import StopRule

    scenario = replace(_scenario(replay=str(RING)), recognition=replace(
        Scenario().recognition, threshold=0.9))
    station = make_station(scenario)
    loop = make_recognition_loop(station, train(scenario), scenario)
    simulator = Simulator(loop.diagram)
    initialize(loop.diagram, simulator.get_mutable_context(), scenario.seed)
    simulator.set_monitor(StopRule(budget=20).monitor(loop.classifier))
    simulator.AdvanceTo(21 * station.schedule.period)
    ctx = loop.classifier.GetMyContextFromRoot(simulator.get_context())
    cli, _ = identify_from_files("foam_brick", train=[RING], seed=2, budget=20, threshold=0.9,
                                 pose_source=DEFAULT_POSE_SOURCE)
    assert cli.decision != -1 and cli.grasps < 20  # it decided before the budget
    assert (loop.classifier.decision(ctx), loop.classifier.grasps_used(ctx)) == \
        (cli.decision, cli.grasps)
    assert simulator.get_context().get_time() < 21 * station.schedule.period  # stopped early
    with pytest.raises(ConfigError, match="budget must be >= 1"):
        StopRule(budget=0)
