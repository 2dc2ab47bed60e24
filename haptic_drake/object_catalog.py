"""A user's object catalogue file: their own meshes and models beside the built-in twenty.

A catalogue is a YAML file (read with ``pydrake.common.yaml.yaml_load_typed`` into
:class:`ObjectCatalog`, like the configs) that lists objects and, optionally, named sets
of them. Each object is a mesh file (OBJ, STL, PLY, glTF/GLB; read with trimesh) from
which a Drake model is generated into a cache folder, or an SDFormat/URDF model taken as
it is. Paths are relative to the catalogue file. The format is documented in
``docs/objects.md``; ``haptic-drake objects add`` writes entries, ``objects check`` tries
them.

No ``from __future__ import annotations`` here: pydrake's YAML reads real field types.

Every problem with a file or an entry is a :class:`CatalogError` (one line naming the
catalogue file, the object and the field, or the mesh file).
"""

import functools
import hashlib
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

import yaml
from pydrake.common.yaml import yaml_load_typed

from haptic_drake.approach_config import ApproachConfig
from haptic_drake.object_info import BUILTIN_CATALOG, ObjectInfo
from haptic_drake.errors import HapticDrakeError
from haptic_drake.fileio import atomic_write_text

CACHE_ENV = "HAPTIC_DRAKE_CACHE"
"""Environment variable naming the folder generated models go into (default: a folder
``<catalogue stem>_models`` next to the catalogue file)."""

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".gltf", ".glb")
MODEL_SUFFIXES = (".sdf", ".urdf")
UNITS = {"m": 1.0, "mm": 1e-3}
CONTACTS = ("rigid", "compliant")
MAX_MASS = 6.0
"""The heaviest object (kg) the hand can hold: Barrett's load limit for the BarrettHand's
fingers, 2 kg per finger ("BarrettHand BH-262 Safety and Cautions",
support.barrett.com/wiki/Hand/262/SafetyFeaturesPrecautions; the BH8-280's fingers are the
same drive), times its three fingers. The built-in twenty weigh 3-1100 g."""


class CatalogError(HapticDrakeError, ValueError):
    """A catalogue file or one of its entries that cannot be used (names file and field)."""


class MeshFileError(CatalogError):
    """A mesh file that cannot be read or made into a model (names the mesh file)."""


@dataclass
class CatalogObject:
    """One object of a catalogue file (see ``docs/objects.md``)."""

    id: str = ""
    """The object's id, as ``--objects`` and the databases name it (e.g.
    ``006_mustard_bottle``); letters, digits, ``_`` and ``-``."""
    alias: str = ""
    """A short second name (default: the id)."""
    mesh: str = ""
    """Mesh file (OBJ, STL, PLY, glTF/GLB), relative to the catalogue file: a model is
    generated from it. Exactly one of ``mesh`` and ``model``."""
    model: str = ""
    """SDFormat or URDF model file taken as it is (its frame must already have the
    origin at the bottom centre, +z up); needs ``size``."""
    units: str = "m"
    """The mesh file's length unit: ``m`` or ``mm`` (scans are often in mm)."""
    mass: Optional[float] = None
    """Mass in kg (> 0, at most :data:`MAX_MASS`); required."""
    inertia: Optional[list[float]] = None
    """Rotational inertia about the centre of mass in the object's frame (after the
    stance), kg m^2, as ``[ixx, iyy, izz, ixy, ixz, iyz]``; unset: computed from the
    mesh's volume if it is watertight, else from its convex hull (the check says which)."""
    contact: str = "rigid"
    """``rigid`` (rigid hydroelastic surface mesh: the hand's fingers are compliant) or
    ``compliant`` (compliant hydroelastic convex hull of the mesh: Drake 1.51 makes a
    compliant volume only from a tetrahedral .vtk or a convex shape)."""
    hydroelastic_modulus: Optional[float] = None
    """Pa; required by ``compliant`` (the foam brick: 2e5, a ball: 1e6-1e7)."""
    dissipation: Optional[float] = None
    """Hunt-Crossley dissipation (s/m); unset: the built-in objects' (2 rigid, 5 compliant)."""
    friction: Optional[float] = None
    """Coulomb friction (static = dynamic); unset: the built-in objects' 0.8."""
    contact_resolution: Optional[float] = None
    """Vertex spacing (m) the collision mesh is simplified to (vertex clustering; the
    visual keeps every triangle): a dense scan makes every grasp slower (many small
    contact polygons; docs/objects.md). Unset: 4 mm for a mesh of more than
    4000 triangles, else the mesh as it is; 0: never simplified."""
    stance_rpy_deg: Optional[list[float]] = None
    """How the object stands: roll, pitch, yaw (deg, fixed axes x then y then z) applied
    to the mesh; unset: as given. Then the frame is moved so that the centre of the
    footprint (of the bounding box in x, y) is at the origin and the lowest point at z = 0."""
    size: Optional[list[float]] = None
    """Bounding box (x, y, z), m: required for a ``model``, computed for a ``mesh``."""
    body: str = ""
    """A ``model``'s body that is the object (default: the id)."""
    approach: Optional[ApproachConfig] = None
    """How the hand approaches it; unset: a top approach derived from its height."""
    three_finger_rate: Optional[float] = None
    """Fraction of grasps with all three fingers on it, as ``objects check`` measured
    (a record; nothing reads it)."""


