"""Every number docs/evaluation.md quotes from a committed run, section by section after
its "Summary" (which tests/evaluation/test_readme_numbers.py pins, as docs/tables.py's
tables are pinned by tests/test_doc_tables.py): each quoted figure is rebuilt here from
the file it comes from (docs/results/*/summary.json, run.json, open_set.json and the
sweeps' JSON; the paper's own numbers from haptic_drake/evaluation/paper.py), so that a
rerun that changes a number, or an edit that quotes another, fails until the two agree.

Numbers from no committed file (a profile, a wall time measured once outside run.json,
a geometry measured on a database, a run of an earlier revision) are not pinned here;
the doc says where each comes from.
"""

from __future__ import annotations

import json
import re
from decimal import Decimal
from functools import cache

import pytest

from haptic_drake.evaluation import paper
from tests.evaluation.test_readme_numbers import REPO, RESULTS, TOP, _cell, _doc, _g, _r, _top

BETAS = ("0.5", "0.6", "0.7", "0.8", "0.9", "0.95", "0.99")
CELLS = tuple(f"{m}+{e}+{lk}" for m in ("PN", "P", "triangle")
              for e in ("passive", "active", "infogain") for lk in ("votes", "naive_bayes"))
"""The 18 cells in the order the doc's tables list them."""

SECTIONS = (  # (name, heading it starts at, heading of the next section or None: the end)
    ("protocol", "## The protocol", "## Command and outputs"),
    ("command", "## Command and outputs", "## Noise: default and paper-matched"),
    ("noise", "## Noise: default and paper-matched", "## Results"),
    ("results", "## Results", "### Table III"),
    ("table3", "### Table III", "### Tables I and II"),
    ("tables12", "### Tables I and II", "### What we match"),
    ("match", "### What we match", "### Held-out poses"),
    ("heldout", "### Held-out poses", "### ycb20"),
    ("ycb20", "### ycb20", "### One approach for every object"),
    ("one approach", "### One approach for every object", "### The default setting"),
    ("default setting", "### The default setting", "### Noise sweep"),
    ("noise sweep", "### Noise sweep", "### Parameter sweep"),
    ("parameter sweep", "### Parameter sweep", "### Wall time"),
    ("wall time", "### Wall time", None),
)


@cache
def _sections() -> dict[str, str]:
    text = (REPO / "docs" / "evaluation.md").read_text()
    out = {}
    for name, start, end in SECTIONS:
        i = text.index(start)
        j = len(text) if end is None else text.index(end, i)
        out[name] = " ".join(text[i:j].split())
    return out


def _pctn(x: float) -> str:
    """An error % as the tables write it: 0, or the file's decimal (1.2, 15.25, 20)."""
    return "0" if x == 0 else f"{Decimal(str(x)).normalize():f}"


def _wall(run: str) -> float:
    return json.loads((RESULTS / run / "run.json").read_text())["wall_time_s"]


def _obj(run: str, label: str, obj: str, beta: str = TOP) -> dict:
    return _cell(run, label)["per_object"][obj][beta]


def _mug_wrong(run: str, label: str) -> list[int]:
    """Wrong decisions on the mug per beta, 0.5 .. 0.99."""
    return [_obj(run, label, "025_mug", b)["wrong"] for b in BETAS]


def _taken_for(run: str, label: str, obj: str, other: str) -> int:
    """Trials of ``obj`` decided as ``other`` at 0.99."""
    p = _doc(run)["protocol"]
    return _cell(run, label)["confusion_top"][p["objects"].index(obj)][
        p["known_objects"].index(other)]


def _span(values, digits: int) -> str:
    return f"{_r(min(values), digits)}-{_r(max(values), digits)}"


def _amo(t: dict) -> str:
    """avg (median), error %[, N outs], as the held-out and ycb20 tables write a cell."""
    outs = f", {t['budget_outs']} outs" if t["budget_outs"] else ""
    return f"{_r(t['avg'], 2)} ({t['median']:g}), {_pctn(t['error_pct'])} %{outs}"


def _mmma(t: dict) -> str:
    return f"{t['min']} / {t['max']} / {_r(t['avg'], 2)} / {t['median']:g}"


# --- The protocol ---------------------------------------------------------------------

def _protocol() -> list[str]:
    p = _doc("ring_paper_noise")["protocol"]
    n = p["trials_per_object"]
    assert p["seeds"] == list(range(n)) and len(p["objects"]) == 5
    betas = ", ".join(_g(b) for b in p["thresholds"])
    worst = max(s["max"] for s in paper.OVERALL.values())
    assert worst == paper.OVERALL[("P", "passive")]["max"]
    return [f"{len(_doc('ring_paper_noise')['cells'])} cells",
            f"each of the {len(p['objects'])} objects, {n} trials with seeds 0..{n - 1}",
            f"trained once per cell with seed {p['train_seed']}",
            f"beta in {{{betas}}}",
            f"**Budget**: {p['budget']} grasps (above the paper's worst case, {worst} for P+passive)"]


# --- Command and outputs --------------------------------------------------------------

def _command() -> list[str]:
    run = "ring_paper_noise"
    grasps = sum(c["all"][TOP]["avg"] * c["all"][TOP]["trials"] for c in _doc(run)["cells"])
    return [f"against {_r(1000 * _wall(run) / grasps, 2)} ms now"]


# --- Noise: default and paper-matched -------------------------------------------------

def _sweep_rows(run: str, kind: str) -> list[dict]:
    return _doc(run, f"sweep_{kind}.json")["rows"]


