"""One scenario, one station, one loop: the calls a Drake user composes a run from, and
the ones ``identify`` runs (manipulation's ``LoadScenario`` -> ``MakeHardwareStation``).

    scenario = load_scenario("run.yaml")          # haptic_drake.scenario
    station = make_station(scenario)              # physics (or replay) station
    trained = train(scenario)                     # what the recognition side needs
    loop = make_recognition_loop(station, trained, scenario)
    simulator = Simulator(loop.diagram)
    initialize(loop.diagram, simulator.get_mutable_context(), scenario.seed)
    simulator.AdvanceTo(3 * station.schedule.period)

Everything ``scenario.between`` implies is derived inside the station
(:class:`~haptic_drake.sim.station.GraspStation`: keep's levers, the object on its own
geometry), and the controller takes its miss avoidance from it, so this loop is the one
``identify --physics`` runs (``tests/test_factory.py``). ``reset`` and ``shuffle`` put
the object back inside the diagram too (the station's
:class:`~haptic_drake.sim.placer.ObjectPlacer`; the first placement is
:func:`~haptic_drake.sim.station.initialize`'s), so a plain ``AdvanceTo`` runs what
:class:`~haptic_drake.diagrams.physics.PhysicsLoopRunner` runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder

from haptic_drake.diagrams.compose import add_recognition
from haptic_drake.diagrams.pose import pose_config_for
from haptic_drake.diagrams.replay_station import ReplayStation
from haptic_drake.diagrams.training import miss_table, train_recognition
from haptic_drake.errors import ConfigError
from haptic_drake.exploration.controller import ExplorationController
from haptic_drake.exploration.strategies import PosePredictions
from haptic_drake.recognition.classifier import PPFClassifier
from haptic_drake.recognition.pose_belief import PoseBeliefConfig
from haptic_drake.recognition.pose_classifier import PoseBeliefClassifier
from haptic_drake.recognition.pose_tables import PoseTable
from haptic_drake.recognition.recognizer import Recognizer
from haptic_drake.sim.cycle import loop_for
from haptic_drake.sim.station import GraspStation


@dataclass(frozen=True)
class Trained:
    """What the recognition side of a run is made of: the recognizer, the exploration's
    candidates (and pose predictions for active and infogain), and which trained grasps
    missed their object (for a loop that avoids misses)."""

    recognizer: Recognizer
    predictions: PosePredictions | None
    yaws: Any
    miss_table: np.ndarray | None
    train_paths: tuple[Path, ...]
    pose_table: PoseTable | None = None
    """The pose belief's table (with ``scenario.pose_source``), else None."""


@dataclass(frozen=True)
class RecognitionLoop:
    """A station with its classifier and controller; ``diagram`` once built."""

    station: Any
    classifier: PPFClassifier
    controller: ExplorationController
    diagram: Diagram | None = None
    pose: PoseBeliefClassifier | None = None
    """The pose belief beside the classifier (with ``scenario.pose_source``)."""


def _object(scenario: Any) -> str:
    if scenario.object is None:
        raise ConfigError("the scenario names no object (object: ...)")
    return scenario.object


def make_station(scenario: Any, builder: DiagramBuilder | None = None,
                 meshcat: Meshcat | None = None) -> GraspStation | ReplayStation:
    """The robot's side of ``scenario``'s run: its ``replay`` database's grasps of its
    object (a ReplayStation) when it names one, else the physics GraspStation on its
    object with its ``grasp``, ``loop`` and ``between``. Added to ``builder`` (as
    ``station``) when given."""
    from haptic_drake.data import load

    scenario.validate()
    name = _object(scenario)
    if scenario.replay is not None:  # with a pose belief the object stays where it lies
        station = ReplayStation(load(scenario.replay, check=False), name,
                                still=scenario.pose_source is not None)
    else:
        station = GraspStation(name, scenario.grasp, scenario.loop, meshcat,
                               yaw_sensor=scenario.pose_source != "touch",
                               between=scenario.between)
    if builder is not None:
        builder.AddNamedSystem("station", station)
    return station


def train(scenario: Any) -> Trained:
    """Train ``scenario``'s recognition on its ``train`` databases (default: the committed
    ring of the approach policy for its object, as ``identify``)."""
    from haptic_drake.data import load
    from haptic_drake.data.defaults import train_paths_for

    scenario.validate()
    paths = tuple(Path(p) for p in (scenario.train or train_paths_for(
        [scenario.object] if scenario.object else None)))
    dbs = [load(p, check=False) for p in paths]
    recognizer, predictions, yaws = train_recognition(dbs, scenario.recognition,
                                                      scenario.exploration)
    loop = loop_for(scenario.loop, scenario.between)
    table = None
    if scenario.pose_source is not None:
        from haptic_drake.recognition.pose_classifier import train_pose_table

        table = train_pose_table(recognizer, dbs, 0, _pose_config(scenario))
    return Trained(recognizer, predictions, yaws, miss_table(dbs, recognizer, loop), paths,
                   table)


def _pose_config(scenario: Any) -> PoseBeliefConfig:
    return scenario.pose if scenario.pose is not None else pose_config_for(scenario.between)


def make_recognition_loop(station: Any, trained: Trained, scenario: Any,
                          builder: DiagramBuilder | None = None) -> RecognitionLoop:
    """The classifier and the controller on ``station`` (``scenario``'s exploration and
    threshold). With ``builder`` (the one ``station`` was added to) they are added to it
    and the caller builds; without, a diagram of the three is built and returned."""
    own = builder is None
    if own:
        builder = DiagramBuilder()
        builder.AddNamedSystem("station", station)
    classifier, controller, pose = add_recognition(
        builder, station, trained.recognizer, scenario.recognition.threshold,
        scenario.exploration, trained.predictions, trained.yaws, trained.pose_table,
        scenario.pose_source, _pose_config(scenario), trained.miss_table)
    diagram = None
    if own:
        for port in ("belief", "decision", "confidence"):
            builder.ExportOutput(classifier.GetOutputPort(port), port)
        diagram = builder.Build()
    return RecognitionLoop(station, classifier, controller, diagram, pose)
