"""The ``identify`` verb: recognise one object from a grasp sequence: replayed from
recorded grasps, or (``--physics``) grasped live in the closed loop in physics; both run
the same Drake systems."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from haptic_drake.errors import UsageError
from haptic_drake.reporting import stderr_line
from haptic_drake.exploration.strategies import STRATEGIES
from haptic_drake.scenario import (
    DEFAULT_EXPLORATION, DEFAULT_LIKELIHOOD, DEFAULT_METHOD, DEFAULT_POSE_SOURCE, PAPER_EXPLORATION,
    PAPER_LIKELIHOOD, PAPER_METHOD,
)
from haptic_drake.recognition.config import FAMILIES, LIKELIHOODS
from haptic_drake.sim.placement import BETWEEN

REPLAY_BUDGET, PHYSICS_BUDGET = 500, 30
EXIT_UNKNOWN = 3
"""Exit status of a run that decided "unknown" (the reject option, ``--reject``)."""

_EPILOG = """\
examples:
  haptic-drake identify --object mug                       # PN+height+joints+weight, infogain, naive Bayes
  haptic-drake identify --object mug --paper               # the paper's: PN, passive, votes
  haptic-drake identify --object mug --method P --exploration active --seed 3
  haptic-drake identify --object baseball --replay data/grasps_heldout100.npz --json
  haptic-drake identify --physics --object mug --exploration active --threshold 0.95 --seed 3 --between shuffle
  haptic-drake identify --object mug --leave-out mug --reject   # an object never trained on
  haptic-drake identify --live --log session.jsonl          # a robot in the loop, JSON lines