def _noise() -> list[str]:
    from haptic_drake.evaluation.sweeps import PAPER_MATCHED_NOISE, interpolate_level

    doc = _doc("sweep_match", "sweep_match.json")
    rows = {a: [r for r in doc["rows"] if r["axis"] == a] for a in ("position_mm", "normal_deg")}
    at = {r["position_mm"] for r in rows["normal_deg"]}
    assert len(at) == 1
    position = interpolate_level(rows["position_mm"], doc["targets"]["P+passive+votes"])
    normal = interpolate_level(rows["normal_deg"], doc["targets"]["PN+passive+votes"])
    base = _doc("ring_paper_noise")["protocol"]["base_config_yaml"]
    pn, p = _top("ring_paper_noise", "PN+passive+votes"), _top("ring_paper_noise", "P+passive+votes")
    ratios = [p["avg"] / doc["targets"]["P+passive+votes"],
              pn["avg"] / doc["targets"]["PN+passive+votes"]]
    assert doc["targets"]["P+passive+votes"] == paper.OVERALL[("P", "passive")]["avg"]
    assert doc["targets"]["PN+passive+votes"] == paper.OVERALL[("PN", "passive")]["avg"]
    noise = {k: float(re.search(rf"{k}: (\S+)", base).group(1)) for k in ("position_mm", "normal_deg")}
    assert noise == {"position_mm": PAPER_MATCHED_NOISE.position_mm,
                     "normal_deg": PAPER_MATCHED_NOISE.normal_deg}  # the committed runs' noise
    default = {k: re.search(rf"{k}: (\S+)", _doc("ring_default")["protocol"]["base_config_yaml"])
               .group(1) for k in ("position_mm", "normal_deg")}
    return [
        f"**default** ({_g(float(default['position_mm']))} mm per axis on positions, "
        f"{_g(float(default['normal_deg']))} deg per tangent axis on normals)",
        f"**paper-matched** ({_g(PAPER_MATCHED_NOISE.position_mm)} mm, "
        f"{_g(PAPER_MATCHED_NOISE.normal_deg)} deg; `--paper-noise`",
        f"(`docs/results/sweep_match/`, {doc['protocol']['trials_per_object']} trials per object",
        f"P+passive to the paper's {_r(doc['targets']['P+passive+votes'], 2)} grasps (Table III)",
        f"PN+passive to the paper's {_r(doc['targets']['PN+passive+votes'], 2)}",
        "| position mm | " + " | ".join(_g(r["value"]) for r in rows["position_mm"]) + " |",
        "| P+passive avg grasps | " + " | ".join(
            f"**{_r(r['avg'], 2)}**" if r["value"] == PAPER_MATCHED_NOISE.position_mm
            else _r(r["avg"], 2) for r in rows["position_mm"]) + " |",
        f"| normal deg (at {_g(at.pop())} mm) | "
        + " | ".join(_g(r["value"]) for r in rows["normal_deg"]) + " |",
        "| PN+passive avg grasps | " + " | ".join(_r(r["avg"], 2) for r in rows["normal_deg"]) + " |",
        f"Log-linear interpolation gives {_r(position, 2)} mm (rounded to "
        f"{_g(doc['matched_noise']['position_mm'])}) and {_r(normal, 2)} deg (rounded to "
        f"{_g(doc['matched_noise']['normal_deg'])})",
        f"stay at {_g(PAPER_MATCHED_NOISE.position_mm)} mm / {_g(PAPER_MATCHED_NOISE.normal_deg)} deg",
        f"the full protocol there measures {_r(p['avg'], 2)} and {_r(pn['avg'], 2)} grasps "
        f"(ratio {_r(ratios[0], 2)} and {_r(ratios[1], 2)} to the paper), so it is "
        f"{_span([100 * (x - 1) for x in ratios[::-1]], 0)} % harder",
    ]


# --- Results: the runs and their commands ---------------------------------------------

def _results() -> list[str]:
    p = _doc("ring_paper_noise")["protocol"]
    base = p["base_config_yaml"]
    got = {k: re.search(rf"{k}: (\S+)", base).group(1) for k in
           ("floor", "smoothing", "evidence_per_grasp")}
    return [
        f"All committed runs: {len(p['objects'])} objects x {p['trials_per_object']} trials per "
        f"cell, budget {p['budget']}, seeds 0..{len(p['seeds']) - 1}, key tables with seed "
        f"{p['train_seed']}",
        f"(vote `floor` {got['floor']}, naive-Bayes `smoothing` {got['smoothing']}, evidence per "
        f"grasp {got['evidence_per_grasp']};",
        f"(the policy databases, the default setting; {_r(_wall('open_set_policy_paper5_heldout'), 0)} s)",
        f"(the policy databases; {_r(_wall('open_set_policy_ycb20_heldout'), 0)} s)",
        f"({_doc('open_set_ycb20_heldout', 'open_set.json')['protocol']['trials_per_object']} "
        f"trials, budget {_doc('open_set_ycb20_heldout', 'open_set.json')['protocol']['budget']}: "
        f"{_r(_wall('open_set_ycb20_heldout') / 60, 1)} min with 2 workers)",
    ]


def _run_file(run: str) -> dict | None:
    for name in ("summary.json", "open_set.json", *(f"sweep_{k}.json" for k in
                                                   ("match", "noise", "params"))):
        if (RESULTS / run / name).exists():
            return _doc(run, name)
    return None


def _folder_rows() -> list[tuple[str, str]]:
    """The Results table's rows of one folder: (folder, command as the doc writes it)."""
    text = (REPO / "docs" / "evaluation.md").read_text()
    body = text[text.index("| folder | command |"):text.index("### Table III")]
    rows = re.findall(r"^\| `([\w]+)/` \| (.*) \|$", body, flags=re.M)
    assert len(rows) >= 20
    return rows


def _reproduce_rows() -> list[tuple[str, str]]:
    rows = _folder_rows()
    # pose_physics/ holds a benchmark's JSON (its command inside), not a reproduce run
    assert [run for run, _ in rows if _run_file(run) is None] == ["pose_physics"]
    return [(run, command) for run, command in rows if _run_file(run) is not None]


@pytest.mark.parametrize("run, command", _reproduce_rows(), ids=[r for r, _ in _reproduce_rows()])
def test_each_results_folder_ran_the_trials_and_budget_its_command_says(run, command):
    """The Results table gives each committed run's command: its --trials and --budget
    (the verb's defaults when not given: 100 and 500, with --open-set 25 and 60) are the
    run's, and so is its noise."""
    from haptic_drake.evaluation.open_set import OPEN_SET_BUDGET, OPEN_SET_TRIALS
    from haptic_drake.evaluation.protocol import DEFAULT_BUDGET, DEFAULT_TRIALS

    if command.startswith("the same with"):  # the row above's command with one flag more
        return
    doc = _run_file(run)
    open_set = "--open-set" in command
    trials = re.search(r"--trials (\d+)", command)
    budget = re.search(r"--budget (\d+)", command)
    want_trials = int(trials.group(1)) if trials else (OPEN_SET_TRIALS if open_set else DEFAULT_TRIALS)
    want_budget = int(budget.group(1)) if budget else (OPEN_SET_BUDGET if open_set else DEFAULT_BUDGET)
    assert doc["protocol"]["trials_per_object"] == want_trials, run
    assert doc["protocol"]["budget"] == want_budget, run
    assert ("--paper-noise" in command) == ("--noise-mm 12 --noise-deg 5.5" in doc["command"]), run


