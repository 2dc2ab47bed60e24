"""The ``grasp`` verb: one physics grasp of one object at one hand yaw.

Exit codes: 0 the grasp ran (status ``ok`` or ``no_contact``); 1 the simulation failed
(status ``sim_failure``), or the --render picture could not be written after all (the
result is printed first); 2 bad input (object, yaw, config file, an unwritable --render
folder, --meshcat that DRAKE_ALLOW_NETWORK forbids), before anything is built; 130
interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from haptic_drake.catalog import OBJECTS
from haptic_drake.errors import UsageError

_EPILOG = """\
exit status: 0 the grasp ran (ok or no_contact); 1 the simulation failed (sim_failure),
or the --render picture could not be written (the result is printed first); 2 bad input
(nothing is built); 130 interrupted (no picture written).

--json prints one object: object, yaw_deg, status, reason, frame ("palm"), units,
fingers (name, valid, position, normal, force) and wall_time_s. --json-lines prints the
same record on one line, with the grasp's action (its name) too: records that
`identify --contacts` reads, one per line (for y in 0 90; do haptic-drake grasp
--object mug --yaw-deg $y --json-lines; done | haptic-drake identify --contacts -).
"""


def format_deg(value: float) -> str:
    """An angle in degrees as short as it reads back exactly (30 -> "30", 359.9999999
    stays "359.9999999", where ``:g`` printed "360", a yaw ``grasp`` refuses)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def check_render_path(path: Path) -> None:
    """A --render target that can be written, checked before the physics: a .png in an
    existing folder where a probe file can be made (a read-only mount fails here)."""
    from haptic_drake.fileio import check_folder_writable

    if path.suffix.lower() != ".png":
        raise UsageError(f"--render {path}: the picture is a PNG, give a .png file name")
    if not path.parent.is_dir():
        raise UsageError(f"--render {path}: no such folder {path.parent}")
    if path.is_dir():
        raise UsageError(f"--render {path} is a folder; give a .png file name")
    check_folder_writable(path.parent, f"--render {path}")


def write_render(path: Path, object_name: str, positions: Any, contacts: Any, config: Any,
                 title: str, planar: bool = False) -> bool:
    """:func:`~haptic_drake.sim.render.render_grasp` to ``path`` after the result is
    printed; a write that fails anyway (the disk filled, the folder went read-only) is
    one error line and False, never a traceback that hides the result."""
    from haptic_drake.errors import OutputPathError
    from haptic_drake.fileio import disk_full_in, disk_full_message
    from haptic_drake.interrupts import interrupts_held

    sys.stdout.flush()  # the result out first, whatever happens to the picture
    with interrupts_held():  # pybind11 turns a Ctrl-C in a pydrake module's import into
        from haptic_drake.sim.render import render_grasp  # "ImportError: initialization failed"
    try:
        render_grasp(object_name, positions, contacts, path, config, title=title, planar=planar)
    except (OSError, OutputPathError) as e:
        full = disk_full_in(e) if isinstance(e, OSError) else None
        why = (disk_full_message(full, path) if full is not None else
               f"cannot write {path}: {e.strerror}" if isinstance(e, OSError) and e.strerror
               else str(e))
        print(f"haptic-drake: error: --render: {' '.join(why.splitlines())}", file=sys.stderr)
        return False
    return True


def approach_config(config: Any, action: str | None) -> Any:
    """``config`` grasping each object by its own approach (``--approach per-object``:
    its catalogue entry's, or a built-in's tuned one), which is one action."""
    from haptic_drake.data.sweep import with_approach

    if action is not None:
        raise UsageError("--action names one of the policy's actions; --approach per-object "
                         "grasps with the object's own approach (one action): drop --action")
    return with_approach(config, "per-object")