Training defaults to the committed ring of the approach policy (data/PAPER5_RING;
data/YCB20_RING for an object beyond paper5); --replay (the grasps to
recognise) defaults to the first training database that holds the object. --truth ID
scores a run of an object the training knows by another id (a scan of the sugar box
against the procedural one: --truth 004_sugar_box). --physics grasps the object live
instead (2.765625 s of simulated time per grasp with keep, 2.390625 s with reset or shuffle,
and 1-3 s of wall time; progress on
stderr, one line per grasp, except when --json goes to a pipe). --reject adds the
hypothesis "unknown" (none of the known objects; docs/recognition.md, "Open set"); an
object absent from the training databases (or left out with --leave-out) is presented as
an unknown object. Exit status: 0 decided an object, 1 the budget ran out before any
belief passed the threshold (or the --render picture could not be written), 2 bad input,
3 decided "unknown" (--reject), 130 interrupted.
"""


def add_identify_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``identify``."""
    p = subparsers.add_parser(
        "identify", help="recognise one object from a sequence of recorded grasps",
        description="Grasp one object again and again (replayed from a grasp database) "
        "until the belief over the known objects passes the threshold; print the belief "
        "after each grasp and the decision.",
        epilog=_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from haptic_drake.cli.catalog_option import add_catalog_option
    add_catalog_option(p)
    p.add_argument("--contacts", metavar="FILE", default=None,
                   help="identify measured contacts from a real hand instead: a CSV in the "
                   "`db export` layout, or JSON grasp records such as `grasp --json-lines` "
                   "prints ('-': standard input), each grasp with its action (a CSV column "
                   "or JSON field `action`, name or index; without it action 0, with a "
                   "warning); --object is then optional (the object you expect). "
                   "docs/objects.md")
    p.add_argument("--object", required=False, help="the object in the hand (YCB id or alias)")
    p.add_argument("--truth", metavar="ID", default=None,
                   help="the object a decision counts as correct for (default --object; with "
                   "--contacts the object expected): a known object the one in the hand is "
                   "a counterpart of, e.g. 004_sugar_box for a scan of the sugar box")
    p.add_argument("--method", default=None,
                   help=f"features: {', '.join(FAMILIES)} or a '+' combination such as "
                   "PN+height (hand-state families need databases that record them; "
                   f"default {DEFAULT_METHOD}, the best measured, less the families the "
                   "training databases (or --contacts' records) do not hold)")
    p.add_argument("--exploration", default=None,
                   help=f"next-grasp strategy: {', '.join(STRATEGIES)} (default "
                   f"{DEFAULT_EXPLORATION}; --contacts: passive, the file's order)")
    p.add_argument("--likelihood", default=None,
                   help=f"P(Z|o): {', '.join(LIKELIHOODS)} (default {DEFAULT_LIKELIHOOD}; "
                   "votes is the paper's)")
    p.add_argument("--paper", action="store_true",
                   help=f"the paper's setting: {PAPER_METHOD}, {PAPER_EXPLORATION}, "
                   f"{PAPER_LIKELIHOOD}, trained on the paper's databases (each object "
                   "grasped by its own approach); the flags given still win")
    p.add_argument("--threshold", type=float, default=None,
                   help="decide once a belief passes this, in (0, 1) (default 0.99)")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of exploration and noise (default 0)")
    p.add_argument("--budget", type=int, default=None,
                   help=f"most grasps to take (default {REPLAY_BUDGET}, with --physics "
                   f"{PHYSICS_BUDGET})")
    p.add_argument("--train", type=Path, action="append", metavar="DB",
                   help=f"training grasp database (repeatable; default: {_default_train()})")
    p.add_argument("--replay", type=Path, metavar="DB",
                   help="grasps to recognise (default: the first training database that "
                   "holds the object)")
    p.add_argument("--config", type=Path, metavar="YAML",
                   help="RecognitionConfig YAML (noise, steps, likelihood options); the "
                   "flags above override it")
    p.add_argument("--reject", action="store_true",
                   help="the reject option: decide \"unknown\" when the grasps fit none of "
                   "the known objects (exit status 3; off by default, docs/recognition.md)")
    p.add_argument("--leave-out", action="append", metavar="OBJECT", default=None,
                   help="train without this object (repeatable): presented, it is an "
                   "unknown object; the replayed grasps still come from the databases "
                   "that hold it")
    p.add_argument("--pose-source", choices=("touch", "sensor"), default=None,
                   help="where active and infogain take the object's yaw from: the pose "
                   "belief from touch (with --physics: no pose sensor in the loop), or a "
                   f"pose sensor (default {DEFAULT_POSE_SOURCE}); the yaw estimate is "
                   "printed either way")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--scenario", type=Path, metavar="YAML",
                   help="a whole run in one file (object, grasp physics and cycle, loop "
                   "timing, recognition, exploration, between, seed, budget, databases: "
                   "haptic_drake/scenario.py); the flags given override its fields")
    p.add_argument("--dump", action="store_true",
                   help="print the effective scenario (the file, the defaults and the flags "
                   "given) as YAML and stop")
    live = p.add_argument_group("live grasps in physics")
    live.add_argument("--physics", action="store_true",
                      help="grasp in the closed loop in physics (plant, contact extractor, "
                      "classifier, controller in one Drake diagram) instead of replaying")
    live.add_argument("--between", default=None, choices=BETWEEN,
                      help="the object between grasps: keep (stays where the last grasp "
                      "left it; default: the hand puts it down and follows it, as an arm "
                      "does, unless the scenario's loop sets place/follow, and the object "
                      "rests on its own geometry, without scene.table.object_feet), reset "
                      "(back to its nominal pose), shuffle (seeded random offset within 5 mm "
                      "and random yaw)")
    live.add_argument("--meshcat", action="store_true",
                      help="watch it live in Meshcat, at real time (needs DRAKE_ALLOW_NETWORK "
                      "to allow meshcat)")
    live.add_argument("--render", type=Path, default=None, metavar="FILE.png",
                      help="write a picture of the hand and object at the last read, with "
                      "the contacts and normals drawn (its folder is checked before the "
                      "physics; should the write fail anyway, the result is printed, then "
                      "one error line, exit 1)")
    live.add_argument("--allow-model-mismatch", action="store_true",
                      help="run even if the installed model files differ from those the "
                      "training databases were made with (a warning, and a note in --json)")
    from haptic_drake.cli.live import add_live_options

    add_live_options(p.add_argument_group("a live robot"))
    p.set_defaults(func=run_identify)
    return p


