"""Grasp one object at a few hand yaws around it and print what each finger feels.

The example builds the grasp diagram once (plant + hand driver + cycle sequencer +
contact extractor) and runs one full grasp cycle per yaw from the same initial state.

    python examples/grasp_ring.py --object mug --yaws 0,90,180,270
    python examples/grasp_ring.py --object baseball --meshcat      # watch it live (*)
    python examples/grasp_ring.py --graphviz diagram.dot           # dump the diagram

(*) Meshcat needs network permission: not under DRAKE_ALLOW_NETWORK=package_map (the
tests' setting); use DRAKE_ALLOW_NETWORK=package_map:meshcat, or leave it unset.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from haptic_drake.contact_types import FINGER_NAMES, GraspPose
from haptic_drake.data.database import check_output_file
from haptic_drake.errors import UsageError
from haptic_drake.fileio import atomic_write_text
from haptic_drake.sim.grasp import GraspRunner, validate_yaw


def parse_yaws(text: str) -> list[float]:
    """``--yaws`` as degrees, each in [0, 360): refused in one line before any grasp."""
    try:
        return [validate_yaw(float(y)) for y in text.split(",")]
    except ValueError as e:  # not a number, or out of range
        raise UsageError(f"--yaws {text!r}: {e}; give comma-separated hand yaws in "
                         "degrees, e.g. 0,90,180,270") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--object", default="mug", help="YCB id or alias (default: mug)")
    parser.add_argument("--yaws", default="0,90,180,270", help="hand yaws in degrees")
    parser.add_argument("--meshcat", action="store_true", help="show the grasps in Meshcat")
    parser.add_argument("--graphviz", type=Path, default=None, help="write the diagram as Graphviz")
    args = parser.parse_args(argv)
    yaws = parse_yaws(args.yaws)
    if args.graphviz is not None:
        check_output_file(args.graphviz)  # a folder, or a missing one: before the build

    meshcat = None
    if args.meshcat:
        from haptic_drake.sim.meshcat import start_meshcat  # refused in one line if forbidden

        meshcat = start_meshcat()
    runner = GraspRunner(args.object, meshcat=meshcat)
    if args.graphviz is not None:
        atomic_write_text(args.graphviz, runner.parts.diagram.GetGraphvizString())
    print(f"{runner.object_id}: distances between contacts (mm) and normal angles (deg)")
    for yaw in yaws:
        outcome = runner.run(GraspPose(yaw_deg=yaw))
        c = outcome.contacts
        if not c.valid.all():
            print(f"  yaw {yaw:6.1f}: {outcome.status} ({outcome.reason})")
            continue
        pairs = [(0, 1), (0, 2), (1, 2)]
        dist = [1000 * np.linalg.norm(c.position[j] - c.position[i]) for i, j in pairs]
        angle = [np.degrees(np.arccos(np.clip(c.normal[i] @ c.normal[j], -1, 1))) for i, j in pairs]
        names = [f"{FINGER_NAMES[i]}-{FINGER_NAMES[j]}" for i, j in pairs]
        print(f"  yaw {yaw:6.1f}: " + "  ".join(
            f"{n} {d:6.1f} mm {a:6.1f} deg" for n, d, a in zip(names, dist, angle)))
    return 0


if __name__ == "__main__":  # bad input: one line and exit 2, as the haptic-drake CLI
    from haptic_drake.reporting import run_main

    raise SystemExit(run_main(main))
