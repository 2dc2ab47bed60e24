"""A user catalogue entry's Drake model: a scanned or CAD mesh made into an SDFormat file.

The mesh is read with trimesh (OBJ, STL, PLY, glTF/GLB), scaled to metres, cleaned
(duplicate vertices merged, so that a scan's seams close; degenerate and repeated
triangles dropped), turned to its stance and moved so that its footprint's centre is at
the origin and its lowest point at z = 0, as the built-in objects' frames are. The
cleaned mesh is written as an OBJ next to an SDF that uses it for both visual and
collision, into the catalogue's cache folder; the SDF is an ordinary Drake model (load it
with ``Parser.AddModels(url="file://...")`` in any diagram). A fact file ``<id>.json``
records what was done (the inertia's source, the repairs) and the hash of the inputs:
models are rebuilt only when the entry or the mesh file changes, and are written the same
bytes every time (fixed number formats), so their hashes are stable.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from haptic_drake.assets.sdf_format import (
    ContactProperties,
    Inertial,
    fixed,
    inertial_xml,
    proximity_xml,
)
from haptic_drake.assets.ycb import materials as m
from haptic_drake.object_info import ObjectInfo
from haptic_drake.assets.model_cache import cache_write_error, model_folder, up_to_date
from haptic_drake.fileio import DISK_FULL_ERRNOS, atomic_write_text
from haptic_drake.object_catalog import UNITS, CatalogError, CatalogObject, MeshFileError, check_inertia

GENERATOR_VERSION = 4
"""Bumped when what this module writes changes, so that caches are rebuilt."""

MAX_SIZE = 2.0
"""A mesh larger than this (m) is taken for one in the wrong units."""
MIN_SIZE = 0.005
"""A mesh smaller than this (m) is taken for one in the wrong units."""
DENSE_FACES = 4000
"""A mesh with more triangles is simplified for contact unless its entry says otherwise."""
DEFAULT_CONTACT_RESOLUTION = 0.004
"""Vertex spacing (m) of a dense mesh's collision mesh: about the built-in rigid objects'
hydroelastic resolution hints (3-6 mm); on a 33 mm radius it stands off the surface by
at most r (1 - cos(s / 2r)), 0.06 mm. At a box's corners it cuts more (1.5 mm on a
scanned box): the spacing is refined until :data:`SURFACE_TOLERANCE` holds."""
SURFACE_TOLERANCE = 0.001
"""How far (m) the simplified collision surface may stray from the mesh's, either way
(:func:`haptic_drake.assets.mesh_distance.surface_deviation`): the project's bound for a
contact off a rigid object's surface (tests/support/surface.py, 1 mm)."""
FINEST_RESOLUTION = 0.0005
"""Below this spacing (m) the mesh is not simplified (its collision is the mesh itself)."""
FORMATS = {".stl": "STL", ".obj": "OBJ", ".ply": "PLY", ".gltf": "glTF", ".glb": "glTF binary (GLB)"}


