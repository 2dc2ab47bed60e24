"""What each catalogue object's model is made of: geometry, inertia and contact."""

from __future__ import annotations

from haptic_drake.assets.sdf_format import ContactProperties, fixed, vec
from haptic_drake.assets.ycb import dimensions as d
from haptic_drake.assets.ycb import materials as m
from haptic_drake.assets.ycb.bowl import bowl_mesh
from haptic_drake.assets.ycb.cups import cup_mesh
from haptic_drake.assets.ycb.inertia import (
    box_inertial,
    cylinder_inertial,
    mesh_inertial,
    sphere_inertial,
)
from haptic_drake.assets.ycb.mug import mug_mesh
from haptic_drake.assets.ycb.obj_io import obj_text
from haptic_drake.assets.ycb.primitives import (
    box_files,
    contact_of,
    cylinder_files,
    sphere_files,
)
from haptic_drake.assets.ycb.sdf import object_sdf
from haptic_drake.object_info import ObjectInfo

CUP_OBJECTS = ("065-a_cups", "065-j_cups")
"""The stacking cups: open cups of revolution (:mod:`.cups`)."""
MESH_OBJECTS = ("025_mug", "024_bowl") + CUP_OBJECTS
"""Objects whose geometry is a generated ``.obj`` surface mesh (always rigid)."""

SHAPES: dict[str, str] = {
    "058_golf_ball": "sphere", "057_racquetball": "sphere", "056_tennis_ball": "sphere",
    "054_softball": "sphere", "017_orange": "sphere",
    "005_tomato_soup_can": "cylinder", "002_master_chef_can": "cylinder",
    "010_potted_meat_can": "box", "009_gelatin_box": "box", "008_pudding_box": "box",
    "004_sugar_box": "box", "077_rubiks_cube": "box", "036_wood_block": "box",
    **{oid: "cup" for oid in CUP_OBJECTS},
}
"""What each ``ycb20`` addition is modelled as (its material: :data:`.materials.MATERIALS`);
the paper's five have their own models below."""


def _cup_files(obj: ObjectInfo, material: m.Material) -> dict[str, str]:
    mesh, oid = cup_mesh(obj), obj.ycb_id
    desc = ("procedural open cup of revolution (straight 2 mm wall), rigid hydroelastic "
            "non-convex mesh (use compliant fingers).")
    return {
        f"{oid}.obj": obj_text(mesh, oid),
        f"{oid}.sdf": object_sdf(obj, desc, mesh_inertial(mesh, obj.mass),
                                 f"<mesh><uri>{oid}.obj</uri></mesh>", 0.0, contact_of(material)),
    }


_BUILDERS = {"sphere": sphere_files, "cylinder": cylinder_files, "box": box_files,
             "cup": _cup_files}


def _rigid(resolution_hint: float | None = None) -> ContactProperties:
    return ContactProperties(False, m.RIGID_DISSIPATION, m.MU_DYNAMIC, m.MU_STATIC,
                             resolution_hint=resolution_hint)


def _compliant(dissipation: float, modulus: float,
               resolution_hint: float | None = None) -> ContactProperties:
    return ContactProperties(True, dissipation, m.MU_DYNAMIC, m.MU_STATIC, modulus,
                             resolution_hint)


def object_files(obj: ObjectInfo) -> dict[str, str]:
    """File name -> text of one object's model (the SDF, plus the OBJ of a mesh object)."""
    oid, mass = obj.ycb_id, obj.mass
    if oid in SHAPES:
        return _BUILDERS[SHAPES[oid]](obj, m.MATERIALS[oid])
    if oid == "007_tuna_fish_can":
        geom = (f"<cylinder><radius>{fixed(d.TUNA_RADIUS)}</radius>"
                f"<length>{fixed(d.TUNA_HEIGHT)}</length></cylinder>")
        sdf = object_sdf(obj, "solid uniform cylinder, rigid hydroelastic.",
                         cylinder_inertial(mass, d.TUNA_RADIUS, d.TUNA_HEIGHT), geom,
                         d.TUNA_HEIGHT / 2, _rigid(m.TUNA_RESOLUTION_HINT))
        return {f"{oid}.sdf": sdf}
    if oid in ("025_mug", "024_bowl"):
        if oid == "025_mug":
            mesh, desc = mug_mesh(), "procedural cup of revolution plus D handle on +x"
        else:
            mesh, desc = bowl_mesh(), "procedural thin shell of revolution with a foot"
        desc += ", rigid hydroelastic non-convex mesh (use compliant fingers)."
        geom = f"<mesh><uri>{oid}.obj</uri></mesh>"
        return {
            f"{oid}.obj": obj_text(mesh, oid),
            f"{oid}.sdf": object_sdf(obj, desc, mesh_inertial(mesh, mass), geom, 0.0, _rigid()),
        }
    if oid == "055_baseball":
        if m.BASEBALL_COMPLIANT:
            contact = _compliant(m.SOFT_DISSIPATION, m.BASEBALL_HYDROELASTIC_MODULUS,
                                 m.BASEBALL_RESOLUTION_HINT)
            desc = "uniform sphere, compliant hydroelastic."
        else:
            contact = _rigid(m.BASEBALL_RESOLUTION_HINT)
            desc = "uniform sphere, rigid hydroelastic."
        geom = f"<sphere><radius>{fixed(d.BASEBALL_RADIUS)}</radius></sphere>"
        sdf = object_sdf(obj, desc, sphere_inertial(mass, d.BASEBALL_RADIUS), geom,
                         d.BASEBALL_RADIUS, contact)
        return {f"{oid}.sdf": sdf}
    if oid == "061_foam_brick":
        sdf = object_sdf(obj, "uniform box, soft compliant hydroelastic.",
                         box_inertial(mass, d.FOAM_SIZE),
                         f"<box><size>{vec(d.FOAM_SIZE, fixed)}</size></box>",
                         d.FOAM_SIZE[2] / 2,
                         _compliant(m.FOAM_DISSIPATION, m.FOAM_HYDROELASTIC_MODULUS))
        return {f"{oid}.sdf": sdf}
    raise ValueError(f"no procedural model for catalogue object {oid!r}")
