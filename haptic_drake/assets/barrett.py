"""Generator of the Barrett BH8-280 hand model (SDFormat, primitives only).

Sources: Barrett Technology's BH8-280 documentation, i.e. the BarrettHand BH8-series
datasheet and the Barrett support wiki pages "BH8-280 Kinematics, Joint Ranges,
Conversion Factors" and "Inertial Tensors and Mass Properties"
(https://support.barrett.com/wiki/Hand/280), for the frame convention (origin at the
mounting face, +z the approach axis), the joint ranges and Barrett's masses and
inertias; the BH8-280 URDF exported from Barrett's CAD for the HERB robot
(https://github.com/personalrobotics/herb_description, ``robots/bh280.urdf.xacro``)
for the joint origins; the primitive boxes and cylinders are measured from the Barrett
CAD meshes that ship with it. The F1/F2 spread coupling (1:1, mirrored) is a
``drake:mimic`` coupler constraint; the proximal/distal coupling and the TorqueSwitch
live in :mod:`haptic_drake.sim.hand` because the real hand realises them with a clutch,
not a fixed ratio.

Regenerate with ``haptic-drake models``.
"""

from __future__ import annotations

from pathlib import Path

from haptic_drake.assets.sdf_format import (
    ContactProperties,
    Inertial,
    exact,
    inertial_xml,
    proximity_xml,
    vec,
)
from haptic_drake.contact_types import FINGER_NAMES
from haptic_drake.fileio import atomic_write_text
from haptic_drake.hand_geometry import (  # noqa: F401 (the hand's facts: importable here too)
    DISTAL_GEOMETRY,
    DISTAL_LIMIT,
    F1_SPREAD_ORIGIN,
    F2_SPREAD_ORIGIN,
    F3_PROXIMAL_ORIGIN,
    HALF_PI,
    KNUCKLE_GEOMETRY,
    KNUCKLE_TO_PROXIMAL,
    PALM_GEOMETRY,
    PALM_SURFACE_HEIGHT,
    PROXIMAL_GEOMETRY,
    PROXIMAL_LIMIT,
    PROXIMAL_TO_DISTAL,
    SPREAD_LIMIT,
    Box,
    Cylinder,
    Pose,
)

HAND_FILE = "bh280.sdf"
HAND_URL = f"package://haptic_drake/barrett/{HAND_FILE}"
MODEL_NAME = "barrett_hand"
PALM = "palm"
FINGERS = FINGER_NAMES  # one source of truth: haptic_drake.contact_types

# Joint effort limits (N m) of the PD actuators: the distal one matches the +-1 N m range of
# Barrett's fingertip torque sensor (about 20 N at 5 cm); the proximal and spread ones are
# below the ~14 N m ideal gear output, since worm losses are unpublished.
PROXIMAL_EFFORT = 5.0
DISTAL_EFFORT = 1.0
SPREAD_EFFORT = 2.0

# Contact: compliant hydroelastic finger and palm primitives (every finger-object pair is
# then compliant-rigid or compliant-compliant, never the rigid-rigid point fallback).
HAND_MODULUS = 5e6  # Pa
HAND_DISSIPATION = 2.0  # s/m (Hunt-Crossley, used by the 'similar' approximation)
HAND_FRICTION = 0.8
CAP_RESOLUTION_HINT = 0.01  # m, fingertip cylinder caps
PALM_RESOLUTION_HINT = 0.015  # m, palm cylinder


# Barrett SolidWorks values (kg, m, kg m^2 about the COM in link axes). The small products
# of inertia are dropped: their sign convention is unverified (Barrett's
# SolidWorks output; HERB copies it unchanged).
PALM_INERTIAL = Inertial.diagonal(0.60858, (5.0e-5, -0.004456, 0.037268), (6.986e-4, 5.035e-4, 6.225e-4))
KNUCKLE_INERTIAL = Inertial.diagonal(0.14109, (0.030616, -7.3e-5, -0.011201), (2.067e-5, 7.411e-5, 6.821e-5))
PROXIMAL_INERTIAL = Inertial.diagonal(0.062139, (0.023133, 0.000786, 0.000528), (4.816e-6, 4.332e-5, 4.444e-5))
DISTAL_INERTIAL = Inertial.diagonal(0.04166, (0.02295, 0.001074, 0.000418), (3.120e-6, 1.695e-5, 1.581e-5))

COLORS = {"palm": "0.25 0.25 0.28 1", "knuckle": "0.35 0.35 0.38 1", "link": "0.75 0.75 0.78 1"}


def _geometry_xml(shape: Box | Cylinder) -> tuple[str, str]:
    """(pose, <geometry>) of one primitive."""
    if isinstance(shape, Box):
        return vec(shape.center) + " 0 0 0", f"<box><size>{vec(shape.size)}</size></box>"
    return (
        vec(shape.center) + " 0 0 0",
        f"<cylinder><radius>{exact(shape.radius)}</radius><length>{exact(shape.length)}</length></cylinder>",
    )


