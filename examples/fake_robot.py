"""A robot for `haptic-drake identify --live`, backed by a recorded grasp database: it
reads each grasp command (a JSON line) on stdin and answers, on stdout, the recorded
grasp of the object nearest the commanded yaw with the commanded action, as the replay
answers it; at the decision line it prints that line on stderr and stops. Connect it to
the session with a pipe each way:

    mkfifo /tmp/replies
    haptic-drake identify --live --seed 1 < /tmp/replies | python examples/fake_robot.py --object mug > /tmp/replies

With `--noise-mm` the robot's contacts get Gaussian noise (seeded by `--seed`), as a real
hand's would; without it the session reaches the replay's decision grasp for grasp.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from haptic_drake.contact_types import FingerContacts
from haptic_drake.data import load
from haptic_drake.data.defaults import PAPER5_RING, default_path
from haptic_drake.data.replay import recorded_row
from haptic_drake.data.rows import reading_of_row
from haptic_drake.diagrams.live import GraspReply, reply_record
from haptic_drake.errors import UsageError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--object", required=True, help="the object in the hand (YCB id or alias)")
    parser.add_argument("--db", type=Path, default=None,
                        help="the grasp database to answer from (default: the committed ring)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the contact noise")
    parser.add_argument("--noise-mm", type=float, default=0.0,
                        help="Gaussian noise on each contact position (mm; default 0)")
    args = parser.parse_args(argv)
    if not args.noise_mm >= 0:
        raise UsageError(f"--noise-mm must be >= 0, got {args.noise_mm}")
    db = load(args.db or default_path(PAPER5_RING), check=False)
    rng = np.random.default_rng(args.seed)
    for line in sys.stdin:
        message = json.loads(line)
        if message.get("command") != "grasp":  # the decision line: the session is over
            print(line.strip(), file=sys.stderr)
            break
        row = recorded_row(db, args.object, float(message["yaw_deg"]), int(message["action_index"]))
        position = db.position[row] + rng.normal(0.0, args.noise_mm * 1e-3, (3, 3))
        contacts = FingerContacts(position, db.normal[row].copy(), db.force[row].copy(),
                                  db.valid[row].copy())
        print(json.dumps(reply_record(GraspReply(contacts, reading_of_row(db, row)))), flush=True)
    return 0


if __name__ == "__main__":  # bad input: one line and exit 2, as the haptic-drake CLI
    from haptic_drake.reporting import run_main

    raise SystemExit(run_main(main))
