"""The ``reproduce`` verb: the paper's protocol (Tables I-III, figures) and its sweeps.

Exit codes: 0 done; 1 the results could not be written (a full disk: one line, reported
by ``haptic_drake.cli.main``; --out is left as it was); 2 bad input (reported by
``haptic_drake.cli.main``, nothing run or written); 130 interrupted (--out left as it was).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from haptic_drake.exploration.strategies import STRATEGIES
from haptic_drake.recognition.config import HAND_FAMILIES, LIKELIHOODS, METHODS

_EPILOG = """\
examples:
  haptic-drake reproduce --workers 2 --out results/ring        # the full protocol, 18 cells
  haptic-drake reproduce --paper-noise --workers 2 --out results/paper_noise
  haptic-drake reproduce --test heldout --workers 2 --out results/heldout
  haptic-drake reproduce --methods PN P --explorations passive --trials 20
  haptic-drake reproduce --methods PN,PN+height,PN+height+joints --test heldout
  haptic-drake reproduce --sweep noise --explorations passive --out results/noise
  haptic-drake reproduce --sweep match --out results/match     # find the paper-matched noise
  haptic-drake reproduce --open-set --objects ycb20 --test heldout --workers 2 --out results/open_set

Writes into --out: summary.json (every figure, configs, seeds, database SHA-256s,
versions; the same command gives the same file), the paper's tables as CSV
(table1_passive.csv, table2_active.csv, table_infogain.csv, table3_methods.csv,
errors.csv, grasps_per_threshold.csv), four PNG figures, and run.json (wall time,
machine). A sweep writes sweep_<kind>.csv/.json/.png. Prints Table III beside the paper's.
--open-set runs the leave-one-out protocol of the reject option instead (each object
left out of training and presented; the closed set with the reject option on and off;
the ROC over its margin) and writes open_set.json, open_set_left_out.csv,
open_set_closed.csv, open_set_roc.csv and open_set_roc.png (defaults there: PN, passive,
both likelihoods, 25 trials, budget 60; docs/recognition.md, "Open set").
--out is replaced whole at the end: the run is written into .OUT.partial-PID beside it
and swapped in, so an interrupted, killed or full-disk run leaves --out as it was (an
earlier run, or nothing); a killed run leaves its .OUT.partial-PID folder, to delete.
An existing --out may hold only an earlier run's files.

Paper: Alves, Bernardino, Moreno, "Pose-free object classification from surface contact
features in sequences of robotic grasps". See docs/evaluation.md.