def run_grasp(args: argparse.Namespace) -> int:
    from haptic_drake.catalog import resolve_object
    from haptic_drake.config import GraspConfig, load_config
    from haptic_drake.contact_types import GraspPose
    from haptic_drake.sim.grasp import GraspRunner, validate_yaw
    from haptic_drake.cli.catalog_option import read_catalog_option

    read_catalog_option(args)  # a missing --catalog file is refused, as by the other verbs
    info = resolve_object(args.object)
    if args.render is not None:
        check_render_path(args.render)
    try:
        yaw = validate_yaw(args.yaw_deg)
    except ValueError as e:
        raise UsageError(f"--yaw-deg: {e}") from None
    config = load_config(GraspConfig, path=args.config) if args.config is not None else None
    if args.approach == "per-object":  # the object's own (objects tune's), a labelled opt-in
        config = approach_config(config or GraspConfig(), args.action)
    from haptic_drake.sim.meshcat import start_meshcat

    meshcat = start_meshcat() if args.meshcat else None
    action = 0
    if args.action is not None and args.approach != "per-object":
        action = (config or GraspConfig()).scene.action_index(args.action)
    runner = GraspRunner(info.ycb_id, config, meshcat)
    outcome = runner.run(GraspPose(yaw_deg=yaw, action_index=action))
    if args.json or args.json_lines:
        record = {
            "object": info.ycb_id,
            "yaw_deg": yaw,
            "status": outcome.status,
            "reason": outcome.reason,
            "frame": "palm",
            "units": {"position": "m", "force": "N"},
            "fingers": outcome.contacts.to_json(),
            "wall_time_s": round(runner.last_wall_time, 4),
        }
        if args.json_lines:  # one line, and the action that identify --contacts reads
            record["action"] = (config or GraspConfig()).scene.actions[action].name
        print(json.dumps(record, indent=None if args.json_lines else 2))
    else:
        print(f"{info.ycb_id} at yaw {format_deg(yaw)} deg: {outcome.status}"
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
    rendered = True
    if args.render is not None and runner.last_read_positions is not None:
        rendered = write_render(
            args.render, info.ycb_id, runner.last_read_positions, outcome.contacts,
            runner.config, title=f"{info.ycb_id}, hand yaw {format_deg(yaw)} deg: {outcome.status}")
        if rendered:
            print(f"picture of the grasp at the read: {args.render}", file=sys.stderr)
    if meshcat is not None:
        try:
            input("Press Enter to quit (the Meshcat page closes with this process)... ")
        except EOFError:  # no terminal (a pipe or CI): nothing to wait for
            pass
    return 0 if outcome.status != "sim_failure" and rendered else 1


def add_grasp_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``grasp``."""
    grasp = subparsers.add_parser(
        "grasp", help="one physics grasp of one object; prints the three finger contacts",
        description="Run one grasp cycle (open, yaw, approach, close, hold, read, release, "
        "retreat) headless and print each finger's contact in the palm frame.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from haptic_drake.cli.catalog_option import add_catalog_option
    add_catalog_option(grasp)
    grasp.add_argument("--object", required=True,
                       help=f"any of the {len(OBJECTS)} catalogued objects: "
                       + ", ".join(o.alias for o in OBJECTS)
                       + " (or its YCB id, 025_mug, or id number, 25)")
    grasp.add_argument("--yaw-deg", type=float, default=0.0,
                       help="hand yaw about the object's vertical axis, degrees in [0, 360), "
                       "counterclockwise seen from above (default 0)")
    output = grasp.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    output.add_argument("--json-lines", action="store_true",
                        help="print the JSON record on one line, with the grasp's action: "
                        "what `identify --contacts -` reads, one grasp per line")
    grasp.add_argument("--meshcat", action="store_true", help="show the grasp live in Meshcat (needs DRAKE_ALLOW_NETWORK to allow meshcat)")
    grasp.add_argument("--config", type=Path, default=None, help="GraspConfig YAML file")
    grasp.add_argument("--action", default=None, metavar="NAME",
                       help="grasp with this action of the config's set (scene.actions; the "
                       "default set: spread0, spread30, tripod); default: the first")
    grasp.add_argument("--approach", choices=("policy", "per-object"), default="policy",
                       help="policy (default): the measured approach, the same for every "
                       "object; per-object: the object's own (its catalogue entry's, as "
                       "objects tune wrote it; a built-in's tuned one), as collect "
                       "--approach per-object grasps it")
    grasp.add_argument("--render", type=Path, default=None, metavar="FILE.png",
                       help="also write a picture of the hand and object at the read, with "
                       "the contacts and normals drawn (offscreen VTK, no display needed)")
    grasp.set_defaults(func=run_grasp)
    return grasp