def _check_physics_flags(args: argparse.Namespace) -> None:
    if args.physics:
        if args.replay is not None:
            raise UsageError("--replay and --physics exclude each other (physics grasps live)")
        if args.render is not None:
            from haptic_drake.cli.grasp import check_render_path

            check_render_path(args.render)
        return
    for flag, value in (("--between", args.between), ("--meshcat", args.meshcat),
                        ("--render", args.render)):
        if value:
            raise UsageError(f"{flag} needs --physics")


def effective_scenario(args: argparse.Namespace) -> Any:
    """The run ``identify`` makes: ``--scenario`` (or the defaults), each flag given
    overriding its field (``--config`` the whole recognition section); written back into
    ``args`` for the rest of the verb. Without ``--scenario`` the flags mean exactly what
    they meant before there were scenarios."""
    from dataclasses import replace

    from haptic_drake.recognition.config import load_recognition_config
    from haptic_drake.cli.catalog_option import load_scenario_option
    from haptic_drake.seeds import validate_seed

    if args.seed is not None:
        validate_seed(args.seed, "--seed")
    scenario = load_scenario_option(args)
    given = args.scenario is not None
    # The defaults: the scenario's (the best measured run), the paper's with --paper,
    # passive for --contacts (the file's grasps, in its order).
    paper = getattr(args, "paper", False)
    # (a scenario that names no method has the default one: fitted as the flags' default)
    args.defaulted_method = (args.method is None and args.config is None
                             and scenario.recognition.features.method == DEFAULT_METHOD)
    contacts = getattr(args, "contacts", None) is not None or (
        args.object is None and scenario.object is None and not getattr(args, "live", False))
    if args.exploration is None and (paper or contacts):
        args.exploration = PAPER_EXPLORATION
    if paper:
        from haptic_drake.data.defaults import train_paths_for

        args.method = args.method or PAPER_METHOD
        args.likelihood = args.likelihood or PAPER_LIKELIHOOD
        if not args.train and not given:
            obj = args.object or scenario.object
            args.train = train_paths_for([obj] if obj else None, "paper")
    recognition = load_recognition_config(
        args.config, args.method, args.likelihood, base=scenario.recognition,
        threshold=args.threshold)
    if getattr(args, "reject", False):
        recognition = replace(recognition, open_set=replace(recognition.open_set, enabled=True))
    scenario = replace(
        scenario, recognition=recognition,
        object=args.object if args.object is not None else scenario.object,
        exploration=args.exploration or scenario.exploration,
        between=args.between or scenario.between,
        seed=args.seed if args.seed is not None else scenario.seed,
        budget=args.budget if args.budget is not None else scenario.budget,
        train=[str(t) for t in args.train] if args.train else scenario.train,
        pose_source=args.pose_source or scenario.pose_source,
        replay=str(args.replay) if args.replay is not None else scenario.replay,
    )
    scenario.validate()
    args.object, args.seed, args.budget = scenario.object, scenario.seed, scenario.budget
    args.exploration, args.method = scenario.exploration, recognition.features.method
    args.pose_source = scenario.pose_source
    args.likelihood = recognition.likelihood.name
    if given:
        args.train = [Path(t) for t in scenario.train] or None
        args.replay = Path(scenario.replay) if scenario.replay is not None else None
        args.between = scenario.between if args.physics else args.between
    return scenario


def _fit_default_method(args: argparse.Namespace, scenario: Any) -> Any:
    """The default method on training databases that cannot feed it (recorded before the
    hand-state or the touch, weigh and squeeze readings: the paper's): the families they
    record (``--help`` says so). A method given (``--method``, a scenario, ``--config``)
    stays, and a database that lacks its fields is refused."""
    from dataclasses import replace

    from haptic_drake.data import load
    from haptic_drake.data.defaults import train_paths_for
    from haptic_drake.recognition.observations import fit_method

    if not getattr(args, "defaulted_method", False):
        return scenario
    method = scenario.recognition.features.method
    paths = args.train or train_paths_for([args.object] if args.object else None)
    fitted = fit_method(method, [load(p, check=False) for p in paths])  # as --help says
    if fitted == method:
        return scenario
    recognition = replace(scenario.recognition,
                          features=replace(scenario.recognition.features, method=fitted))
    args.method = fitted
    return replace(scenario, recognition=recognition)


