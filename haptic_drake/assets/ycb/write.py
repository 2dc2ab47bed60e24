"""Write every catalogue object's model files, checked first and each written atomically."""

from __future__ import annotations

from pathlib import Path

from haptic_drake.assets.ycb.obj_io import parse_obj
from haptic_drake.assets.ycb.objects import object_files
from haptic_drake.assets.ycb.validation import validate_mesh
from haptic_drake.object_catalog import read_builtin_catalog
from haptic_drake.fileio import atomic_write_text


def write_object_models(out_dir: Path) -> list[Path]:
    """Write every catalogue object's model into ``out_dir/<ycb_id>/``; return the paths.

    Meshes are validated (watertight, consistent outward winding, positive volume), both
    as built and as re-parsed from the exact text to be written, before any file is written.
    """
    out_dir = Path(out_dir)
    contents = {obj.ycb_id: object_files(obj) for obj in read_builtin_catalog()[0]}
    for oid, files in contents.items():
        for name, text in files.items():
            if name.endswith(".obj"):
                validate_mesh(parse_obj(text, f"{oid}/{name}"), f"{oid}/{name}")
    written: list[Path] = []
    for oid, files in contents.items():
        for name in sorted(files):
            written.append(atomic_write_text(out_dir / oid / name, files[name]))
    return written
