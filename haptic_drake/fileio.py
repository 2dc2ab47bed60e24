"""Atomic file writes: a reader (or a crash) never sees half a file.

Every file the project writes (models, databases, tables, results) goes through
:func:`atomic_write`: the bytes go to a temporary file in the same folder, are flushed to
disk, and the temporary file is renamed over the target in one step. A folder of results
is written whole by :func:`folder_written_whole`: into a temporary folder beside it,
swapped in at the end. A full disk is a :class:`DiskFullError` naming the file, the free
space and what the write needed.
"""

from __future__ import annotations

import errno
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

DISK_FULL_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT})
"""No space left on the device, or the user's quota spent: the same for the user."""


def human_bytes(n: float) -> str:
    """``1536`` -> ``'1.5 kB'`` (powers of 1000, as ``df -H``)."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} TB"  # pragma: no cover


def free_bytes(path: str | os.PathLike) -> int | None:
    """Free space on the disk holding ``path`` (or its nearest existing folder)."""
    p = Path(os.path.abspath(path))
    for folder in (p, *p.parents):
        if folder.exists():
            try:
                return shutil.disk_usage(folder).free
            except OSError:
                return None
    return None


class DiskFullError(OSError):
    """The disk (or the quota) filled while writing ``filename``; an ``OSError`` with
    errno ENOSPC or EDQUOT, so callers that catch ``OSError`` still catch it."""

    def __init__(self, path: str | os.PathLike, code: int = errno.ENOSPC,
                 needed: int | None = None, written: int | None = None) -> None:
        super().__init__(code, os.strerror(code), str(path))
        self.needed = needed
        """Bytes the whole file needed, when known."""
        self.written = written
        """Bytes that fitted before the disk filled, when the total is unknown."""
        self.free = free_bytes(path)

    def __str__(self) -> str:
        return disk_full_message(self)


def disk_full_message(err: OSError, fallback: str | os.PathLike | None = None) -> str:
    """One line: which path, that the disk is full, how much is free, what was needed."""
    path = err.filename if err.filename is not None else fallback
    where = f"cannot write {path}: " if path is not None else ""
    what = "the disk quota is spent" if err.errno == errno.EDQUOT else "the disk is full"
    free = getattr(err, "free", None)
    if free is None and path is not None:
        free = free_bytes(path)
    parts = [f"{human_bytes(free)} free" if free is not None else None]
    needed, written = getattr(err, "needed", None), getattr(err, "written", None)
    if needed is not None:
        parts.append(f"the file needs {human_bytes(needed)}")
    elif written:
        parts.append(f"it filled after {human_bytes(written)} of the file")
    detail = "; ".join(p for p in parts if p)
    return f"{where}{what}" + (f" ({detail}); free some space and run it again" if detail
                               else "; free some space and run it again")


def disk_full_in(err: BaseException) -> OSError | None:
    """The disk-full ``OSError`` in ``err`` or in what caused it (a worker's error
    re-raised, a wrapped write), or None."""
    seen: set[int] = set()
    e: BaseException | None = err
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, OSError) and e.errno in DISK_FULL_ERRNOS:
            return e
        e = e.__cause__ or e.__context__
    return None


def atomic_write(path: str | os.PathLike, write: Callable[[IO[bytes]], Any]) -> Path:
    """Call ``write(binary_file)`` on a temporary file, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; written files are ordinary files
        os.replace(tmp, path)
    except OSError as e:
        if e.errno not in DISK_FULL_ERRNOS or isinstance(e, DiskFullError):
            Path(tmp).unlink(missing_ok=True)
            raise
        written = _size(tmp)
        Path(tmp).unlink(missing_ok=True)
        raise DiskFullError(path, e.errno, needed=getattr(write, "size", None),
                            written=written) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    try:  # make the rename itself durable; best effort (not every filesystem allows it)
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:
        pass
    return path


def _size(path: str) -> int | None:
    try:
        return os.path.getsize(path)
    except OSError:
        return None


