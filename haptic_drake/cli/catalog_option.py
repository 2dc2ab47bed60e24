"""The ``--catalog FILE`` option every verb that names objects takes.

It makes a user catalogue file's objects known beside the built-in twenty
(:func:`haptic_drake.catalog.use_catalog`), as the ``HAPTIC_DRAKE_CATALOG`` environment
variable does; the option wins over the variable. The file is read when an object is
first looked up, so a bad file is one ``haptic-drake: error:`` line like any bad input.
"""

from __future__ import annotations

import argparse
from typing import Any

CATALOG_HELP = (
    "a user catalogue file (YAML, docs/objects.md) whose objects are known beside the "
    "built-in twenty (default: $HAPTIC_DRAKE_CATALOG, if set)"
)


class _UseCatalog(argparse.Action):
    def __call__(self, parser: Any, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        from haptic_drake.catalog import forget_catalogs, use_catalog

        setattr(namespace, self.dest, values)
        forget_catalogs()
        use_catalog(values)


def add_catalog_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--catalog FILE`` to a verb's parser."""
    parser.add_argument("--catalog", metavar="FILE", action=_UseCatalog, default=None,
                        help=CATALOG_HELP)


def read_catalog_option(args: argparse.Namespace) -> None:
    """Read the ``--catalog`` file now, so that a missing or bad one is refused (one line)
    even when the verb names only built-in objects, which never read it."""
    if getattr(args, "catalog", None) is not None:
        from haptic_drake.catalog import user_catalog

        user_catalog()


def load_scenario_option(args: argparse.Namespace) -> Any:
    """The ``--scenario`` file's Scenario (the defaults without one), with a ``--catalog``
    flag in place of its ``catalog`` (the flag wins, as every flag over its field)."""
    from dataclasses import replace

    from haptic_drake.catalog import use_catalog
    from haptic_drake.scenario import Scenario, load_scenario

    scenario = load_scenario(args.scenario) if args.scenario is not None else Scenario()
    flag = getattr(args, "catalog", None)
    if flag is not None:
        use_catalog(flag)
        scenario = replace(scenario, catalog=str(flag))
    return scenario