def _contact(shape: Box | Cylinder) -> ContactProperties:
    """Every hand primitive is compliant; cylinders get a tessellation hint by size."""
    hint = None
    if isinstance(shape, Cylinder):
        hint = PALM_RESOLUTION_HINT if shape.radius > 0.03 else CAP_RESOLUTION_HINT
    return ContactProperties(True, HAND_DISSIPATION, HAND_FRICTION, HAND_FRICTION,
                             HAND_MODULUS, hint)


def _link(name: str, pose: tuple[str, Pose] | None, inertial: Inertial, shapes, color: str) -> str:
    lines = [f'  <link name="{name}">']
    if pose is not None:
        lines.append(f'    <pose relative_to="{pose[0]}">{vec(pose[1])}</pose>')
    lines.append(inertial_xml(inertial, "    ").rstrip("\n"))
    for i, shape in enumerate(shapes):
        shape_pose, geometry = _geometry_xml(shape)
        lines.append(
            f"""    <collision name="{name}_collision_{i}">
      <pose>{shape_pose}</pose>
      <geometry>{geometry}</geometry>
{proximity_xml(_contact(shape), "      ").rstrip()}
    </collision>
    <visual name="{name}_visual_{i}">
      <pose>{shape_pose}</pose>
      <geometry>{geometry}</geometry>
      <material><diffuse>{color}</diffuse></material>
    </visual>"""
        )
    lines.append("  </link>")
    return "\n".join(lines)


def _joint(name: str, parent: str, child: str, axis: tuple[int, int, int], upper: float,
           effort: float, mimic: str | None = None) -> str:
    mimic_xml = f'\n    <drake:mimic joint="{mimic}" multiplier="1" offset="0"/>' if mimic else ""
    return f"""  <joint name="{name}" type="revolute">
    <parent>{parent}</parent>
    <child>{child}</child>{mimic_xml}
    <axis>
      <xyz>{vec(axis)}</xyz>
      <limit><lower>0</lower><upper>{exact(upper)}</upper><effort>{exact(effort)}</effort></limit>
    </axis>
  </joint>"""


def hand_sdf() -> str:
    """The whole BH8-280 SDFormat text."""
    parts = [_link(PALM, None, PALM_INERTIAL, PALM_GEOMETRY, COLORS["palm"])]
    parts.append(
        f'  <frame name="palm_surface" attached_to="{PALM}"><pose>0 0 {exact(PALM_SURFACE_HEIGHT)} 0 0 0</pose></frame>'
    )
    links: list[str] = []
    for finger in FINGERS:
        prox, dist = f"{finger}_proximal", f"{finger}_distal"
        if finger == "F3":
            parts.append(_link(prox, (PALM, F3_PROXIMAL_ORIGIN), PROXIMAL_INERTIAL, PROXIMAL_GEOMETRY, COLORS["link"]))
            parent = PALM
        else:
            knuckle = f"{finger}_knuckle"
            origin = F1_SPREAD_ORIGIN if finger == "F1" else F2_SPREAD_ORIGIN
            parts.append(_link(knuckle, (PALM, origin), KNUCKLE_INERTIAL, KNUCKLE_GEOMETRY, COLORS["knuckle"]))
            parts.append(_link(prox, (knuckle, KNUCKLE_TO_PROXIMAL), PROXIMAL_INERTIAL, PROXIMAL_GEOMETRY, COLORS["link"]))
            parent = knuckle
            links.append(knuckle)
            # F1 turns about -z, F2 about +z: one spread motor, mirrored (F2 mimics F1).
            parts.append(
                _joint(f"{finger}_spread_joint", PALM, knuckle, (0, 0, -1 if finger == "F1" else 1), SPREAD_LIMIT,
                       SPREAD_EFFORT if finger == "F1" else 0.0, mimic=None if finger == "F1" else "F1_spread_joint")
            )
        parts.append(_link(dist, (prox, PROXIMAL_TO_DISTAL), DISTAL_INERTIAL, DISTAL_GEOMETRY, COLORS["link"]))
        parts.append(_joint(f"{finger}_proximal_joint", parent, prox, (0, 0, 1), PROXIMAL_LIMIT, PROXIMAL_EFFORT))
        parts.append(_joint(f"{finger}_distal_joint", prox, dist, (0, 0, 1), DISTAL_LIMIT, DISTAL_EFFORT))
        links += [prox, dist]
    members = "\n".join(f"    <drake:member>{n}</drake:member>" for n in [PALM, *links])
    # The real hand's links never collide with each other in use (HERB SRDF filters them all).
    parts.append(
        f"""  <drake:collision_filter_group name="hand_self">
{members}
    <drake:ignored_collision_filter_group>hand_self</drake:ignored_collision_filter_group>
  </drake:collision_filter_group>"""
    )
    body = "\n".join(parts)
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by haptic_drake.assets.barrett; do not edit. Regenerate with\n"
        "     `haptic-drake models`. -->\n"
        f'<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n<model name="{MODEL_NAME}">\n'
        f"{body}\n</model>\n</sdf>\n"
    )


def write_hand_model(out_dir: Path) -> list[Path]:
    """Write ``bh280.sdf`` into ``out_dir``; returns the written paths."""
    path = Path(out_dir) / HAND_FILE
    atomic_write_text(path, hand_sdf())
    return [path]