# --- Table III, Tables I and II -------------------------------------------------------

def _table3() -> list[str]:
    rows = []
    for label in CELLS:
        method, exploration, likelihood = label.split("+")
        theirs = paper.paper_overall(method, exploration, likelihood)
        d, m = _top("ring_default", label), _top("ring_paper_noise", label)
        shown = "-" if theirs is None else _mmma(theirs)
        ratio = "-" if theirs is None else _r(m["avg"] / theirs["avg"], 2)
        rows.append(f"| {label} | {shown} | {_mmma(d)} | {_pctn(d['error_pct'])} % | {_mmma(m)} | "
                    f"{_pctn(m['error_pct'])} % | {ratio} |")
    run = "ring_paper_noise"
    wrong = {(label, b): _cell(run, label)["all"][b]["wrong"] + _cell(run, label)["all"][b][
        "budget_outs"] for label in CELLS for b in BETAS}
    for run_ in ("ring_default", "ring_paper_noise"):  # "not one budget-out, not one wrong ..."
        for label in CELLS:
            if (run_, label) != (run, "PN+infogain+votes"):
                t = _top(run_, label)
                assert t["wrong"] == t["budget_outs"] == 0, (run_, label)
    trap = "PN+infogain+votes"
    n = _top(run, trap)
    assert {wrong[(trap, b)] for b in BETAS} == {n["wrong"]}  # "the same 14 at every beta"
    assert _taken_for(run, trap, "025_mug", "007_tuna_fish_can") == n["wrong"]
    assert "mug 4 % at beta 0.99" in paper.STATED_ERRORS["P+passive"]
    assert "mug about 15 %" in paper.STATED_ERRORS["P+active"]
    return [*rows,
            f"Grasps min / max / avg / median over the {_top(run, trap)['trials']} trials of each cell",
            f"PN+infogain+votes at the matched noise ({n['wrong']} of {n['trials']} wrong, all mugs "
            f"taken for the tuna can, the same {n['wrong']} at every beta)",
            "(its text: P+passive 4 % on the mug at 0.99, P+active about 15 % on the mug)"]


def _tables12() -> list[str]:
    cols = (("PN", "passive"), ("P", "passive"), ("PN", "active"), ("P", "active"))
    rows = []
    for obj in paper.PAPER_OBJECTS:
        cells = []
        for method, exploration in cols:
            o = _obj("ring_paper_noise", f"{method}+{exploration}+votes", obj)
            t = paper.PER_OBJECT[(method, exploration)][obj]
            cells.append(f"{_r(o['avg'], 2)} [{o['min']}-{o['max']}] "
                         f"({_r(t['avg'], 2)} [{t['min']}-{t['max']}])")
        rows.append(f"| {obj} | " + " | ".join(cells) + " |")
    return rows


# --- What we match, beat and miss -----------------------------------------------------

def _match() -> list[str]:
    run = "ring_paper_noise"
    avg = {(lb, o): _obj(run, lb, o)["avg"] for lb in
           ("PN+passive+votes", "PN+active+votes", "P+passive+votes", "P+active+votes")
           for o in paper.PAPER_OBJECTS}
    th = {(f"{m}+{e}+votes", o): paper.PER_OBJECT[(m, e)][o]["avg"]
          for m, e in paper.PER_OBJECT for o in paper.PAPER_OBJECTS}
    tot = {lb: _top(run, lb) for lb in CELLS}
    pp, pa = "PN+passive+votes", "PN+active+votes"

    def vs(lb: str, o: str, digits: int = 1) -> tuple[str, str]:
        return _r(avg[(lb, o)], digits), _r(th[(lb, o)], digits)

    tuna, mug, bowl, ball, brick = paper.PAPER_OBJECTS
    p_objs = [_obj(run, "P+passive+votes", o) for o in (tuna, ball)]
    saving = [100 * (1 - tot[f"{m}+{e}+naive_bayes"]["avg"] / tot[f"{m}+{e}+votes"]["avg"])
              for m in ("PN", "P") for e in ("passive", "active", "infogain")]
    within = [abs(avg[(pp, o)] - avg[(pa, o)]) / avg[(pp, o)] for o in (tuna, bowl)]
    assert max(within) < 0.05  # "PN's within 5 % on the tuna can and the bowl"
    assert max(abs(avg[("P+passive+votes", o)] - avg[("P+active+votes", o)])
               for o in (tuna, ball)) <= 0.1  # "P's ... agree within 0.1 grasp"
    assert max(avg[(pp, o)] for o in paper.PAPER_OBJECTS) == avg[(pp, ball)]  # the hardest
    for lb in ("PN+passive+votes", "PN+active+votes", "P+passive+votes", "P+active+votes"):
        assert _top("ring_default", lb)["error_pct"] == tot[lb]["error_pct"] == 0, lb
    tri = "triangle+passive"
    return [
        f"PN+passive and P+passive averages ({_r(tot[pp]['avg'] / paper.OVERALL[('PN', 'passive')]['avg'], 2)}"
        f" and {_r(tot['P+passive+votes']['avg'] / paper.OVERALL[('P', 'passive')]['avg'], 2)} x the paper's)",
        "tuna can {} (paper {}), mug {} ({}), baseball {} ({})".format(
            *vs(pp, tuna), *vs(pp, mug), *vs(pp, ball)),
        "the bowl is easier for us ({} vs {}) and the foam brick harder ({} vs {})".format(
            *vs(pp, bowl), *vs(pp, brick)),
        f"(PN+passive max {tot[pp]['max']} vs {paper.OVERALL[('PN', 'passive')]['max']}; "
        f"P+passive {tot['P+passive+votes']['max']} vs {paper.OVERALL[('P', 'passive')]['max']})",
        f"median ({tot['P+passive+votes']['median']:g}) above the paper's "
        f"({paper.OVERALL[('P', 'passive')]['median']:g})",
        f"need {min(t['min'] for t in p_objs)}-{max(t['max'] for t in p_objs)} grasps",
        f"(PN+active {_r(tot[pa]['avg'], 2)} vs {_r(paper.OVERALL[('PN', 'active')]['avg'], 2)}; "
        f"P+active {_r(tot['P+active+votes']['avg'], 2)} vs "
        f"{_r(paper.OVERALL[('P', 'active')]['avg'], 2)})",
        "(PN: mug {} -> {}, paper {} -> {}; brick {} -> {}, paper {} -> {})".format(
            _r(avg[(pp, mug)], 2), _r(avg[(pa, mug)], 2), _r(th[(pp, mug)], 2), _r(th[(pa, mug)], 2),
            _r(avg[(pp, brick)], 2), _r(avg[(pa, brick)], 2), _r(th[(pp, brick)], 2),
            _r(th[(pa, brick)], 2)),
        "(tuna can {} and {}, baseball {} vs {})".format(
            *(_r(avg[(lb, o)], 2) for o in (tuna, ball)
              for lb in ("P+passive+votes", "P+active+votes"))),
        "({} vs {}, {} vs {})".format(*(_r(avg[(lb, o)], 2) for o in (tuna, bowl) for lb in (pp, pa))),
        f"{_r(100 * (1 - avg[(pa, ball)] / avg[(pp, ball)]), 0)} % on the baseball "
        f"({_r(avg[(pp, ball)], 2)} vs {_r(avg[(pa, ball)], 2)})",
        f"(PN {_r(tot['PN+infogain+votes']['avg'], 2)} vs {_r(tot[pa]['avg'], 2)})",
        f"needs {_span(saving, 0)} % fewer grasps",
        f"(PN+passive {_r(tot['PN+passive+naive_bayes']['avg'], 2)} vs {_r(tot[pp]['avg'], 2)}, "
        f"P+passive {_r(tot['P+passive+naive_bayes']['avg'], 2)} vs "
        f"{_r(tot['P+passive+votes']['avg'], 2)})",
        f"default noise ({_r(_top('ring_default', tri + '+votes')['avg'], 1)} grasps) but lose to "
        f"PN at the matched noise ({_r(tot[tri + '+votes']['avg'], 1)} vs {_r(tot[pp]['avg'], 1)})",
        f"they are slow ({_r(_top('ring_default', tri + '+naive_bayes')['avg'], 1)} and "
        f"{_r(tot[tri + '+naive_bayes']['avg'], 1)} grasps)",
    ]


