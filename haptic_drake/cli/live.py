"""``identify --live``: recognition with a real robot over JSON lines.

On stdout, one line per grasp: the next command (``{"format": "haptic_drake.live",
"command": "grasp", "grasp": 1, "yaw_deg": 63.0, "action": "spread0", "action_index":
0}``, the hand's yaw relative to its start); on stdin, the robot's reply to it, one line
(``{"status": "ok", "contacts": [{"finger": "F1", "valid": true, "position": [...],
"normal": [...], "force": 2.1}, ...], "hand": {...}}``: palm frame, metres, newtons). The
last line on stdout is the decision (``decision``, ``grasps``, ``beliefs``). Notes and
errors go to stderr, one line each. Every grasp is appended to ``--log`` at once, and
``--resume`` plays a log back first, so a session stopped by a bad reply, a robot that
stopped answering or Ctrl-C goes on where it stopped. :mod:`haptic_drake.diagrams.live`
is the same as a Python API.
"""

from __future__ import annotations

import argparse
import json
import select
import sys
from pathlib import Path
from typing import Any

from haptic_drake.errors import HapticDrakeError, UsageError
from haptic_drake.reporting import stderr_line

DEFAULT_TIMEOUT = 120.0
"""Seconds to wait for the robot's reply before giving up (the log is kept)."""
LIVE_BUDGET = 30


class RobotSilentError(HapticDrakeError):
    """The robot gave no reply in time, or closed its side: the session so far is logged."""


def add_live_options(group: Any) -> None:
    group.add_argument("--live", action="store_true",
                       help="recognise with a real robot: write each next grasp command as a "
                       "JSON line on stdout, read the robot's reply from stdin, and end with "
                       "a decision line (docs/objects.md, \"A live robot\")")
    group.add_argument("--log", type=Path, default=None, metavar="FILE",
                       help="with --live: append every command and reply to this JSON-lines "
                       "file as it happens")
    group.add_argument("--resume", action="store_true",
                       help="with --live: play the --log file back first and go on from its "
                       "last grasp (same training, settings and seed)")
    group.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                       help=f"with --live: seconds to wait for a reply (default {DEFAULT_TIMEOUT:g})")


def check_live_flags(args: argparse.Namespace) -> None:
    if not args.live:
        for flag, value in (("--log", args.log), ("--resume", args.resume)):
            if value:
                raise UsageError(f"{flag} needs --live")
        return
    for flag, value in (("--physics", args.physics), ("--contacts", args.contacts),
                        ("--replay", args.replay), ("--json", args.json)):
        if value:
            raise UsageError(f"--live and {flag} exclude each other")
    if args.resume and args.log is None:
        raise UsageError("--resume needs --log FILE (the session to go on with)")
    if not args.timeout > 0:
        raise UsageError(f"--timeout must be > 0 s, got {args.timeout:g}")


def read_log(path: Path) -> list[dict[str, Any]]:
    """The entries of a session log (one JSON object per line)."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UsageError(f"--log {path}: no such file to resume") from None
    entries = []
    lines = text.splitlines()
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            entries.append(json.loads(line))
        except json.JSONDecodeError as err:
            if n == len(lines) and not text.endswith("\n"):
                break  # a last line cut short by a crash: that grasp is made again
            raise UsageError(f"--log {path}, line {n}: not JSON ({err.msg})") from None
    return entries


def _append(path: Path | None, entry: dict[str, Any]) -> None:
    """One line added to the log, flushed to disk (a crash loses at most this grasp)."""
    if path is None:
        return
    import os

    with open(path, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(entry) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def _read_reply(timeout: float, grasp: int) -> str:
    ready, _, _ = select.select([sys.stdin], [], [], timeout)
    if not ready:
        raise RobotSilentError(f"no reply to grasp {grasp} within {timeout:g} s")
    line = sys.stdin.readline()
    if not line:
        raise RobotSilentError(f"the robot closed its side before answering grasp {grasp}")
    return line


def run_identify_live(args: argparse.Namespace, scenario: Any) -> int:
    from haptic_drake.data import load
    from haptic_drake.data.defaults import train_paths_for
    from haptic_drake.data.rows import action_names
    from haptic_drake.diagrams.live import LiveSession, ReplyError, parse_reply
    from haptic_drake.diagrams.training import train_recognition

    check_live_flags(args)
    log = read_log(args.log) if args.resume else []
    if args.log is not None and not args.resume and args.log.exists():
        raise UsageError(f"--log {args.log} exists: pass --resume to go on with it, or "
                         "name another file")
    train_paths = [Path(p) for p in (args.train or train_paths_for([args.object] if args.object else None))]
    train = [load(p, check=False) for p in train_paths]
    recognizer, predictions, yaws = train_recognition(train, scenario.recognition,
                                                      scenario.exploration)
    session = LiveSession(recognizer, scenario.exploration, predictions,
                          scenario.recognition.threshold, yaws, scenario.seed,
                          scenario.budget or LIVE_BUDGET, tuple(action_names(train[0])))
    note = stderr_line("note")
    if log:
        session.resume(log)
        note(f"resumed {len(log)} grasps from {args.log}")
    while not session.done:
        command = session.next_command()
        print(json.dumps(command), flush=True)
        try:
            line = _read_reply(args.timeout, command["grasp"])
            try:
                record = json.loads(line)
            except json.JSONDecodeError as err:
                raise ReplyError(f"reply to grasp {command['grasp']}: not JSON ({err.msg})") from None
            session.observe(parse_reply(record, f"reply to grasp {command['grasp']}"))
        except (ReplyError, RobotSilentError) as err:
            kept = (f"the {session.grasps} grasps so far are in {args.log} (go on with --resume)"
                    if args.log is not None else "pass --log FILE to keep a session")
            raise type(err)(f"{err}; {kept}") from None
        _append(args.log, session.log[-1])
    print(json.dumps(session.decision_record()), flush=True)
    if session.decision == "unknown":
        return 3
    return 0 if session.decision is not None else 1
