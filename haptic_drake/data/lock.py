"""An exclusive lock on a folder: one sweep at a time writes a sweep's parts folder.

Two sweeps on one output would share ``OUT.parts/``: the first to finish deletes it under
the other, and a shorter one can delete a longer one's chunks. The lock is a file in the
folder holding its owner's pid and host, locked with ``fcntl.flock``: the kernel drops
the lock when its owner dies however it dies (``kill -9`` included), so a lock file left
behind by a dead run is stale by construction and is taken over, with a warning naming
the run that left it. A second run while the owner lives is refused at once with a
:class:`FolderLockedError` (bad input: nothing is run).
"""

from __future__ import annotations

import fcntl
import os
import socket
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from haptic_drake.errors import HapticDrakeError

LOCK_NAME = "lock"
"""The lock file's name inside the locked folder."""


class FolderLockedError(HapticDrakeError):
    """The folder is locked by another live process (a concurrent sweep on the same output)."""


class StaleLockWarning(UserWarning):
    """A lock file left by a run that died (its lock was free): it is taken over."""


def _owner(text: str) -> tuple[str, str]:
    pid, _, host = text.strip().partition(" ")
    return (pid or "?"), (host or "?")


def _open_locked(path: Path) -> tuple[int, str]:
    """Open ``path`` (created if missing) and lock it; returns the fd and what it held.

    Retries when the file was replaced between open and lock (its owner removed it on
    release), so that the lock held is always on the file the path names.
    """
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                with open(path, encoding="utf-8", errors="replace") as f:
                    pid, host = _owner(f.read())
            finally:
                os.close(fd)
            raise FolderLockedError(
                f"{path.parent} is in use by another sweep (process {pid} on {host}, lock file "
                f"{path}): wait for it to finish or stop it; never run two sweeps on one output"
            ) from None
        except BaseException:
            os.close(fd)
            raise
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            previous = os.read(fd, 4096).decode("utf-8", errors="replace")
            return fd, previous
        os.close(fd)  # the owner removed it as we opened it: lock the new one


@contextmanager
def folder_lock(folder: str | os.PathLike) -> Iterator[Path]:
    """Hold the exclusive lock of ``folder`` (which must exist) for the ``with`` block.

    Raises :class:`FolderLockedError` at once if another live process holds it; takes over
    a stale lock file (its owner died), warning with :class:`StaleLockWarning`. On leaving,
    the lock file is removed (if the folder is still there) and the lock released.
    """
    path = Path(folder) / LOCK_NAME
    fd, previous = _open_locked(path)
    try:
        me = f"{os.getpid()} {socket.gethostname()}"
        if previous.strip():
            pid, host = _owner(previous)
            warnings.warn(
                f"taking over the stale lock {path} of process {pid} on {host}, which ended "
                "without releasing it (killed?)",
                StaleLockWarning,
                stacklevel=3,
            )
        try:  # who holds it, for the message of a refused run (the lock is the flock)
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{me}\n".encode(), 0)
        except OSError:  # a full disk, say: the lock holds all the same
            pass
        yield path
    finally:
        try:
            path.unlink(missing_ok=True)  # before the release: a waiter then locks a new file
        except OSError:
            pass
        os.close(fd)