def run_identify(args: argparse.Namespace) -> int:
    from haptic_drake.diagrams.from_files import identify_from_files

    scenario = effective_scenario(args)
    if args.dump:
        from haptic_drake.scenario import dump_scenario

        print(dump_scenario(scenario), end="")
        return 0
    from haptic_drake.cli.live import check_live_flags, run_identify_live

    check_live_flags(args)
    if args.live:  # a robot in the loop, over JSON lines
        return run_identify_live(args, scenario)
    if args.contacts is not None or args.object is None:  # measured contacts
        from haptic_drake.cli.contacts import run_identify_contacts

        return run_identify_contacts(args, scenario)
    _check_physics_flags(args)
    scenario = _fit_default_method(args, scenario)
    if args.physics:
        return run_identify_physics(args, scenario)
    args.budget = REPLAY_BUDGET if args.budget is None else args.budget
    trial, setup = identify_from_files(  # the recognition config as the scenario has it
        args.object, method=None, exploration=args.exploration, likelihood=None,
        seed=args.seed, budget=args.budget, train=args.train, replay=args.replay,
        note=stderr_line("note"), recognition=scenario.recognition,
        leave_out=args.leave_out or (),
        pose_source=args.pose_source or DEFAULT_POSE_SOURCE, truth=args.truth,
        pose_config=scenario.pose,
    )
    if args.json:
        print(json.dumps({
            "object": trial.object, "objects": list(trial.objects),
            "method": setup.config.features.method, "exploration": setup.strategy,
            "likelihood": setup.config.likelihood.name, "threshold": setup.threshold,
            "seed": args.seed, "budget": args.budget,
            **decision_fields(trial, setup),
            "correct": trial.correct, "truth": trial.expected, "grasps": trial.grasps,
            "poses": [round(p, 6) for p in trial.poses_deg], "beliefs": trial.beliefs,
            "actions": trial.actions, "grasps_ignored": trial.grasps_ignored,
            "train": [str(p) for p in setup.train_paths], "replay": str(setup.replay_path),
            "model_mismatch": setup.model_mismatch, **pose_json(trial),
        }, indent=2))
    else:
        print(format_trial(trial, setup.threshold))
    return exit_status(trial)


def decision_fields(trial: Any, setup: Any) -> dict[str, Any]:
    """The JSON fields of the decision: ``decision`` (a YCB id, ``"unknown"`` or null),
    ``decided``, and the reject option's ``reject``, ``unknown_beliefs`` (P(unknown)
    after each grasp) and ``left_out``."""
    from haptic_drake.recognition.open_set import decision_name

    return {"decision": decision_name(trial.decision, trial.objects), "decided": trial.decided,
            "reject": setup.config.open_set.enabled,
            "unknown_beliefs": [round(u, 6) for u in trial.unknown_beliefs],
            "left_out": list(setup.left_out)}


def exit_status(trial: Any) -> int:
    """0 an object named, 1 the budget ran out, 3 "unknown"."""
    if trial.unknown:
        return EXIT_UNKNOWN
    return 0 if trial.decided else 1


def pose_json(trial: Any) -> dict[str, Any]:
    """The JSON fields of the pose belief: where the yaw came from, the estimate of the
    decided (else most likely) object, its spread and period, the true yaw and the error
    (deg; None where there is none)."""
    if getattr(trial, "pose_source", None) is None:
        return {}

    def r(v: Any) -> Any:
        return None if v is None else round(v, 4)

    return {"pose_source": trial.pose_source, "yaw_estimate_deg": r(trial.yaw_estimate_deg),
            "yaw_spread_deg": r(trial.yaw_spread_deg), "yaw_period_deg": r(trial.yaw_period_deg),
            "object_yaw_deg": r(trial.object_yaw_deg), "yaw_error_deg": r(trial.yaw_error_deg)}


