"""A user catalogue file's objects, built: :func:`catalog_objects` reads the file
(:mod:`haptic_drake.object_catalog`), generates each object's model into the cache
(:func:`~haptic_drake.assets.user_models.build_object`) and checks its approach. This is
what :func:`haptic_drake.catalog.use_catalog` makes known; it sits above the file format
and the generators and below the catalogue that uses it (docs/architecture.md).
"""

from __future__ import annotations

from pathlib import Path

from haptic_drake.assets.user_models import build_object
from haptic_drake.errors import ConfigError
from haptic_drake.object_catalog import CatalogError, cache_dir, default_approach, read_catalog
from haptic_drake.object_info import UserCatalog


def catalog_objects(path: "str | Path") -> UserCatalog:
    """Read a catalogue file and build its objects' models (in the cache, when they are
    missing or stale): what :func:`haptic_drake.catalog.use_catalog` makes known."""
    path = Path(path).resolve()
    catalog = read_catalog(path)
    objects, approaches = [], {}
    for entry in catalog.objects:
        info = build_object(entry, path, cache_dir(path))
        objects.append(info)
        approach = entry.approach if entry.approach is not None else default_approach(info.size)
        try:
            approach.validate(info)
        except ConfigError as err:
            raise CatalogError(f"catalogue file {path}: object {entry.id}: approach: "
                               f"{str(err).split(': ', 1)[-1]}") from None
        approaches[info.ycb_id] = approach
    ids = {o.alias.lower(): o.ycb_id for o in objects} | {o.ycb_id.lower(): o.ycb_id for o in objects}
    sets = {}
    for name, members in catalog.sets.items():
        sets[name.lower()] = tuple(ids.get(m.lower(), m) for m in members)
    return UserCatalog(path=path, objects=tuple(objects), sets=sets, approaches=approaches)