def cluster_vertices(mesh: trimesh.Trimesh, spacing: float) -> trimesh.Trimesh:
    """Simplify a mesh by vertex clustering on a ``spacing`` grid: each cell's vertices
    become the one nearest their mean (so every vertex stays on the surface), collapsed
    and repeated triangles are dropped. Deterministic (its hash is stable). Thin walls
    under ``spacing`` collapse: give such an object ``contact_resolution: 0``."""
    v, f = mesh.vertices, mesh.faces
    cell = np.floor((v - v.min(axis=0)) / spacing).astype(np.int64)
    _, inverse = np.unique(cell, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    n = int(inverse.max()) + 1
    mean = np.zeros((n, 3))
    np.add.at(mean, inverse, v)
    mean /= np.bincount(inverse, minlength=n)[:, None]
    distance = np.linalg.norm(v - mean[inverse], axis=1)
    order = np.lexsort((np.arange(len(v)), distance, inverse))
    first = order[np.r_[True, inverse[order][1:] != inverse[order][:-1]]]
    vertices = np.empty((n, 3))
    vertices[inverse[first]] = v[first]
    faces = inverse[f]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    faces = faces[keep]
    _, unique = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    out = trimesh.Trimesh(vertices, faces[np.sort(unique)], process=False)
    out.remove_unreferenced_vertices()
    return out


def load_mesh(path: Path, units: str) -> tuple[trimesh.Trimesh, list[str]]:
    """Read and clean a mesh file, in metres; returns it and the repairs made. One clear
    :class:`MeshFileError` naming the file for a mesh that cannot be used."""
    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as err:  # trimesh raises many kinds for a bad file
        detail = ' '.join(str(err).split())
        # An import or a missing key is trimesh's own trouble with the bytes, not news to the user.
        why = "" if isinstance(err, (ImportError, KeyError)) or not detail else f" ({detail})"
        kind = FORMATS.get(path.suffix.lower(), path.suffix)
        raise MeshFileError(f"mesh file {path}: not a readable {kind} file{why}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshFileError(f"mesh file {path}: no triangles in it")
    if not np.all(np.isfinite(mesh.vertices)):
        raise MeshFileError(f"mesh file {path}: non-finite vertex coordinates")
    mesh.apply_scale(UNITS[units])
    repairs = []
    n_vertices = len(mesh.vertices)
    mesh.merge_vertices()
    if len(mesh.vertices) < n_vertices:
        repairs.append(f"merged {n_vertices - len(mesh.vertices)} duplicate vertices")
    n_faces = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-9))
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) < n_faces:
        repairs.append(f"dropped {n_faces - len(mesh.faces)} degenerate or repeated triangles")
    if len(mesh.faces) < 4:
        raise MeshFileError(f"mesh file {path}: fewer than 4 usable triangles")
    extent = float(np.max(mesh.extents))
    if extent > MAX_SIZE or extent < MIN_SIZE:
        raise MeshFileError(implausible_size(path, extent, units))
    if mesh.is_watertight and not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
        repairs.append("made the triangle winding consistent")
    if mesh.is_watertight and mesh.is_winding_consistent and mesh.volume < 0:
        mesh.invert()
        repairs.append("turned the triangles outward")
    return mesh, repairs


def implausible_size(path: Path, extent: float, units: str) -> str:
    """Why a mesh's size is not a hand-held object's: its size in metres, and the unit
    that would make it one (or that none does)."""
    raw = extent / UNITS[units]
    fits = [u for u in UNITS if u != units and MIN_SIZE <= raw * UNITS[u] <= MAX_SIZE]
    what = "more" if extent > MAX_SIZE else "less"
    bound = f"{MAX_SIZE:g} m" if extent > MAX_SIZE else f"{1000 * MIN_SIZE:g} mm"
    text = (f"mesh file {path}: {extent:.4g} m across with units: {units} ({raw:.4g} in the "
            f"file's numbers), {what} than a hand-held object's {bound}; ")
    if fits:
        size = raw * UNITS[fits[0]]
        shown = f"{size:.4g} m" if size >= 1 else f"{1000 * size:.4g} mm"
        return text + (f"with units: {fits[0]} it is {shown} across: set units to {fits[0]} if "
                       "that is the mesh file's own length unit")
    return text + ("no unit (" + ", ".join(UNITS) + ") makes it 5 mm to 2 m across: scale the "
                   "mesh file to the object's size")


def stand(mesh: trimesh.Trimesh, rpy_deg: list[float] | None) -> tuple[trimesh.Trimesh, list[float]]:
    """Turn a mesh to its stance, then move its footprint's centre to the origin and its
    lowest point to z = 0; returns it and the offset applied after the turn (m)."""
    if rpy_deg is not None:
        from pydrake.math import RollPitchYaw, RotationMatrix

        R = RotationMatrix(RollPitchYaw(np.radians(np.asarray(rpy_deg, dtype=float)))).matrix()
        transform = np.eye(4)
        transform[:3, :3] = R
        mesh.apply_transform(transform)
    low, high = mesh.bounds
    offset = -np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])
    mesh.apply_translation(offset)
    return mesh, [float(v) for v in offset]