exit status: 0 done; 1 the results could not be written (disk full; --out as it was);
2 bad input (nothing is run or written); 130 interrupted (--out as it was).
"""


def _hand_noise_scale(args: argparse.Namespace) -> float | None:
    """``--hand-noise-scale``, checked: a finite number >= 0 (None: not given)."""
    import math

    from haptic_drake.errors import UsageError

    value = getattr(args, "hand_noise_scale", None)
    if value is not None and not (math.isfinite(value) and value >= 0):
        raise UsageError(f"--hand-noise-scale must be a finite number >= 0, got {value:g}")
    return value


def _names(values: list[str] | None) -> tuple[str, ...] | None:
    """``--methods PN P`` and ``--methods PN,P`` alike."""
    if values is None:
        return None
    return tuple(n for v in values for n in v.split(",") if n)


def add_reproduce_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``reproduce``."""
    from haptic_drake.evaluation.protocol import (
        DEFAULT_BUDGET,
        DEFAULT_TRIALS,
        MAX_BUDGET,
        MAX_RUN_TRIALS,
    )
    from haptic_drake.evaluation.sweeps import SWEEPS

    p = subparsers.add_parser(
        "reproduce", help="run the paper's evaluation protocol (Tables I-III, figures) or a sweep",
        description="The paper's section V on recorded grasps: every method x exploration x "
        "likelihood, 100 seeded trials per object, first crossing of every threshold; "
        "tables and figures beside the paper's own numbers.",
        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from haptic_drake.cli.catalog_option import add_catalog_option
    add_catalog_option(p)
    p.add_argument("--trials", type=int, default=None,
                   help=f"trials per object and cell (default {DEFAULT_TRIALS}, 25 with "
                   "--open-set; a run takes at "
                   f"most {MAX_RUN_TRIALS:,} trials, cells x objects x trials)")
    p.add_argument("--out", type=Path, default=None,
                   help="folder to write into (default results/reproduce, or "
                   "results/sweep_KIND with --sweep)")
    p.add_argument("--test", default="ring",
                   help="grasps to recognise: ring (the training ring, as the paper), heldout "
                   "(off-grid yaws, object moved) or a database PATH (default ring)")
    p.add_argument("--train", action="append", metavar="DB",
                   help="training database (repeatable; default: the committed ring of the "
                   "objects' setting, see --paper-setting)")
    p.add_argument("--noise-mm", type=float, help="position noise per axis, mm")
    p.add_argument("--noise-deg", type=float, help="normal tilt noise per axis, degrees")
    p.add_argument("--hand-noise-scale", type=float, metavar="X",
                   help="multiply every hand family's noise (height, joints, palm, weight, "
                   "com, stiffness) by X (default: the --noise-mm level over the default "
                   "2 mm, else 1; recorded in summary.json's hand_noise)")
    p.add_argument("--paper-noise", action="store_true",
                   help="the paper-matched noise (docs/evaluation.md); not with --noise-*")
    p.add_argument("--paper-setting", action="store_true",
                   help="the databases committed before the approach policy, each object "
                   "grasped by its own tuned approach (paper5: ring + jittered ring, "
                   "held-out 100; ycb20: ring 360, held-out 30): the paper's setting and "
                   "the results committed with it (default: the policy databases, one "
                   "approach for every object, three actions)")
    p.add_argument("--methods", nargs="+", metavar="M",
                   help=f"key methods (default all: {', '.join(METHODS)}); also the "
                   f"hand-state families {', '.join(HAND_FAMILIES)} and '+' combinations "
                   "such as PN+height (their databases must record them)")
    p.add_argument("--explorations", nargs="+", metavar="E",
                   help=f"strategies (default all: {', '.join(STRATEGIES)})")
    p.add_argument("--likelihoods", nargs="+", metavar="L",
                   help=f"P(Z|o) (default all: {', '.join(LIKELIHOODS)})")
    p.add_argument("--objects", nargs="+", metavar="O",
                   help="objects to test: names or sets (paper5, ycb20), space- or comma-separated "
                   "(default: every object of the test database)")
    p.add_argument("--budget", type=int, default=None,
                   help=f"grasps before a trial is a budget-out (default {DEFAULT_BUDGET}, at "
                   f"most {MAX_BUDGET:,})")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of each object's first trial; trial k uses seed + k (default 0)")
    p.add_argument("--config", type=Path, metavar="YAML",
                   help="RecognitionConfig YAML (steps, likelihood options, noise)")
    p.add_argument("--sweep", choices=SWEEPS,
                   help="instead of the protocol: noise levels, parameters (steps, likelihood "
                   "options) or the paper-matched noise search")
    p.add_argument("--workers", type=int, default=1,
                   help="local worker processes (default 1, in-process)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask cluster at ADDRESS (e.g. tcp://host:8786); needs "
                   "dask.distributed and the same haptic-drake and data on every worker")
    p.add_argument("--open-set", action="store_true",
                   help="the leave-one-out protocol of the reject option (\"unknown\"): "
                   "train without each object, present it; reject rates, the closed set "
                   "with the option on and off, the ROC over its margin")
    p.add_argument("--no-figures", action="store_true",
                   help="write summary.json and the CSV tables only (a sweep always draws "
                   "its figure)")
    p.add_argument("--scenario", type=Path, metavar="YAML",
                   help="a scenario file (haptic_drake/scenario.py): its recognition, seed, "
                   "budget and training databases; the flags given override them")
    p.add_argument("--baseline", type=Path, metavar="SUMMARY",
                   help="an earlier run's summary.json: also write baseline_comparison.csv, "
                   "each cell and object beside the earlier numbers (a hand-state method "
                   "beside its contact families' cell)")
    p.add_argument("--dump", action="store_true",
                   help="print the effective scenario as YAML and stop")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--truth", action="append", metavar="TESTED=KNOWN", default=None,
                   help="count a decision naming the trained object KNOWN as correct for the "
                   "tested object TESTED (repeatable), which the training then need not "
                   "know: a scan of the sugar box replayed against the procedural ycb20, "
                   "--truth my_sugar_scan=004_sugar_box")
    p.add_argument("--pose-source", choices=("touch", "sensor"), default=None,
                   help="run the pose belief beside the classifier and report its yaw error; "
                   "active and infogain take the object's yaw from it (touch) or from the "
                   "recording, as a pose sensor (sensor). Not given: no pose belief, the "
                   "recorded yaw (the committed runs)")
    p.set_defaults(func=run_reproduce)
    return p


