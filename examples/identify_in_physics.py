"""Identify one object by touch in the closed loop in full physics, printing the belief
after every grasp.

One Drake diagram holds everything: the plant (Barrett hand on its wrist, the table, the
object), the hand driver, the grasp cycler, the contact extractor, the PPF classifier and
the exploration controller. The Simulator runs it until a belief passes the threshold or
the budget is spent; the next yaw is chosen by the controller inside the diagram.

    python examples/identify_in_physics.py --object mug --threshold 0.95 --seed 3
    python examples/identify_in_physics.py --object foam_brick --between shuffle --exploration active
    python examples/identify_in_physics.py --graphviz loop.dot --budget 1   # the diagram

(--meshcat needs DRAKE_ALLOW_NETWORK to allow meshcat, as for `haptic-drake grasp`.)
"""

from __future__ import annotations

import argparse
from pathlib import Path

from haptic_drake.catalog import column_names
from haptic_drake.data import load
from haptic_drake.data.database import check_output_file
from haptic_drake.data.defaults import PAPER5_RING as RING, default_path
from haptic_drake.diagrams import load_recognition_config, make_physics_loop
from haptic_drake.fileio import atomic_write_text
from haptic_drake.sim.placement import BETWEEN


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--object", default="mug", help="YCB id or alias (default: mug)")
    parser.add_argument("--method", default="PN", help="PN, P or triangle (default PN)")
    parser.add_argument("--exploration", default="passive", help="passive, active, infogain")
    parser.add_argument("--threshold", type=float, default=0.95)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=int, default=20)
    parser.add_argument("--between", default="keep", choices=BETWEEN)
    parser.add_argument("--train", type=Path, action="append",
                        help="training database (default: the committed ring)")
    parser.add_argument("--graphviz", type=Path, help="write the diagram as Graphviz")
    parser.add_argument("--meshcat", action="store_true", help="watch it in Meshcat")
    args = parser.parse_args(argv)
    if args.graphviz is not None:
        check_output_file(args.graphviz)  # a folder, or a missing one: before the build

    meshcat = None
    if args.meshcat:
        from haptic_drake.sim.meshcat import start_meshcat  # refused in one line if forbidden

        meshcat = start_meshcat()
    config = load_recognition_config(method=args.method)
    train = [load(p, check=False) for p in (args.train or [default_path(RING)])]
    # The loop derives what --between needs, as identify --physics (keep: put down at
    # home, followed, on the object's own geometry).
    setup = make_physics_loop(train, args.object, config, args.exploration, args.threshold,
                              meshcat=meshcat, between=args.between)
    runner = setup.runner
    if args.graphviz is not None:
        atomic_write_text(args.graphviz, runner.parts.diagram.GetGraphvizString(max_depth=2))
    objects = column_names(runner.parts.classifier.objects)
    widths = [max(10, len(o)) for o in objects]
    print(f"{runner.object_id} in physics, {args.method}/{args.exploration}, between grasps: "
          f"{args.between}")
    print("grasp  rel. yaw  object x, y mm  " + " ".join(f"{o:>{w}}" for o, w in zip(objects, widths)))

    def progress(grasp: int, partial) -> None:
        x, y = (1000 * v for v in partial.object_poses[-1][:2])
        print(f"{grasp:5d}  {partial.poses_deg[-1]:8.1f}  {x:6.2f} {y:6.2f}   "
              + " ".join(f"{b:{w}.4f}" for b, w in zip(partial.beliefs[-1], widths)), flush=True)

    result = runner.run(seed=args.seed, budget=args.budget,
                        progress=progress)
    if result.decided:
        verdict = "correct" if result.correct else f"wrong, it was {result.object}"
        print(f"decision: {result.decided_object} after {result.grasps} grasps ({verdict})")
    else:
        print(f"no decision in {result.grasps} grasps")
    return 0 if result.decided else 1


if __name__ == "__main__":  # bad input: one line and exit 2, as the haptic-drake CLI
    from haptic_drake.reporting import run_main

    raise SystemExit(run_main(main))