STANCE_TIE = 1e-3
"""Resting poses whose probabilities differ by less than this are equally likely: of
those, the one nearest the file's own frame is taken (a can's two flat ends)."""


def find_stance(entry: CatalogObject, catalog_path: Path) -> tuple[list[float], str]:
    """How a mesh entry most likely rests on the table (haptic_drake/assets/resting.py,
    with its centre of mass as its inertia has it): the stance (roll, pitch, yaw, deg)
    that puts that face down with the least turn, its footprint lined up with x and y, and
    one line saying which it chose."""
    from pydrake.math import RollPitchYaw, RotationMatrix

    from haptic_drake.assets.resting import (
        SAME_FACE_DEG,
        aligning_yaw,
        resting_faces,
        rotation_onto_table,
    )

    mesh, _ = load_mesh((catalog_path.parent / entry.mesh).resolve(), entry.units)
    inertial, _, _ = inertial_of(mesh, entry)
    faces = resting_faces(mesh, np.asarray(inertial.com))
    likely = [f for f in faces if f[1] >= faces[0][1] - STANCE_TIE]
    normal, probability = min(likely, key=lambda f: (float(f[0][2]), *f[0]))  # nearest the bottom
    down = rotation_onto_table(normal)
    yaw = aligning_yaw((mesh.convex_hull.vertices @ down.T)[:, :2])  # its footprint along x, y
    turn = RotationMatrix.MakeZRotation(yaw).matrix() @ down
    rpy = RollPitchYaw(RotationMatrix(turn)).vector()
    stance = [float(round(np.degrees(v), 4)) + 0.0 for v in rpy]
    own = sum(p for n, p in faces if n[2] <= -np.cos(np.radians(SAME_FACE_DEG)))
    flag = " ".join(f"{v:g}" for v in stance)
    line = (f"stance: its most likely resting pose, --stance-rpy-deg {flag} "
            f"(probability {probability:.2f}; as the file has it: {own:.2f})")
    return stance, line


BASE_TOLERANCE = 0.001
"""Vertices this close to the lowest point (m) are what the object stands on."""


def base_radius(mesh: trimesh.Trimesh) -> float:
    """Radius of the largest circle about the origin (x, y) inside the convex hull of the
    lowest vertices: where the object can stand (0 on a point or an edge)."""
    from scipy.spatial import ConvexHull, QhullError

    low = mesh.vertices[mesh.vertices[:, 2] <= mesh.vertices[:, 2].min() + BASE_TOLERANCE][:, :2]
    if len(low) < 3:
        return 0.0
    try:
        hull = ConvexHull(low)
    except QhullError:  # collinear: an edge
        return 0.0
    # Each facet: normal . p + offset <= 0 inside; the origin's distance is -offset.
    return float(max(0.0, np.min(-hull.equations[:, 2])))


def inertial_of(mesh: trimesh.Trimesh, entry: CatalogObject) -> tuple[Inertial, str, float]:
    """Uniform-density inertia at the entry's mass: from the mesh's volume when it is
    watertight, else from its convex hull; or the entry's own inertia (about the COM of
    the same solid). Returns it, where it came from, and that solid's volume (m^3)."""
    if mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0:
        solid, source = mesh, "mesh volume (watertight)"
    else:
        solid, source = mesh.convex_hull, "convex hull (the mesh is not watertight)"
    props = trimesh.triangles.mass_properties(solid.triangles, density=1.0, skip_inertia=False)
    volume = float(props["volume"])
    if not volume > 0:
        raise MeshFileError(f"mesh file {entry.mesh}: encloses no volume (a flat or open sheet)")
    com = tuple(float(c) for c in props["center_mass"])
    if entry.inertia is not None:
        ixx, iyy, izz, ixy, ixz, iyz = entry.inertia
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float)
        source = "given in the catalogue (centre of mass from the " + source.split(" (")[0] + ")"
    else:
        inertia = np.asarray(props["inertia"], dtype=float) * (entry.mass / volume)
    return Inertial(entry.mass, com, inertia), source, volume


