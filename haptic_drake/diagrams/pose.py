"""The pose belief in a loop: a PoseBeliefClassifier beside the PPFClassifier, and what a
run reads off it (:mod:`haptic_drake.recognition.pose_classifier`)."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, OutputPort

from haptic_drake.recognition.classifier import PPFClassifier
from haptic_drake.recognition.pose_belief import PoseBeliefConfig
from haptic_drake.recognition.pose_classifier import PoseBeliefClassifier
from haptic_drake.recognition.pose_tables import PoseTable
from haptic_drake.recognition.recognizer import Recognizer


def add_pose_classifier(
    builder: DiagramBuilder, recognizer: Recognizer, table: PoseTable,
    classifier: PPFClassifier, contacts: OutputPort, grasp_count: OutputPort,
    hand_yaw: OutputPort, period: float, offset: float,
    config: PoseBeliefConfig | None = None, name: str = "pose_classifier",
    grasp_action: OutputPort | None = None,
) -> PoseBeliefClassifier:
    """A PoseBeliefClassifier reading the grasps the classifier reads and the hand yaw
    (and ``grasp_action``, the port the classifier's ``grasp_action`` reads) of each,
    polling with it; its ``object_yaw`` follows the classifier's most likely object."""
    pose = builder.AddNamedSystem(name, PoseBeliefClassifier(
        recognizer, table, config, poll_period=period, poll_offset=offset))
    builder.Connect(contacts, pose.GetInputPort("contacts"))
    builder.Connect(grasp_count, pose.GetInputPort("grasp_count"))
    builder.Connect(hand_yaw, pose.GetInputPort("hand_yaw"))
    if grasp_action is not None:
        builder.Connect(grasp_action, pose.GetInputPort("grasp_action"))
    builder.Connect(classifier.GetOutputPort("belief"), pose.GetInputPort("object_belief"))
    return pose


def yaw_classes(table: PoseTable | None, source: str,
                config: PoseBeliefConfig | None = None) -> int:
    """How many yaw classes the controller's ``pose_belief`` has: the pose table's
    with the pose from touch scored over the belief, else 0 (no such port)."""
    expected = (config or PoseBeliefConfig()).expected
    return table.num_bins if table is not None and source == "touch" and expected else 0


def pose_fields(pose: PoseBeliefClassifier | None, context: Context, object_index: int,
                true_yaw: float | None, source: str | None) -> dict[str, Any]:
    """TrialResult's pose fields after a run: the yaw estimate of ``object_index`` (the
    decided or most likely object), its spread and period, and the true yaw (rad in)."""
    if pose is None:
        return {}
    estimate, spread = pose.estimates(context)
    period = float(pose.table.period_deg[object_index])
    fields: dict[str, Any] = {"pose_source": source, "yaw_period_deg": period,
                              "object_yaw_deg": None if true_yaw is None
                              else float(np.degrees(true_yaw) % 360.0)}
    if not np.isnan(estimate[object_index]):
        fields.update(yaw_estimate_deg=float(np.degrees(estimate[object_index])),
                      yaw_spread_deg=float(np.degrees(spread[object_index])))
    return fields


def pose_config_for(between: str) -> PoseBeliefConfig:
    """The pose belief's motion model for a ``between`` placement: ``shuffle`` puts the
    object down at a new yaw before every grasp (``moved`` 1: each grasp's yaw is its
    own); ``keep`` and ``reset`` leave it to drift."""
    return PoseBeliefConfig(moved=1.0 if between == "shuffle" else 0.0)
