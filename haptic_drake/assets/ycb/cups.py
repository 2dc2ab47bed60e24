"""The 065 stacking cups: thin open cups of revolution (a flat floor, a straight wall),
rigid ``.obj`` meshes like the mug's body.

The rim's outer diameter and the height are the catalogue's; the wall and floor
thickness are ours (:data:`CUP_WALL`, :data:`CUP_FLOOR`): no source read gives them, and
the real cups' ~1 mm plastic (13 g over the small cup's ~136 cm^2, 38 g over the large
one's ~330 cm^2) is thinner than a fingertip's contact patch is deep, so the wall is 2 mm
like the bowl's modelled wall (the mass stays the catalogue's). Nor does a source give the
base diameter, so the wall is straight, not tapered as the real cups are to nest.
"""

from __future__ import annotations

import numpy as np
import trimesh

from haptic_drake.assets.ycb.canonical import canonical_mesh
from haptic_drake.assets.ycb.dimensions import MM
from haptic_drake.assets.ycb.revolve import revolve_profile
from haptic_drake.assets.ycb.validation import validate_mesh
from haptic_drake.object_info import ObjectInfo

CUP_SEGMENTS = 48
"""Angular segments of a cup (a multiple of 4)."""
CUP_WALL = 2.0
"""Wall thickness (mm)."""
CUP_FLOOR = 2.0
"""Floor thickness (mm)."""
CUP_BOTTOM_CHAMFER = 1.0
"""Chamfer of the outer bottom edge (mm), as the mug's."""


def cup_profile(obj: ObjectInfo) -> np.ndarray:
    """Closed (r, z) cross-section of a cup, mm (axis -> outside -> rim -> inside)."""
    r = round(obj.size[0] / 2 / MM, 6)
    h = round(obj.size[2] / MM, 6)
    w, f, c = CUP_WALL, CUP_FLOOR, CUP_BOTTOM_CHAMFER
    return np.array([(0.0, 0.0), (r - c, 0.0), (r, c), (r, h), (r - w, h), (r - w, f), (0.0, f)])


def cup_mesh(obj: ObjectInfo) -> trimesh.Trimesh:
    """The cup surface, metres, canonical order (validated)."""
    body = revolve_profile(cup_profile(obj), CUP_SEGMENTS)
    validate_mesh(body, obj.ycb_id, MM)
    mesh = canonical_mesh(body, MM)
    validate_mesh(mesh, obj.ycb_id)
    return mesh
