"""The ``collect`` verb: the grasp sweep that writes a grasp database.

Exit codes: 0 done; 1 the sweep could not finish (finished grasps kept: rerun with
``--resume``; a full disk too), a grasp function's bug (its traceback), or every grasp
failed; 2 bad input (an existing OUT without ``--force``, a sweep already running on OUT,
... raised as a
:class:`~haptic_drake.errors.HapticDrakeError`, reported by ``haptic_drake.cli.main``
before any grasp runs); 130 interrupted.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import sys
import warnings
from pathlib import Path
from typing import Any

from haptic_drake.catalog import DEFAULT_OBJECT_SET, OBJECT_SET_HELP, known_names
from haptic_drake.errors import ConfigError, HapticDrakeError, UsageError

_EPILOG = """\
examples:
  haptic-drake collect --objects paper5 --poses ring:360 --workers 2 --out data/ring360.npz
  haptic-drake collect --objects paper5 --poses heldout:100:0 --workers 2 --out data/heldout100.npz
  haptic-drake collect --objects ycb20 --poses ring:120 --actions spread0,spread30,tripod --workers 2 --out ring120x3.npz
  haptic-drake collect --objects paper5 --approach per-object ...   # each object's own approach (studies)
  haptic-drake collect ... --resume                  # finish an interrupted sweep
  haptic-drake collect ... --scheduler tcp://host:8786   # run on a Dask cluster

Every finished grasp is kept in OUT.parts/ until the sweep completes; after an
interruption, a kill or a crash, rerun the same command with --resume. An existing OUT
is replaced only with --force; a second collect on the same OUT while one runs is
refused (OUT.parts/lock names the running one). The database format is described in
docs/database.md.

exit status: 0 done; 1 the sweep could not finish (use --resume) or every grasp failed;
2 bad input (nothing is run or written); 130 interrupted.
"""


def add_collect_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``collect``: the grasp sweep over objects x poses."""
    from haptic_drake.data.sweep import DEFAULT_CHUNK_SIZE

    p = subparsers.add_parser(
        "collect",
        help="run the grasp sweep and write a grasp database (.npz)",
        description="Grasp every object at every pose of a pose set, in parallel, and write\n"
        "the per-finger contacts (palm frame, metres, newtons) to a grasp database.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from haptic_drake.cli.catalog_option import add_catalog_option
    add_catalog_option(p)
    p.add_argument(
        "--objects",
        default=None,
        help=f"{OBJECT_SET_HELP} (default: {DEFAULT_OBJECT_SET}; 'all' is kept as another "
        "name for it). Known: " + ", ".join(known_names()),
    )
    p.add_argument(
        "--poses",
        default="ring:360",
        help="pose set: 'ring:L' (L hand yaws over 360 deg), 'heldout:N[:SEED]' (off-grid "
        "yaws, object moved by up to 5 mm and turned) or 'jitter:L[:SEED]' (the ring's yaws, "
        "object moved and turned) (default: ring:360)",
    )
    p.add_argument(
        "--out", type=Path,
        help="database file to write (.npz); its folder must exist (required but with --dump)",
    )
    p.add_argument(
        "--workers", type=int, default=1, help="local worker processes (default: 1, in-process)"
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="finish an interrupted sweep with the same settings, skipping finished grasps",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace OUT if it exists (without it, an existing file is never overwritten)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster at ADDRESS (e.g. tcp://host:8786) instead of local "
        "processes; needs dask.distributed (pip install 'haptic-drake[dask]') and the same "
        "haptic-drake on every worker",
    )
    p.add_argument(
        "--chunk-size",
        type=int,
        default=DEFAULT_CHUNK_SIZE,
        metavar="K",
        help="grasps per chunk file in OUT.parts/ (grasps are run and saved one by one); "
        "a resumed sweep must use the same K (default: %(default)s)",
    )
    p.add_argument(
        "--config",
        type=Path,
        metavar="YAML",
        help="grasp scene and cycle config (GraspConfig as YAML; default: the built-in one); "
        "with --grasp-fn, the file's text is passed to that function as it is",
    )
    p.add_argument(
        "--grasp-fn",
        metavar="MODULE:FUNCTION",
        help="advanced: run this grasp function (object_id, pose, config_yaml) -> "
        "GraspOutcome instead of the Drake physics; MODULE is imported from the working "
        "directory too, e.g. tests.support.synthetic:synthetic_grasp in a source checkout "
        "for a fast dry run",
    )
    p.add_argument(
        "--scenario", type=Path, metavar="YAML",
        help="a scenario file (haptic_drake/scenario.py): its grasp physics and cycle and its "
        "object set; --config and --objects override them",
    )
    p.add_argument(
        "--actions", metavar="NAME,NAME",
        help="grasp every pose with each of these actions of the config's action set "
        "(scene.actions), in this order (default: all of them: spread0, spread30, tripod); "
        "recorded in the rows' action_index and the metadata 'actions'",
    )
    p.add_argument(
        "--approach", choices=("policy", "per-object"), default=None,
        help="policy (default): one measured approach for every object (palm above the "
        "measured top); per-object: each object's own tuned approach, keyed by its id: "
        "only for database studies, never for recognition (the hand must not know the object)",
    )
    p.add_argument("--dump", action="store_true",
                   help="print the effective scenario as YAML and stop")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_collect)
    return p


def _error(message: str) -> None:
    print(f"haptic-drake: error: {message}", file=sys.stderr)


def _warning(message: Any, category: Any, filename: str, lineno: int, file: Any = None,
             line: str | None = None) -> None:
    """A sweep's warnings (a stale lock taken over, an unreadable chunk redone) in one line."""
    print(f"haptic-drake: warning: {message}", file=sys.stderr)


def _read_config(path: Path, physics: bool) -> Any:
    """The physics' GraspConfig (validated, errors naming the file), or a custom function's text."""
    from haptic_drake.config import GraspConfig, load_config

    if physics:
        return load_config(GraspConfig, path=path)
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"config file {path}: cannot be read: {e}") from None


