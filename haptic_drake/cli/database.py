"""The ``db`` verbs: look into a grasp database (``db info``) or export it (``db export``).

Exit codes: 0 success; 1 ``db info --strict`` found other model files, or the CSV could
not be written (disk full, say); 2 bad input (an unreadable database, an output path
that cannot be written), reported by ``haptic_drake.cli.main``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

INFO_JSON_FIELDS = """\
--json prints one object: file, grasps, objects (per object: object, grasps,
all_valid_fraction, ok, no_contact, sim_failure, and failures = sim_failure, kept for
scripts written against 0.1.0), metadata, models_match_installed, models_mismatch.
"""


def add_db_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``db info`` and ``db export``."""
    p = subparsers.add_parser(
        "db",
        help="inspect or export a grasp database",
        description="Inspect or export a grasp database written by `collect`.",
    )
    verbs = p.add_subparsers(dest="db_command", metavar="{info,export}", required=True)
    info = verbs.add_parser(
        "info",
        help="per object: grasps, fraction with all three fingers in contact, failures; metadata",
        description="Summarise a grasp database: per object the number of grasps, the "
        "fraction with all three fingers on the object and the count of each status, then "
        "the metadata (Drake version, model files, config) and whether the model files "
        "match the installed ones.",
        epilog=INFO_JSON_FIELDS,
    )
    from haptic_drake.cli.catalog_option import add_catalog_option  # issue 16
    add_catalog_option(info)
    info.add_argument("file", type=Path, help="grasp database (.npz)")
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")
    info.add_argument(
        "--strict",
        action="store_true",
        help="exit with 1 if the file was made with model files other than the installed ones",
    )
    info.set_defaults(func=run_db_info)
    export = verbs.add_parser(
        "export",
        help="write one CSV row per finger contact",
        description="Export to CSV, one row per finger contact: object, pose_index, yaw_deg, "
        "object_dx, object_dy, object_yaw_deg, finger, valid, px, py, pz, nx, ny, nz, force, "
        "status, reason (metres, newtons, palm frame P; empty cells where a finger has no "
        "contact).",
    )
    add_catalog_option(export)
    export.add_argument("file", type=Path, help="grasp database (.npz)")
    export.add_argument("--csv", required=True, type=Path, metavar="OUT", help="CSV file to write")
    export.set_defaults(func=run_db_export)
    return p


def _error(message: str) -> None:
    print(f"haptic-drake: error: {message}", file=sys.stderr)


def info_json(db: Any, file: Path, installed: dict[str, str]) -> dict[str, Any]:
    """What ``db info --json`` prints (documented in INFO_JSON_FIELDS and docs/database.md)."""
    info = db.info()
    for entry in info["objects"]:
        entry["failures"] = entry["sim_failure"]  # alias from 0.1.0; the same count
    mismatch = db.model_mismatch(installed)
    return {
        **info,
        "file": str(file),
        "models_match_installed": mismatch is None,
        "models_mismatch": mismatch,
    }


def run_db_info(args: argparse.Namespace) -> int:
    """``db info``: summary and metadata; with --strict, fail on other model files."""
    from haptic_drake.data import provenance
    from haptic_drake.data.database import load

    db = load(args.file, check=False)
    installed = provenance.installed_model_hashes()
    if args.json:
        print(json.dumps(info_json(db, args.file, installed), indent=2, sort_keys=True))
    else:
        print(f"file: {args.file}")
        print(db.format_info(installed))
    mismatch = db.model_mismatch(installed)
    if args.strict and mismatch is not None:
        _error(f"{args.file} was made with other model files ({mismatch})")
        return 1
    return 0


def run_db_export(args: argparse.Namespace) -> int:
    """``db export --csv``: one row per finger contact."""
    from haptic_drake.data.database import check_output_file, load

    check_output_file(args.csv)  # before reading a large file
    db = load(args.file, check=False)
    try:
        db.to_csv(args.csv)
    except OSError as e:
        _error(f"cannot write {args.csv}: {e}")
        return 1
    print(f"wrote {args.csv} ({3 * len(db)} rows)")
    return 0
