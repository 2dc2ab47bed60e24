"""How a mesh comes to rest on a table: its stable poses and how likely each is.

The quasi-static drop model of trimesh's ``compute_stable_poses`` (Goldberg et al.,
"Part pose statistics", the algorithm of ``trimesh.poses``): dropped in a uniformly random
orientation, the object first lands on the face of its convex hull that the downward
direction from its centre of mass passes through (probability: that face's solid angle
seen from the centre of mass over 4 pi); a face on which the centre of mass does not
project inside topples over the edge it projects beyond, until it reaches one it does
(a stable face). trimesh's own function needs networkx, which is not among this
package's dependencies, so the same steps are written here with numpy: deterministic
(no sampling of the centre of mass), stable faces within :data:`SAME_FACE_DEG` of each
other counted as one resting face.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

SAME_FACE_DEG = 1.0
"""Stable hull faces whose normals are this close (deg) are one resting face (a scan's
noisy flat bottom, a face split into triangles)."""


ALIGN_GAIN = 0.01
"""A footprint is turned to line up with x and y only if that shrinks its bounding
rectangle by more than this fraction."""


def solid_angles(triangles: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Solid angle (sr) of each triangle seen from ``point`` (Van Oosterom and Strackee)."""
    a, b, c = (triangles[:, i] - point for i in range(3))
    la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
    triple = np.abs(np.einsum("ij,ij->i", a, np.cross(b, c)))
    denominator = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc
                   + np.einsum("ij,ij->i", a, c) * lb + np.einsum("ij,ij->i", b, c) * la)
    return 2.0 * np.arctan2(triple, denominator)


def _topple_targets(hull: trimesh.Trimesh, com: np.ndarray) -> np.ndarray:
    """For each hull face, the face it topples onto (itself if the centre of mass projects
    inside it): across the edge opposite its vertex with the most negative barycentric
    coordinate of the projection, the edge that the line from the face's centroid to the
    projection crosses first."""
    normals = hull.face_normals
    triangles = hull.triangles
    distance = np.einsum("ij,ij->i", normals, com - triangles[:, 0])
    projected = com - distance[:, None] * normals
    bary = trimesh.triangles.points_to_barycentric(triangles, projected)
    across = {}
    for face, (f0, f1) in zip(hull.face_adjacency, hull.face_adjacency_edges):
        key = (min(f0, f1), max(f0, f1))
        across.setdefault(key, []).extend([face[0], face[1]])
    targets = np.arange(len(hull.faces))
    for i in np.flatnonzero(np.any(bary < 0, axis=1)):
        k = int(np.argmin(bary[i]))
        j0, j1 = (int(v) for v in np.delete(hull.faces[i], k))
        pair = across.get((min(j0, j1), max(j0, j1)), [])
        others = [f for f in pair if f != i]
        if others:
            targets[i] = others[0]
    return targets


def resting_faces(mesh: trimesh.Trimesh, com: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """The resting faces of ``mesh`` (its convex hull) with its centre of mass at ``com``:
    (outward unit normal, probability), most likely first (equals: the one nearer the
    mesh's own bottom, normal -z, first). Probabilities sum to 1."""
    hull = mesh.convex_hull
    com = np.asarray(com, dtype=float)
    prob = solid_angles(hull.triangles, com) / (4.0 * math.pi)
    targets = _topple_targets(hull, com)
    sink = np.arange(len(targets))
    for _ in range(len(targets)):  # toppling lowers the centre of mass: no cycles
        following = targets[sink]
        if np.array_equal(following, sink):
            break
        sink = following
    stable = np.flatnonzero(targets == np.arange(len(targets)))
    mass = {int(f): 0.0 for f in stable}
    for f, s in enumerate(sink):
        if int(s) in mass:
            mass[int(s)] += float(prob[f])
    groups: list[list] = []  # [normal, probability]
    cos_same = math.cos(math.radians(SAME_FACE_DEG))
    for f in sorted((f for f in mass if mass[f] > 0), key=lambda f: (-mass[f], f)):
        normal = hull.face_normals[f]
        for g in groups:
            if float(np.dot(g[0], normal)) >= cos_same:
                g[1] += mass[f]
                break
        else:
            groups.append([normal.copy(), mass[f]])
    total = sum(p for _, p in groups) or 1.0
    out = [(n, p / total) for n, p in groups]
    out.sort(key=lambda t: (-t[1], float(t[0][2]), *t[0]))
    return out


def rotation_onto_table(normal: np.ndarray) -> np.ndarray:
    """The smallest rotation turning the outward ``normal`` of a face to -z (the face
    down on the table): the identity for a face already at the bottom."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    down = np.array([0.0, 0.0, -1.0])
    axis = np.cross(n, down)
    s, c = float(np.linalg.norm(axis)), float(np.dot(n, down))
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])  # upside down: about x
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * K @ K


def aligning_yaw(points: np.ndarray) -> float:
    """The turn about z (rad, in (-pi/4, pi/4]) that lines the smallest bounding rectangle
    of ``points`` (n x 2, the footprint) up with x and y (rotating calipers: one of the
    hull's edges lies along a side of it); equal areas: the smallest turn; 0 unless it
    shrinks the rectangle by :data:`ALIGN_GAIN`."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = points[ConvexHull(points).vertices]
    except QhullError:  # a flat footprint: nothing to line up
        return 0.0
    edges = np.roll(hull, -1, axis=0) - hull
    angles = np.unique(np.round(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2), 12))

    def area(turn: float) -> float:
        c, s = np.cos(turn), np.sin(turn)
        turned = hull @ np.array([[c, s], [-s, c]])
        return float(np.prod(turned.max(axis=0) - turned.min(axis=0)))

    turns = [float(-t if t <= np.pi / 4 else np.pi / 2 - t) for t in angles]  # (-pi/4, pi/4]
    best = min(turns, key=lambda t: (round(area(t), 12), abs(t)))
    # A round footprint (a can's) gains nothing from a turn: keep the file's yaw.
    return best if area(best) < (1.0 - ALIGN_GAIN) * area(0.0) else 0.0