class _Bytes:
    """A write callback that knows its size (for the disk-full message)."""

    def __init__(self, data: bytes) -> None:
        self.data, self.size = data, len(data)

    def __call__(self, f: IO[bytes]) -> None:
        f.write(self.data)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return atomic_write(path, _Bytes(data))


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 text with LF line ends to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def check_folder_writable(folder: str | os.PathLike, what: str) -> None:
    """Create and delete a probe file in ``folder``: the only test a read-only mount,
    an ACL or root's bypass of the mode bits cannot fool. ``what`` starts the message
    (``--render x.png``). Raises :class:`~haptic_drake.errors.OutputPathError`."""
    from haptic_drake.errors import OutputPathError

    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".haptic-drake-probe-")
    except OSError as e:
        reason = e.strerror or str(e)
        raise OutputPathError(f"{what}: cannot write in {folder} ({reason})") from None
    os.close(fd)
    os.unlink(probe)


class InterruptedAfterWrite(KeyboardInterrupt):
    """Ctrl-C came while a finished folder was being swapped in: it is on disk, whole."""

    def __init__(self, path: str | os.PathLike) -> None:
        super().__init__(f"{path} was written whole before the interrupt")
        self.path = Path(path)


PARTIAL = ".partial-"
"""Tag of a folder being written (``.NAME.partial-PID`` beside NAME)."""
OLD = ".old-"
"""Tag of the earlier folder while the new one is swapped in (``.NAME.old-PID``)."""


def partial_folder(out: str | os.PathLike, pid: int | None = None) -> Path:
    """Where a run into ``out`` writes before it is swapped in: ``.OUT.partial-PID`` beside
    it, so that a folder left by a killed run says what it is and whose it was."""
    out = Path(out)
    return out.parent / f".{out.name}{PARTIAL}{os.getpid() if pid is None else pid}"


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass


@contextmanager
def folder_written_whole(out: str | os.PathLike) -> Iterator[Path]:
    """Yield an empty temporary folder beside ``out`` to write a whole result into; when
    the block ends, it replaces ``out`` (any earlier ``out`` is renamed aside, the new
    folder renamed in, the earlier one deleted). When the block raises (Ctrl-C, a full
    disk, a bug), the temporary folder is deleted and ``out`` is left as it was.

    POSIX cannot rename a folder over a non-empty one, so the swap is two renames; Ctrl-C
    is held between them (:mod:`haptic_drake.interrupts`) and a failed second rename puts
    the earlier folder back. Only a SIGKILL (or a power cut) in that instant leaves
    ``.OUT.old-PID`` (the earlier run, whole) and ``.OUT.partial-PID`` (the new one, whole)
    with no ``out``. A kill while writing leaves ``out`` as it was beside
    ``.OUT.partial-PID``, an incomplete run to delete.
    """
    from haptic_drake.interrupts import interrupts_held

    target = Path(os.path.realpath(out))  # a symlinked --out: swap the folder it names
    target.parent.mkdir(parents=True, exist_ok=True)
    stage = partial_folder(target)
    if stage.exists():  # left by an earlier process with our pid: not a live run's
        shutil.rmtree(stage)
    stage.mkdir()
    try:
        yield stage
        _fsync_dir(stage)
        old = target.parent / f".{target.name}{OLD}{os.getpid()}"
        swapped = False
        try:
            with interrupts_held():
                if target.exists():
                    os.rename(target, old)
                    try:
                        os.rename(stage, target)
                    except BaseException:
                        os.rename(old, target)
                        raise
                else:
                    os.rename(stage, target)
                swapped = True
                _fsync_dir(target.parent)
                shutil.rmtree(old, ignore_errors=True)
        except KeyboardInterrupt:
            if swapped:
                raise InterruptedAfterWrite(out) from None
            raise
    except DiskFullError as e:  # name the file as the user knows it: OUT/NAME
        shutil.rmtree(stage, ignore_errors=True)
        if e.filename and Path(e.filename).is_relative_to(stage):
            e.filename = str(Path(out) / Path(e.filename).relative_to(stage))
        raise
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
