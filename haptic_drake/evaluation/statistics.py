"""Tables I-III and error rates from trial records (pure Python and numpy, no Drake).

Grasp statistics include budget-outs at the budget (a lower bound on what they would have
needed), so that a method that gives up is never made to look fast; their number is
always reported beside. Error % = (wrong decisions + budget-outs) / trials: a trial that
never decides did not identify its object.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from haptic_drake.evaluation.protocol import Cell, TrialRecord

NONE_COLUMN = "(none)"
"""The confusion matrix's column of budget-outs."""


def grasp_stats(grasps: Sequence[int]) -> dict[str, float]:
    """min, max, avg, median of grasp counts (the paper's four columns)."""
    g = np.asarray(grasps, dtype=float)
    if g.size == 0:
        raise ValueError("no trials")
    return {"min": int(g.min()), "max": int(g.max()), "avg": round(float(g.mean()), 4),
            "median": float(np.median(g))}


def threshold_stats(records: Sequence[TrialRecord], index: int, budget: int,
                    truth: dict[str, str] | None = None) -> dict[str, Any]:
    """Grasps and outcome at threshold ``index`` over some trials; a decision is correct
    when it names the object, or the known object ``truth`` maps it to (``--truth``)."""
    truth = truth or {}
    crossing = np.array([r.crossings[index] for r in records])
    decided = crossing > 0
    correct = np.array([r.decisions[index] == truth.get(r.object, r.object) for r in records])
    wrong = int(np.count_nonzero(decided & ~correct))
    outs = int(np.count_nonzero(~decided))
    n = len(records)
    return {
        "trials": n,
        **grasp_stats(np.where(decided, crossing, budget)),
        "correct": int(np.count_nonzero(correct)),
        "wrong": wrong,
        "budget_outs": outs,
        "error_pct": round(100.0 * (wrong + outs) / n, 4),
    }


def confusion(records: Sequence[TrialRecord], objects: Sequence[str], known: Sequence[str],
              index: int) -> list[list[int]]:
    """Counts [true object][decided object, then budget-outs] at threshold ``index``."""
    columns = {o: j for j, o in enumerate(known)}
    matrix = np.zeros((len(objects), len(known) + 1), dtype=int)
    rows = {o: i for i, o in enumerate(objects)}
    for r in records:
        d = r.decisions[index]
        matrix[rows[r.object], len(known) if d is None else columns[d]] += 1
    return matrix.tolist()


def trials_digest(records: Sequence[TrialRecord]) -> str:
    """SHA-256 of the trials themselves: two runs agree trial for trial iff it matches."""
    rows = [[r.object, r.seed, r.grasps, list(r.crossings), list(r.decisions)] for r in records]
    return hashlib.sha256(json.dumps(rows).encode()).hexdigest()


def cell_summary(records: Sequence[TrialRecord], objects: Sequence[str], known: Sequence[str],
                 thresholds: Sequence[float], budget: int,
                 truth: dict[str, str] | None = None) -> dict[str, Any]:
    """Every figure of one cell: per object and over all, at every threshold; and, when
    any trial had them, per object the grasps with fewer than two fingers
    (``grasps_ignored``) and the grasps taken with each action (``grasps_per_action``,
    all trials, to the budget or the top threshold's crossing)."""
    top = len(thresholds) - 1
    by_object = {o: [r for r in records if r.object == o] for o in objects}

    def per_beta(recs: Sequence[TrialRecord]) -> dict[str, Any]:
        return {beta_key(b): threshold_stats(recs, i, budget, truth)
                for i, b in enumerate(thresholds)}

    out = {
        "per_object": {o: per_beta(recs) for o, recs in by_object.items()},
        "all": per_beta(records),
        "confusion_top": confusion(records, objects, known, top),
        "grasps_top": {o: [r.crossings[top] or budget for r in recs]
                       for o, recs in by_object.items()},
        "trials_digest": {o: trials_digest(recs) for o, recs in by_object.items()},
    }
    # Only where there is something to say, so that a run on the older databases (one
    # action, every grasp with two fingers or more) keeps its summary as it was.
    if any(r.ignored for r in records):
        out["grasps_ignored"] = {o: sum(r.ignored for r in recs) for o, recs in by_object.items()}
    if any(r.action_counts for r in records):
        width = max(len(r.action_counts) for r in records)
        out["grasps_per_action"] = {
            o: [sum(r.action_counts[a] for r in recs if a < len(r.action_counts))
                for a in range(width)] for o, recs in by_object.items()}
    return out


def beta_key(beta: float) -> str:
    """How a threshold names its entry ("0.5", "0.95")."""
    return f"{beta:g}"


def summarize_cells(records: Sequence[TrialRecord], cells: Sequence[Cell],
                    objects: Sequence[str], known: Sequence[str], thresholds: Sequence[float],
                    budget: int, truth: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """One entry per cell, in the given order."""
    out = []
    for cell in cells:
        recs = [r for r in records if r.cell == cell]
        out.append({"method": cell.method, "exploration": cell.exploration,
                    "likelihood": cell.likelihood, "label": cell.label,
                    **cell_summary(recs, objects, known, thresholds, budget, truth)})
    return out
