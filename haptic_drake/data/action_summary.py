"""Per action, how often all three fingers landed: ``db info``'s view of a multi-action
database.

Why: the actions of one database differ most in that rate (the tripod closes past thin
objects that a spread-0 grasp holds), and a recognizer that chooses among them, or a user
choosing the actions of a sweep, needs it per action; an object's rate over all actions
hides an action that never grasps it.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _fraction(all_valid: np.ndarray) -> float | None:
    return float(all_valid.mean()) if all_valid.size else None


def fractions_per_action(db: Any, rows: np.ndarray) -> list[float | None]:
    """For the grasps ``rows`` selects, the fraction with all three fingers valid under
    each action, in ``db.actions`` order (None for an action with no grasp there)."""
    all_valid = np.all(db.valid, axis=1)
    action = db.action_of()
    return [_fraction(all_valid[rows & (action == a)]) for a in range(len(db.actions))]


def per_action(db: Any) -> list[dict[str, Any]]:
    """Over every object: per action its name, grasps and all-three-valid fraction."""
    all_valid = np.all(db.valid, axis=1)
    action = db.action_of()
    return [{"action": name, "grasps": int(np.count_nonzero(action == a)),
             "all_valid_fraction": _fraction(all_valid[action == a])}
            for a, name in enumerate(db.actions)]


def format_per_action(info: dict[str, Any], actions: list[str]) -> list[str]:
    """The table of :meth:`GraspDatabase.info`'s per-action fractions: a row per object
    and one over all objects, a column per action."""
    widths = [max(9, len(a)) for a in actions]

    def cells(fractions: list[float | None]) -> str:
        return " ".join(f"{'-' if f is None else f'{100 * f:.1f} %':>{w}}"
                        for f, w in zip(fractions, widths))

    lines = ["all 3 valid per action:",
             f"{'object':<20} " + " ".join(f"{a:>{w}}" for a, w in zip(actions, widths))]
    for o in info["objects"]:
        lines.append(f"{o['object']:<20} {cells(o['all_valid_fraction_per_action'])}")
    total = [a["all_valid_fraction"] for a in info["per_action"]]
    lines.append(f"{'all objects':<20} {cells(total)}")
    return lines
