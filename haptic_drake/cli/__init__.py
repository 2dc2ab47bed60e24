"""The ``haptic-drake`` command line: one module per verb group, each verb with ``--help``.

Bad input (an unknown object, an out-of-range option, a malformed config or database
file, an output path that cannot be written: any
:class:`~haptic_drake.errors.HapticDrakeError`) prints one line
``haptic-drake: error: ...`` and exits with status 2, before any work starts. A full disk
is one line naming the path and the free space (exit 1); a closed stdout pipe
(``| head``) a quiet exit 141; Ctrl-C exits with 130 (:mod:`haptic_drake.reporting`).
Any other exception is a bug or an internal failure and keeps its traceback (exit 1).
Every verb module is imported here, unconditionally: a verb that cannot be
imported is an error, never a verb silently missing from ``--help``.
"""

from __future__ import annotations

import argparse

from haptic_drake import __version__
from haptic_drake.cli.collect import add_collect_parser
from haptic_drake.cli.database import add_db_parser
from haptic_drake.cli.grasp import add_grasp_parser
from haptic_drake.cli.identify import add_identify_parser
from haptic_drake.cli.models import add_models_parser
from haptic_drake.cli.objects import add_objects_parser
from haptic_drake.cli.reproduce import add_reproduce_parser
from haptic_drake.reporting import run_reporting
from haptic_drake.errors import command_line_spelling

REGISTRARS = (
    add_grasp_parser, add_identify_parser, add_models_parser, add_collect_parser, add_db_parser,
    add_reproduce_parser, add_objects_parser,
)
"""One per verb group, in ``--help`` order."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="haptic-drake",
        description="Identify objects by touch with a simulated Barrett hand (Drake).",
    )
    parser.add_argument("--version", action="version", version=f"haptic-drake {__version__}")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB")
    verbs.required = True
    for register in REGISTRARS:
        register(verbs)
    return parser


OUTPUT_FLAGS = ("out", "csv", "render")
"""Attributes of a verb's parsed flags that name what it writes (for a disk-full line)."""


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)

    def output() -> object:
        return next((v for v in (getattr(args, f, None) for f in OUTPUT_FLAGS) if v), None)

    with command_line_spelling():  # the library's messages name --force, not force=True
        return run_reporting(lambda: args.func(args), output=output)


if __name__ == "__main__":
    raise SystemExit(main())
