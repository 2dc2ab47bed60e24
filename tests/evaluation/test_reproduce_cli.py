"""``haptic-drake reproduce``: every file written, the same command gives the same
summary.json (whatever the worker count), bad input is one line and writes nothing."""

from __future__ import annotations

import contextlib
import csv
import io
import json
from pathlib import Path

import pytest

from haptic_drake.cli import build_parser, main
from haptic_drake.cli.reproduce import options
from haptic_drake.evaluation.plots import FIGURES
from haptic_drake.evaluation.report import PAPER_TABLES
from haptic_drake.evaluation.run import reproduce

RING = str(Path(__file__).resolve().parents[2] / "data" / "grasps_ring360.npz")
SMALL = ["reproduce", "--train", RING, "--test", "ring", "--methods", "P",
         "--likelihoods", "votes", "--objects", "mug", "bowl", "--trials", "2",
         "--noise-mm", "6", "--no-progress"]
FILES = {"summary.json", "run.json", "table3_methods.csv", "errors.csv",
         "grasps_per_threshold.csv", *PAPER_TABLES.values(), *FIGURES}


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """The small protocol's folder (its run in ``a``) and what it printed."""
    out = tmp_path_factory.mktemp("small")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main([*SMALL, "--out", str(out / "a")]) == 0
    return out, printed.getvalue()


def test_a_small_protocol_writes_every_file(small_run):
    a = small_run[0] / "a"
    assert {p.name for p in a.iterdir()} == FILES
    summary = json.loads((a / "summary.json").read_text())
    assert [c["label"] for c in summary["cells"]] == ["P+passive+votes", "P+active+votes",
                                                      "P+infogain+votes"]
    assert summary["protocol"]["seeds"] == [0, 1]
    assert summary["protocol"]["objects"] == ["025_mug", "024_bowl"]
    assert "position_mm: 6.0" in summary["protocol"]["base_config_yaml"]
    assert summary["versions"]["drake"] == "1.51.1"
    assert len(summary["protocol"]["train"][0]["sha256"]) == 64
    assert summary["command"].startswith("haptic-drake reproduce --trials 2 --test ring")
    rows = list(csv.reader((a / "table3_methods.csv").open()))
    assert rows[0][:4] == ["method", "exploration", "likelihood", "trials"]
    assert rows[1][:4] == ["P", "passive", "votes", "4"] and rows[1][-4] == "30.8"  # paper avg
    table1 = list(csv.reader((a / "table1_passive.csv").open()))
    assert [r[0] for r in table1[1:]] == ["025_mug", "024_bowl", "all"]
    for name in FIGURES:
        data = (a / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) < 200_000


def test_the_same_command_gives_the_same_summary_with_any_worker_count(small_run):
    """Two spawned workers (figures skipped: they do not enter summary.json)."""
    folder = small_run[0]
    reproduce(options(build_parser().parse_args(SMALL)), folder / "b", workers=2,
              progress=False, figures=False)
    assert (folder / "b" / "summary.json").read_bytes() == \
        (folder / "a" / "summary.json").read_bytes()


def test_the_terminal_shows_table3_beside_the_paper(small_run):
    printed = small_run[1]
    assert "Table III at beta 0.99" in printed and "ours/paper" in printed
    assert "P+passive+votes" in printed and "30.80" in printed  # the paper's avg
    assert "(not in the paper)" in printed  # infogain


def test_a_sweep_writes_its_table_and_figure(tmp_path, capsys):
    out = tmp_path / "sweep"
    argv = [a for a in SMALL if a != "bowl"]
    argv[argv.index("--trials") + 1] = "1"
    assert main([*argv, "--explorations", "passive", "--sweep", "noise", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "sweep_noise.csv").open()))
    assert {r["axis"] for r in rows} == {"position_mm", "normal_deg"}
    assert len([r for r in rows if r["axis"] == "position_mm"]) >= 4
    assert len([r for r in rows if r["axis"] == "normal_deg"]) >= 4
    assert (out / "sweep_noise.png").read_bytes().startswith(b"\x89PNG")
    assert json.loads((out / "sweep_noise.json").read_text())["kind"] == "noise"


