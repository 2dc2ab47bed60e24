"""The catalogue of known objects: YCB ids, short aliases and their physical facts.

The twenty built-in objects are the entries of the package's own catalogue file
(``models/objects.yaml``, :data:`BUILTIN_CATALOG`), in the same format as a user's
(:mod:`haptic_drake.object_catalog`, ``docs/objects.md``), read here on first use into
:data:`OBJECTS`. That file is the one source of the objects' sizes and masses: the model
generator (:mod:`haptic_drake.assets.ycb`) builds every model to exactly these sizes. A
user catalogue (:func:`use_catalog`, ``--catalog``, ``HAPTIC_DRAKE_CATALOG``) adds its
objects beside them, found by the same functions (:func:`resolve_object`, ...). The
file also names the object *sets* (:data:`OBJECT_SETS`): ``paper5``, the paper's five
objects (the default everywhere, and all the committed databases hold), and ``ycb20``,
the whole catalogue.

Sources: the YCB Object and Model Set, B. Calli, A. Walsman, A. Singh, S. Srinivasa,
P. Abbeel and A. M. Dollar, "Benchmarking in Manipulation Research: The YCB Object and
Model Set and Benchmarking Protocols", arXiv:1502.03143 (2015); journal version
"Benchmarking in Manipulation Research Using the Yale-CMU-Berkeley Object and Model Set",
IEEE Robotics & Automation Magazine 22(3), 2015; https://www.ycbbenchmarks.com. Masses are
those of the set's object list (the baseball's differs between copies of that table,
138-148 g; 148 g is used, within the 142-149 g of a regulation baseball). Sizes are
measured on the set's laser-scan models (``google_16k`` meshes) and rounded to the
procedural shapes: the tuna can a cylinder, the baseball a sphere, the foam brick its
nominal 50 x 50 x 75 mm box.

The fifteen ``ycb20`` additions (their table: models/ycb/README.md). The object-list sheet
itself (ycbbenchmarks.com, object-list-Sheet1.pdf) could not be read here; its figures are
taken from projects that copied it, and every choice is said below:

- Masses: the object list as copied in the URDFs of ``elpis-lab/ycb_dataset`` (whose README
  says they were typed from the sheet); for 004, 005, 009 and 010 the same figures are in
  Drake's own ``RobotLocomotion/models`` ``ycb/*.sdf`` ("the mass ... given with the YCB
  dataset") and for 002, 004, 005, 008, 009, 010 and 036 in D-Grasp's object table
  (``christsa/dgrasp``, ``IDX_TO_OBJ``). No two of these disagree.
- Balls (spheres): the diameter is the mean of the three extents of the scan
  (``google_16k``) as measured in ``bentonkt/mink``'s YCB library
  (``ycb_manipulation_library.json``, ``extents_m``): golf ball 42.7/42.7/42.4 mm, racquetball
  55.8/56.1/55.6, tennis ball 67.0/67.0/66.5, softball 95.4/96.2/94.6, orange
  72.2/74.0/71.4. (That file's masses are volume estimates, not the YCB masses: not used.)
- Cans: the tomato soup can (66 x 101 mm) and the master chef can (102 x 139 mm) are the
  sheet's sizes as D-Grasp copies them (radius 33 and 51 mm, heights 101 and 139 mm); the
  scans agree within 1.5 mm (67.8 x 101.9, 102.5 x 140.2) and so does Drake's fitted soup
  cylinder (65.7 x 100.9 with its 1 mm inset). The potted meat can is a box of Drake's fit
  (``010_potted_meat_can.sdf``: 95.6 x 77.5 x 51.6 mm plus its 0.5 mm inset each side, i.e.
  96.6 wide, 52.6 deep, 78.5 tall), standing on its base: D-Grasp's copy gives 50 x 97 x 89
  and the scan's tilted bounding box 102 x 60 x 83.5, so the heights disagree (78.5-89 mm);
  Drake's is the one fitted to the object's own axes.
- Boxes: gelatin box 85 x 73 x 28 mm and sugar box 89 x 38 x 175 mm (the sheet's sizes in
  D-Grasp's copy; Drake's fits are 84.2 x 68.1 x 25.0 and 87.7 x 40.1 x 171.3, the scans'
  thicknesses 30.1 and 49.5 tilted); pudding box 110 x 89 x 35 mm: D-Grasp has 210 x 89 x
  35, but its scan's rotated bounding box (137.9 x 128.8 mm) needs two sides summing to at
  least 189 mm and fits 110 + 89, not 210 + 89, so 210 is read as a typo for 110. Wood
  block 85 x 85 x 200 mm (D-Grasp's copy of the sheet). Rubik's cube: the scan's height
  57.9 mm (its x, y extents are the cube turned in the scan's frame), a 58 mm cube.
- Stacking cups (065): the smallest (065-a, 13 g) and the largest (065-j, 38 g); rim
  diameter and height from the scans' extents in mink's library (065-a 57.1/57.4 x 61.5 mm,
  065-j 102.4/103.0 x 75.5 mm). No source read gives a cup's base diameter or wall, so the
  model's wall is straight (:mod:`haptic_drake.assets.ycb.cups`).

Where each object stands (its model frame): the wood block upright (a top grasp spans its
85 mm cross-section), the gelatin, pudding and sugar boxes flat, the potted meat can on
its base, the cups open end up. The sugar box lies flat (175 x 89 x 38 mm) rather than
upright: upright, its 38 mm thickness leaves the fingers still closing at the read
(0.6875 s), so one finger missed it at 3 to 4 of 8 yaws at every spread tried (30-90
deg); flat, all three fingers touch it at 12 of 12 yaws.

Every object's model frame O has its origin at the centre of the object's footprint on
the support (bottom centre), +z up; the mug's handle points along +x.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from haptic_drake.errors import UnknownObjectError
from haptic_drake.object_info import BUILTIN_CATALOG, ObjectInfo, UserCatalog  # noqa: F401


_builtin: dict[str, Any] = {}


def _load_builtin() -> dict[str, Any]:
    """Read the package's catalogue once (the models are not read: ``haptic-drake
    models`` regenerates them from these sizes, so they may be missing)."""
    if not _builtin:
        from haptic_drake.object_catalog import read_builtin_catalog  # pydrake's YAML: lazy

        objects, sets = read_builtin_catalog()
        _builtin.update(objects=objects, sets=sets)
    return _builtin


def builtin_objects() -> tuple[ObjectInfo, ...]:
    """The built-in twenty (:data:`OBJECTS`): the paper's five first (o1..o5, the paper's
    order), then the fifteen more of ``ycb20``."""
    return _load_builtin()["objects"]


def builtin_sets() -> dict[str, tuple[str, ...]]:
    """Named object sets (:data:`OBJECT_SETS`): set name -> YCB ids in order. ``paper5``
    is the default everywhere (the committed databases hold exactly these); ``ycb20`` is
    the whole built-in catalogue."""
    return _load_builtin()["sets"]


def __getattr__(name: str) -> Any:
    """``OBJECTS`` and ``OBJECT_SETS``, read from the package's catalogue file on first
    use (so that this module imports nothing heavy)."""
    if name == "OBJECTS":
        return builtin_objects()
    if name == "OBJECT_SETS":
        return builtin_sets()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


DEFAULT_OBJECT_SET = "paper5"
"""The set a verb uses when no objects are named."""

OBJECT_SET_HELP = (
    "a named set (paper5: the paper's five, the default; ycb20: all 20 objects), "
    "or a comma list of names (YCB ids, aliases or id numbers), sets and names mixed"
)
"""One help text for every ``--objects`` option."""


CATALOG_ENV = "HAPTIC_DRAKE_CATALOG"
"""Environment variable naming a user catalogue file (:func:`use_catalog`); spawned worker
processes inherit it, so they know the same objects."""


_user_cache: dict[str, UserCatalog] = {}
_loading: set[str] = set()


def use_catalog(path: str | Path | None) -> None:
    """Make a user catalogue file's objects known beside the built-in twenty (None: only
    the built-in ones). Process-wide (the ``--catalog`` option and ``HAPTIC_DRAKE_CATALOG``
    do this); it sets the environment variable so that spawned workers see it too. The
    file is read (and its models built) when an object is first looked up."""
    if path is None or str(path) == "":
        os.environ.pop(CATALOG_ENV, None)
    else:
        os.environ[CATALOG_ENV] = str(Path(path).expanduser().resolve())


def active_catalog() -> Path | None:
    """The user catalogue file in use (:func:`use_catalog`), or None."""
    value = os.environ.get(CATALOG_ENV, "").strip()
    return Path(value).expanduser().resolve() if value else None


def user_catalog() -> UserCatalog | None:
    """The active user catalogue, read (and its models built) on first use; None if none."""
    path = active_catalog()
    if path is None:
        return None
    try:  # a file changed since it was read (``objects add``) is read again
        stat = path.stat()
        key = f"{path}:{stat.st_mtime_ns}:{stat.st_size}"
    except OSError:
        key = str(path)
    if key not in _user_cache:
        if key in _loading:  # a lookup made while the file is read: the built-in only
            return None
        from haptic_drake.assets.user_catalog import catalog_objects  # pydrake, trimesh: lazy

        _loading.add(key)
        try:
            loaded = catalog_objects(path)
        finally:
            _loading.discard(key)
        _user_cache.clear()
        _user_cache[key] = loaded
    return _user_cache[key]


def catalog_record(object_ids: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """The ``catalog`` metadata a database of ``object_ids`` records: the user catalogue
    file and the entries its objects among them were made from (``{}`` when they are all
    built-in, so such a database's metadata is as before)."""
    builtin = {o.ycb_id for o in builtin_objects()}
    mine = [i for i in object_ids if i not in builtin]
    user = user_catalog() if mine else None
    if user is None:
        return {}
    from haptic_drake.object_catalog import catalog_record as record

    return {"catalog": record(user.path, mine)}


def forget_catalogs() -> None:
    """Drop what was read of user catalogue files (they are read again when next used)."""
    _user_cache.clear()


def user_objects() -> tuple[ObjectInfo, ...]:
    """The active user catalogue's objects (:func:`use_catalog`), in the file's order."""
    user = user_catalog()
    return user.objects if user is not None else ()


def all_objects() -> tuple[ObjectInfo, ...]:
    """The built-in twenty, then the active user catalogue's objects."""
    return builtin_objects() + user_objects()


def object_sets() -> dict[str, tuple[str, ...]]:
    """:data:`OBJECT_SETS`, plus the sets the active user catalogue names."""
    user = user_catalog()
    return {**builtin_sets(), **(user.sets if user is not None else {})}


def known_names(include_user: bool = False) -> list[str]:
    """Every accepted object name: YCB ids and aliases (set names are not object names);
    the built-in objects' only unless ``include_user`` (reading the user catalogue)."""
    objects = all_objects() if include_user else builtin_objects()
    return [n for o in objects for n in (o.ycb_id, o.alias)]


def _number(ycb_id: str) -> int | None:
    head = ycb_id[:3]
    return int(head) if head.isdigit() else None


def resolve_object(name: str) -> ObjectInfo:
    """Find an object by YCB id (``025_mug``), alias (``mug``) or bare id number (``25``)."""
    key = name.strip().lower()
    builtin = [o for o in builtin_objects() if key in (o.ycb_id, o.alias)]
    if builtin:  # never reads a user catalogue (its names cannot be these)
        return builtin[0]
    objects = all_objects()
    found = [o for o in objects if key in (o.ycb_id.lower(), o.alias.lower())] or [
        o for o in objects if key.isdigit() and int(key) == _number(o.ycb_id)]
    if len(found) == 1:
        return found[0]
    if found:  # a bare number shared by several objects (65: the stacking cups)
        raise UnknownObjectError(
            f"ambiguous object {name!r}: " + ", ".join(o.ycb_id for o in found))
    raise UnknownObjectError(
        f"unknown object {name!r}; known objects: "
        + ", ".join(f"{o.ycb_id} ({o.alias})" for o in objects)
        + "; object sets: " + ", ".join(object_sets())
    )


def object_set(name: str) -> list[ObjectInfo]:
    """The objects of a named set (:data:`OBJECT_SETS`), in the set's order."""
    key = name.strip().lower()
    if key == "all":
        key = DEFAULT_OBJECT_SET
    sets = object_sets()
    if key not in sets:
        raise UnknownObjectError(
            f"unknown object set {name!r}; object sets: " + ", ".join(sets))
    return [resolve_object(i) for i in sets[key]]


def column_names(objects: Any) -> list[str]:
    """Column headings for a belief over ``objects``: each object's catalogue alias, whole
    and unique (the YCB names cut to ten letters were not: both stacking cups were
    "cups"); a name the catalogue does not know stands as it is."""
    names = []
    for name in objects:
        try:
            names.append(resolve_object(name).alias)
        except UnknownObjectError:
            names.append(name)
    return names


def resolve_objects(names: str | list[str] | tuple[str, ...] | None) -> list[ObjectInfo]:
    """Resolve object names and set names into objects, in order, without repeats.

    ``names``: a comma-separated string or a list (whose items may themselves be comma
    lists) of object names (:func:`resolve_object`) and set names (``paper5``, ``ycb20``),
    mixed freely: ``"ycb20"``, ``"mug,bowl"``, ``["paper5", "golf_ball"]``. ``None`` or
    empty means the default set, ``paper5``. ``all`` is kept as it always was: the objects
    the committed databases hold, i.e. ``paper5`` (it meant "the whole catalogue" when the
    catalogue was those five).
    """
    if names is None:
        names = []
    if isinstance(names, str):
        names = [names]
    items = [n.strip() for part in names for n in part.split(",") if n.strip()]
    if not items:
        return object_set(DEFAULT_OBJECT_SET)
    out: list[ObjectInfo] = []
    sets = object_sets()
    for item in items:
        key = item.lower()
        found = object_set(key) if key in sets or key == "all" else [resolve_object(item)]
        out.extend(o for o in found if o not in out)
    return out


def user_model_hashes() -> dict[str, str]:
    """SHA-256 of the active user catalogue's model files, keyed ``ycb/<id>/<file>`` like
    the built-in objects' (so a database holds, and checks, exactly its objects')."""
    import hashlib

    from haptic_drake.object_catalog import object_model_files

    out = {}
    for info in user_objects():
        files = object_model_files(info)
        root = files[0].parent if files else None
        for f in files:
            name = Path(os.path.relpath(f, root)).as_posix()
            out[f"ycb/{info.ycb_id}/{name}"] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


def user_approaches() -> dict[str, Any]:
    """The active user catalogue's approaches (each entry's, or derived from its size)."""
    user = user_catalog()
    return dict(user.approaches) if user is not None else {}
