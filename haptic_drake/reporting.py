"""How the command line and the examples report what went wrong: one rule, one place.

- Bad input (a :class:`~haptic_drake.errors.HapticDrakeError`): one line
  ``PROG: error: ...``, exit 2.
- A full disk or quota (``OSError`` ENOSPC/EDQUOT, also as the cause of another error):
  one line naming the path, the free space and what the write needed, exit 1.
- Ctrl-C: ``PROG: interrupted``, exit 130 (also when a library turned it into another
  error: pybind11 raises ``ImportError: initialization failed`` from a KeyboardInterrupt
  that lands in a pydrake module's import).
- A closed pipe on stdout (``haptic-drake db info BIG.npz | head -1``): quiet, exit 141
  (128 + SIGPIPE, what the shell reports for a tool that SIGPIPE stopped).
- Anything else is a bug or an internal failure and keeps its traceback.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import Any

from haptic_drake.errors import USER_ERRORS
from haptic_drake.fileio import disk_full_in, disk_full_message

EXIT_BROKEN_PIPE = 128 + 13
"""128 + SIGPIPE: the status of ``cat BIG | head -1``'s ``cat``."""


def one_line(message: object) -> str:
    return " ".join(str(message).splitlines())  # one line, whatever the message holds


def _stdout_broken() -> bool:
    """True when stdout's reader has gone (or stdout is no real file, where a
    BrokenPipeError can only be its own); then stdout is pointed at /dev/null so that
    the interpreter's last flush is quiet too. False for a BrokenPipeError of another
    pipe, which is a failure to report."""
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError, AttributeError):
        return True
    try:
        import select

        poll = select.poll()
        poll.register(fd, select.POLLOUT)
        events = poll.poll(0)
        if events and not any(ev & (select.POLLERR | select.POLLHUP) for _, ev in events):
            return False
    except (OSError, ValueError, AttributeError):  # no poll() (not POSIX): assume stdout's
        pass
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
        os.close(devnull)
    except OSError:
        pass
    return True


def _caused_by_interrupt(err: BaseException) -> bool:
    """True when a KeyboardInterrupt is the direct cause of ``err`` (or of its cause)."""
    seen = set()
    while err.__cause__ is not None and id(err) not in seen:
        seen.add(id(err))
        err = err.__cause__
        if isinstance(err, KeyboardInterrupt):
            return True
    return False


def run_reporting(run: Callable[[], Any], prog: str = "haptic-drake",
                  output: Callable[[], Any] | None = None) -> int:
    """``run()`` with the command line's error reporting; returns the exit status.

    ``output()`` names the verb's output path, for a disk-full error that names none.
    """
    try:
        code = int(run() or 0)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        return code
    except BrokenPipeError:
        if _stdout_broken():
            return EXIT_BROKEN_PIPE
        raise
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Exception as err:
        if _caused_by_interrupt(err):
            print(f"{prog}: interrupted", file=sys.stderr)
            return 130
        full = disk_full_in(err)
        if full is not None:
            hint = output() if output is not None else None
            print(f"{prog}: error: {one_line(disk_full_message(full, hint))}", file=sys.stderr)
            return 1
        if isinstance(err, USER_ERRORS):
            print(f"{prog}: error: {one_line(err)}", file=sys.stderr)
            return 2
        raise


def stderr_line(kind: str, prog: str = "haptic-drake") -> Callable[[str], None]:
    """A callback printing one ``PROG: KIND: ...`` line on stderr (a note, a warning)."""
    return lambda message: print(f"{prog}: {kind}: {message}", file=sys.stderr, flush=True)


def run_main(main: Callable[[], Any], prog: str | None = None) -> int:
    """What an example's ``if __name__ == "__main__"`` calls: its ``main`` with the
    command line's error reporting, named after the script."""
    return run_reporting(main, prog or os.path.basename(sys.argv[0]) or "python")