def _bad(capsys, argv: list[str], *words: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("haptic-drake: error: ") and err.count("\n") == 1, err
    for word in words:
        assert word in err, (word, err)


@pytest.mark.parametrize("extra, words", [
    (["--workers", "0"], ["workers"]),
    (["--trials", "0"], ["trials"]),
    (["--budget", "0"], ["budget"]),
    (["--methods", "PPF"], ["PPF", "PN"]),
    (["--explorations", "greedy"], ["greedy", "infogain"]),
    (["--objects", "teapot"], ["teapot"]),
    (["--noise-mm", "-1"], ["position_mm"]),
    (["--paper-noise", "--noise-deg", "3"], ["--paper-noise"]),
    (["--test", "missing.npz"], ["missing.npz"]),
])
def test_bad_input_is_one_line_and_writes_nothing(capsys, tmp_path, extra, words):
    out = tmp_path / "never"
    _bad(capsys, [*SMALL, "--out", str(out), *extra], *words)
    assert not out.exists()


def test_an_output_path_that_is_a_file_is_refused_before_any_work(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    _bad(capsys, [*SMALL, "--out", str(blocker)], str(blocker))
    _bad(capsys, [*SMALL, "--out", str(blocker / "sub")], "is a file")
    assert blocker.read_text() == "x"


def test_open_set_writes_its_files_and_records_the_command(tmp_path, capsys):
    from haptic_drake.evaluation.open_set import FILES as OPEN_SET_FILES

    out = tmp_path / "open"
    assert main(["reproduce", "--open-set", "--train", RING, "--test", "ring", "--objects",
                 "mug", "--likelihoods", "naive_bayes", "--trials", "2", "--budget", "12",
                 "--no-progress", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "PN+passive+naive_bayes: left-out rejected" in printed and "025_mug" in printed
    assert {p.name for p in out.iterdir()} == {*OPEN_SET_FILES, "run.json"}
    doc = json.loads((out / "open_set.json").read_text())
    assert doc["command"].startswith("haptic-drake reproduce --open-set --trials 2 --test ring")
    assert doc["protocol"]["objects"] == ["025_mug"] and len(doc["protocol"]["known_objects"]) == 5
    # the same folder takes the next open-set run; the closed-set protocol refuses the option
    assert main(["reproduce", "--open-set", "--train", RING, "--objects", "mug", "--likelihoods",
                 "naive_bayes", "--trials", "1", "--budget", "5", "--no-progress",
                 "--out", str(out)]) == 0
    config = tmp_path / "on.yaml"
    config.write_text("open_set: {enabled: true}\n")
    assert main(["reproduce", "--config", str(config), "--trials", "1",
                 "--out", str(tmp_path / "x")]) == 2
    assert "--open-set" in capsys.readouterr().err
    assert main(["reproduce", "--open-set", "--sweep", "noise", "--out", str(tmp_path / "y")]) == 2


OPEN_SET = ["reproduce", "--open-set", "--train", RING, "--test", "ring", "--objects", "mug",
            "--likelihoods", "naive_bayes", "--no-progress"]


@pytest.mark.parametrize("extra, words", [
    (["--trials", "0"], ["--trials", ">= 1", "got 0"]),
    (["--trials", "-3"], ["--trials", "got -3"]),
    (["--trials", "100000000"], ["100,000,000", "at most 1,000,000"]),
    (["--budget", "0"], ["--budget", "got 0"]),
    (["--budget", "100001"], ["--budget", "100,000"]),
    (["--seed", "-1"], ["--seed"]),
    (["--baseline", "x/summary.json"], ["--baseline does not apply with --open-set"]),
    (["--pose-source", "touch"], ["--pose-source does not apply with --open-set"]),
    (["--no-figures"], ["--no-figures does not apply with --open-set"]),
])
def test_open_set_bad_input_is_one_line_and_writes_nothing(capsys, tmp_path, extra, words):
    """Before the checks --trials 0 wrote nan results with exit 0, and 10**8 trials ran
    for minutes (4 GB) before the first trial."""
    out = tmp_path / "never"
    _bad(capsys, [*OPEN_SET, "--out", str(out), *extra], *words)
    assert not out.exists()


def test_the_open_set_protocol_runs_with_hand_state_families(tmp_path, capsys):
    """Each family has its own background (recognition/open_set), so the leave-one-out
    protocol takes hand-state methods: the paper's five, held out, naive Bayes."""
    out = tmp_path / "hand"
    assert main(["reproduce", "--open-set", "--methods", "PN+height+joints", "--test", "heldout",
                 "--likelihoods", "naive_bayes", "--trials", "3", "--no-progress",
                 "--out", str(out)]) == 0
    (cell,) = json.loads((out / "open_set.json").read_text())["cells"]
    assert cell["label"] == "PN+height+joints+passive+naive_bayes"
    assert cell["totals"]["known_rejected_on"] == 0.0  # was most of them: the whole table's background
    assert cell["totals"]["left_out_rejected"] >= 0.6
