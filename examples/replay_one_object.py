"""The replay diagram on one object, as the paper's protocol: the grasps are not retaken
but read from a recorded database (RecordedGraspSource in place of the plant), the same
PPFClassifier and ExplorationController decide, and one trial per seed runs until a
belief passes the threshold.

    python examples/replay_one_object.py --object mug --trials 20
    python examples/replay_one_object.py --object baseball --method P --exploration active \\
        --test data/grasps_heldout100.npz
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from haptic_drake.data import load
from haptic_drake.data.defaults import PAPER5_RING as RING, default_path
from haptic_drake.diagrams import load_recognition_config, make_replay
from haptic_drake.errors import UsageError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--object", default="mug", help="YCB id or alias (default: mug)")
    parser.add_argument("--method", default="PN", help="PN, P or triangle (default PN)")
    parser.add_argument("--exploration", default="passive", help="passive, active, infogain")
    parser.add_argument("--threshold", type=float, default=0.99)
    parser.add_argument("--trials", type=int, default=10, help="one per seed 0..N-1")
    parser.add_argument("--budget", type=int, default=100)
    parser.add_argument("--train", type=Path, default=default_path(RING))
    parser.add_argument("--test", type=Path, default=None,
                        help="the grasps to replay (default: the training database)")
    args = parser.parse_args(argv)
    if args.trials < 1:  # the library checks the rest (budget, threshold, names, files)
        raise UsageError(f"--trials must be >= 1, got {args.trials}")

    train = load(args.train, check=False)
    test = load(args.test, check=False) if args.test is not None else train
    config = load_recognition_config(method=args.method)
    setup = make_replay([train], test, config, args.exploration, args.threshold)
    results = [setup.runner.run(args.object, seed=s, budget=args.budget) for s in range(args.trials)]
    print(f"{results[0].object}: {args.method}/{args.exploration}, threshold {args.threshold}, "
          f"replaying {(args.test or args.train).name}")
    for seed, r in enumerate(results):
        print(f"  seed {seed:3d}: {r.decided_object or 'no decision'} after {r.grasps} grasps"
              + ("" if r.correct else "  <- wrong" if r.decided else ""))
    correct = sum(r.correct for r in results)
    print(f"correct {correct}/{len(results)}; grasps to decision: mean "
          f"{statistics.mean(r.grasps for r in results):.1f}, median "
          f"{statistics.median(r.grasps for r in results):.0f}")
    return 0


if __name__ == "__main__":  # bad input: one line and exit 2, as the haptic-drake CLI
    from haptic_drake.reporting import run_main

    raise SystemExit(run_main(main))
