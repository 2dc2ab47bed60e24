"""Shapes of the procedural YCB models.

Overall sizes come from the catalogue (:mod:`haptic_drake.catalog`, the one source of
object sizes): the primitives are exactly the catalogue's boxes, and the mug and bowl
profiles reach exactly the catalogue's extents. The finer profile numbers of the mug and
the bowl live only here.

Units: the primitive sizes are in metres; the mug and bowl profile tables are in
millimetres (they read better so) and are scaled by :data:`MM` when meshed.
"""

from __future__ import annotations

from haptic_drake.object_catalog import read_builtin_catalog

_SIZES = {o.ycb_id: o.size for o in read_builtin_catalog()[0]}
"""The package catalogue's sizes (the generators read the file, not the registry above
them: docs/architecture.md)."""

MM = 1e-3
"""One millimetre in metres: the unit of the profile tables."""


def _mm(metres: float) -> float:
    """A catalogue length in millimetres, on the 1 nm grid (``0.0813`` -> ``81.3``)."""
    return round(metres / MM, 6)


_TUNA = _SIZES["007_tuna_fish_can"]
_BASEBALL = _SIZES["055_baseball"]
_MUG = _SIZES["025_mug"]
_BOWL = _SIZES["024_bowl"]

# --------------------------------------------------------------------------------------
# Primitives (metres), straight from the catalogue.
# --------------------------------------------------------------------------------------

TUNA_RADIUS = _TUNA[0] / 2
TUNA_HEIGHT = _TUNA[2]
BASEBALL_RADIUS = _BASEBALL[2] / 2
FOAM_SIZE = _SIZES["061_foam_brick"]

# --------------------------------------------------------------------------------------
# Mug (millimetres). Body: outer radius 41, wall 3, floor 4, a lip flaring over the top
# 4 mm to the catalogue's y extent, rim at the catalogue's height. Handle: a D-shaped
# loop in the xz-plane on +x whose outer face is at the catalogue's x extent.
# --------------------------------------------------------------------------------------

MUG_SEGMENTS = 48
"""Angular segments of the mug's body of revolution (a multiple of 4)."""
MUG_OUTER_R = 41.0
MUG_WALL = 3.0
MUG_FLOOR = 4.0
MUG_HEIGHT = _mm(_MUG[2])  # 81.3
MUG_LIP_R = _mm(_MUG[1] / 2)  # 46.5: the lip is the widest part along y
MUG_LIP_HEIGHT = 4.0
MUG_LIP_INNER_FLARE = 4.5
MUG_BOTTOM_CHAMFER = 1.0
MUG_HANDLE_THICKNESS = 8.0  # in the handle plane
MUG_HANDLE_WIDTH = 11.0  # along y
MUG_HANDLE_OUTER_X = _mm(_MUG[0]) - MUG_LIP_R  # 70.5: the box spans -lip .. handle face
MUG_HANDLE_ROOT_X = 39.0  # handle ends are buried inside the 38..41 mm wall
MUG_HANDLE_BAR_X = MUG_HANDLE_OUTER_X - MUG_HANDLE_THICKNESS / 2  # grip bar centreline 66.5
MUG_HANDLE_TOP_Z = 67.0  # centreline of the upper arm (faces 63..71)
MUG_HANDLE_BOTTOM_Z = 15.0  # centreline of the lower arm (faces 11..19)
MUG_HANDLE_CORNER_R = 10.0  # centreline corner radius (inner 6, outer 14)
MUG_HANDLE_CORNER_SEGMENTS = 6
MUG_HANDLE_SECTION_POINTS = 12
MUG_HANDLE_SECTION_EXPONENT = 4.0  # superellipse: a rounded rectangle

# --------------------------------------------------------------------------------------
# Bowl (millimetres). Outer profile (r, z) from ray casts of the YCB scan, with a foot
# ring (contact annulus r 35..42.5), an underside raised 1.2 mm, and a rolled rim reaching
# the catalogue's radius with its top at the catalogue's height (inner top edge r 77).
# The scan point z 15.6 is dropped (0.3 mm off the chord) to save faces.
# --------------------------------------------------------------------------------------

BOWL_SEGMENTS = 48
"""Angular segments of the bowl (a multiple of 4)."""
BOWL_RIM_R = _mm(_BOWL[0] / 2)  # 81.4
BOWL_HEIGHT = _mm(_BOWL[2])  # 55.0
BOWL_WALL = 3.0
BOWL_UNDERSIDE_Z = 1.2
BOWL_FOOT = ((34.0, BOWL_UNDERSIDE_Z), (35.0, 0.0), (42.5, 0.0), (43.4, 1.5))
BOWL_OUTER_WALL = (
    (50.2, 6.0),
    (55.3, 10.7),
    (62.7, 20.5),
    (67.8, 30.2),
    (71.5, 39.9),
    (73.5, 49.6),
)
BOWL_RIM = (
    (78.0, 50.9),
    (BOWL_RIM_R, 52.5),
    (BOWL_RIM_R, 53.8),
    (80.2, BOWL_HEIGHT),
    (77.0, BOWL_HEIGHT),
)
BOWL_INNER_LIP = ((74.2, 53.7), (71.9, 51.0), (70.6, 47.0))
BOWL_FLOOR_FILLET = ((45.0, 5.9), (40.0, BOWL_UNDERSIDE_Z + BOWL_WALL))