@dataclass
class ObjectCatalog:
    """A catalogue file: objects, and named sets of their ids (or built-in names)."""

    objects: list[CatalogObject] = field(default_factory=list)
    sets: dict[str, list[str]] = field(default_factory=dict)


# --------------------------------------------------------------------------- reading


def read_catalog(path: "str | Path") -> ObjectCatalog:
    """Read and check a catalogue file (the models are not built: :func:`catalog_objects`)."""
    path = Path(path)
    catalog = _parse_catalog(path)
    check_catalog(catalog, path)
    return catalog


def _parse_catalog(path: Path) -> ObjectCatalog:
    where = f"catalogue file {path}"
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CatalogError(f"{where}: no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise CatalogError(f"{where}: cannot be read: {err}") from None
    if not text.strip():
        catalog = ObjectCatalog()
    else:
        try:
            catalog = yaml_load_typed(schema=ObjectCatalog, data=text)
        except yaml.YAMLError as err:
            raise CatalogError(f"{where}: YAML syntax error: {' '.join(str(err).split())}") from None
        except (RuntimeError, ValueError, TypeError) as err:
            raise CatalogError(f"{where}: {' '.join(str(err).split())}") from None
    return catalog


BUILTIN_FIELDS = ("id", "alias", "mass", "size", "model")
"""What a built-in entry gives; the rest of each model (geometry, inertia, contact) is
the generator's (haptic_drake/assets/ycb), which builds it to exactly this size and mass."""


@functools.cache
def read_builtin_catalog() -> "tuple[tuple[ObjectInfo, ...], dict[str, tuple[str, ...]]]":
    """The package's own catalogue (``models/objects.yaml``): the built-in objects, each
    a model taken as it is at ``ycb/<id>/<id>.sdf`` (found by its ``package://haptic_drake``
    URL, as before), and the sets ``paper5`` and ``ycb20``. The model files themselves are
    not read (``haptic-drake models`` regenerates them from these sizes)."""
    import haptic_drake_models

    path = Path(haptic_drake_models.__file__).resolve().parent / BUILTIN_CATALOG
    catalog = _parse_catalog(path)
    defaults = CatalogObject()
    objects, ids = [], set()
    for e in catalog.objects:
        where = f"catalogue file {path}: object {e.id or '(no id)'}"
        extra = [k for k in CatalogObject.__dataclass_fields__
                 if k not in BUILTIN_FIELDS and getattr(e, k) != getattr(defaults, k)]
        if extra:
            raise CatalogError(f"{where}: a built-in entry gives only {', '.join(BUILTIN_FIELDS)} "
                               f"(its model is generated by haptic_drake/assets/ycb), not {', '.join(extra)}")
        if e.model != f"ycb/{e.id}/{e.id}.sdf":
            raise CatalogError(f"{where}: model must be ycb/{e.id}/{e.id}.sdf, got {e.model!r}")
        if not (_valid_id(e.id) and _valid_id(e.alias) and (e.mass or 0) > 0 and e.size is not None
                and len(e.size) == 3 and all(v > 0 for v in e.size)):
            raise CatalogError(f"{where}: needs an id, an alias, mass > 0 and size: [x, y, z] > 0")
        if e.id in ids:
            raise CatalogError(f"{where}: a second entry with this id")
        ids.add(e.id)
        objects.append(ObjectInfo(e.id, e.alias, float(e.mass), tuple(float(v) for v in e.size)))
    sets = {}
    for name, members in catalog.sets.items():
        unknown = [m for m in members if m not in ids]
        if unknown:
            raise CatalogError(f"catalogue file {path}: set {name}: unknown object(s) {', '.join(unknown)}")
        sets[name] = tuple(members)
    return tuple(objects), sets


def _valid_id(text: str) -> bool:
    return bool(text) and all(c.isalnum() or c in "_-." for c in text) and text[0] != "."


def catalog_folder(catalog_path: Path) -> Path:
    """The folder a catalogue's paths are relative to: the real file's (a symlinked
    catalogue's paths are those of the file it names, where ``objects add`` writes)."""
    return Path(os.path.realpath(catalog_path)).parent


def _not_xml(path: Path, root_tag: str) -> "str | None":
    """Why a model file is not an XML file with ``root_tag`` at its root (None if it is)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        return f"is not XML ({err})"
    except (OSError, UnicodeDecodeError) as err:
        return f"cannot be read ({err})"
    if root.tag != root_tag:
        return f"is XML but its root is <{root.tag}>, not <{root_tag}>"
    return None


def check_entry(obj: CatalogObject, catalog_path: Path) -> None:
    """Refuse an entry that cannot become a model, naming the file, object and field."""
    where = f"catalogue file {catalog_path}: object {obj.id or '(no id)'}"
    if not _valid_id(obj.id):
        raise CatalogError(f"{where}: id must be letters, digits, '_', '-' or '.', got {obj.id!r}")
    if obj.alias and not _valid_id(obj.alias):
        raise CatalogError(f"{where}: alias must be letters, digits, '_', '-' or '.', got {obj.alias!r}")
    if bool(obj.mesh) == bool(obj.model):
        raise CatalogError(f"{where}: give exactly one of mesh (a mesh file) and model (an SDFormat/URDF file)")
    source = catalog_folder(catalog_path) / (obj.mesh or obj.model)
    kind, suffixes = ("mesh", MESH_SUFFIXES) if obj.mesh else ("model", MODEL_SUFFIXES)
    if source.suffix.lower() not in suffixes:
        raise CatalogError(f"{where}: {kind} {source} must be one of {', '.join(suffixes)}")
    if not source.is_file():
        raise CatalogError(f"{where}: {kind} file {source} does not exist")
    if obj.model:
        why = _not_xml(source, "sdf" if source.suffix.lower() == ".sdf" else "robot")
        if why:
            raise CatalogError(f"{where}: model file {source} {why}")
    if obj.units not in UNITS:
        raise CatalogError(f"{where}: units must be one of {', '.join(UNITS)}, got {obj.units!r}")
    if obj.mass is None:
        raise CatalogError(f"{where}: mass is missing (kg, > 0)")
    if not (math.isfinite(obj.mass) and obj.mass > 0):
        raise CatalogError(f"{where}: mass must be > 0 kg, got {obj.mass:g}")
    if obj.mass > MAX_MASS:
        raise CatalogError(f"{where}: mass {obj.mass:g} kg is more than the hand can hold "
                           f"(at most {MAX_MASS:g} kg: the BarrettHand's 2 kg per finger)")
    if obj.contact not in CONTACTS:
        raise CatalogError(f"{where}: contact must be rigid or compliant, got {obj.contact!r}")
    modulus = obj.hydroelastic_modulus
    if obj.contact == "compliant" and not (modulus is not None and modulus > 0):
        raise CatalogError(f"{where}: a compliant object needs hydroelastic_modulus > 0 (Pa)")
    if obj.contact == "rigid" and modulus is not None:
        raise CatalogError(f"{where}: hydroelastic_modulus is for a compliant object (contact: compliant)")
    for name in ("dissipation", "friction", "contact_resolution"):
        value = getattr(obj, name)
        if value is not None and not (value >= 0 and math.isfinite(value)):
            raise CatalogError(f"{where}: {name} must be a finite number >= 0, got {value:g}")
    if obj.stance_rpy_deg is not None and len(obj.stance_rpy_deg) != 3:
        raise CatalogError(f"{where}: stance_rpy_deg must be [roll, pitch, yaw] in degrees")
    if obj.stance_rpy_deg is not None and not all(math.isfinite(v) for v in obj.stance_rpy_deg):
        raise CatalogError(f"{where}: stance_rpy_deg must be finite degrees, got "
                           + ", ".join(f"{v:g}" for v in obj.stance_rpy_deg))
    if obj.inertia is not None:
        check_inertia(obj.inertia, where)
    if obj.model and (obj.size is None or len(obj.size) != 3
                      or not all(s > 0 and math.isfinite(s) for s in obj.size)):
        raise CatalogError(f"{where}: a model taken as it is needs size: [x, y, z] (m, > 0)")
    if obj.mesh and (obj.size is not None or obj.body):
        raise CatalogError(f"{where}: size and body are for a model; a mesh's are computed")


def check_inertia(inertia: List[float], where: str) -> None:
    """An inertia ``[ixx, iyy, izz, ixy, ixz, iyz]`` must be a physical one."""
    import numpy as np

    if len(inertia) != 6:
        raise CatalogError(f"{where}: inertia must be [ixx, iyy, izz, ixy, ixz, iyz] (kg m^2)")
    if not all(math.isfinite(v) for v in inertia):
        raise CatalogError(f"{where}: inertia is not finite (got "
                           + ", ".join(f"{v:g}" for v in inertia) + " kg m^2)")
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    moments = np.linalg.eigvalsh(matrix)
    a, b, c = sorted(moments)
    if not (a > 0 and a + b >= c * (1 - 1e-9)):
        raise CatalogError(
            f"{where}: inertia is not a physical one (principal moments {a:.3g}, {b:.3g}, "
            f"{c:.3g} kg m^2 must be > 0 and each at most the sum of the other two)")


def check_catalog(catalog: ObjectCatalog, path: Path) -> None:
    """Every entry (:func:`check_entry`), ids and aliases unique and not the built-in
    ones (nor a built-in id number or set name, which would shadow them), and every
    set's names known."""
    builtin, sets = read_builtin_catalog()

    taken = {n.lower(): "a built-in object" for o in builtin for n in (o.ycb_id, o.alias)}
    numbers = {int(o.ycb_id[:3]) for o in builtin if o.ycb_id[:3].isdigit()}
    for obj in catalog.objects:
        check_entry(obj, path)
        for name in dict.fromkeys([obj.id, obj.alias or obj.id]):
            if name.isdigit() and int(name) in numbers:
                raise CatalogError(
                    f"catalogue file {path}: object {obj.id}: the name {name!r} is a built-in "
                    "object's id number (it names that object); give a name with letters")
            if name.lower() in sets or name.lower() == "all":
                raise CatalogError(
                    f"catalogue file {path}: object {obj.id}: the name {name!r} is a built-in "
                    "object set's name")
            if name.lower() in taken:
                raise CatalogError(
                    f"catalogue file {path}: object {obj.id}: the name {name!r} is already "
                    f"{taken[name.lower()]}")
            taken[name.lower()] = f"object {obj.id} of this file"
    for name, members in catalog.sets.items():
        if name.lower() in sets or name.lower() == "all" or name.lower() in taken:
            raise CatalogError(f"catalogue file {path}: set {name!r} is already a set or object name")
        for member in members:
            if member.lower() not in taken and member.lower() not in sets:
                raise CatalogError(f"catalogue file {path}: set {name}: unknown object {member!r}")


# --------------------------------------------------------------------------- writing


def entry_dict(obj: CatalogObject) -> dict:
    """An entry as plain data, without its unset fields (as the file has it)."""
    defaults = CatalogObject()
    out = {}
    for name in CatalogObject.__dataclass_fields__:
        value = getattr(obj, name)
        if value == getattr(defaults, name) and name not in ("id", "mass"):
            continue
        if isinstance(value, ApproachConfig):
            base = ApproachConfig()
            value = {k: getattr(value, k) for k in ApproachConfig.__dataclass_fields__
                     if getattr(value, k) != getattr(base, k) or k == "height"}
        out[name] = value
    return out


def catalog_record(path: Path, ids: "list[str]") -> dict:
    """What a database records of the catalogue entries its user objects were made from:
    the file, and per object its entry and the SHA-256 of its mesh or model file."""
    catalog = read_catalog(path)
    entries = {}
    for obj in catalog.objects:
        if obj.id in ids:
            source = path.parent / (obj.mesh or obj.model)
            entries[obj.id] = {**entry_dict(obj),
                               "source_sha256": hashlib.sha256(source.read_bytes()).hexdigest()}
    return {"file": str(path), "entries": entries}


def catalog_yaml(catalog: ObjectCatalog) -> str:
    """YAML text of a catalogue, without the unset fields (what :func:`read_catalog` reads)."""
    data: dict = {"objects": [entry_dict(o) for o in catalog.objects]}
    if catalog.sets:
        data["sets"] = {k: list(v) for k, v in catalog.sets.items()}
    header = "# haptic-drake object catalogue (docs/objects.md); paths relative to this file.\n"
    return header + yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False)


