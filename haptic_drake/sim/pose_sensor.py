"""ObjectYawSensor: the object's yaw from the plant's body poses, the stand-in for a pose
sensor (an external camera, say) that the active strategies need."""

from __future__ import annotations

import math
from collections.abc import Callable

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import Body
from pydrake.systems.framework import BasicVector, Context, LeafSystem


def yaw_of(X_WO: RigidTransform) -> float:
    """Yaw about W z of the object's x axis (rad, in (-pi, pi]); also right for a tilted
    object, as the heading of its x axis projected on the table."""
    R = X_WO.rotation().matrix()
    return math.atan2(R[1, 0], R[0, 0])


class _ObjectPoseReading(LeafSystem):
    """One number read off the object's pose in the world (what a camera over the table
    gives): the shared body of the sensors below, which differ only in what they read."""

    def __init__(self, object_body: Body, name: str, read: Callable[[RigidTransform], float]):
        super().__init__()
        self._index, self._read = int(object_body.index()), read
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self.DeclareVectorOutputPort(
            name, 1, self._calc, prerequisites_of_calc={self._poses.ticket()}
        )

    def _calc(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._read(self._poses.Eval(context)[self._index]))


class ObjectYawSensor(_ObjectPoseReading):
    """The object's yaw in the world.

    Input ports:
        body_poses: ``plant.get_body_poses_output_port()``.
    Output ports:
        object_yaw (1): rad about W z (+z up, counterclockwise seen from above), for the
            ExplorationController's ``object_yaw``.
    Parameters: the object body (its index, taken once here).
    """

    def __init__(self, object_body: Body):
        super().__init__(object_body, "object_yaw", yaw_of)


def height_of(X_WO: RigidTransform) -> float:
    """The z of the object's frame in the world (its nominal pose rests at z = 0)."""
    return float(X_WO.translation()[2])


class ObjectHeightSensor(_ObjectPoseReading):
    """How high the object is held above where it rests: the z of its frame in the world
    (its nominal pose rests at z = 0), as a camera over the table would give it.

    Input ports:
        body_poses: ``plant.get_body_poses_output_port()``.
    Output ports:
        object_height (1): m, for the GraspCycler's place phase (how far to lower a
            lifted object before opening the hand).
    Parameters: the object body.
    """

    def __init__(self, object_body: Body):
        super().__init__(object_body, "object_height", height_of)
