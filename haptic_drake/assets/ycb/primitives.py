"""Models that are one Drake primitive sized straight from the catalogue: spheres (balls),
cylinders (round cans) and boxes (boxes, the rectangular potted meat can).

Each rests on z = 0 with its footprint centred on the origin; its inertia is the uniform
solid's at the catalogue mass (:mod:`.inertia`)."""

from __future__ import annotations

from haptic_drake.assets.sdf_format import ContactProperties, fixed, vec
from haptic_drake.assets.ycb import materials as m
from haptic_drake.assets.ycb.inertia import (
    box_inertial,
    cylinder_inertial,
    sphere_inertial,
)
from haptic_drake.assets.ycb.sdf import object_sdf
from haptic_drake.object_info import ObjectInfo


def contact_of(material: m.Material) -> ContactProperties:
    """The SDF contact properties of a :class:`~.materials.Material`."""
    return ContactProperties(material.compliant, material.dissipation, m.MU_DYNAMIC,
                             m.MU_STATIC, material.modulus, material.resolution_hint)


def _kind(material: m.Material) -> str:
    return "compliant hydroelastic" if material.compliant else "rigid hydroelastic"


def sphere_files(obj: ObjectInfo, material: m.Material) -> dict[str, str]:
    """A uniform solid sphere of the catalogue's diameter."""
    r = obj.size[2] / 2
    sdf = object_sdf(obj, f"uniform sphere, {_kind(material)}.", sphere_inertial(obj.mass, r),
                     f"<sphere><radius>{fixed(r)}</radius></sphere>", r, contact_of(material))
    return {f"{obj.ycb_id}.sdf": sdf}


def cylinder_files(obj: ObjectInfo, material: m.Material) -> dict[str, str]:
    """A uniform solid upright cylinder of the catalogue's diameter and height."""
    r, h = obj.size[0] / 2, obj.size[2]
    geom = f"<cylinder><radius>{fixed(r)}</radius><length>{fixed(h)}</length></cylinder>"
    sdf = object_sdf(obj, f"solid uniform cylinder, {_kind(material)}.",
                     cylinder_inertial(obj.mass, r, h), geom, h / 2, contact_of(material))
    return {f"{obj.ycb_id}.sdf": sdf}


def box_files(obj: ObjectInfo, material: m.Material) -> dict[str, str]:
    """A uniform solid box of the catalogue's size."""
    size = obj.size
    sdf = object_sdf(obj, f"uniform box, {_kind(material)}.", box_inertial(obj.mass, size),
                     f"<box><size>{vec(size, fixed)}</size></box>", size[2] / 2,
                     contact_of(material))
    return {f"{obj.ycb_id}.sdf": sdf}