# --- Held-out poses -------------------------------------------------------------------

HELDOUT_COLUMNS = ("ring_default", "heldout_default", "heldout_ring_only", "heldout_paper_noise")


def _heldout() -> list[str]:
    rows = [f"| {label} | " + " | ".join(_amo(_top(run, label)) for run in HELDOUT_COLUMNS) + " |"
            for label in CELLS]
    test = _doc("heldout_default")["protocol"]["test"]
    rows.append(f"`data/{test['name']}`: {test['grasps'] // 5} grasps per object")
    paper_cells = ("PN+passive+votes", "PN+active+votes", "P+passive+votes", "P+active+votes")
    more = [_top("heldout_default", lb)["avg"] - _top("ring_default", lb)["avg"] for lb in paper_cells]
    err = [_top("heldout_default", lb)["error_pct"] for lb in paper_cells]
    ring_only = {lb: _top("heldout_ring_only", lb)["error_pct"] for lb in paper_cells}
    default = {lb: _top("heldout_default", lb)["error_pct"] for lb in paper_cells}
    tri = {lb: _mug_wrong("heldout_default", lb) for lb in
           ("triangle+active+votes", "triangle+infogain+votes")}
    assert tri["triangle+active+votes"] == tri["triangle+infogain+votes"]  # "the same 56"
    t = tri["triangle+active+votes"]
    assert len(set(t[:4])) == 1 and t[-1] == 0
    ring_trap = _mug_wrong("ring_paper_noise", "PN+infogain+votes")
    assert len(set(ring_trap)) == 1 and _mug_wrong("ring_paper_noise", "PN+passive+votes")[-1] == 0
    hp = "heldout_paper_noise"
    act, tri_act = _mug_wrong(hp, "PN+active+votes"), _mug_wrong(hp, "triangle+active+votes")
    assert act[4] == act[5] and len(set(tri_act[:6])) == 1
    assert _taken_for(hp, "PN+active+votes", "025_mug", "007_tuna_fish_can") == act[-1]
    only = _mug_wrong("heldout_ring_only", "PN+active+votes")
    mug = _obj(hp, "P+passive+votes", "025_mug")
    assert mug["correct"] == 0  # "wrong on every mug trial"
    nb_errors = [_top(run, lb)["error_pct"] for run in HELDOUT_COLUMNS[1:] for lb in CELLS
                 if lb.endswith("naive_bayes")]
    assert set(nb_errors) == {0.0}  # "0 % error at 0.99 in every held-out cell"
    early = _mug_wrong("heldout_default", "PN+passive+naive_bayes")
    assert early[BETAS.index("0.9"):] == [0, 0, 0]  # "none from 0.9"
    nb_hp = {lb: _top(hp, lb)["avg"] for lb in CELLS}
    assert min(nb_hp, key=nb_hp.get) == "PN+infogain+naive_bayes"  # "the fewest grasps"
    return [
        *rows,
        f"need {_span(more, 1)} more grasps and err on {_g(min(err))}-{_g(max(err))} % of the trials",
        f"(PN+active {_g(ring_only['PN+active+votes'])} -> {_g(default['PN+active+votes'])} %, "
        f"PN+passive {_g(ring_only['PN+passive+votes'])} -> {_g(default['PN+passive+votes'])} %, "
        f"P+passive {_g(ring_only['P+passive+votes'])} -> {_r(default['P+passive+votes'], 1)} %)",
        f"take the same {t[0]} of 100 mugs for the tuna can at beta 0.5-0.8 ({t[4]} at 0.9, "
        f"{t[5]} at 0.95), confidently, but escape it by 0.99 ({_g(t[6])} %;",
        f"PN+infogain+votes takes the same {ring_trap[-1]} of 100 mugs for the tuna can at every beta",
        f"PN+active+votes takes {act[-1]} mugs for the tuna can at 0.99 ({act[4]} at 0.9-0.95) "
        f"against PN+passive's {_mug_wrong(hp, 'PN+passive+votes')[-1]}, and triangle+active+votes "
        f"{tri_act[0]} at every beta up to 0.95 ({tri_act[-1]} at 0.99)",
        f"PN+active+votes takes {min(only[:6])}-{max(only[:6])} of the 100 held-out mugs for the "
        f"tuna can at beta 0.5-0.95 ({only[-1]} at 0.99)",
        f"({_obj('heldout_ring_only', 'triangle+infogain+votes', '025_mug')['wrong']} in the "
        "committed run at 0.01)",
        f"({_taken_for(hp, 'P+passive+votes', '025_mug', '007_tuna_fish_can')} taken for the "
        f"tuna can, {mug['budget_outs']} budget-outs; {_g(_top(hp, 'P+passive+votes')['error_pct'])}"
        f" % error, {_r(_top(hp, 'P+passive+votes')['avg'], 1)} grasps on average)",
        f"{early[0]} of 100 wrong at 0.5 for PN+passive, none from 0.9",
        f"fewest grasps at the matched noise ({_r(nb_hp['PN+infogain+naive_bayes'], 2)}; "
        f"PN+passive {_r(nb_hp['PN+passive+naive_bayes'], 2)})",
    ]


