"""A scan-like mesh made in the test: what a laser scan of a real object looks like to the
loader (a triangle soup with every vertex repeated per triangle, a little noise, a hole,
an origin far from the object, millimetres)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh


def scan_like_cylinder(path: Path, radius_mm: float = 35.0, height_mm: float = 90.0,
                       origin_mm: tuple[float, float, float] = (120.0, -40.0, 300.0),
                       noise_mm: float = 0.05, seed: int = 0) -> trimesh.Trimesh:
    """Write a scan-like cylinder (STL or OBJ by suffix) and return the clean primitive it
    came from, in metres and in the object's own frame (bottom centre at the origin)."""
    clean = trimesh.creation.cylinder(radius=radius_mm, height=height_mm, sections=48)
    rng = np.random.default_rng(seed)
    vertices = clean.vertices + rng.normal(0.0, noise_mm, size=clean.vertices.shape)
    vertices += np.asarray(origin_mm) + [0.0, 0.0, height_mm / 2]
    triangles = vertices[clean.faces][3:]  # three triangles dropped: a hole
    soup = trimesh.Trimesh(vertices=triangles.reshape(-1, 3),
                           faces=np.arange(3 * len(triangles)).reshape(-1, 3), process=False)
    soup.export(str(path))
    primitive = clean.copy()
    primitive.apply_translation([0.0, 0.0, height_mm / 2])
    primitive.apply_scale(1e-3)
    return primitive
