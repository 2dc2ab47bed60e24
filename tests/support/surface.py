"""Physical truth of a contact: it lies on the object model's surface, and its normal
points out of the object there.

The surfaces are read from the object's SDFormat model (its collision geometry), so the
check holds the simulation to the model it simulated: exact signed distances for the
sphere, box and cylinder, exact closest points on the OBJ triangles for the meshes (mug,
bowl). Everything is vectorised over contacts, so whole databases check in seconds.

The rules (per contact, in the object frame O; limits per object in :data:`LIMITS`):

- Position: the signed distance to the surface (negative inside) is within
  [-inside, outside]. Rigid objects: 1 mm either way (the contact surface is the
  object's surface; a patch centroid on a curved face sits a little inside it).
  Compliant objects are pressed in by the fingers, so ``inside`` is their measured
  indentation.
- Normal: the contact normal n agrees (cosine above ``MIN_ALIGNMENT``) with the outward
  surface normal at p (the gradient of the signed distance) or with that of the surface
  rounded by ``ROUNDING`` (the gradient at p + ROUNDING * n). On a face both are the face
  normal; at a convex edge or rim the rounded one passes any blend of the adjacent face
  normals, as a patch averaging its normal over the edge gives; a flipped normal gives a
  cosine near -1 with both.
- The mug's handle joints: a finger pressing the body right beside a handle root also
  touches the handle, and Drake gives one contact surface in two pieces whose centroid
  floats in the concave corner between them, up to 7.9 mm out (measured on the ring with
  the feet; 6.1 mm without). There, and only
  there (:func:`mug_handle_joint`), a contact may be up to ``JOINT_OUTSIDE`` out with a
  normal cosine above ``JOINT_MIN_ALIGNMENT``; such contacts must stay rare
  (``MAX_JOINT_FRACTION``, :func:`joint_allowance`).
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import trimesh
from pydrake.math import RigidTransform, RollPitchYaw

from haptic_drake.assets.locate import models_dir
from haptic_drake.assets.ycb import dimensions as dims
from haptic_drake.catalog import resolve_object


@dataclass(frozen=True)
class Limits:
    inside: float = 1e-3
    """How far inside the surface a contact may be (m)."""
    outside: float = 1e-3
    """How far outside (m)."""


LIMITS: dict[str, Limits] = {
    "007_tuna_fish_can": Limits(),
    "025_mug": Limits(),
    # F3 of the policy's spread-0 grasp (palm 120 mm up) presses the concave corner under
    # the rolled rim (74.5 mm from the axis, 42.4 mm up, normal 26 deg below horizontal):
    # the contact surface comes in two pieces and its centroid sits up to 2.69 mm out
    # (measured: every such contact of the policy ring and held-out set; the normals
    # within 15 deg). The per-object approach (palm 130 mm up) stayed within 1 mm.
    "024_bowl": Limits(outside=2.8e-3),
    # Compliant (hydroelastic modulus 1e7 Pa): measured indentation up to 1.1 mm.
    "055_baseball": Limits(inside=2.5e-3),
    # Soft foam (2e5 Pa): the fingers press 2-7 mm in (measured up to 7.0 mm).
    "061_foam_brick": Limits(inside=8e-3),
    # ycb20. Rigid: the golf ball, cans, boxes and cups (cups: their OBJ mesh).
    **{oid: Limits() for oid in (
        "058_golf_ball", "005_tomato_soup_can", "002_master_chef_can", "010_potted_meat_can",
        "009_gelatin_box", "008_pudding_box", "004_sugar_box", "077_rubiks_cube",
        "065-a_cups", "065-j_cups")},
    # Rigid, but at diagonal yaws F3 closes on a top corner of the 200 mm block: the patch
    # wraps the vertex and its centroid sits up to 1.07 mm inside (ring:360, 47 of 1080).
    "036_wood_block": Limits(inside=1.5e-3),
    # Compliant at the baseball's 1e7 Pa: its allowance (measured up to 1.04 mm in 4 ring
    # grasps each with the measured approaches; the rigid ones within 0.45 mm).
    "054_softball": Limits(inside=2.5e-3),
    "017_orange": Limits(inside=2.5e-3),
    # Compliant at 1e6 Pa, ten times softer: measured up to 3.2 mm in the same grasps.
    "056_tennis_ball": Limits(inside=5e-3),
    "057_racquetball": Limits(inside=5e-3),
}
ROUNDING = 0.02
"""Radius (m) of the rounding of edges against which normals are judged."""
MIN_ALIGNMENT = 0.8
"""Least cosine between a contact normal and the outward surface normal (37 deg)."""
JOINT_OUTSIDE = 8.5e-3
JOINT_MIN_ALIGNMENT = 0.7
MAX_JOINT_FRACTION = 0.05
"""The handle-joint allowance is for a rare case: at most this rate of a set's contacts
(measured 2.4-3.7 % on the ring, jitter and held-out sets; 5 of 90 on the 30 held-out mugs
of ycb20, hence the sampling margin of :func:`joint_allowance`)."""
_JOINT_REACH = 0.013
"""How far (m) from a handle arm's centreline, along the body, the joint zone reaches
(a held-out mug contact of ycb20 was 12.3 mm above the lower arm)."""


def joint_allowance(contacts: int) -> float:
    """How many of ``contacts`` may use the joint allowance: the rate
    ``MAX_JOINT_FRACTION`` plus two standard deviations of its sampling spread, so a
    small set (30 grasps) is not failed by chance while a systematic offset still is."""
    p = MAX_JOINT_FRACTION
    return max(1.0, p * contacts + 2.0 * np.sqrt(p * (1.0 - p) * contacts))


def mug_handle_joint(p_O: np.ndarray) -> np.ndarray:
    """Whether points p_O (n, 3) are on the mug's body beside a handle root: the body wall
    (38..50 mm from the axis) within 20 mm of the handle plane toward +x, and within
    12 mm of the height of a handle arm."""
    mm = 1e-3
    rho = np.linalg.norm(p_O[:, :2], axis=1)
    near_arm = np.minimum(np.abs(p_O[:, 2] - dims.MUG_HANDLE_BOTTOM_Z * mm),
                          np.abs(p_O[:, 2] - dims.MUG_HANDLE_TOP_Z * mm)) <= _JOINT_REACH
    beside = (p_O[:, 0] > 0) & (np.abs(p_O[:, 1]) <= 20 * mm)
    on_wall = (rho >= (dims.MUG_OUTER_R - dims.MUG_WALL) * mm) & (rho <= 50 * mm)
    return near_arm & beside & on_wall


class Surface(Protocol):
    def closest(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For points p (n, 3) in the geometry's frame G: signed distance (n,) to the
        surface (negative inside) and the outward normal (n, 3) of the signed distance
        there (its gradient)."""


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-15)


