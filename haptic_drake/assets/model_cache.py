"""A generated model's folder in the cache: written whole, or not at all.

A model is built into ``.ID.partial-PID`` beside its folder and renamed into place when
every file is written (:func:`haptic_drake.fileio.folder_written_whole`), so that an
interrupted build, a refused input or a full disk never leaves half a model (a
``<id>_collision.obj`` and no SDF); what a ``kill -9`` leaves is removed by the next
build in that cache.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

from haptic_drake.errors import OutputPathError
from haptic_drake.fileio import DISK_FULL_ERRNOS, OLD, PARTIAL, folder_written_whole


def cache_write_error(path: Path, err: OSError) -> OutputPathError:
    """The one line for a model file or folder that cannot be written."""
    return OutputPathError(f"cannot write the generated model {path}: {err.strerror or err}; "
                           "set HAPTIC_DRAKE_CACHE to a folder you can write")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process: alive
        return True
    return True


def _clear_leftovers(cache: Path) -> None:
    """Delete what killed builds left in a catalogue's cache folder (``.ID.partial-PID``,
    and ``.ID.old-PID`` of a kill during the swap), when their process is gone."""
    for tag in (PARTIAL, OLD):
        for left in cache.glob(f".*{tag}*"):
            pid = left.name.rsplit("-", 1)[-1]
            if pid.isdigit() and not _alive(int(pid)):
                shutil.rmtree(left, ignore_errors=True)


@contextmanager
def model_folder(folder: Path) -> Iterator[Path]:
    """:func:`~haptic_drake.fileio.folder_written_whole` for a model folder; a cache that
    cannot be written is one line."""
    stack = ExitStack()
    made = not folder.parent.exists()
    try:
        try:
            folder.parent.mkdir(parents=True, exist_ok=True)
            _clear_leftovers(folder.parent)
            stage = stack.enter_context(folder_written_whole(folder))
        except OSError as err:
            if err.errno in DISK_FULL_ERRNOS:
                raise
            raise cache_write_error(folder, err) from None
        with stack:
            yield stage
    except BaseException:
        if made:  # the cache folder this build made, left empty: not left behind
            try:
                folder.parent.rmdir()
            except OSError:
                pass
        raise


def up_to_date(folder: Path, oid: str, key: str) -> dict[str, Any] | None:
    """The facts of the model in ``folder`` if it was built from these inputs, whole."""
    try:
        facts = json.loads((folder / f"{oid}.json").read_text(encoding="utf-8"))
        if facts.get("inputs") == key and all((folder / f).is_file() for f in facts["files"]):
            return facts
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None
