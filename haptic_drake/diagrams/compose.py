"""The recognition side on a station: a PPFClassifier and an ExplorationController
connected to any station's ports (:mod:`haptic_drake.sim.station`) in five ``Connect``
calls (and, where the station has them, ``hand.reading`` and ``hand.action_command``),
timed by the station's :class:`~haptic_drake.sim.station.GraspSchedule`."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from haptic_drake.diagrams.pose import add_pose_classifier, yaw_classes
from haptic_drake.errors import ConfigError
from haptic_drake.exploration.controller import ExplorationController
from haptic_drake.exploration.strategies import GraspCandidates, PosePredictions
from haptic_drake.recognition.classifier import PPFClassifier
from haptic_drake.recognition.pose_belief import PoseBeliefConfig
from haptic_drake.recognition.pose_classifier import PoseBeliefClassifier
from haptic_drake.recognition.pose_tables import PoseTable
from haptic_drake.recognition.recognizer import Recognizer


def add_classifier(builder: DiagramBuilder, station: Any, recognizer: Recognizer,
                   threshold: float | None = None, name: str = "ppf_classifier") -> PPFClassifier:
    """A PPFClassifier reading ``station``'s ``contacts`` and ``grasp_count``, polling
    once per grasp just after the read."""
    if recognizer.needs_hand and not station.HasOutputPort("hand.reading"):
        raise ConfigError(f"method {recognizer.config.features.method} needs the hand's "
                          "reading, and this station has no hand.reading port")
    s = station.schedule
    classifier = builder.AddNamedSystem(name, PPFClassifier(
        recognizer, threshold, poll_period=s.period, poll_offset=s.classify_offset))
    builder.Connect(station.GetOutputPort("contacts"), classifier.GetInputPort("contacts"))
    builder.Connect(station.GetOutputPort("grasp_count"), classifier.GetInputPort("grasp_count"))
    if station.HasOutputPort("hand.reading"):
        builder.Connect(station.GetOutputPort("hand.reading"),
                        classifier.GetInputPort("hand_reading"))
    return classifier


def add_controller(builder: DiagramBuilder, station: Any, classifier: PPFClassifier,
                   strategy: str = "passive", predictions: PosePredictions | None = None,
                   yaws: np.ndarray | GraspCandidates | None = None,
                   name: str = "exploration_controller",
                   object_yaw: Any = None, yaw_classes: int = 0,
                   avoid_misses: bool | None = None, miss_table: np.ndarray | None = None,
                   miss_risk: float | None = None) -> ExplorationController:
    """An ExplorationController following ``classifier``'s belief and the station's
    ``object_yaw``, commanding its ``wrist.yaw_command``; ``yaws`` (rad) are the poses
    passive draws from (default: the predictions' ring, else a 1-degree ring).
    ``object_yaw``: another output port to take the object's yaw from (a
    PoseBeliefClassifier's ``object_yaw``; then it is connected by the caller once it
    exists: pass ``"later"``). ``avoid_misses``: the controller also reads the station's
    ``contacts`` and ``grasp_count`` and does not choose again an action that missed,
    nor (with a ``miss_table``) a grasp the training predicts to miss with a chance
    above ``miss_risk`` (``loop.avoid_misses``, ``loop.miss_risk``). Unset, both are the
    station's own (a GraspStation's ``loop``: on for ``keep``; a ReplayStation's: off),
    so a loop composed by hand chooses as ``identify --physics`` does."""
    loop = getattr(station, "loop", None)
    if avoid_misses is None:
        avoid_misses = bool(loop is not None and loop.avoid_misses)
    if miss_risk is None:
        miss_risk = loop.miss_risk if loop is not None else 0.05
    if yaws is None:
        yaws = predictions.yaws if predictions is not None else np.radians(np.arange(360.0))
    s = station.schedule
    actions = (predictions.candidates.actions if predictions is not None else
               yaws.actions if isinstance(yaws, GraspCandidates) else np.zeros(1))
    if np.any(actions != 0) and not station.HasInputPort("hand.action_command"):
        raise ConfigError(f"the training ring has {int(np.max(actions)) + 1} actions, and this "
                          "station takes no hand.action_command: it could grasp only action 0")
    controller = builder.AddNamedSystem(name, ExplorationController(
        strategy, len(classifier.objects), yaws, predictions,
        period=s.period, offset=s.choose_offset, yaw_classes=yaw_classes,
        avoid_misses=avoid_misses, miss_table=miss_table, miss_risk=miss_risk))
    builder.Connect(classifier.GetOutputPort("belief"), controller.GetInputPort("belief"))
    if avoid_misses:
        for port in ("contacts", "grasp_count"):
            builder.Connect(station.GetOutputPort(port), controller.GetInputPort(port))
    if object_yaw is None:
        builder.Connect(station.GetOutputPort("object_yaw"), controller.GetInputPort("object_yaw"))
    elif object_yaw != "later":
        builder.Connect(object_yaw, controller.GetInputPort("object_yaw"))
    builder.Connect(controller.GetOutputPort("grasp_yaw"),
                    station.GetInputPort("wrist.yaw_command"))
    # The action is chosen with the yaw and held until the next choice, after the
    # classifier's update: at that update it is the action of the grasp just read.
    if station.HasInputPort("hand.action_command"):
        builder.Connect(controller.GetOutputPort("grasp_action"),
                        station.GetInputPort("hand.action_command"))
    builder.Connect(controller.GetOutputPort("grasp_action"),
                    classifier.GetInputPort("grasp_action"))
    return controller


def add_recognition(
    builder: DiagramBuilder, station: Any, recognizer: Recognizer, threshold: float | None,
    strategy: str, predictions: PosePredictions | None, yaws: Any,
    pose_table: PoseTable | None = None, pose_source: str | None = None,
    pose_config: PoseBeliefConfig | None = None, miss_table: np.ndarray | None = None,
) -> tuple[PPFClassifier, ExplorationController, PoseBeliefClassifier | None]:
    """The whole recognition side on ``station``, as every loop has it (the library's
    :func:`~haptic_drake.diagrams.factory.make_recognition_loop`, the paper protocol's
    :func:`~haptic_drake.diagrams.replay.build_replay_diagram`): the classifier, the
    controller and, with a ``pose_table``, the pose belief beside them, which with
    ``pose_source="touch"`` gives the controller the object's yaw. The pose belief reads
    the hand's yaw of each grasp from the station's ``wrist.yaw`` where it has one (a
    replay snaps the command to a recorded grasp), else the commanded yaw."""
    classifier = add_classifier(builder, station, recognizer, threshold)
    touch = pose_source == "touch"
    controller = add_controller(
        builder, station, classifier, strategy, predictions, yaws,
        object_yaw="later" if touch else None, miss_table=miss_table,
        yaw_classes=yaw_classes(pose_table, pose_source or "sensor", pose_config))
    pose = None
    if pose_table is not None:
        s = station.schedule
        replayed = station.HasOutputPort("wrist.yaw")
        pose = add_pose_classifier(
            builder, recognizer, pose_table, classifier, station.GetOutputPort("contacts"),
            station.GetOutputPort("grasp_count"),
            station.GetOutputPort("wrist.yaw") if replayed else controller.GetOutputPort("grasp_yaw"),
            s.period, s.classify_offset, pose_config,
            grasp_action=station.GetOutputPort("hand.action") if replayed
            else controller.GetOutputPort("grasp_action"))
        if touch:
            builder.Connect(pose.GetOutputPort("object_yaw"), controller.GetInputPort("object_yaw"))
        if controller.HasInputPort("pose_belief"):
            builder.Connect(pose.GetOutputPort("pose_belief"), controller.GetInputPort("pose_belief"))
    return classifier, controller, pose