def options(args: argparse.Namespace) -> Any:
    """The parsed flags as :class:`haptic_drake.evaluation.run.Options` (checked)."""
    from haptic_drake.errors import UsageError
    from haptic_drake.evaluation.protocol import DEFAULT_BUDGET
    from haptic_drake.evaluation.run import Options
    from haptic_drake.evaluation.sweeps import PAPER_MATCHED_NOISE

    noise_mm, noise_deg = args.noise_mm, args.noise_deg
    if args.paper_noise:
        if noise_mm is not None or noise_deg is not None:
            raise UsageError("--paper-noise sets the noise: drop --noise-mm/--noise-deg")
        noise_mm, noise_deg = PAPER_MATCHED_NOISE.position_mm, PAPER_MATCHED_NOISE.normal_deg
    defaults = Options()
    scenario = _scenario(args)
    base = scenario.recognition if args.scenario is not None and args.config is None else None
    trials = args.trials
    if getattr(args, "open_set", False):
        from haptic_drake.evaluation.open_set import OPEN_SET_BUDGET, OPEN_SET_TRIALS

        if args.sweep:
            raise UsageError("--open-set and --sweep exclude each other")
        if args.no_figures:
            raise UsageError("--no-figures does not apply with --open-set (its one figure, "
                             "open_set_roc.png, is always drawn)")
        defaults = Options(methods=("PN",), explorations=("passive",))
        trials = OPEN_SET_TRIALS if trials is None else trials
        if args.budget is None and not scenario.budget:
            args.budget = OPEN_SET_BUDGET
    from haptic_drake.evaluation.protocol import DEFAULT_TRIALS

    return Options(
        trials=DEFAULT_TRIALS if trials is None else trials, test=args.test,
        train=tuple(args.train or scenario.train),
        methods=_names(args.methods) or defaults.methods,
        explorations=_names(args.explorations) or defaults.explorations,
        likelihoods=_names(args.likelihoods) or defaults.likelihoods,
        objects=_names(args.objects) or (), noise_mm=noise_mm, noise_deg=noise_deg,
        hand_noise_scale=_hand_noise_scale(args),
        setting="paper" if getattr(args, "paper_setting", False) else "policy",
        config_path=str(args.config) if args.config else None,
        budget=args.budget if args.budget is not None else scenario.budget or DEFAULT_BUDGET,
        first_seed=args.seed if args.seed is not None else scenario.seed, base_config=base,
        scenario_path=str(args.scenario) if args.scenario is not None else None,
        baseline=str(args.baseline) if getattr(args, "baseline", None) else None,
        note=lambda message: print(f"haptic-drake: note: {message}", file=sys.stderr, flush=True),
        pose_source=args.pose_source, truth=_truth_pairs(getattr(args, "truth", None)),
    )


def _truth_pairs(values: list[str] | None) -> tuple[tuple[str, str], ...]:
    """``--truth TESTED=KNOWN`` as pairs (the names are resolved with the databases)."""
    from haptic_drake.errors import UsageError

    pairs = []
    for v in values or ():
        tested, sep, known = v.partition("=")
        if not sep or not tested.strip() or not known.strip():
            raise UsageError(f"--truth takes TESTED=KNOWN (e.g. my_sugar_scan=004_sugar_box), "
                             f"got {v!r}")
        pairs.append((tested.strip(), known.strip()))
    return tuple(pairs)


def _scenario(args: argparse.Namespace) -> Any:
    from haptic_drake.cli.catalog_option import load_scenario_option

    return load_scenario_option(args)


def effective_scenario(args: argparse.Namespace, opts: Any) -> Any:
    """The scenario this run is: the file (or the defaults) with the flags given."""
    from dataclasses import replace

    from haptic_drake.evaluation.run import resolve_config

    return replace(_scenario(args), recognition=resolve_config(opts), seed=opts.first_seed,
                   budget=opts.budget, train=list(opts.train))


def run_reproduce(args: argparse.Namespace) -> int:
    from haptic_drake.cli.collect import _dask_executor
    from haptic_drake.fileio import InterruptedAfterWrite

    opts = options(args)
    if args.dump:
        from haptic_drake.scenario import dump_scenario

        print(dump_scenario(effective_scenario(args, opts)), end="")
        return 0
    out = args.out or Path("results") / (f"sweep_{args.sweep}" if args.sweep else
                                         "open_set" if args.open_set else "reproduce")
    client = executor = None
    try:
        if args.scheduler:
            client, executor = _dask_executor(args.scheduler)
        if args.open_set:
            from haptic_drake.evaluation.open_set import format_open_set, reproduce_open_set

            doc, wall = reproduce_open_set(opts, out, executor, args.workers,
                                           not args.no_progress)
            text = format_open_set(doc)
        elif args.sweep:
            from haptic_drake.evaluation.sweep_report import run_sweep

            text, wall = run_sweep(args.sweep, opts, out, executor, args.workers,
                                   not args.no_progress)
        else:
            from haptic_drake.evaluation.report import format_table3
            from haptic_drake.evaluation.run import reproduce

            summary, wall = reproduce(opts, out, executor, args.workers, not args.no_progress,
                                      figures=not args.no_figures)
            text = format_table3(summary)
    except InterruptedAfterWrite:
        print(f"haptic-drake: interrupted; {out} was already written whole", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print(f"haptic-drake: interrupted; nothing was written ({out} is as it was)",
              file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    print(text)
    print(f"wrote {out} ({wall:.1f} s)")
    return 0