def contact_of(entry: CatalogObject) -> ContactProperties:
    """The entry's proximity properties (built-in objects' materials where unset)."""
    mu_d = entry.friction if entry.friction is not None else m.MU_DYNAMIC
    mu_s = entry.friction if entry.friction is not None else m.MU_STATIC
    if entry.contact == "compliant":
        d = entry.dissipation if entry.dissipation is not None else m.SOFT_DISSIPATION
        return ContactProperties(True, d, mu_d, mu_s, entry.hydroelastic_modulus)
    d = entry.dissipation if entry.dissipation is not None else m.RIGID_DISSIPATION
    return ContactProperties(False, d, mu_d, mu_s)


def obj_text(mesh: trimesh.Trimesh, name: str, source: str) -> str:
    """OBJ text: vertices in metres with 6 decimals, 1-based triangles (one text per mesh)."""
    lines = [
        f"# {name}: generated by haptic_drake.assets.user_models from {source}; do not edit.",
        "# Units: metres. Frame: origin at the footprint's centre, lowest point z = 0, +z up.",
        f"# {len(mesh.vertices)} vertices, {len(mesh.faces)} triangles.",
    ]
    lines += [f"v {fixed(x)} {fixed(y)} {fixed(z)}" for x, y, z in mesh.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    return "\n".join(lines) + "\n"


def sdf_text(oid: str, obj_name: str, inertial: Inertial, contact: ContactProperties,
             note: str, collision_name: str | None = None) -> str:
    """The SDF: one link named by the id, the mesh as visual and as collision geometry
    (a compliant object's collision is the mesh's convex hull, ``drake:declare_convex``)."""
    convex = "<drake:declare_convex/>" if contact.compliant else ""
    collision_name = collision_name or obj_name
    return (
        '<?xml version="1.0"?>\n'
        f"<!-- {oid}: {note}\n"
        "     Generated by haptic_drake.assets.user_models from a catalogue entry; do not\n"
        "     edit (it is rebuilt when the entry changes). Frame: origin at the footprint's\n"
        "     centre, lowest point at z = 0, +z up. -->\n"
        '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n'
        f'  <model name="{oid}">\n'
        f'    <link name="{oid}">\n'
        + inertial_xml(inertial, "      ")
        + '      <visual name="visual">\n'
        f"        <geometry><mesh><uri>{obj_name}</uri></mesh></geometry>\n"
        "        <material><diffuse>0.6 0.6 0.65 1</diffuse></material>\n"
        "      </visual>\n"
        '      <collision name="collision">\n'
        f"        <geometry><mesh><uri>{collision_name}</uri>{convex}</mesh></geometry>\n"
        + proximity_xml(contact, "        ")
        + "      </collision>\n"
        "    </link>\n"
        "  </model>\n"
        "</sdf>\n"
    )


def _inputs_key(entry: CatalogObject, source: Path) -> str:
    record = {k: v for k, v in asdict(entry).items()
              if k not in ("approach", "three_finger_rate", "alias")}
    h = hashlib.sha256(json.dumps({"entry": record, "version": GENERATOR_VERSION},
                                  sort_keys=True, default=str).encode())
    h.update(source.read_bytes())
    return h.hexdigest()


def _write(path: Path, text: str, shown: Path) -> None:
    """Write ``path`` (in a model's temporary folder); ``shown`` is where it goes."""
    try:
        atomic_write_text(path, text)
    except OSError as err:
        if err.errno in DISK_FULL_ERRNOS:
            raise  # one line naming the file and the free space (haptic_drake.reporting)
        raise cache_write_error(shown, err) from None


def simplified_collision(mesh: trimesh.Trimesh, spacing: float, refine: bool,
                         source: Path) -> tuple[trimesh.Trimesh | None, float, float]:
    """The collision mesh clustered at ``spacing``; with ``refine`` (the default spacing)
    the spacing is halved until the surface is within :data:`SURFACE_TOLERANCE` of the
    mesh's (below :data:`FINEST_RESOLUTION`: not simplified, None). Returns it, the
    spacing used and how far its surface strays from the mesh's (m)."""
    from haptic_drake.assets.mesh_distance import surface_deviation

    while True:
        collision = cluster_vertices(mesh, spacing)
        if len(collision.faces) < 4 and not refine:
            raise MeshFileError(f"mesh file {source}: contact_resolution {spacing:g} m leaves "
                                "no surface; give a smaller one")
        deviation = surface_deviation(collision, mesh) if len(collision.faces) >= 4 else np.inf
        if deviation <= SURFACE_TOLERANCE or not refine:
            return collision, spacing, deviation
        spacing /= 2
        if spacing < FINEST_RESOLUTION:
            return None, 0.0, 0.0


def _build_into(stage: Path, folder: Path, entry: CatalogObject, catalog_path: Path,
                source: Path, key: str) -> dict[str, Any]:
    """Generate a mesh entry's model files into ``stage`` (to become ``folder``)."""
    mesh, repairs = load_mesh(source, entry.units)
    mesh, offset = stand(mesh, entry.stance_rpy_deg)
    inertial, inertia_source, volume = inertial_of(mesh, entry)
    if entry.inertia is not None:
        check_inertia(entry.inertia, f"catalogue file {catalog_path}: object {entry.id}")
    contact = contact_of(entry)
    obj_name, sdf_name = f"{entry.id}.obj", f"{entry.id}.sdf"
    size = [float(fixed(v)) for v in mesh.extents]
    spacing = entry.contact_resolution
    if spacing is None:
        spacing = DEFAULT_CONTACT_RESOLUTION if len(mesh.faces) > DENSE_FACES else 0.0
    collision_name, collision_faces, deviation = None, len(mesh.faces), 0.0
    if spacing > 0:
        collision, spacing, deviation = simplified_collision(
            mesh, spacing, entry.contact_resolution is None, source)
    if spacing > 0:
        collision_name, collision_faces = f"{entry.id}_collision.obj", len(collision.faces)
        _write(stage / collision_name, obj_text(collision, entry.id + " (collision)", source.name),
               folder / collision_name)
    note = (f"from {source.name} ({entry.units}), {entry.contact}"
            + (" (collision: the mesh's convex hull)" if contact.compliant else "")
            + (f"; collision mesh simplified to {1000 * spacing:g} mm ({collision_faces} "
               f"triangles, within {1000 * deviation:.2f} mm of the mesh)" if collision_name else "")
            + f"; inertia: {inertia_source}.")
    _write(stage / obj_name, obj_text(mesh, entry.id, source.name), folder / obj_name)
    _write(stage / sdf_name, sdf_text(entry.id, obj_name, inertial, contact, note, collision_name),
           folder / sdf_name)
    files = [sdf_name, obj_name] + ([collision_name] if collision_name else [])
    facts = {
        "base_radius_m": base_radius(mesh), "collision_faces": collision_faces, "contact_resolution_m": spacing,
        "collision_deviation_m": deviation,
        "inputs": key, "files": files, "sdf": sdf_name, "size": size,
        "source": str(source), "watertight": bool(mesh.is_watertight),
        "inertia_source": inertia_source, "volume_m3": volume,
        "offset_m": offset, "repairs": repairs, "faces": len(mesh.faces),
    }
    _write(stage / f"{entry.id}.json", json.dumps(facts, indent=1, sort_keys=True) + "\n",
           folder / f"{entry.id}.json")
    return facts


@contextmanager
def staged_mesh_model(entry: CatalogObject, catalog_path: Path, cache: Path) -> Iterator[dict[str, Any]]:
    """Build a mesh entry's model into a temporary folder beside its own and yield its
    facts; the folder is renamed into place only when the block ends without an error.
    Ctrl-C, a refused input or a full disk leave nothing; a ``kill -9`` leaves a hidden
    ``.ID.partial-PID`` folder that the next build in the cache removes. A model up to date in
    ``cache`` is yielded as it is."""
    source = (catalog_path.parent / entry.mesh).resolve()
    folder = cache / entry.id
    key = _inputs_key(entry, source)
    facts = up_to_date(folder, entry.id, key)
    if facts is not None:
        yield facts
        return
    with model_folder(folder) as stage:
        yield _build_into(stage, folder, entry, catalog_path, source, key)


def build_mesh_model(entry: CatalogObject, catalog_path: Path, cache: Path) -> dict[str, Any]:
    """Generate (or find up to date in ``cache``) the model of a mesh entry; returns its
    facts (``size``, ``sdf``, ``inertia_source``, ``repairs``, ...)."""
    try:
        with staged_mesh_model(entry, catalog_path, cache) as facts:
            pass
    except OSError as err:  # the swap: another process built the same model meanwhile?
        source = (catalog_path.parent / entry.mesh).resolve()
        done = up_to_date(cache / entry.id, entry.id, _inputs_key(entry, source))
        if err.errno in DISK_FULL_ERRNOS or done is None:
            raise
        return done
    return facts


def check_model_file(model: Path, body: str, where: str) -> None:
    """A model taken as it is must load in Drake and have the object's body: one line
    naming the file if not (never a traceback in the middle of a run)."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from haptic_drake.assets import locate

    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    locate.add_package(parser.package_map())  # as the scene loads it
    try:
        instances = parser.AddModels(url=model.as_uri())
    except RuntimeError as err:
        raise CatalogError(f"{where}: model file {model}: Drake cannot load it: "
                           f"{' '.join(str(err).split())[:300]}") from None
    if len(instances) != 1:
        raise CatalogError(f"{where}: model file {model} has {len(instances)} models; give one")
    if not plant.HasBodyNamed(body, instances[0]):
        raise CatalogError(f"{where}: model file {model} has no body named {body!r} (set body)")


def _mesh_info(entry: CatalogObject, cache: Path, facts: dict[str, Any]) -> ObjectInfo:
    return ObjectInfo(entry.id, entry.alias or entry.id, float(entry.mass), tuple(facts["size"]),
                      model_file=str(cache / entry.id / facts["sdf"]),
                      base_radius=float(facts["base_radius_m"]))


def _model_info(entry: CatalogObject, catalog_path: Path) -> ObjectInfo:
    model = (catalog_path.parent / entry.model).resolve()
    check_model_file(model, entry.body or entry.id, f"catalogue file {catalog_path}: object {entry.id}")
    return ObjectInfo(entry.id, entry.alias or entry.id, float(entry.mass),
                      tuple(float(s) for s in entry.size), model_file=str(model),
                      body_name=entry.body or None)


@contextmanager
def staged_object(entry: CatalogObject, catalog_path: Path, cache: Path) -> Iterator[ObjectInfo]:
    """:func:`build_object`, a mesh's model moved into place only when the block ends
    without an error (``objects add`` writes the catalogue inside it)."""
    if entry.model:
        yield _model_info(entry, catalog_path)
        return
    with staged_mesh_model(entry, catalog_path, cache) as facts:
        yield _mesh_info(entry, cache, facts)


def build_object(entry: CatalogObject, catalog_path: Path, cache: Path) -> ObjectInfo:
    """The :class:`ObjectInfo` of a catalogue entry, its model built if it is a mesh."""
    if entry.model:
        return _model_info(entry, catalog_path)
    return _mesh_info(entry, cache, build_mesh_model(entry, catalog_path, cache))


def mesh_facts(info: ObjectInfo) -> dict[str, Any] | None:
    """The fact file of a generated model (None for a built-in object or a model taken as it is)."""
    if info.model_file is None:
        return None
    path = Path(info.model_file).with_suffix(".json")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