def format_yaw(trial: Any) -> str | None:
    """One line: the yaw estimate beside the decision (None without a pose belief)."""
    if getattr(trial, "pose_source", None) is None:
        return None
    truth = "" if trial.object_yaw_deg is None else f"; true {trial.object_yaw_deg:.1f}"
    if trial.yaw_estimate_deg is None:
        return (f"yaw: none (one yaw class: its yaw means nothing{truth}; "
                f"pose from {trial.pose_source})")
    period = "" if trial.yaw_period_deg >= 360 else f", modulo {trial.yaw_period_deg:g}"
    error = "" if trial.yaw_error_deg is None else f", error {trial.yaw_error_deg:.1f}"
    return (f"yaw: {trial.yaw_estimate_deg:.1f} deg +- {trial.yaw_spread_deg:.1f}{period}"
            f"{truth}{error}; pose from {trial.pose_source}")


def belief_columns(objects: Any) -> list[str]:
    """Deprecated here: :func:`haptic_drake.catalog.column_names` (the examples use it)."""
    from haptic_drake.catalog import column_names

    return column_names(objects)


def format_trial(trial: Any, threshold: float) -> str:
    """The belief after each grasp as a compact table (with the reject option, a last
    column P(unknown)), then the decision."""
    names = belief_columns(trial.objects)
    widths = [max(10, len(n)) for n in names]
    lines = [f"{'grasp':>5} {'yaw':>7}  " + " ".join(f"{n:>{w}}" for n, w in zip(names, widths))]
    for g, (yaw, belief) in enumerate(zip(trial.poses_deg, trial.beliefs), start=1):
        lines.append(f"{g:>5} {yaw:7.2f}  "
                     + " ".join(f"{b:{w}.4f}" for b, w in zip(belief, widths)))
    unknown = list(getattr(trial, "unknown_beliefs", ()))
    if any(u > 0 for u in unknown):
        lines[0] += f" {'P(unknown)':>10}"
        for g, u in enumerate(unknown[:len(lines) - 1], start=1):
            lines[g] += f" {u:10.4f}"
    if getattr(trial, "unknown", False):
        verdict = "correct" if trial.correct else f"WRONG, it was {_it_was(trial)}"
        lines.append(f"decision: unknown after {trial.grasps} grasps "
                     f"(P(unknown) > {threshold:g}; {verdict})")
    elif trial.decided:
        expected = getattr(trial, "expected", trial.object)
        verdict = ("correct" if trial.correct else f"WRONG, it was {_it_was(trial)}"
                   + (", which the training lacks" if expected not in trial.objects else ""))
        lines.append(f"decision: {trial.decided_object} after {trial.grasps} grasps "
                     f"(belief > {threshold:g}; {verdict})")
    else:
        lines.append(f"no decision: no belief passed {threshold:g} in {trial.grasps} grasps")
    yaw = format_yaw(trial)
    if yaw is not None:
        lines.append(yaw)
    return "\n".join(lines)


def _it_was(trial: Any) -> str:
    """What was expected: the object, or the known object ``--truth`` names for it."""
    truth = getattr(trial, "truth", None)
    return trial.object if truth in (None, trial.object) else f"{truth} (--truth)"


def _epilog() -> str:
    from haptic_drake.data.defaults import PAPER5_RING, YCB20_POLICY_RING

    return _EPILOG.replace("PAPER5_RING", PAPER5_RING).replace("YCB20_RING", YCB20_POLICY_RING)


def _default_train() -> str:
    """The default training databases, as ``haptic_drake.data.defaults`` has them."""
    from haptic_drake.data.defaults import PAPER5_RING, YCB20_POLICY_RING

    return (f"the committed ring of the approach policy, data/{PAPER5_RING}, or "
            f"data/{YCB20_POLICY_RING} for an object beyond paper5")


