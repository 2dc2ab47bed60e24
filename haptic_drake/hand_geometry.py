"""The Barrett BH8-280's dimensions and joint limits: the facts the hand model is built
from (:mod:`haptic_drake.assets.barrett`, which generates the SDFormat file) and that the
configs check an approach against (:mod:`haptic_drake.approach_config`). Plain data on
the ground floor of the layers (docs/architecture.md), so a config needs no model
generator.

Sources: Barrett Technology's BH8-280 documentation (the BarrettHand BH8-series
datasheet and the Barrett support wiki pages "BH8-280 Kinematics, Joint Ranges,
Conversion Factors", https://support.barrett.com/wiki/Hand/280) for the frame convention
(origin at the mounting face, +z the approach axis) and the joint ranges; the BH8-280 URDF
exported from Barrett's CAD for the HERB robot
(https://github.com/personalrobotics/herb_description, ``robots/bh280.urdf.xacro``) for the
joint origins; the primitive boxes and cylinders are measured from the Barrett CAD meshes
that ship with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# Joint limits (rad): proximal 0-140 deg, distal 0-48 deg, spread 0-180 deg.
PROXIMAL_LIMIT = math.radians(140.0)
DISTAL_LIMIT = math.radians(48.0)
SPREAD_LIMIT = math.pi

Pose = tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class Box:
    center: tuple[float, float, float]
    size: tuple[float, float, float]


@dataclass(frozen=True)
class Cylinder:
    center: tuple[float, float, float]
    radius: float
    length: float
    """Along the link's z axis."""


# Primitive geometry in each link frame (metres), measured from the CAD meshes.
PALM_GEOMETRY: tuple[Box | Cylinder, ...] = (
    Cylinder((0.0, 0.0, 0.02075), 0.0445, 0.0415),  # lower body
    Box((0.0, 0.0, 0.07275), (0.086, 0.056, 0.0125)),  # palm plate, surface at z 79 mm
    Box((0.0, -0.002, 0.05405), (0.0246, 0.080, 0.0251)),  # spine under the plate
    Box((0.0, 0.0503, 0.0663), (0.0264, 0.0311, 0.0514)),  # F3 fixed knuckle post
)
KNUCKLE_GEOMETRY = (
    Box((0.014, 0.0, -0.024), (0.052, 0.0246, 0.030)),  # low arm under the palm plate
    Box((0.051, 0.0, -0.00925), (0.022, 0.0246, 0.0485)),  # clevis around the proximal axis
)
PROXIMAL_GEOMETRY = (Box((0.040, 0.00125, 0.0), (0.070, 0.0275, 0.020)),)
DISTAL_GEOMETRY = (
    Box((0.01925, 0.00075, 0.0), (0.0575, 0.0205, 0.023)),
    Cylinder((0.048, 0.0008, 0.0), 0.0102, 0.023),  # rounded fingertip
)

# Joint origins in the parent link frame (xyz, fixed-axis rpy), HERB BH8-280 CAD values.
HALF_PI = math.pi / 2
F1_SPREAD_ORIGIN: Pose = (-0.025, 0.0, 0.0754, 0.0, 0.0, -HALF_PI)
F2_SPREAD_ORIGIN: Pose = (0.025, 0.0, 0.0754, 0.0, 0.0, -HALF_PI)
KNUCKLE_TO_PROXIMAL: Pose = (0.050, 0.0008, 0.0, HALF_PI, 0.0, 0.0)
F3_PROXIMAL_ORIGIN: Pose = (-0.0008, 0.050, 0.0754, HALF_PI, 0.0, HALF_PI)
PROXIMAL_TO_DISTAL: Pose = (0.06994, 0.0030, 0.0002, 0.0, 0.0, math.radians(40.0))
PALM_SURFACE_HEIGHT = 0.079  # m above the mount face
