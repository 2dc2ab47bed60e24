"""A run beside an earlier one: per cell and object, grasps and error now and then.

The issue-19 evaluation reports every feature family x exploration with "today's
numbers" beside it. The earlier run is any ``summary.json`` (e.g. a committed one in
``docs/results/``); a cell is compared with the earlier cell of the same label, else with
the earlier cell of its contact families alone (``PN+height+passive+votes`` beside
``PN+passive+votes``: what the hand-state families add), else with nothing. Read from the
summaries alone: ``python -m haptic_drake.evaluation.compare NEW.json OLD.json`` prints
the table without rerunning a trial; ``reproduce --baseline OLD.json`` writes it into the
run as :data:`COMPARISON_FILE`.
"""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path
from typing import Any

from haptic_drake.errors import UsageError
from haptic_drake.evaluation.statistics import beta_key
from haptic_drake.recognition.config import HAND_FAMILIES, method_families

COMPARISON_FILE = "baseline_comparison.csv"
COLUMNS = ("avg", "median", "error_pct", "budget_outs")


def load_baseline(path: str | Path) -> dict[str, Any]:
    """An earlier run's summary, refused with one message if it is not one."""
    from haptic_drake.evaluation.summary import SUMMARY_FORMAT

    path = Path(path)
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise UsageError(f"--baseline {path}: not a readable summary.json ({e})") from None
    if not isinstance(summary, dict) or summary.get("format") != SUMMARY_FORMAT:
        raise UsageError(f"--baseline {path}: not a reproduce summary ({SUMMARY_FORMAT})")
    return summary


def baseline_cell(baseline: dict[str, Any], cell: dict[str, Any]) -> dict[str, Any] | None:
    """The earlier cell a cell stands beside (same label, else its contact families')."""
    by_label = {c["label"]: c for c in baseline["cells"]}
    if cell["label"] in by_label:
        return by_label[cell["label"]]
    contact = [f for f in method_families(cell["method"]) if f not in HAND_FAMILIES]
    if not contact:
        return None
    return by_label.get("+".join([*contact, cell["exploration"], cell["likelihood"]]))


def comparison_rows(summary: dict[str, Any], baseline: dict[str, Any]) -> list[list[Any]]:
    """Rows per cell and object (then ``all``) at the top beta: now, then, and the
    change in average grasps and in error."""
    top = beta_key(summary["protocol"]["thresholds"][-1])
    then_top = beta_key(baseline["protocol"]["thresholds"][-1])
    rows: list[list[Any]] = [["method", "exploration", "likelihood", "object",
                              *COLUMNS, "baseline_cell", *(f"baseline_{k}" for k in COLUMNS),
                              "change_avg", "change_error_pct"]]
    for cell in summary["cells"]:
        old = baseline_cell(baseline, cell)
        for obj in [*summary["protocol"]["objects"], "all"]:
            now = (cell["all"] if obj == "all" else cell["per_object"][obj])[top]
            then = None
            if old is not None:
                then = (old["all"] if obj == "all" else old["per_object"].get(obj, {})).get(then_top)
            row = [cell["method"], cell["exploration"], cell["likelihood"], obj,
                   *(_fmt(now[k]) for k in COLUMNS)]
            if then is None:
                row += ["", *([""] * len(COLUMNS)), "", ""]
            else:
                row += [old["label"], *(_fmt(then[k]) for k in COLUMNS),
                        _fmt(now["avg"] - then["avg"]),
                        _fmt(now["error_pct"] - then["error_pct"])]
            rows.append(row)
    return rows


def _fmt(v: Any) -> Any:
    return f"{v:.4g}" if isinstance(v, float) else v


def comparison_csv(summary: dict[str, Any], baseline: dict[str, Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(comparison_rows(summary, baseline))
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m haptic_drake.evaluation.compare NEW_SUMMARY OLD_SUMMARY",
              file=sys.stderr)
        return 2
    new, old = (load_baseline(p) for p in argv)
    sys.stdout.write(comparison_csv(new, old))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