# --- ycb20 ----------------------------------------------------------------------------

YCB20 = ("ycb20_heldout_default", "ycb20_heldout_3mm_10deg", "ycb20_heldout_paper_noise")
CAN = "002_master_chef_can"


def _nineteen(run: str, label: str) -> tuple[float, float]:
    """Average grasps and error % over the 19 objects other than the master chef can."""
    st = [_top(run, label, o) for o in _doc(run)["protocol"]["objects"] if o != CAN]
    n = sum(s["trials"] for s in st)
    return (sum(s["avg"] * s["trials"] for s in st) / n,
            100 * sum(s["wrong"] + s["budget_outs"] for s in st) / n)


def _ycb20() -> list[str]:
    rows = []
    for label in CELLS:
        cells = []
        for run in YCB20:
            avg, err = _nineteen(run, label)
            cells.append(f"{_amo(_top(run, label))} / {_r(avg, 2)}, {_r(err, 1)} %")
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    trials = [_doc(r)["protocol"]["trials_per_object"] for r in YCB20]
    p_votes = [_nineteen(r, f"P+{e}+votes")[1] for r in YCB20[:2]
               for e in ("passive", "active", "infogain")]
    pn_nb = [[_nineteen(r, f"PN+{e}+naive_bayes") for e in ("passive", "active", "infogain")]
             for r in YCB20]
    assert all(err == 0 for level in pn_nb for _, err in level)  # "0 % error on the 19"
    for run in YCB20[:2]:  # naive_bayes "wrong on no object but the can"
        for label in CELLS:
            if label.endswith("naive_bayes"):
                assert _nineteen(run, label)[1] == 0, (run, label)
    hard = [_nineteen(YCB20[2], lb)[1] for lb in CELLS if not lb.startswith("PN+")]
    pn_votes = [_nineteen(YCB20[2], f"PN+{e}+votes")[1] for e in ("passive", "active", "infogain")]
    for e in ("passive", "active", "infogain"):  # "the whole foam brick ... the whole tomato soup can"
        for obj, other in (("061_foam_brick", "057_racquetball"), ("005_tomato_soup_can", "055_baseball")):
            assert _taken_for(YCB20[2], f"PN+{e}+votes", obj, other) == trials[2], (e, obj)
    minutes = _wall(YCB20[2]) / 60
    p0 = _doc(YCB20[0])["protocol"]
    held_out = p0["test"]["grasps"] // len(p0["objects"])
    return [
        f"({held_out} held-out grasps per object",
        f"`data/{p0['train'][0]['name']}` ({len(p0['objects'])} objects x "
        f"{p0['train'][0]['grasps'] // len(p0['objects'])} yaws;",
        f"(3 mm, 10 deg; {trials[1]} trials per object)",
        f"(12 mm, 5.5 deg; {trials[2]} trials per object: even so the run took {_r(minutes, 0)} min)",
        f"| cell | default (2 mm, 5 deg), {trials[0]} trials | 3 mm, 10 deg, {trials[1]} trials | "
        f"paper-matched (12 mm, 5.5 deg), {trials[2]} trials |",
        *rows,
        f"the vote ratio of P errs on {_span(p_votes, 0)} % of the other trials",
        "0 % error on the 19 at all three levels, {} grasps at the default noise, {} at 3 mm / "
        "10 deg and {} at the paper-matched noise".format(
            *(_span([avg for avg, _ in level], 1) for level in pn_nb)),
        f"on {_span(hard, 0)} % of the other 19 objects' trials",
        f"PN+votes errs on {_span(pn_votes, 1)} %: the whole foam brick taken for the racquetball "
        "and the whole tomato soup can (67 mm) for the baseball",
    ]


# --- One approach for every object ----------------------------------------------------

def _fingers() -> list[str]:
    """The sentence under the fingers-per-action table (docs/tables.py writes the table
    from the same database)."""
    import numpy as np

    from haptic_drake.data import load

    db = load(REPO / "data" / "grasps_ycb20_ring120x3.npz", check=False)
    fingers = db.valid.sum(axis=1)
    names = [a["name"] if isinstance(a, dict) else str(a) for a in db.metadata["actions"]]
    brick = np.asarray(db.rows_of("061_foam_brick"))
    tripod = brick[db.action_index[brick] == names.index("tripod")]
    shares = [_r(100 * float(np.mean(x)), 1) for x in (fingers == 3, fingers == 2, fingers < 2)]
    return ["all: {} % three-finger, {} % two-finger, {} % fewer".format(*shares),
            f"({_r(100 * float(np.mean(fingers[tripod] < 3)), 0)} % of its tripod grasps with "
            "fewer than three)"]


