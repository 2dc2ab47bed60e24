"""ObjectYawSensor: the object's yaw from the plant's body poses, the stand-in for a pose
sensor (an external camera, say) that the active strategies need; ObjectHeightSensor its
lift; ObjectTopSensor its highest point (a depth camera looking down), for the measured
approach height."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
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


def _shape_support(shape) -> "Callable[[np.ndarray, np.ndarray], float] | None":
    """``top(R_WG, p_WG)``: the highest z in W of ``shape`` at pose (R_WG, p_WG), exact:
    the support function in +z of a primitive, or the highest vertex of a mesh's convex
    hull (the highest point of any mesh is a hull vertex). None: a shape with no top
    (a half space)."""
    from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, HalfSpace, Mesh, Sphere

    if isinstance(shape, Sphere):
        r = shape.radius()
        return lambda R, p: p[2] + r
    if isinstance(shape, Ellipsoid):
        axes = np.array([shape.a(), shape.b(), shape.c()])
        return lambda R, p: p[2] + float(np.linalg.norm(R[2] * axes))
    if isinstance(shape, (Cylinder, Capsule)):
        r, half = shape.radius(), shape.length() / 2
        if isinstance(shape, Capsule):  # a segment swept by a sphere
            return lambda R, p: p[2] + half * abs(R[2, 2]) + r
        return lambda R, p: p[2] + half * abs(R[2, 2]) + r * math.sqrt(max(0.0, 1.0 - R[2, 2] ** 2))
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        return lambda R, p: p[2] + float(np.abs(R[2]) @ half)
    if isinstance(shape, (Mesh, Convex)):
        hull = shape.GetConvexHull()  # scaled, in G
        vertices = np.array([hull.vertex(i) for i in range(hull.num_vertices())]).T  # (3, k)
        return lambda R, p: p[2] + float(np.max(R[2] @ vertices))
    if isinstance(shape, HalfSpace):
        return None
    raise TypeError(f"ObjectTopSensor: no support function for a {type(shape).__name__}")


def object_top_function(plant, scene_graph, object_body: Body) -> Callable[[RigidTransform], float]:
    """``top(X_WO)``: the highest point (z in W, m) of ``object_body``'s collision
    geometry with the body at X_WO, from the geometry itself (any primitive or mesh)."""
    inspector = scene_graph.model_inspector()
    parts = []
    for gid in plant.GetCollisionGeometriesForBody(object_body):
        support = _shape_support(inspector.GetShape(gid))
        if support is not None:
            X_BG = inspector.GetPoseInFrame(gid)
            parts.append((X_BG.rotation().matrix(), X_BG.translation(), support))
    if not parts:
        raise ValueError(f"body {object_body.name()} has no collision geometry with a top")

    def top(X_WO: RigidTransform) -> float:
        R_WO, p_WO = X_WO.rotation().matrix(), X_WO.translation()
        return max(s(R_WO @ R, p_WO + R_WO @ p) for R, p, s in parts)

    return top


class ObjectTopSensor(_ObjectPoseReading):
    """The highest point of the object above the support: the stand-in for a depth camera
    looking down on the table, which sees the object's top whatever the object is.

    Computed exactly from the object's collision geometry (support functions of the
    primitives, the convex hull's vertices of a mesh) at its current pose, so it follows
    an object that was moved or tilted.

    Input ports:
        body_poses: ``plant.get_body_poses_output_port()``.
    Output ports:
        object_top (1): m, z of the highest point in W (the support's top face is z = 0),
            for the grasp's measured approach height (``scene.policy``).
    Parameters: the plant, its scene graph and the object body (the geometry is read
        once here, from the scene graph's model).
    """

    def __init__(self, plant, scene_graph, object_body: Body):
        top_at = object_top_function(plant, scene_graph, object_body)
        super().__init__(object_body, "object_top", top_at)
        self.top_at = top_at
        """``top_at(X_WO)``: what the sensor reads with the object at X_WO."""


def object_axis_point(plant, scene_graph, object_body: Body) -> np.ndarray:
    """The point of the object's vertical axis (its frame's z axis, on which the scene
    centres it) half way between its lowest and highest points, in its own frame O: the
    centre a camera sees, whether the object stands, lies on its side or has rolled."""
    top = object_top_function(plant, scene_graph, object_body)
    flipped = RigidTransform(RotationMatrix.MakeXRotation(math.pi))  # z -> -z
    z_top, z_bottom = top(RigidTransform()), -top(flipped)
    return np.array([0.0, 0.0, 0.5 * (z_top + z_bottom)])


class ObjectCentreSensor(LeafSystem):
    """Where the object is on the table: x, y in W of the middle of its vertical axis
    (:func:`object_axis_point`), the stand-in for a camera locating the object, for a
    closed loop that re-centres the hand over it at each grasp (``loop.follow``). At the
    object's nominal pose it reads (0, 0), the wrist's axis.

    Input ports:
        body_poses: ``plant.get_body_poses_output_port()``.
    Output ports:
        object_centre (2): m, x and y in W, for the GraspCycler's ``object_centre``.
    Parameters: the plant, its scene graph and the object body (the geometry is read
        once here).
    """

    def __init__(self, plant, scene_graph, object_body: Body):
        super().__init__()
        self._index = int(object_body.index())
        self.point = object_axis_point(plant, scene_graph, object_body)
        """The point it reports, in the object's frame (m)."""
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclareVectorOutputPort("object_centre", 2, self._calc,
                                     prerequisites_of_calc={self._poses.ticket()})

    def _calc(self, context: Context, output: BasicVector) -> None:
        X_WO = self._poses.Eval(context)[self._index]
        output.SetFromVector((X_WO @ self.point)[:2])
