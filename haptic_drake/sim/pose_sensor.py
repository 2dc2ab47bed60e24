"""ObjectYawSensor: the object's yaw from the plant's body poses, the stand-in for a pose
sensor (an external camera, say) that the active strategies need."""

from __future__ import annotations

import math

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import Body
from pydrake.systems.framework import BasicVector, Context, LeafSystem


def yaw_of(X_WO: RigidTransform) -> float:
    """Yaw about W z of the object's x axis (rad, in (-pi, pi]); also right for a tilted
    object, as the heading of its x axis projected on the table."""
    R = X_WO.rotation().matrix()
    return math.atan2(R[1, 0], R[0, 0])


class ObjectYawSensor(LeafSystem):
    """The object's yaw in the world.

    Input ports:
        body_poses: ``plant.get_body_poses_output_port()``.
    Output ports:
        object_yaw (1): rad about W z (+z up, counterclockwise seen from above), for the
            ExplorationController's ``object_yaw``.
    Parameters: the object body (its index, taken once here).
    """

    def __init__(self, object_body: Body):
        super().__init__()
        self._index = int(object_body.index())
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self.DeclareVectorOutputPort(
            "object_yaw", 1, self._calc, prerequisites_of_calc={self._poses.ticket()}
        )

    def _calc(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, yaw_of(self._poses.Eval(context)[self._index]))


class ObjectHeightSensor(LeafSystem):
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
        super().__init__()
        self._index = int(object_body.index())
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self.DeclareVectorOutputPort(
            "object_height", 1, self._calc, prerequisites_of_calc={self._poses.ticket()}
        )

    def _calc(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, float(self._poses.Eval(context)[self._index].translation()[2]))