def run_identify_physics(args: argparse.Namespace, scenario: Any = None) -> int:
    """``identify --physics``: the closed loop on the live plant (``scenario``: the
    recognition, grasp physics and loop timing; default: the flags')."""
    if scenario is None:
        scenario = effective_scenario(args)
    from haptic_drake.diagrams.from_files import identify_in_physics_from_files

    budget = PHYSICS_BUDGET if args.budget is None else args.budget
    between = args.between or "keep"
    quiet = args.json and not sys.stdout.isatty()
    meshcat = None
    if args.meshcat:
        from haptic_drake.sim.meshcat import start_meshcat

        meshcat = start_meshcat()

    def progress(grasp: int, partial: Any) -> None:
        belief = partial.beliefs[-1]
        best = max(range(len(belief)), key=belief.__getitem__)
        print(f"grasp {grasp}: relative yaw {partial.poses_deg[-1]:.1f} deg, "
              f"{partial.objects[best]} {belief[best]:.4f}, {partial.wall_times_s[-1]:.2f} s",
              file=sys.stderr, flush=True)

    trial, setup = identify_in_physics_from_files(
        args.object, method=None, exploration=args.exploration, likelihood=None,
        seed=args.seed, budget=budget, train=args.train, between=between, meshcat=meshcat,
        progress=None if quiet else progress, allow_model_mismatch=args.allow_model_mismatch,
        note=stderr_line("warning"), recognition=scenario.recognition,
        grasp_config=scenario.grasp, loop=scenario.loop, leave_out=args.leave_out or (),
        pose_source=args.pose_source or DEFAULT_POSE_SOURCE, truth=args.truth,
        pose_config=scenario.pose,
    )
    if args.json:
        print(json.dumps({
            "object": trial.object, "objects": list(trial.objects),
            "method": setup.config.features.method, "exploration": setup.strategy,
            "likelihood": setup.config.likelihood.name, "threshold": setup.threshold,
            "seed": args.seed, "budget": budget,
            **decision_fields(trial, setup),
            "correct": trial.correct, "truth": trial.expected, "grasps": trial.grasps,
            "poses": [round(p, 6) for p in trial.poses_deg], "beliefs": trial.beliefs,
            "actions": trial.actions, "grasps_ignored": trial.grasps_ignored,
            "train": [str(p) for p in setup.train_paths], "replay": None,
            "physics": True, "between": between, "model_mismatch": setup.model_mismatch,
            "object_poses": [{"position": [round(v, 6) for v in pose[:3]],
                              "rpy_deg": [round(v, 4) for v in pose[3:]]}
                             for pose in trial.object_poses],
            "wall_times_s": [round(w, 4) for w in trial.wall_times_s],
            "fingers": trial.fingers, **pose_json(trial),
        }, indent=2))
    else:
        print(format_physics_trial(trial, setup.threshold))
    runner, rendered = setup.runner, True
    if args.render is not None and runner.last_read_positions is not None:
        from haptic_drake.cli.grasp import write_render

        rendered = write_render(args.render, trial.object, runner.last_read_positions,
                                runner.last_read_contacts, runner.parts.config,
                                title=f"{trial.object}, grasp {trial.grasps} ({between})",
                                planar=runner.parts.scene.wrist_base is not None)
        if rendered and not quiet:
            print(f"picture of the last grasp at the read: {args.render}", file=sys.stderr)
    if meshcat is not None:
        try:
            input("Press Enter to quit (the Meshcat page closes with this process)... ")
        except EOFError:  # no terminal (a pipe or CI): nothing to wait for
            pass
    if not rendered:
        return 1
    return exit_status(trial)


def format_physics_trial(trial: Any, threshold: float) -> str:
    """:func:`format_trial`, each grasp row followed by where the object lay and the wall
    time that grasp took."""
    lines = format_trial(trial, threshold).splitlines()
    lines[0] += "   object x, y mm   yaw deg   wall s"
    for g, (pose, wall) in enumerate(zip(trial.object_poses, trial.wall_times_s), start=1):
        lines[g] += f"   {1000 * pose[0]:6.2f} {1000 * pose[1]:6.2f}  {pose[5]:8.2f}  {wall:7.2f}"
    return "\n".join(lines)
