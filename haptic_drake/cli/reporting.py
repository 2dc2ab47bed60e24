"""Deprecated location: the error reporting lives in :mod:`haptic_drake.reporting` (the
examples use it too, and they import no ``haptic_drake.cli`` module); re-exported here."""

from haptic_drake.reporting import (  # noqa: F401
    EXIT_BROKEN_PIPE,
    one_line,
    run_main,
    run_reporting,
)
