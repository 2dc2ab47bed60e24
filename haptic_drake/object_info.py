"""What the catalogue knows of one object (:class:`ObjectInfo`), what a user catalogue file
adds (:class:`UserCatalog`) and the package catalogue's file name: plain data on the
ground floor of the layers (docs/architecture.md), so that the model generators, the
configs and the catalogue file's reader all use it without importing the catalogue
itself (:mod:`haptic_drake.catalog`, which re-exports these names).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class ObjectInfo:
    """Physical facts of one catalogued object (SI units)."""

    ycb_id: str
    alias: str
    mass: float
    """Mass in kg."""
    size: tuple[float, float, float]
    """Axis-aligned bounding box (x, y, z) of the model in its frame O, metres (the
    generated model spans exactly this box)."""
    model_file: str | None = None
    """A user catalogue's object (:mod:`haptic_drake.object_catalog`): the absolute path
    of its SDFormat/URDF model (generated into the catalogue's cache folder, or the
    user's own model taken as it is). None: a built-in object, in the package."""
    body_name: str | None = None
    """The model's body that is the object (None: the body named by ``ycb_id``)."""
    base_radius: float | None = None
    """A generated model's: the radius of the largest circle about the origin inside the
    convex hull of its lowest points (within 1 mm of z = 0), i.e. where it can stand; the
    scene's feet go no further out (no feet if it is too small: a cone on its tip). None:
    a flat bottom as wide as the footprint (the built-in objects)."""

    @property
    def model_url(self) -> str:
        """Drake URL of the object's model: ``package://`` for a built-in object,
        ``file://`` for a user catalogue's."""
        if self.model_file is not None:
            return Path(self.model_file).as_uri()
        return f"package://haptic_drake/ycb/{self.ycb_id}/{self.ycb_id}.sdf"

    @property
    def body(self) -> str:
        """Name of the object's body in its model."""
        return self.body_name or self.ycb_id

    @property
    def builtin(self) -> bool:
        return self.model_file is None

    @property
    def height(self) -> float:
        return self.size[2]


BUILTIN_CATALOG = "objects.yaml"
"""The package's own catalogue file, in the models folder (``models/objects.yaml`` in a
source checkout): the twenty built-in objects as entries of the user catalogue format
(:mod:`haptic_drake.object_catalog`), each a model taken as it is, and the sets
``paper5`` and ``ycb20``."""


@dataclass(frozen=True)
class UserCatalog:
    """What a user catalogue file adds (:func:`haptic_drake.assets.user_catalog.catalog_objects`)."""

    path: Path
    objects: tuple[ObjectInfo, ...]
    sets: dict[str, tuple[str, ...]]
    approaches: dict[str, Any]
    """YCB id -> its :class:`~haptic_drake.config.ApproachConfig` (the entry's own, or
    one derived from its size)."""
