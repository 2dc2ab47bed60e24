"""``reproduce --sweep KIND``: run a sweep and write sweep_KIND.csv, .json and .png."""

from __future__ import annotations

import csv
import io
import json
import time
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from haptic_drake.evaluation import paper, sweeps
from haptic_drake.evaluation.plots import _figure, _png
from haptic_drake.evaluation.run import Options, canonical_command, check_output_dir, plan
from haptic_drake.evaluation.summary import protocol_entry, summary_json, versions
from haptic_drake.fileio import atomic_write_bytes, atomic_write_text, folder_written_whole

COLUMNS = ("axis", "value", "position_mm", "normal_deg", "method", "exploration", "likelihood",
           "trials", "min", "max", "avg", "median", "error_pct", "wrong", "budget_outs")


def rows_csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    w.writerows([[r[c] for c in COLUMNS] for r in rows])
    return buf.getvalue()


def rows_text(rows: list[dict[str, Any]]) -> str:
    lines = [(f"{'axis':<19}{'value':>7}  {'cell':<30}{'avg':>8}{'med':>6}{'max':>5}"
              f"{'err%':>7}{'outs':>6}")]
    for r in rows:
        cell = f"{r['method']}+{r['exploration']}+{r['likelihood']}"
        lines.append(f"{r['axis']:<19}{r['value']:>7g}  {cell:<30}{r['avg']:>8.2f}"
                     f"{r['median']:>6g}{r['max']:>5}{r['error_pct']:>7.1f}{r['budget_outs']:>6}")
    return "\n".join(lines)


def sweep_figure(rows: list[dict[str, Any]], kind: str) -> bytes:
    """Per axis: average grasps (top, log) and error % (bottom) against the value."""
    axes_names = list(dict.fromkeys(r["axis"] for r in rows))
    fig = _figure(3.2 * len(axes_names), 5.0)
    axes = fig.subplots(2, len(axes_names), squeeze=False)
    for j, axis in enumerate(axes_names):
        mine = [r for r in rows if r["axis"] == axis]
        cells = list(dict.fromkeys((r["method"], r["exploration"], r["likelihood"]) for r in mine))
        for k, cell in enumerate(cells):
            pts = sorted((r["value"], r["avg"], r["error_pct"]) for r in mine
                         if (r["method"], r["exploration"], r["likelihood"]) == cell)
            x, g, e = np.array(pts).T
            style = {"PN": "-", "P": "--", "triangle": ":"}.get(cell[0], "-.")
            label = "+".join(cell)
            axes[0][j].plot(x, g, style, marker="o", ms=3, color=f"C{k}", label=label)
            axes[1][j].plot(x, e, style, marker="o", ms=3, color=f"C{k}", label=label)
        axes[0][j].set_yscale("log")
        axes[0][j].set_title(axis, fontsize=8)
        axes[1][j].set_xlabel(axis, fontsize=7)
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("avg grasps at top beta (log)", fontsize=7)
    axes[1][0].set_ylabel("error % (wrong + budget-outs)", fontsize=7)
    axes[0][-1].legend(fontsize=5)
    fig.suptitle(f"sweep: {kind}", fontsize=9)
    fig.tight_layout()
    return _png(fig)


def run_sweep(kind: str, opts: Options, out: Path, executor: Executor | None, workers: int,
              progress: bool) -> tuple[str, float]:
    """Check, run, write; returns the terminal text and the wall time (s)."""
    from haptic_drake.errors import UsageError

    if workers < 1:
        raise UsageError(f"--workers must be >= 1, got {workers}")
    spec, dbs = plan(opts)
    out = check_output_dir(out)
    start = time.perf_counter()
    matched = None
    if kind == "match":
        rows, matched = sweeps.match_paper_noise(spec, executor, workers, progress)
    else:
        points = (sweeps.noise_points if kind == "noise" else sweeps.param_points)(
            spec.base_config, spec.cells)
        rows = sweeps.run_points(spec, points, executor, workers, progress, f"sweep {kind}")
    wall = time.perf_counter() - start
    doc = {"format": "haptic_drake.evaluation.sweep", "format_version": 1, "kind": kind,
           "command": canonical_command(opts) + f" --sweep {kind}", "paper": paper.CITATION,
           "versions": versions(), "protocol": protocol_entry(spec, dbs), "rows": rows}
    text = rows_text(rows)
    if kind == "match":
        doc["targets"] = {"P+passive+votes": paper.OVERALL[("P", "passive")]["avg"],
                          "PN+passive+votes": paper.OVERALL[("PN", "passive")]["avg"]}
        doc["matched_noise"] = (None if matched is None else
                                {"position_mm": matched.position_mm,
                                 "normal_deg": matched.normal_deg})
        text += ("\nno level brackets the paper's grasps" if matched is None else
                 f"\npaper-matched noise: {matched.position_mm:g} mm, {matched.normal_deg:g} deg")
    with folder_written_whole(out) as stage:  # `out` is either this whole sweep or untouched
        atomic_write_text(stage / f"sweep_{kind}.json", summary_json(doc))
        atomic_write_text(stage / f"sweep_{kind}.csv", rows_csv(rows))
        atomic_write_bytes(stage / f"sweep_{kind}.png", sweep_figure(rows, kind))
        atomic_write_text(stage / "run.json", json.dumps({"wall_time_s": round(wall, 2),
                                                          "workers": workers}, indent=1) + "\n")
    return text, wall
