"""The run's figures as PNG (matplotlib's Agg canvas: headless, no pyplot global state).

As the paper's figures: average grasps per threshold per object (PN solid, P dashed; our
triangle keys dotted), error per threshold, the grasp distribution of every cell, and
a confusion matrix at the top threshold; and one confusion figure per near-twin group
(balls, cans, boxes, cups) with two or more tested objects. Drawn from the summary dict
alone.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from haptic_drake.evaluation.statistics import NONE_COLUMN, beta_key
from haptic_drake.fileio import atomic_write_bytes

LINESTYLES = {"PN": "-", "P": "--", "triangle": ":"}
DPI = 90


def _figure(width: float, height: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


def object_colours(objects: list[str]) -> dict[str, Any]:
    """One colour per object: matplotlib's ten cycle colours, or tab20 past ten (ycb20)."""
    if len(objects) <= 10:
        return {o: f"C{i}" for i, o in enumerate(objects)}
    from matplotlib import colormaps

    cmap = colormaps["tab20"]
    return {o: cmap(i % 20) for i, o in enumerate(objects)}


def _short(obj: str) -> str:
    """A label: the catalogue alias (``cup_a``, not the id's ``cups`` twice), else the id
    without its number."""
    from haptic_drake.catalog import OBJECTS

    alias = {o.ycb_id: o.alias for o in OBJECTS}.get(obj)
    return alias or (obj.split("_", 1)[1] if "_" in obj else obj)


def _likelihood(summary: dict[str, Any]) -> str:
    """The likelihood of the paper-style figures: the paper's votes when it was run."""
    names = [c["likelihood"] for c in summary["cells"]]
    return "votes" if "votes" in names else names[0]


def _explorations(summary: dict[str, Any]) -> list[str]:
    return list(dict.fromkeys(c["exploration"] for c in summary["cells"]))


def _methods(summary: dict[str, Any]) -> list[str]:
    return list(dict.fromkeys(c["method"] for c in summary["cells"]))


def _cell(summary: dict[str, Any], method: str, exploration: str, likelihood: str) -> Any:
    return next((c for c in summary["cells"] if (c["method"], c["exploration"], c["likelihood"])
                 == (method, exploration, likelihood)), None)


def _two_legends(ax: Any, colours: dict[str, str], styles: dict[str, str]) -> None:
    """Objects by colour and methods by line style, instead of one entry per pair."""
    from matplotlib.lines import Line2D

    first = ax.legend([Line2D([], [], color=c) for c in colours.values()], list(colours),
                      fontsize=6, loc="upper left")
    ax.add_artist(first)
    ax.legend([Line2D([], [], color="grey", linestyle=st) for st in styles.values()],
              list(styles), fontsize=6, loc="upper center")


def grasps_per_threshold(summary: dict[str, Any]) -> bytes:
    """Average grasps against beta, one panel per exploration, one colour per object."""
    betas = summary["protocol"]["thresholds"]
    objects = summary["protocol"]["objects"]
    lik = _likelihood(summary)
    explorations = _explorations(summary)
    fig = _figure(4.2 * len(explorations), 3.6)
    axes = fig.subplots(1, len(explorations), squeeze=False)[0]
    colours = object_colours(objects)
    for ax, exploration in zip(axes, explorations):
        for method in _methods(summary):
            c = _cell(summary, method, exploration, lik)
            if c is None:
                continue
            for obj in objects:
                y = [c["per_object"][obj][beta_key(b)]["avg"] for b in betas]
                ax.plot(betas, y, LINESTYLES.get(method, "-."), color=colours[obj], marker=".")
        ax.set_title(f"{exploration} ({lik})")
        ax.set_xlabel("threshold beta")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("average grasps")
    _two_legends(axes[0], {_short(o): c for o, c in colours.items()},
                 {m: LINESTYLES.get(m, "-.") for m in _methods(summary)})
    fig.suptitle("grasps to decide: PN solid, P dashed, triangle dotted", fontsize=9)
    fig.tight_layout()
    return _png(fig)