def _box_sdf(q: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance and gradient for an axis-aligned box of half-sizes ``half``, at
    points with non-negative coordinates q (n, k) (mirror the gradient back after)."""
    excess = q - half
    outside = np.maximum(excess, 0.0)
    out_norm = np.linalg.norm(outside, axis=1)
    is_outside = out_norm > 0
    # Inside: the nearest face is the one with the largest (least negative) excess.
    face_normal = np.eye(q.shape[1])[np.argmax(excess, axis=1)]
    gradient = np.where(is_outside[:, None], outside / np.maximum(out_norm, 1e-15)[:, None], face_normal)
    return np.where(is_outside, out_norm, np.max(excess, axis=1)), gradient


@dataclass(frozen=True)
class Sphere:
    radius: float

    def closest(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.linalg.norm(p, axis=1) - self.radius, _unit(p)


@dataclass(frozen=True)
class Box:
    size: tuple[float, float, float]

    def closest(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        distance, gradient = _box_sdf(np.abs(p), np.asarray(self.size) / 2)
        return distance, gradient * np.where(p < 0, -1.0, 1.0)


@dataclass(frozen=True)
class Cylinder:
    radius: float
    length: float
    """Along G's z axis, centred on G's origin."""

    def closest(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # A 2-D box in (distance from the axis, |z|).
        q = np.column_stack([np.linalg.norm(p[:, :2], axis=1), np.abs(p[:, 2])])
        distance, g = _box_sdf(q, np.array([self.radius, self.length / 2]))
        radial = _unit(np.column_stack([p[:, :2], np.zeros(len(p))]))
        axial = np.column_stack([np.zeros((len(p), 2)), np.where(p[:, 2] < 0, -1.0, 1.0)])
        return distance, g[:, :1] * radial + g[:, 1:] * axial


def _closest_on_segments(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Closest points (n, m, 3) on segments a-b (m, 3) to points q (n, 1, 3)."""
    ab = b - a
    t = np.clip(np.einsum("nmk,mk->nm", q - a, ab) / np.einsum("mk,mk->m", ab, ab), 0.0, 1.0)
    return a + t[..., None] * ab


@dataclass(frozen=True)
class Mesh:
    """A closed triangle mesh wound outward; exact closest points, a chunk of nearby
    points at a time, over the triangles that bounding spheres cannot rule out."""

    vertices: np.ndarray
    faces: np.ndarray
    chunk: int = 32

    @functools.cached_property
    def _triangles(self) -> tuple[np.ndarray, ...]:
        a, b, c = (self.vertices[self.faces[:, k]] for k in range(3))
        centre = (a + b + c) / 3
        radius = np.max(np.linalg.norm(np.stack([a, b, c]) - centre, axis=-1), axis=0)
        return a, b, c, _unit(np.cross(b - a, c - a)), centre, radius

    def _candidates(self, q: np.ndarray) -> np.ndarray:
        """Triangles that can be the nearest to a point of q (n, 3), from bounding-sphere
        bounds, so that the exact pass sees only a few."""
        *_, centre, radius = self._triangles
        to_centre = np.linalg.norm(q[:, None, :] - centre, axis=-1)
        upper = np.min(to_centre + radius, axis=1)  # >= each point's distance
        return np.flatnonzero(np.any(to_centre - radius <= upper[:, None] + 1e-9, axis=0))

    def _exact(self, q: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distances (n, k) from q (n, 1, 3) to triangles ``tri`` (k,), closest points (n, k, 3)."""
        a, b, c, normal = (x[tri] for x in self._triangles[:4])
        height = np.einsum("nmk,mk->nm", q - a, normal)
        foot = q - height[..., None] * normal
        inside = np.ones(height.shape, dtype=bool)
        for u, v in ((a, b), (b, c), (c, a)):
            inside &= np.einsum("nmk,mk->nm", np.cross(v - u, foot - u), normal) >= 0
        best, dist = foot, np.where(inside, np.abs(height), np.inf)
        for u, v in ((a, b), (b, c), (c, a)):
            point = _closest_on_segments(q, u, v)
            d = np.linalg.norm(q - point, axis=-1)
            closer = d < dist
            best, dist = np.where(closer[..., None], point, best), np.where(closer, d, dist)
        return dist, best

    def closest(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        distance, gradient = np.empty(len(p)), np.empty((len(p), 3))
        # Chunks of neighbouring points (sorted on a 1 cm grid) share their candidates.
        order = np.lexsort(np.floor(p / 0.01).T[::-1])
        for start in range(0, len(p), self.chunk):
            index = order[start:start + self.chunk]
            distance[index], gradient[index] = self._closest_chunk(p[index])
        return distance, gradient

    def _closest_chunk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tri = self._candidates(q)
        normal = self._triangles[3][tri]
        dist, point = self._exact(q[:, None, :], tri)
        rows = np.arange(len(q))
        face = np.argmin(dist, axis=1)
        d, n_face, offset = dist[rows, face], normal[face], q - point[rows, face]
        # Outside if the offset leaves through any face sharing the closest point (at an
        # edge or vertex, one adjacent face alone can give the wrong side).
        tied = dist <= d[:, None] + 1e-9
        outside = np.any(tied & (np.einsum("nk,mk->nm", offset, normal) > 0), axis=1)
        gradient = np.where((outside & (d > 1e-9))[:, None], _unit(offset), n_face)
        return np.where(outside, d, -d), gradient


@dataclass(frozen=True)
class ObjectSurface:
    """An object's collision surface and its pose X_OG in the object frame O."""

    geometry: Surface
    X_OG: np.ndarray

    def closest(self, p_O: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance and outward normal (in O) at points p_O (n, 3)."""
        R, t = self.X_OG[:3, :3], self.X_OG[:3, 3]
        distance, n_G = self.geometry.closest((p_O - t) @ R)  # R^T (p - t), row-wise
        return distance, n_G @ R.T


def _parse_geometry(geometry: ET.Element, model_dir: Path) -> Surface:
    shape = geometry[0]
    if shape.tag == "sphere":
        return Sphere(float(shape.findtext("radius")))
    if shape.tag == "box":
        return Box(tuple(float(v) for v in shape.findtext("size").split()))
    if shape.tag == "cylinder":
        return Cylinder(float(shape.findtext("radius")), float(shape.findtext("length")))
    if shape.tag == "mesh":
        mesh = trimesh.load(model_dir / shape.findtext("uri"), force="mesh")
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0, (
            "outward face normals need a closed mesh wound outward")
        return Mesh(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces))
    raise ValueError(f"no surface check for <{shape.tag}>")


@functools.lru_cache(maxsize=None)
def object_surface(object_name: str) -> ObjectSurface:
    """The surface of the (single) collision geometry of a catalogued object's model."""
    ycb_id = resolve_object(object_name).ycb_id
    sdf = models_dir() / "ycb" / ycb_id / f"{ycb_id}.sdf"
    (collision,) = ET.parse(sdf).getroot().iter("collision")
    xyzrpy = [float(v) for v in (collision.findtext("pose") or "0 0 0 0 0 0").split()]
    X_OG = RigidTransform(RollPitchYaw(xyzrpy[3:]), xyzrpy[:3]).GetAsMatrix4()
    return ObjectSurface(_parse_geometry(collision.find("geometry"), sdf.parent), X_OG)


@dataclass(frozen=True)
class SurfaceReport:
    """Per valid contact: signed distance to the surface (m, negative inside), cosine of
    its normal with the outward surface normal, and whether it is at a mug handle joint."""

    object_id: str
    distance: np.ndarray
    alignment: np.ndarray
    joint: np.ndarray

    @property
    def on_surface(self) -> np.ndarray:
        limits = LIMITS[self.object_id]
        return (self.distance >= -limits.inside) & (self.distance <= limits.outside)

    @property
    def off_at_joint(self) -> np.ndarray:
        """Off the surface, but at a handle joint within its allowance."""
        return ~self.on_surface & self.joint & (self.distance >= 0) & (self.distance <= JOINT_OUTSIDE)

    def failures(self) -> np.ndarray:
        """Indices of the contacts that break the rules (module docstring)."""
        least = np.where(self.off_at_joint, JOINT_MIN_ALIGNMENT, MIN_ALIGNMENT)
        return np.flatnonzero(~((self.on_surface | self.off_at_joint) & (self.alignment > least)))

    def summary(self) -> str:
        return (f"{self.object_id}: {self.distance.size} contacts, distance "
                f"{1000 * self.distance.min():.2f}..{1000 * self.distance.max():.2f} mm, "
                f"least alignment {self.alignment.min():.3f}, {int(self.off_at_joint.sum())} off "
                f"the surface at a handle joint")


def to_object_frame(X_PO: np.ndarray, p_P: np.ndarray, n_P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Contacts (m, k, 3) in the palm frame P to the object frame O, one X_PO (m, 4, 4) per
    grasp (or one (4, 4) for all)."""
    X_PO = np.broadcast_to(X_PO, (len(p_P), 4, 4))
    R_PO, p_PO = X_PO[:, :3, :3], X_PO[:, :3, 3]
    # p_O = R_PO^T (p_P - p_PO); n_O = R_PO^T n_P
    p_O = np.einsum("mji,mkj->mki", R_PO, p_P - p_PO[:, None, :])
    n_O = np.einsum("mji,mkj->mki", R_PO, n_P)
    return p_O, n_O


def check_contacts(
    object_name: str, position: np.ndarray, normal: np.ndarray, valid: np.ndarray, X_PO: np.ndarray,
) -> SurfaceReport:
    """Surface report of the valid contacts of grasps of one object (palm-frame arrays as
    a database stores them: position, normal (m, 3, 3), valid (m, 3), X_PO (m, 4, 4))."""
    ycb_id = resolve_object(object_name).ycb_id
    p_O, n_O = to_object_frame(np.asarray(X_PO), np.asarray(position), np.asarray(normal))
    valid = np.asarray(valid, dtype=bool)
    p, n = p_O[valid], _unit(n_O[valid])
    surface = object_surface(ycb_id)
    distance, outward = surface.closest(p)
    _, rounded = surface.closest(p + ROUNDING * n)
    # The better of the surface normal at p (right near concave features, where the
    # rounded surface's would be a neighbouring face's) and that of the rounded surface
    # (right at convex edges, where p's nearest face is one side of the edge).
    alignment = np.maximum(np.einsum("ij,ij->i", n, outward), np.einsum("ij,ij->i", n, rounded))
    joint = mug_handle_joint(p) if ycb_id == "025_mug" else np.zeros(len(p), dtype=bool)
    return SurfaceReport(ycb_id, distance, alignment, joint)


def assert_on_surface(object_name: str, position, normal, valid, X_PO) -> SurfaceReport:
    """Fail, listing the worst contacts, unless every valid contact is on the surface
    with an outward normal (and the handle-joint allowance stays rarely used)."""
    report = check_contacts(object_name, position, normal, valid, X_PO)
    bad = report.failures()
    assert report.distance.size > 0, f"{object_name}: no valid contact to check"
    assert bad.size == 0, (
        f"{report.summary()}; {bad.size} break the rules, first: "
        + ", ".join(f"#{i} ({1000 * report.distance[i]:.2f} mm, cos {report.alignment[i]:.3f}"
                    f"{', handle joint' if report.joint[i] else ''})" for i in bad[:5])
    )
    allowed = joint_allowance(report.distance.size)
    assert report.off_at_joint.sum() <= allowed, report.summary()
    return report