def _one_approach() -> list[str]:
    pol, hap = "policy_ycb20_heldout_default", "policy_ycb20_heldout_haptic"
    best = "PN+height+joints+weight+infogain+naive_bayes"
    pn = _top(pol, "PN+infogain+naive_bayes")
    orange = _obj(pol, "PN+infogain+naive_bayes", "017_orange")
    wrong = {o: _obj(pol, "PN+infogain+naive_bayes", o)["wrong"]
             for o in _doc(pol)["protocol"]["objects"]}
    assert wrong["017_orange"] > sum(wrong.values()) / 2  # "nearly all of it the orange"
    assert _taken_for(pol, "PN+infogain+naive_bayes", "017_orange", "055_baseball") == orange["wrong"]
    hj = "PN+height+joints+infogain+naive_bayes"
    over = {o: _obj(pol, hj, o)["error_pct"] for o in _doc(pol)["protocol"]["objects"]}
    assert [o for o, e in over.items() if e > 0] == ["057_racquetball", "056_tennis_ball"]
    t = _top(hap, best)
    fam, hfam = "policy_ycb20_heldout_families", "policy_ycb20_heldout_haptic_families"
    fp = _doc(fam)["protocol"]
    assert fp["trials_per_object"] == _doc(hfam)["protocol"]["trials_per_object"] == 20
    assert fp["budget"] == _doc(hfam)["protocol"]["budget"] == 100
    joints, weight = _top(fam, "joints+infogain+naive_bayes"), _top(hfam, "weight+infogain+naive_bayes")
    pnw = _top(hfam, "PN+weight+infogain+naive_bayes")
    five = _top("policy_heldout_haptic", best)
    for run, outs in (("policy_ring_default", 1), ("policy_heldout_default", 0)):
        # "every mug trial taken for the tuna can, but for one budget-out on the ring test"
        mug = _top(run, "P+passive+votes", "025_mug")
        assert mug["budget_outs"] == outs, run
        assert _taken_for(run, "P+passive+votes", "025_mug", "007_tuna_fish_can") == mug["trials"] - outs
        assert _top(run, "P+passive+votes")["error_pct"] == 20, run
    p = _doc(hap)["protocol"]
    (ring,), held = p["train"], p["test"]
    yaws = int(ring["pose_set"].split(":")[1])
    assert ring["grasps"] == yaws * 3 * len(p["objects"]) and len(p["objects"]) == 20
    return [
        f"The ycb20 ring is {yaws} yaws ({_g(360 / yaws)} deg) x 3 actions, {ring['grasps']:,} grasps",
        f"the held-out set {held['grasps'] // (3 * len(p['objects']))} off-grid yaws x 3 actions per "
        f"object ({held['grasps']:,} grasps",
        *_fingers(),
        f"PN with infogain and naive Bayes needs {_r(pn['avg'], 2)} grasps at "
        f"{_pctn(pn['error_pct'])} % error",
        f"the orange taken for the baseball ({_g(orange['error_pct'])} % of its trials)",
        f"PN+height+joints+infogain+naive_bayes, {_r(_top(pol, hj)['avg'], 2)} grasps at "
        f"{_pctn(_top(pol, hj)['error_pct'])} % error (the racquetball "
        f"{_g(over['057_racquetball'])} %, the tennis ball {_g(over['056_tennis_ball'])} %); the baseball and the orange still need "
        f"{_r(_obj(pol, hj, '055_baseball')['avg'], 1)} and {_r(_obj(pol, hj, '017_orange')['avg'], 1)}",
        f"needs {_r(t['avg'], 2)} grasps at {_g(t['error_pct'])} % error, the baseball "
        f"{_r(_obj(hap, best, '055_baseball')['avg'], 1)} and the orange "
        f"{_r(_obj(hap, best, '017_orange')['avg'], 1)}",
        "(`policy_ycb20_heldout_paper_noise`, "
        f"{_doc('policy_ycb20_heldout_paper_noise')['protocol']['trials_per_object']} trials per object",
        f"the default cell at that noise needs "
        f"{_r(_top('policy_ycb20_heldout_haptic_paper_noise', best)['avg'], 2)} grasps",
        f"alone the joints come closest ({_r(joints['avg'], 2)} grasps, {_pctn(joints['error_pct'])} %)",
        f"the weight alone {_r(weight['avg'], 0)} grasps at {_r(weight['error_pct'], 0)} %",
        f"PN+weight {_r(pnw['avg'], 2)} grasps at {_pctn(pnw['error_pct'])} %",
        f"(P+passive+votes errs on {_g(_top('policy_heldout_default', 'P+passive+votes')['error_pct'])}"
        " % of the trials",
        f"needs {_r(five['avg'], 2)} grasps on the paper's five (`policy_heldout_haptic`)",
    ]


# --- The default setting --------------------------------------------------------------

def _default_setting() -> list[str]:
    from haptic_drake.scenario import DEFAULT_EXPLORATION, DEFAULT_LIKELIHOOD, DEFAULT_METHOD

    choice = _doc("policy_ycb20_heldout_choice")
    best = min(choice["cells"], key=lambda c: (c["all"][TOP]["avg"], c["all"][TOP]["error_pct"]))
    assert best["label"] == f"{DEFAULT_METHOD}+{DEFAULT_EXPLORATION}+{DEFAULT_LIKELIHOOD}"
    least = min(choice["cells"], key=lambda c: (c["all"][TOP]["error_pct"], c["all"][TOP]["avg"]))
    t = _top("policy_ycb20_heldout_haptic", best["label"])
    p = choice["protocol"]
    return [f"({p['trials_per_object']} trials per object, 2 mm / 5 deg, beta 0.99;",
            f"needs the fewest grasps ({_r(best['all'][TOP]['avg'], 2)}, at "
            f"{_g(best['all'][TOP]['error_pct'])} % error; the lowest error, "
            f"{_g(least['all'][TOP]['error_pct'])} %, is {least['method']}' at "
            f"{_r(least['all'][TOP]['avg'], 2)} grasps)",
            f"with {_doc('policy_ycb20_heldout_haptic')['protocol']['trials_per_object']} trials per "
            f"object (`policy_ycb20_heldout_haptic`, docs/haptics.md, \"What the families give\") "
            f"it needs {_r(t['avg'], 2)} grasps at {_r(t['error_pct'], 2)} % error"]


# --- Noise sweep, parameter sweep -----------------------------------------------------

