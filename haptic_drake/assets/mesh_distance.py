"""How far apart two triangle meshes' surfaces are: exact point-to-triangle distances.

A simplified collision mesh (:func:`haptic_drake.assets.user_models.cluster_vertices`)
must stay close to the scanned surface, since the fingers touch the collision mesh and
the contacts should be the scan's. trimesh's own closest-point queries need ``rtree``,
which is not a dependency; this module needs only numpy and scipy: a k-d tree over the
triangles' centroids finds the candidates, and the closest point on each candidate
triangle is computed exactly (C. Ericson, *Real-Time Collision Detection*, 2005, 5.1.5).
"""

from __future__ import annotations

import numpy as np
import trimesh

CHUNK = 200_000
"""Point-triangle pairs computed at once (bounds the memory, about 100 MB)."""


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", u, v)


def closest_on_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Closest point to each ``p[i]`` on triangle ``(a[i], b[i], c[i])`` (rows paired)."""
    ab, ac, ap, bp, cp = b - a, c - a, p - a, p - b, p - c
    d1, d2, d3, d4, d5, d6 = _dot(ab, ap), _dot(ac, ap), _dot(ab, bp), _dot(ac, bp), _dot(ab, cp), _dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        out = a + ab * (vb / denom)[:, None] + ac * (vc / denom)[:, None]  # inside the face
        # The edge and vertex regions, least precedence first (later ones win).
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        on = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        out[on] = (b + (c - b) * w[:, None])[on]
        w = d2 / (d2 - d6)
        on = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        out[on] = (a + ac * w[:, None])[on]
        on = (d6 >= 0) & (d5 <= d6)
        out[on] = c[on]
        v = d1 / (d1 - d3)
        on = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        out[on] = (a + ab * v[:, None])[on]
        on = (d3 >= 0) & (d4 <= d3)
        out[on] = b[on]
        on = (d1 <= 0) & (d2 <= 0)
        out[on] = a[on]
    bad = ~np.all(np.isfinite(out), axis=1)  # a degenerate triangle: its nearest corner
    if bad.any():
        corners = np.stack([a[bad], b[bad], c[bad]], axis=1)
        nearest = np.argmin(np.linalg.norm(corners - p[bad][:, None], axis=2), axis=1)
        out[bad] = corners[np.arange(len(corners)), nearest]
    return out


def distance_to_surface(points: np.ndarray, mesh: trimesh.Trimesh) -> np.ndarray:
    """Exact distance from each point to the nearest point of ``mesh``'s triangles."""
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float).reshape(-1, 3)
    tri = mesh.triangles
    centroids = tri.mean(axis=1)
    reach = np.linalg.norm(tri - centroids[:, None], axis=2).max(axis=1)  # centroid to corner
    # The few large triangles (a scan's capped hole) are measured against every point, the
    # rest through a k-d tree of their centroids, whose search radius then stays small.
    limit = 2.0 * float(np.percentile(reach, 99))
    small, large = np.flatnonzero(reach <= limit), np.flatnonzero(reach > limit)
    out = np.full(len(points), np.inf)
    step = 4096
    if len(small):
        tree, r = cKDTree(centroids[small]), float(reach[small].max())
        for start in range(0, len(points), step):
            out[start:start + step] = _distances(points[start:start + step], tri[small], tree, r)
    step = max(1, CHUNK // max(1, len(large)))
    for start in range(0, len(points) if len(large) else 0, step):
        p = points[start:start + step]
        rows, cols = np.repeat(np.arange(len(p)), len(large)), np.tile(large, len(p))
        d = _pair_distances(p, tri, rows, cols).reshape(len(p), len(large)).min(axis=1)
        out[start:start + step] = np.minimum(out[start:start + step], d)
    return out


def _distances(points: np.ndarray, tri: np.ndarray, tree, reach: float) -> np.ndarray:
    k = min(4, len(tri))
    _, near = tree.query(points, k=k)
    near = np.asarray(near).reshape(len(points), k)
    rows = np.repeat(np.arange(len(points)), k)
    upper = _pair_distances(points, tri, rows, near.reshape(-1)).reshape(len(points), k).min(axis=1)
    # A triangle nearer than ``upper`` has its centroid within upper + reach of the point.
    candidates = tree.query_ball_point(points, upper + reach + 1e-12)
    sizes = np.fromiter((len(c) for c in candidates), dtype=np.int64, count=len(points))
    rows = np.repeat(np.arange(len(points)), sizes)
    cols = np.concatenate([np.asarray(c, dtype=np.int64) for c in candidates])
    best = upper.copy()
    np.minimum.at(best, rows, _pair_distances(points, tri, rows, cols))
    return best


def _pair_distances(points: np.ndarray, tri: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    out = np.empty(len(rows))
    for start in range(0, len(rows), CHUNK):
        r, c = rows[start:start + CHUNK], cols[start:start + CHUNK]
        p = points[r]
        t = tri[c]
        out[start:start + CHUNK] = np.linalg.norm(p - closest_on_triangles(p, t[:, 0], t[:, 1], t[:, 2]), axis=1)
    return out


def surface_samples(mesh: trimesh.Trimesh, level: int = 3) -> np.ndarray:
    """Points on every triangle of ``mesh``: a barycentric grid with ``level`` steps per
    edge (corners, edge points and inner points; deterministic)."""
    weights = np.array([(i, j, level - i - j) for i in range(level + 1) for j in range(level + 1 - i)],
                       dtype=float) / level
    return np.einsum("wk,fkd->fwd", weights, mesh.triangles).reshape(-1, 3)


def surface_deviation(simplified: trimesh.Trimesh, original: trimesh.Trimesh) -> float:
    """How far (m) ``simplified``'s surface strays from ``original``'s, either way: the
    largest distance from a point of one (the original's vertices; a grid on each of the
    simplified triangles) to the other surface. An approximation of the Hausdorff
    distance from below that is exact at the points measured."""
    out = distance_to_surface(surface_samples(simplified), original)
    back = distance_to_surface(original.vertices, simplified)
    return float(max(out.max(initial=0.0), back.max(initial=0.0)))