def error_per_threshold(summary: dict[str, Any]) -> bytes:
    """Error % against beta: one panel per exploration (rows) and method (columns)."""
    betas = summary["protocol"]["thresholds"]
    objects = summary["protocol"]["objects"]
    lik = _likelihood(summary)
    explorations, methods = _explorations(summary), _methods(summary)
    fig = _figure(3.0 * len(methods), 2.4 * len(explorations))
    axes = fig.subplots(len(explorations), len(methods), squeeze=False, sharex=True,
                        sharey=True)
    for i, exploration in enumerate(explorations):
        for j, method in enumerate(methods):
            ax = axes[i][j]
            c = _cell(summary, method, exploration, lik)
            if c is not None:
                for obj, colour in object_colours(objects).items():
                    y = [c["per_object"][obj][beta_key(b)]["error_pct"] for b in betas]
                    ax.plot(betas, y, color=colour, marker=".", label=_short(obj))
                y = [c["all"][beta_key(b)]["error_pct"] for b in betas]
                ax.plot(betas, y, color="black", lw=2, label="all")
            ax.set_title(f"{method}+{exploration}", fontsize=8)
            ax.grid(alpha=0.3)
            if j == 0:
                ax.set_ylabel("error % (wrong + budget-outs)", fontsize=7)
            if i == len(explorations) - 1:
                ax.set_xlabel("threshold beta", fontsize=7)
    axes[0][-1].legend(fontsize=6)
    fig.suptitle(f"perception error per threshold ({lik})", fontsize=9)
    fig.tight_layout()
    return _png(fig)


def grasps_distribution(summary: dict[str, Any]) -> bytes:
    """Violins of grasps at the top beta for every cell, error % written above each."""
    top = beta_key(summary["protocol"]["thresholds"][-1])
    cells = summary["cells"]
    data = [np.concatenate([np.asarray(v, dtype=float) for v in c["grasps_top"].values()])
            for c in cells]
    fig = _figure(max(4.0, 0.55 * len(cells) + 1.5), 4.0)
    ax = fig.subplots()
    positions = np.arange(1, len(cells) + 1)
    parts = ax.violinplot(data, positions, showmedians=True, showextrema=True)
    for body, c in zip(parts["bodies"], cells):
        body.set_facecolor({"passive": "C0", "active": "C1", "infogain": "C2"}.get(
            c["exploration"], "C3"))
        body.set_alpha(0.6)
    ax.set_yscale("log")
    top_y = max(float(d.max()) for d in data)
    for x, c in zip(positions, cells):
        s = c["all"][top]
        ax.text(x, top_y * 1.6, f"{s['error_pct']:.0f}%", ha="center", fontsize=6)
    ax.set_ylim(0.8, top_y * 3)
    ax.set_xticks(positions, [c["label"].replace("+", "\n") for c in cells], fontsize=6)
    ax.set_ylabel(f"grasps at beta {top} (log)")
    ax.set_title("grasps per cell (error % above)", fontsize=9)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _png(fig)


