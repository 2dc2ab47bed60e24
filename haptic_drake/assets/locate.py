"""Where the model files live, and the generator that rewrites them.

Models are found through a Drake ``PackageMap`` entry ``haptic_drake`` whose
``package.xml`` is located from the ``haptic_drake_models`` package's ``__file__`` (the
top-level ``models/`` folder in a source checkout, package data in a wheel), never from
the working directory.

Regenerate every model file with ``haptic-drake models``.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import haptic_drake_models
from pydrake.multibody.parsing import PackageMap

from haptic_drake.errors import ModelFileError

PACKAGE_NAME = "haptic_drake"


def models_dir() -> Path:
    """The folder that holds ``package.xml``, ``barrett/`` and ``ycb/``."""
    return Path(haptic_drake_models.__file__).resolve().parent


def add_package(package_map: PackageMap) -> None:
    """Register the ``haptic_drake`` package (idempotent)."""
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(models_dir() / "package.xml"))


def resolve_url(url: str) -> Path:
    """Turn a ``package://haptic_drake/...`` URL (a built-in model) or a ``file://`` URL
    (a user catalogue's model, :mod:`haptic_drake.object_catalog`) into a file path,
    checking it exists."""
    if url.startswith("file://"):
        from urllib.parse import unquote, urlparse

        path = Path(unquote(urlparse(url).path))
        if not path.is_file():
            raise ModelFileError(
                f"model file missing: {path} (from {url}); a generated model is rebuilt "
                "when its catalogue is next read (delete its cache folder to force it)")
        return path
    prefix = f"package://{PACKAGE_NAME}/"
    if not url.startswith(prefix):
        raise ModelFileError(f"not a {PACKAGE_NAME} package URL: {url!r}")
    path = models_dir() / url[len(prefix):]
    if not path.is_file():
        raise ModelFileError(
            f"model file missing: {path} (from {url}); regenerate with "
            "`haptic-drake models`"
        )
    return path


def model_files() -> list[Path]:
    """Every model file (SDFormat and meshes), sorted, relative paths from models_dir()."""
    root = models_dir()
    files = [p for ext in ("*.sdf", "*.obj") for p in root.rglob(ext)]
    return sorted(p.relative_to(root) for p in files)


def model_hashes() -> dict[str, str]:
    """SHA-256 of every model file, keyed by its path relative to models_dir()."""
    root = models_dir()
    return {
        str(rel): hashlib.sha256((root / rel).read_bytes()).hexdigest() for rel in model_files()
    }


def generate_models(out_dir: Path | None = None) -> list[Path]:
    """Write the Barrett hand and every YCB object model; returns the files written."""
    from haptic_drake.assets import (  # generation needs trimesh; keep import lazy
        barrett,
        ycb,
    )

    out = Path(out_dir) if out_dir is not None else models_dir()
    return barrett.write_hand_model(out / "barrett") + ycb.write_object_models(out / "ycb")
