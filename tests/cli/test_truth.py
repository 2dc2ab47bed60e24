"""``--truth``: a run of an object the training knows under another id (a scan of the
sugar box replayed against the procedural one) is scored against the trained object.

The stand-in: the mug's held-out grasps under another id (``017_orange``, an
object the paper5 training lacks), so that a decision naming the mug is right only
because ``--truth mug`` says so. Before ``--truth``, ``correct`` was false whatever the
decision."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from haptic_drake.cli import main
from haptic_drake.data import load
from haptic_drake.data.defaults import default_path
from haptic_drake.data.subset import only_objects

STAND_IN = "017_orange"
COMMON = ["--likelihood", "naive_bayes", "--json"]


@pytest.fixture(scope="module")
def stand_in(tmp_path_factory) -> Path:
    """The mug's held-out grasps of action 0, named as another object."""
    db = only_objects(load(default_path("grasps_paper5_heldout20x3.npz"), check=False), ["mug"])
    db = dataclasses.replace(db, objects=(STAND_IN,))
    path = tmp_path_factory.mktemp("truth") / "scan.npz"
    db.save(path)
    return path


def _json(capsys, argv: list[str], status: int = 0) -> dict:
    assert main(argv) == status
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow
def test_replay_counts_the_truth_as_correct(stand_in, capsys):
    argv = ["identify", "--object", STAND_IN, "--replay", str(stand_in), *COMMON]
    out = _json(capsys, [*argv, "--truth", "mug"])
    assert (out["object"], out["decision"], out["truth"]) == (STAND_IN, "025_mug", "025_mug")
    assert out["correct"] is True
    plain = _json(capsys, argv)  # the same run without --truth: right object, wrong id
    assert plain["decision"] == "025_mug" and plain["truth"] == STAND_IN
    assert plain["correct"] is False
    assert main([*argv[:-1], "--truth", "mug"]) == 0  # the table's verdict
    assert "(belief > 0.99; correct)" in capsys.readouterr().out


def test_an_unknown_truth_is_one_line(stand_in, capsys):
    assert main(["identify", "--object", STAND_IN, "--replay", str(stand_in), "--truth",
                 "teapot"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "teapot" in err


@pytest.mark.slow
def test_measured_contacts_take_the_truth_as_the_expected_object(stand_in, capsys, tmp_path):
    db = load(stand_in, check=False)
    rows = np.flatnonzero(db.action_index == 0)[:20]
    lines = [json.dumps({"yaw_deg": float(db.yaw_deg[r]), "fingers": [
        {"name": f"F{i + 1}", "valid": bool(db.valid[r, i]),
         "position": db.position[r, i].tolist(), "normal": db.normal[r, i].tolist(),
         "force": float(db.force[r, i])} for i in range(3)]}) for r in rows]
    contacts = tmp_path / "scan.jsonl"
    contacts.write_text("\n".join(lines) + "\n")
    argv = ["identify", "--contacts", str(contacts), "--object", STAND_IN, *COMMON]
    out = _json(capsys, [*argv, "--truth", "025_mug"])
    assert (out["decision"], out["expected"], out["correct"]) == ("025_mug", "025_mug", True)
    plain = _json(capsys, argv)
    assert (plain["expected"], plain["correct"]) == (STAND_IN, False)


@pytest.mark.slow
def test_physics_scores_against_the_truth(capsys):
    """The brick grasped live and named: wrong when --truth says it stands for the mug."""
    out = _json(capsys, ["identify", "--physics", "--object", "foam_brick", "--truth", "mug",
                         "--threshold", "0.5", "--budget", "2", *COMMON])
    assert (out["decision"], out["truth"], out["correct"]) == ("061_foam_brick", "025_mug", False)


def test_reproduce_scores_each_tested_object_against_its_truth(stand_in, tmp_path, capsys):
    argv = ["reproduce", "--test", str(stand_in), "--methods", "PN", "--explorations",
            "passive", "--likelihoods", "naive_bayes", "--trials", "3", "--no-figures",
            "--no-progress"]
    assert main([*argv, "--truth", f"{STAND_IN}=mug", "--out", str(tmp_path / "a")]) == 0
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["protocol"]["truth"] == {STAND_IN: "025_mug"}
    assert summary["command"].endswith(f"--truth {STAND_IN}=mug")
    (cell,) = summary["cells"]
    top = cell["per_object"][STAND_IN]["0.99"]
    assert (top["trials"], top["correct"], top["wrong"], top["error_pct"]) == (3, 3, 0, 0.0)
    capsys.readouterr()
    # without --truth the stand-in is an object the training does not know: refused
    assert main([*argv, "--out", str(tmp_path / "b")]) == 2
    assert "do not know 017_orange" in capsys.readouterr().err
    for bad, words in ((f"{STAND_IN}", "TESTED=KNOWN"), (f"{STAND_IN}=teapot", "teapot"),
                       (f"{STAND_IN}={STAND_IN}", "do not know")):
        assert main([*argv, "--truth", bad, "--out", str(tmp_path / "c")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err, err
    assert not (tmp_path / "b").exists() and not (tmp_path / "c").exists()