def confusion_matrices(summary: dict[str, Any]) -> bytes:
    """One matrix per cell at the top beta: rows true object, columns decision."""
    p = summary["protocol"]
    objects, known = p["objects"], p["known_objects"]
    explorations = _explorations(summary)
    rows = list(dict.fromkeys((c["method"], c["likelihood"]) for c in summary["cells"]))
    scale = max(1.0, (len(known) + 1) / 7)  # 20 objects need bigger panels than 5
    fig = _figure(2.3 * scale * len(explorations) + 0.5, 2.2 * scale * len(rows) + 0.4)
    axes = fig.subplots(len(rows), len(explorations), squeeze=False)
    for i, (method, lik) in enumerate(rows):
        for j, exploration in enumerate(explorations):
            ax = axes[i][j]
            c = _cell(summary, method, exploration, lik)
            ax.set_xticks(range(len(known) + 1), [*map(_short, known), NONE_COLUMN],
                          fontsize=5, rotation=90)
            ax.set_yticks(range(len(objects)), [_short(o) for o in objects], fontsize=5)
            ax.set_title(f"{method}+{exploration}+{lik}", fontsize=6)
            if c is None:
                continue
            m = np.asarray(c["confusion_top"], dtype=float)
            ax.imshow(m / np.maximum(m.sum(axis=1, keepdims=True), 1), cmap="Blues",
                      vmin=0, vmax=1)
            share = m / np.maximum(m.sum(axis=1, keepdims=True), 1)
            for (r, k), v in np.ndenumerate(m):
                if v:
                    ax.text(k, r, f"{int(v)}", ha="center", va="center", fontsize=5,
                            color="white" if share[r, k] > 0.5 else "black")
    fig.suptitle(f"confusion at beta {beta_key(p['thresholds'][-1])}", fontsize=8)
    fig.tight_layout()
    return _png(fig)


def group_confusion(summary: dict[str, Any], members: tuple[str, ...]) -> bytes:
    """The confusion of one near-twin group at the top beta, one panel per cell: rows the
    group's tested objects, columns the group's objects, then every other known object
    together ("other") and the budget-outs, as shares of the trials (counts written)."""
    p = summary["protocol"]
    known = p["known_objects"]
    objects = p["objects"]
    cols = [known.index(o) for o in members if o in known]
    columns = list(dict.fromkeys((c["exploration"], c["likelihood"]) for c in summary["cells"]))
    methods = _methods(summary)
    n = len(members)
    size = 1.0 + 0.42 * (n + 2)
    fig = _figure(size * len(columns) + 0.6, size * len(methods) + 0.5)
    axes = fig.subplots(len(methods), len(columns), squeeze=False)
    labels = [*map(_short, members), "other", NONE_COLUMN]
    for i, method in enumerate(methods):
        for j, (exploration, lik) in enumerate(columns):
            ax = axes[i][j]
            ax.set_xticks(range(n + 2), labels, fontsize=7, rotation=90)
            ax.set_yticks(range(n), [_short(o) for o in members], fontsize=7)
            ax.set_title(f"{method}+{exploration}+{lik}", fontsize=7)
            c = _cell(summary, method, exploration, lik)
            if c is None:
                continue
            full = np.asarray(c["confusion_top"], dtype=float)
            rows = full[[objects.index(o) for o in members]]
            inside = rows[:, cols]
            other = rows[:, :-1].sum(axis=1) - inside.sum(axis=1)
            m = np.column_stack([inside, other, rows[:, -1]])
            share = m / np.maximum(m.sum(axis=1, keepdims=True), 1)
            ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
            for (r, k), v in np.ndenumerate(m):
                if v:
                    ax.text(k, r, f"{int(v)}", ha="center", va="center", fontsize=7,
                            color="white" if share[r, k] > 0.5 else "black")
    fig.suptitle(f"confusion within {', '.join(map(_short, members))} at beta "
                 f"{beta_key(p['thresholds'][-1])}", fontsize=8)
    fig.tight_layout()
    return _png(fig)


FIGURES = {
    "grasps_per_threshold.png": grasps_per_threshold,
    "error_per_threshold.png": error_per_threshold,
    "grasps_per_cell.png": grasps_distribution,
    "confusion_top.png": confusion_matrices,
}


def write_figures(summary: dict[str, Any], out: Path) -> list[Path]:
    """The four figures, and one confusion figure per near-twin group with two or more
    tested objects (:mod:`haptic_drake.evaluation.groups`)."""
    from haptic_drake.evaluation.groups import group_figure_name, groups_in

    written = [atomic_write_bytes(out / name, draw(summary)) for name, draw in FIGURES.items()]
    for group, members in groups_in(summary["protocol"]["objects"]).items():
        written.append(atomic_write_bytes(out / group_figure_name(group),
                                          group_confusion(summary, members)))
    return written
