"""The project's own error types: what the command line reports as bad input.

Anything derived from :class:`HapticDrakeError` is the user's input being wrong (an
unknown name, a malformed file, an option out of range, an output path that cannot be
written): the CLI prints its message on one line and exits with status 2. Every other
exception is a bug or an internal failure (a Drake error in the middle of a grasp, say)
and keeps its traceback, so that it can be reported and fixed.

Errors of one area live next to the code that raises them and derive from
:class:`HapticDrakeError` (``GraspDatabaseError`` in ``data/database.py``,
``PoseSetError`` in ``data/poses.py``, ...); the ones shared by several areas live here.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar


class HapticDrakeError(Exception):
    """Base of every bad-input error; the message names what is wrong and where."""


class ConfigError(HapticDrakeError, ValueError):
    """A config file or value that cannot be used (names the file and the field)."""


class UnknownObjectError(HapticDrakeError, ValueError):
    """An object name that is neither a YCB id nor an alias in the catalogue."""


class ModelFileError(HapticDrakeError):
    """A model file that is missing or that Drake cannot parse."""


class OutputPathError(HapticDrakeError):
    """An output path that cannot be written (a folder where a file is due, a missing folder)."""


class UsageError(HapticDrakeError, ValueError):
    """A command-line option or API argument out of range (``--workers 0``, a bad yaw)."""


USER_ERRORS: tuple[type[BaseException], ...] = (HapticDrakeError,)
"""What the CLI reports as bad input (one line, exit 2): the project's own types only."""


_COMMAND_LINE: ContextVar[bool] = ContextVar("haptic_drake_command_line", default=False)


def option(keyword: str, value: object = True) -> str:
    """An option as a message should name it: ``force=True`` to a caller of the library,
    ``--force`` on the command line (inside :func:`command_line_spelling`); ``value=None``
    names the keyword alone (``out``). A message that names both misleads both: the
    library raises, and only the CLI knows who called."""
    if _COMMAND_LINE.get():
        return "--" + keyword.replace("_", "-")
    return keyword if value is None else f"{keyword}={value!r}"


@contextmanager
def command_line_spelling() -> Iterator[None]:
    """Within: :func:`option` names the command-line flag (what ``haptic_drake.cli.main``
    runs its verbs in)."""
    token = _COMMAND_LINE.set(True)
    try:
        yield
    finally:
        _COMMAND_LINE.reset(token)
