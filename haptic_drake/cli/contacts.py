"""``identify --contacts FILE``: recognise measured contacts from a real hand.

The contacts are read (:mod:`haptic_drake.data.measured`), played grasp by grasp into the
same :class:`~haptic_drake.recognition.classifier.PPFClassifier` the other loops use, and
the belief after each grasp and the decision are printed. The hand is not commanded (the
grasps are what the file holds), so there is no exploration strategy.
"""

from __future__ import annotations

import argparse
import json

from haptic_drake.errors import UsageError


def run_identify_contacts(args: argparse.Namespace) -> int:
    from haptic_drake.catalog import resolve_object
    from haptic_drake.data import load
    from haptic_drake.data.defaults import train_paths_for
    from haptic_drake.data.measured import identify_measured, read_contacts
    from haptic_drake.recognition.config import load_recognition_config
    from haptic_drake.recognition.config import validate_threshold
    from haptic_drake.recognition.recognizer import Recognizer

    if args.contacts is None:
        raise UsageError("--object is required (or --contacts FILE: measured contacts)")
    for flag, value in (("--physics", args.physics), ("--replay", args.replay),
                        ("--between", args.between), ("--meshcat", args.meshcat),
                        ("--render", args.render)):
        if value:
            raise UsageError(f"--contacts and {flag} exclude each other")
    if args.exploration != "passive":
        raise UsageError("--contacts: the grasps are the file's, so --exploration is passive only")
    # --truth: what a decision counts as correct for (default the --object expected)
    expected = resolve_object(args.truth or args.object).ycb_id if (
        getattr(args, "truth", None) or args.object) else None
    config = load_recognition_config(args.config, args.method, args.likelihood)
    from haptic_drake.recognition.observations import hand_families

    if hand_families(config.features.method):
        raise UsageError(f"--contacts: measured contacts carry no hand reading, so method "
                         f"{config.features.method} cannot be used; choose PN, P or triangle")
    if getattr(args, "reject", False):
        from dataclasses import replace

        config = replace(config, open_set=replace(config.open_set, enabled=True))
    threshold = config.threshold if args.threshold is None else args.threshold
    validate_threshold(threshold)
    grasps = read_contacts(args.contacts)
    budget = len(grasps) if args.budget is None else args.budget
    if budget < 1:
        raise UsageError(f"--budget must be >= 1 grasp, got {budget}")
    train_paths = list(args.train or train_paths_for([args.object] if args.object else None))
    from haptic_drake.cli.identify_files import _leave_out

    train_dbs = _leave_out([load(p, check=False) for p in train_paths], args.leave_out or ())
    recognizer = Recognizer.train(train_dbs, config, seed=0)
    result = identify_measured(recognizer, grasps[:budget], threshold, args.seed)
    from haptic_drake.recognition.open_set import decision_name

    decided = decision_name(result.decision, result.objects)
    if args.json:
        print(json.dumps({
            "contacts": str(args.contacts), "objects": list(result.objects),
            "method": config.features.method, "likelihood": config.likelihood.name,
            "threshold": threshold, "seed": args.seed, "grasps": result.grasps,
            "beliefs": result.beliefs, "grasp_labels": result.labels,
            "decision": decided, "decided": decided is not None, "expected": expected,
            "correct": None if expected is None else decided == expected,
            "train": [str(p) for p in train_paths],
        }, indent=2))
    else:
        short = [o.split("_", 1)[-1][:10] for o in result.objects]
        print(f"{'grasp':>5} {'from':>16}  " + " ".join(f"{s:>10}" for s in short))
        for g, (label, belief) in enumerate(zip(result.labels, result.beliefs), start=1):
            print(f"{g:>5} {label:>16}  " + " ".join(f"{b:10.4f}" for b in belief))
        if decided == "unknown":
            print(f"decision: unknown after {result.grasps} grasps (P(unknown) > {threshold:g})")
        elif decided is not None:
            verdict = "" if expected is None else ("; correct" if decided == expected
                                                   else f"; WRONG, expected {expected}")
            print(f"decision: {decided} after {result.grasps} grasps (belief > {threshold:g}{verdict})")
        else:
            print(f"no decision: no belief passed {threshold:g} in {result.grasps} grasps")
    if decided == "unknown":
        return 3
    return 0 if decided is not None else 1
