"""A grasp database behind a GraspStation's ports: :class:`ReplayStation`.

A user swaps simulated for recorded grasps by changing the line that makes the station
(:func:`~haptic_drake.diagrams.factory.make_station` does it for a scenario with
``replay``), and the paper's protocol (:func:`~haptic_drake.diagrams.replay.build_replay_diagram`)
runs on it too. It lives here, above ``sim`` and ``data``, because it joins the two: the
station contract of :mod:`haptic_drake.sim.station` and the recorded grasps of
:class:`~haptic_drake.data.replay.RecordedGraspSource`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydrake.systems.framework import Context, Diagram, DiagramBuilder

from haptic_drake.data.replay import RecordedGraspSource
from haptic_drake.sim.station import GraspSchedule

REPLAY_OUTPUTS = ("contacts", "grasp_count", "object_yaw", "row", "hand.reading",
                  "hand.action", "wrist.yaw")
"""A ReplayStation's outputs, in order."""


def start_yaw(seed: int) -> float:
    """Where the object lies before a replayed run's first grasp (rad, drawn from the
    seed), when it stays where it lies: a pose from touch must find it."""
    return float(np.random.default_rng([int(seed), 19]).uniform(0.0, 2.0 * np.pi))


class ReplayStation(Diagram):
    """A grasp database behind a GraspStation's ports (``wrist.yaw_command`` and
    ``hand.action_command`` in; ``contacts``, ``grasp_count``, ``object_yaw``, ``row``,
    ``hand.reading``, ``hand.action`` and ``wrist.yaw`` out): the recorded grasp of the
    commanded action (unconnected: 0) nearest each yaw command, one per ``period`` s,
    read from ``period / 4`` on (``schedule``). The default Context replays
    ``object_name``.

    ``still``: the object stays where it lies (``source.set_object_yaw``) instead of
    taking each recorded row's own yaw, and the hand goes to the row's relative yaw from
    there: a pose belief from touch can then follow the object (``wrist.yaw``, the hand's
    yaw of the last grasp, is what it reads). The rows chosen are the same either way.
    """

    def __init__(self, db: Any, object_name: str | None = None, period: float = 1.0,
                 still: bool = False):
        super().__init__()
        builder = DiagramBuilder()
        source = builder.AddNamedSystem(
            "grasp_source", RecordedGraspSource(db, period, period / 4, object_name,
                                                still=still))
        builder.ExportInput(source.GetInputPort("grasp_yaw"), "wrist.yaw_command")
        builder.ExportInput(source.GetInputPort("grasp_action"), "hand.action_command")
        for port in ("contacts", "grasp_count", "object_yaw", "row"):
            builder.ExportOutput(source.GetOutputPort(port), port)
        builder.ExportOutput(source.GetOutputPort("hand_reading"), "hand.reading")
        builder.ExportOutput(source.GetOutputPort("action"), "hand.action")
        builder.ExportOutput(source.GetOutputPort("hand_yaw"), "wrist.yaw")
        builder.BuildInto(self)
        self.source = source
        self.still = bool(still)
        self.schedule = GraspSchedule(period, 0.0, period / 2)

    def place_object(self, root_context: Context, between: str, seed: int, grasp: int) -> None:
        """Recorded grasps lie where they were recorded; a ``still`` object lies, before
        the first grasp, at the seed's :func:`start_yaw` (as the paper protocol's
        runner puts it), which the hand never knows."""
        if self.still and grasp == 0:
            self.source.set_object_yaw(self.source.GetMyMutableContextFromRoot(root_context),
                                       start_yaw(seed))