def import_function(spec: str) -> Any:
    """``MODULE:FUNCTION`` -> the function; MODULE may also live in the working directory.

    The working directory is searched last (installed packages win), so that a module of
    a source checkout, such as the tests' dry-run double, works from the console script
    as it would with ``python -m``; spawned worker processes inherit the search path.
    """
    module, _, name = spec.partition(":")
    if not module or not name:
        raise UsageError(f"--grasp-fn must look like MODULE:FUNCTION, got {spec!r}")
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.append(cwd)
    try:
        target: Any = importlib.import_module(module)
        for part in name.split("."):
            target = getattr(target, part)
    except (ImportError, AttributeError) as e:
        raise UsageError(f"--grasp-fn {spec}: {e}") from None
    return target


def _dask_executor(address: str) -> tuple[Any, Any]:
    try:
        from dask.distributed import Client
    except ImportError:
        raise UsageError(
            "--scheduler needs dask.distributed, which is not installed: "
            "pip install 'haptic-drake[dask]'"
        ) from None
    try:
        client = Client(address, timeout=30)
    except (OSError, TimeoutError, ValueError) as e:  # not reachable, or not an address
        raise UsageError(f"cannot connect to the Dask scheduler at {address}: {e}") from None
    return client, client.get_executor()


def _apply_scenario(args: argparse.Namespace) -> tuple[Any, Any]:
    """The effective scenario (``--scenario`` or the defaults, ``--objects`` and
    ``--config`` over it) and the config the sweep runs with: ``--config``'s (a
    GraspConfig, or with ``--grasp-fn`` the file's text as it is), else the scenario's
    grasp section, else None (the built-in)."""
    from dataclasses import replace

    from haptic_drake.cli.catalog_option import load_scenario_option

    scenario = load_scenario_option(args)
    if args.objects is None:
        args.objects = scenario.objects or DEFAULT_OBJECT_SET
    scenario = replace(scenario, objects=args.objects)
    config = scenario.grasp if args.scenario is not None else None
    if args.config is not None:
        config = _read_config(args.config, physics=args.grasp_fn is None)
        if args.grasp_fn is None:
            scenario = replace(scenario, grasp=config)
    return scenario, config


def run_collect(args: argparse.Namespace) -> int:
    """``collect``: run the sweep; returns the exit code (bad input raises)."""
    scenario, config = _apply_scenario(args)
    if args.dump:
        from haptic_drake.scenario import dump_scenario

        print(dump_scenario(scenario), end="")
        return 0
    if args.out is None:
        raise UsageError("collect needs --out FILE.npz")
    with warnings.catch_warnings():
        warnings.showwarning = _warning
        return _run_collect(args, config)


def _run_collect(args: argparse.Namespace, config: Any = None) -> int:
    import numpy as np

    from haptic_drake.data import sweep

    client = None
    try:
        grasp_fn = import_function(args.grasp_fn) if args.grasp_fn else None
        executor = None
        if args.scheduler:
            client, executor = _dask_executor(args.scheduler)
        db = sweep.collect(
            args.objects,
            args.poses,
            args.out,
            executor=executor,
            workers=args.workers,
            resume=args.resume,
            grasp_fn=grasp_fn,
            config=config,
            chunk_size=args.chunk_size,
            progress=not args.no_progress,
            force=args.force,
            actions=None if not args.actions else [a.strip() for a in args.actions.split(",")],
            approach=args.approach,
        )
    except KeyboardInterrupt:
        parts = sweep.parts_dir(args.out)
        kept = (
            f"finished grasps are kept in {parts}. Rerun with --resume to finish."
            if parts.is_dir()
            else "no grasp had finished."
        )
        _error(f"interrupted; {kept}")
        return 130
    except OSError as e:
        if e.errno != errno.ENOSPC:
            raise
        parts = sweep.parts_dir(args.out)
        kept = (f"; finished grasps are kept in {parts}: free some space and rerun with "
                "--resume" if parts.is_dir() else "")
        what = str(e.strerror)
        if e.filename is not None and str(e.filename) not in what:
            what += f": {e.filename}"
        _error(f"{what}{kept}")  # one line; a database's save names the space it needs
        return 1
    except sweep.SweepError as e:
        if isinstance(e, HapticDrakeError):  # ResumeError: bad input, reported by main
            raise
        _error(str(e))
        return 1
    finally:
        if client is not None:
            client.close()
    print(db.format_info(show_config=False))
    print(f"wrote {args.out}")
    if len(db) and bool(np.all(db.status == "sim_failure")):
        _error(
            f"every one of the {len(db)} grasps failed (status sim_failure; "
            f"the first: {db.reason[0]}); see `haptic-drake db info {args.out}`"
        )
        return 1
    return 0
