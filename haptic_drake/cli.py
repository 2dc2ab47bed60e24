"""The ``haptic-drake`` command line.

Each verb has ``--help``. Errors from bad input (unknown object, missing model file,
out-of-range yaw, malformed config or data file) print one line ``haptic-drake: error:
...`` and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

from haptic_drake import __version__


def _load_grasp_config(path: Path | None):
    from haptic_drake.config import GraspConfig, load_config

    return load_config(GraspConfig, path=path)


def _cmd_grasp(args: argparse.Namespace) -> int:
    from haptic_drake.contact_types import GraspPose
    from haptic_drake.grasp import GraspRunner, validate_yaw
    from haptic_drake.objects import resolve_object

    info = resolve_object(args.object)
    yaw = validate_yaw(args.yaw_deg)
    config = _load_grasp_config(args.config)
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import StartMeshcat

        meshcat = StartMeshcat()
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    runner = GraspRunner(info.ycb_id, config, meshcat)
    outcome = runner.run(GraspPose(yaw_deg=yaw))
    if args.json:
        print(json.dumps({
            "object": info.ycb_id,
            "yaw_deg": yaw,
            "status": outcome.status,
            "reason": outcome.reason,
            "frame": "palm",
            "units": {"position": "m", "force": "N"},
            "fingers": outcome.contacts.to_json(),
            "wall_time_s": round(runner.last_wall_time, 4),
        }, indent=2))
    else:
        print(f"{info.ycb_id} at yaw {yaw:g} deg: {outcome.status}"
              + (f" ({outcome.reason})" if outcome.reason else ""))
        print("finger  valid   position in palm frame [mm]      outward normal            force [N]")
        for finger in outcome.contacts.to_json():
            if finger["valid"]:
                p = " ".join(f"{1000 * v:8.2f}" for v in finger["position"])
                n = " ".join(f"{v:7.3f}" for v in finger["normal"])
                print(f"{finger['name']:6s}  yes   {p}   {n}   {finger['force']:8.2f}")
            else:
                print(f"{finger['name']:6s}  no    (no contact)")
        print(f"wall time {runner.last_wall_time:.2f} s")
    if meshcat is not None:
        try:
            input("Press Enter to quit (the Meshcat page closes with this process)... ")
        except EOFError:  # no terminal (a pipe or CI): nothing to wait for
            pass
    return 0 if outcome.status != "sim_failure" else 1


def _cmd_models(args: argparse.Namespace) -> int:
    from haptic_drake.models import generate_models

    for path in generate_models(args.out):
        print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="haptic-drake",
        description="Identify objects by touch with a simulated Barrett hand (Drake).",
    )
    parser.add_argument("--version", action="version", version=f"haptic-drake {__version__}")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB")
    verbs.required = True

    grasp = verbs.add_parser(
        "grasp", help="one physics grasp of one object; prints the three finger contacts",
        description="Run one grasp cycle (open, yaw, approach, close, hold, read, release, "
        "retreat) headless and print each finger's contact in the palm frame.",
    )
    grasp.add_argument("--object", required=True,
                       help="YCB id or alias: 007_tuna_fish_can/tuna_can, 025_mug/mug, "
                       "024_bowl/bowl, 055_baseball/baseball, 061_foam_brick/foam_brick")
    grasp.add_argument("--yaw-deg", type=float, default=0.0,
                       help="hand yaw about the object's vertical axis, in [0, 360) (default 0)")
    grasp.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    grasp.add_argument("--meshcat", action="store_true", help="show the grasp live in Meshcat")
    grasp.add_argument("--config", type=Path, default=None, help="GraspConfig YAML file")
    grasp.set_defaults(func=_cmd_grasp)

    gen = verbs.add_parser(
        "models", help="regenerate the hand and object model files (bit for bit)",
        description="Rewrite models/barrett and models/ycb from their generators.",
    )
    gen.add_argument("--out", type=Path, default=None, help="output folder (default: the package's models/)")
    gen.set_defaults(func=_cmd_models)

    for register in _optional_verbs():
        register(verbs)
    return parser


def _optional_verbs() -> list[Callable]:
    """Verbs from other modules (each registers its own parser)."""
    registrars: list[Callable] = []
    try:
        from haptic_drake import database_cli
    except ImportError:
        return registrars
    registrars += [database_cli.add_collect_parser, database_cli.add_db_parser]
    return registrars


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from haptic_drake.errors import USER_ERRORS

    try:
        return int(args.func(args) or 0)
    except USER_ERRORS as err:
        print(f"haptic-drake: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("haptic-drake: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