def _row(rows: list[dict], axis: str, value: float, method: str, likelihood: str) -> dict:
    return next(r for r in rows if r["axis"] == axis and r["value"] == value
                and r["method"] == method and r["likelihood"] == likelihood)


def _noise_sweep() -> list[str]:
    rows = _sweep_rows("sweep_noise_heldout", "noise")
    pos = sorted({r["value"] for r in rows if r["axis"] == "position_mm"})
    deg = sorted({r["value"] for r in rows if r["axis"] == "normal_deg"})
    lo, hi = pos[0], pos[-1]

    def ends(axis, a, b, method, likelihood, key, digits):
        x, y = (_row(rows, axis, v, method, likelihood)[key] for v in (a, b))
        return (_r(x, digits), _r(y, digits)) if key == "avg" else (_g(x), _g(y))

    p = "position_mm"
    n = "normal_deg"
    assert all(r["error_pct"] == 0 for r in rows if r["likelihood"] == "naive_bayes")
    assert all(r["axis"] == n or r["normal_deg"] == 5 for r in rows)
    assert all(r["axis"] == p or r["position_mm"] == 2 for r in rows)
    return [
        f"(held-out, passive, "
        f"{_doc('sweep_noise_heldout', 'sweep_noise.json')['protocol']['trials_per_object']} "
        "trials per object)",
        "position noise " + ", ".join(_g(v) for v in pos[:-1]) + f", {_g(pos[-1])} mm (normals at 5 "
        "deg) and normal noise " + ", ".join(_g(v) for v in deg[:-1]) + f", {_g(deg[-1])} deg",
        "(P+votes {} -> {} grasps from {} to {} mm, PN+votes {} -> {}, PN+naive_bayes {} -> {})".format(
            *ends(p, lo, hi, "P", "votes", "avg", 1), _g(lo), _g(hi),
            *ends(p, lo, hi, "PN", "votes", "avg", 1), *ends(p, lo, hi, "PN", "naive_bayes", "avg", 1)),
        "(P {} -> {} %, with {} budget-outs at {} mm; triangle {} -> {} %; PN {} -> {} %)".format(
            *ends(p, lo, hi, "P", "votes", "error_pct", 1),
            _row(rows, p, hi, "P", "votes")["budget_outs"], _g(hi),
            *ends(p, lo, hi, "triangle", "votes", "error_pct", 1),
            *ends(p, lo, hi, "PN", "votes", "error_pct", 1)),
        "(votes {} -> {} grasps from {} to {} deg, error {} -> {} %; naive_bayes {} -> {}, 0 %)".format(
            *ends(n, deg[0], deg[-1], "PN", "votes", "avg", 1), _g(deg[0]), _g(deg[-1]),
            *ends(n, deg[0], deg[-1], "PN", "votes", "error_pct", 1),
            *ends(n, deg[0], deg[-1], "PN", "naive_bayes", "avg", 1)),
    ]