class _Dumper(yaml.SafeDumper):
    """Block style, but a list of numbers or names on one line (``[0.0, 90.0, 0.0]``)."""


def _list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(isinstance(v, (int, float, str)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _list)


def write_catalog(path: "str | Path", catalog: ObjectCatalog) -> None:
    """Check then write a catalogue file atomically (never half a file on disk); a
    symlinked catalogue stays a symlink, the file it names is written."""
    path = Path(path)
    check_catalog(catalog, path)
    atomic_write_text(os.path.realpath(path), catalog_yaml(catalog))  # a symlink: its file


# --------------------------------------------------------------------------- models


def cache_dir(catalog_path: Path) -> Path:
    """Where a catalogue's generated models go: ``$HAPTIC_DRAKE_CACHE/<stem>-<hash>`` or
    ``<stem>_models`` next to the catalogue file (never inside the installed package)."""
    catalog_path = Path(catalog_path).resolve()
    root = os.environ.get(CACHE_ENV, "").strip()
    if root:
        tag = hashlib.sha256(str(catalog_path).encode()).hexdigest()[:8]
        return Path(root).expanduser().resolve() / f"{catalog_path.stem}-{tag}"
    return catalog_path.parent / f"{catalog_path.stem}_models"


def default_approach(size: "tuple[float, float, float]") -> ApproachConfig:
    """A top approach for an object nobody tuned: the palm surface 45 mm above its top, at
    least 125 mm up (the built-in twenty's tuned heights all follow this within 10 mm:
    config._default_approaches), spread 0."""
    return ApproachConfig(height=round(max(0.125, size[2] + 0.045), 4))


_REFERENCE = re.compile(r"<uri>\s*([^<\s]+)\s*</uri>|filename\s*=\s*[\"']([^\"']+)[\"']")


def object_model_files(info: ObjectInfo) -> List[Path]:
    """The files a user object's grasps depend on: its SDF and meshes (generated), or its
    own model file and the files it names by a relative path (``<uri>``, URDF
    ``filename=``; taken as it is)."""
    if info.model_file is None:
        return []
    model = Path(info.model_file)
    if model.suffix == ".sdf" and (model.parent / f"{info.ycb_id}.json").is_file():
        return sorted(p for p in model.parent.iterdir() if p.suffix in (".sdf", ".obj"))
    files = [model]
    for match in _REFERENCE.finditer(model.read_text(encoding="utf-8", errors="replace")):
        ref = match.group(1) or match.group(2)
        if "://" in ref or Path(ref).is_absolute():
            continue  # package:// and absolute files are not the catalogue's to hash
        path = (model.parent / ref).resolve()
        if path.is_file() and path not in files:
            files.append(path)
    return files


_MOVED = {"catalog_objects": "haptic_drake.assets.user_catalog",
          "user_model_hashes": "haptic_drake.catalog", "user_approaches": "haptic_drake.catalog"}
"""Names that moved above this module (they need the generators or the active catalogue)."""


def __getattr__(name: str):
    """The moved names still resolve here, by name and with a DeprecationWarning: an alias is
    no dependency of this module on the layers above (docs/architecture.md)."""
    if name in _MOVED:
        import importlib
        import warnings

        warnings.warn(f"haptic_drake.object_catalog.{name} is deprecated: import it from "
                      f"{_MOVED[name]}", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