def _params() -> list[str]:
    d, m = _sweep_rows("sweep_params_heldout", "params"), _sweep_rows("sweep_params_heldout_paper_noise",
                                                                      "params")

    def avgs(rows, axis, method, likelihood, values=None) -> list[float]:
        return [r["avg"] for r in rows if r["axis"] == axis and r["method"] == method
                and r["likelihood"] == likelihood and (values is None or r["value"] in values)]

    def one(rows, axis, value, method, likelihood, key="avg", digits=2) -> str:
        x = _row(rows, axis, value, method, likelihood)[key]
        return _r(x, digits) if key == "avg" else _g(x)

    ds, an, fl, sm, ev = "distance_step_mm", "angle_step_deg", "floor", "smoothing", "evidence_per_grasp"
    p_err = {v: one(d, ds, v, "P", "votes", "error_pct") for v in (2, 3, 4, 6, 8)}
    assert p_err[3] == p_err[4]
    assert {r["error_pct"] for r in m if r["axis"] == ds and r["method"] == "P"
            and r["likelihood"] == "votes"} == {20.0}
    fewer = [100 * (1 - x / _row(m, an, 12, "PN", "naive_bayes")["avg"])
             for x in avgs(m, an, "PN", "naive_bayes", (6, 9))]
    close = [abs(_row(rows, fl, 0.0001, meth, "votes")["avg"] - _row(rows, fl, 0.001, meth, "votes")["avg"])
             for rows in (d, m) for meth in ("PN", "P")]
    assert max(close) <= 0.15
    for rows in (d, m):
        for meth in ("PN", "P"):
            assert (_row(rows, fl, 0.0001, meth, "votes")["error_pct"]
                    == _row(rows, fl, 0.001, meth, "votes")["error_pct"])
    assert all(r["error_pct"] == 0 for rows in (d, m) for r in rows if r["axis"] == sm)
    ev1 = [r["error_pct"] for rows in (d, m) for r in rows if r["axis"] == ev and r["value"] == 1]
    p_ev = _row(d, ev, 0.5, "P", "naive_bayes")
    assert p_ev["wrong"] + p_ev["budget_outs"] == 1  # "one trial"
    trials = {_doc(r, "sweep_params.json")["protocol"]["trials_per_object"]
              for r in ("sweep_params_heldout", "sweep_params_heldout_paper_noise")}
    assert len(trials) == 1
    return [
        f"(held-out, PN and P passive, {trials.pop()} trials per object)",
        f"votes: flat (PN {_span(avgs(d, ds, 'PN', 'votes'), 2)} grasps and P "
        f"{_span(avgs(d, ds, 'P', 'votes'), 2)} at the default noise, P "
        f"{_span(avgs(m, ds, 'P', 'votes'), 2)} at the matched)",
        f"P+votes errs {p_err[2]} % at 2 mm, {p_err[3]} % at 3-4, {p_err[6]} % at 6, {p_err[8]} % at 8 "
        "(default noise), 20 % at every step at the matched noise",
        f"naive_bayes: flat (PN {_span(avgs(d, ds, 'PN', 'naive_bayes'), 2)} grasps at the default "
        f"noise, {_span(avgs(m, ds, 'PN', 'naive_bayes'), 2)} at the matched)",
        f"votes: flat at the default noise ({_span(avgs(d, an, 'PN', 'votes'), 2)} grasps); at the "
        f"matched noise 6-9 deg slightly fewer ({_span(avgs(m, an, 'PN', 'votes', (6, 9)), 2)} vs "
        f"{one(m, an, 12, 'PN', 'votes')}), 18-24 deg more "
        f"({_span(avgs(m, an, 'PN', 'votes', (18, 24)), 2)})",
        f"naive_bayes: 6-9 deg {_r(min(fewer), 0)} % fewer at the matched noise "
        f"({_span(avgs(m, an, 'PN', 'naive_bayes', (6, 9)), 2)} vs {one(m, an, 12, 'PN', 'naive_bayes')})"
        f" but none fewer at the default ({_span(avgs(d, an, 'PN', 'naive_bayes', (6, 9, 12)), 2)} vs "
        f"{one(d, an, 12, 'PN', 'naive_bayes')}), 18-24 deg more at the matched "
        f"({_span(avgs(m, an, 'PN', 'naive_bayes', (18, 24)), 2)})",
        f"(PN {one(d, fl, 0.001, 'PN', 'votes')} vs {one(d, fl, 0.01, 'PN', 'votes')} grasps at the "
        f"default noise, {one(m, fl, 0.001, 'PN', 'votes')} vs {one(m, fl, 0.01, 'PN', 'votes')} at "
        f"the matched; P {one(d, fl, 0.001, 'P', 'votes')} vs {one(d, fl, 0.01, 'P', 'votes')} and "
        f"{one(m, fl, 0.001, 'P', 'votes')} vs {one(m, fl, 0.01, 'P', 'votes')})",
        f"PN errs twice as often at the default noise ({one(d, fl, 0.001, 'PN', 'votes', 'error_pct')} "
        f"vs {one(d, fl, 0.01, 'PN', 'votes', 'error_pct')} %; P "
        f"{one(d, fl, 0.001, 'P', 'votes', 'error_pct')} % at both)",
        f"(0.1: PN {one(d, fl, 0.1, 'PN', 'votes')} and {one(m, fl, 0.1, 'PN', 'votes')} grasps)",
        "PN " + ", ".join(f"{one(d, sm, v, 'PN', 'naive_bayes')} ({_g(v)})" for v in (10, 1, 0.1, 0.01, 0.001))
        + " at the default noise, " + ", ".join(one(m, sm, v, "PN", "naive_bayes")
                                                for v in (10, 1, 0.1, 0.01, 0.001)) + " at the matched",
        f"P {one(d, sm, 1, 'P', 'naive_bayes')} -> {one(d, sm, 0.01, 'P', 'naive_bayes')} (default) and "
        f"{one(m, sm, 1, 'P', 'naive_bayes')} -> {one(m, sm, 0.01, 'P', 'naive_bayes')} (matched) from 1 to 0.01",
        f"(PN {one(d, ev, 0.5, 'PN', 'naive_bayes')} vs {one(d, ev, 0.25, 'PN', 'naive_bayes')} at the "
        f"default noise, {one(m, ev, 0.5, 'PN', 'naive_bayes')} vs {one(m, ev, 0.25, 'PN', 'naive_bayes')}"
        f" at the matched) but P errs ({_g(p_ev['error_pct'])} %, one trial, at the default noise); "
        f"1 errs {_g(min(ev1))}-{_g(max(ev1))} %",
        f"(0.001: PN {one(d, sm, 0.001, 'PN', 'naive_bayes')} vs {one(d, sm, 0.01, 'PN', 'naive_bayes')} "
        f"grasps at the default noise, {one(m, sm, 0.001, 'PN', 'naive_bayes')} vs "
        f"{one(m, sm, 0.01, 'PN', 'naive_bayes')} at the matched, both 0 %)",
        f"(PN errs {one(d, fl, 0.001, 'PN', 'votes', 'error_pct')} % at 0.001 against "
        f"{one(d, fl, 0.01, 'PN', 'votes', 'error_pct')} % at 0.01, default noise)",
    ]


# --- Wall time ------------------------------------------------------------------------

def _wall_time() -> list[str]:
    grasps = {run: sum(c["all"][TOP]["avg"] * c["all"][TOP]["trials"] for c in _doc(run)["cells"])
              for run in ("ring_default", "ring_paper_noise")}
    ratio = grasps["ring_paper_noise"] / grasps["ring_default"]
    return [
        f"takes {_r(_wall('ring_default'), 1)} s at the default noise",
        f"and {_r(_wall('ring_paper_noise'), 1)} s at the paper-matched noise",
        f"{_r(ratio, 1)} times the grasps",
        f"took {_r(_wall(YCB20[0]), 0)} s at the default noise "
        f"({_doc(YCB20[0])['protocol']['trials_per_object']} trials), {_r(_wall(YCB20[1]), 0)} s at "
        f"3 mm / 10 deg ({_doc(YCB20[1])['protocol']['trials_per_object']} trials) and "
        f"{_r(_wall(YCB20[2]), 0)} s at the paper-matched noise "
        f"({_doc(YCB20[2])['protocol']['trials_per_object']} trials)",
    ]


EXPECTED = {"protocol": _protocol, "command": _command, "noise": _noise, "results": _results,
            "table3": _table3, "tables12": _tables12, "match": _match, "heldout": _heldout,
            "ycb20": _ycb20, "one approach": _one_approach, "default setting": _default_setting,
            "noise sweep": _noise_sweep, "parameter sweep": _params, "wall time": _wall_time}


@pytest.mark.parametrize("section", list(EXPECTED))
def test_every_number_the_section_quotes_is_its_committed_runs(section):
    text = _sections()[section]
    missing = [want for want in EXPECTED[section]() if " ".join(want.split()) not in text]
    assert not missing, f"docs/evaluation.md's {section!r} section should say: {missing}"


def test_every_section_is_pinned():
    """A new section of docs/evaluation.md gets its numbers pinned here (or in
    test_readme_numbers.py, the Summary)."""
    text = (REPO / "docs" / "evaluation.md").read_text()
    headings = re.findall(r"^#{2,3} .+$", text, flags=re.M)
    covered = {start for _, start, _ in SECTIONS}
    summary = [h for h in headings if h.startswith("## Summary")]
    assert [h for h in headings[headings.index(summary[0]) + 1:]
            if not any(h.startswith(c) for c in covered)] == []
