"""Measured contacts (issue 16): a file of a real hand's grasps, in the ``db export``
layout or as JSON lines, identified by the same PPFClassifier in a diagram; a malformed
row or a missing finger is one clear line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from haptic_drake.cli import main
from haptic_drake.data import load
from haptic_drake.data.defaults import HELDOUT, default_path
from haptic_drake.data.measured import (
    ContactsFileError,
    MeasuredContactSource,
    read_contacts,
)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The committed held-out grasps as `db export` writes them (never trained on)."""
    path = tmp_path_factory.mktemp("measured") / "heldout.csv"
    assert main(["db", "export", str(default_path(HELDOUT)), "--csv", str(path)]) == 0
    rows = list(csv.reader(path.open()))
    return rows[0], rows[1:]


def _write(path, header, rows, drop_object=True):
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow(["" if drop_object else r[0], *r[1:]])
    return path


@pytest.mark.parametrize("name, ycb_id", [("mug", "025_mug"), ("baseball", "055_baseball")])
def test_contacts_written_by_the_project_are_identified(exported, tmp_path, capsys, name, ycb_id):
    header, rows = exported
    mine = [r for r in rows if r[0] == ycb_id][:60]  # 20 grasps of one object, no object column
    path = _write(tmp_path / "measured.csv", header, mine)
    assert main(["identify", "--contacts", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["decision"] == ycb_id and out["expected"] is None
    assert len(out["beliefs"]) == out["grasps"] and out["grasp_labels"][0] == "pose_index " + mine[0][1]
    assert all(abs(sum(b) - 1) < 1e-9 for b in out["beliefs"])
    assert main(["identify", "--contacts", str(path), "--object", name]) == 0
    assert "correct" in capsys.readouterr().out


def test_json_lines_as_grasp_json_prints_them(tmp_path, capsys):
    db = load(default_path(HELDOUT), check=False)
    rows = db.rows_of("024_bowl")[:20]
    lines = [json.dumps({"yaw_deg": float(db.yaw_deg[i]), "fingers": db.outcome(i).contacts.to_json()})
             for i in rows]
    path = tmp_path / "bowl.jsonl"
    path.write_text("\n".join(lines) + "\n")
    assert main(["identify", "--contacts", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["decision"] == "024_bowl"


def test_the_source_plays_one_grasp_per_period_and_stops_at_the_last(exported, tmp_path):
    header, rows = exported
    grasps = read_contacts(_write(tmp_path / "m.csv", header, rows[:9]))  # 3 grasps
    assert len(grasps) == 3 and grasps[0].contacts.valid.all()
    source = MeasuredContactSource(grasps, period=1.0)
    simulator = Simulator(source)
    counts = []
    for t in (0.5, 1.5, 2.5, 3.5, 4.5):
        simulator.AdvanceTo(t)
        counts.append(source.count(simulator.get_context()))
    assert counts == [1, 2, 3, 3, 3]
    contacts = source.GetOutputPort("contacts").Eval(simulator.get_context())
    np.testing.assert_array_equal(contacts.position, grasps[2].contacts.position)


def _edit(rows, index, column, value, header):
    rows = [list(r) for r in rows]
    rows[index][header.index(column)] = value
    return rows


@pytest.mark.parametrize("change, message", [
    ("drop F2", r"line 2: grasp pose_index 0 has no row for finger F2"),
    ("px abc", r"line 3: px is not a number: 'abc'"),
    ("valid yes", r"line 2: valid must be 0 or 1, got 'yes'"),
    ("finger F4", r"line 4: finger must be one of F1, F2, F3, got 'F4'"),
    ("short row", r"line 3: 5 cells, the header has 17"),
    ("long normal", r"line 2: the normal is not a unit vector"),
    ("no header column", r"line 1: missing column\(s\) nz"),
])
def test_a_bad_file_is_one_clear_line(exported, tmp_path, capsys, change, message):
    header, rows = exported
    rows = [list(r) for r in rows[:6]]
    if change == "drop F2":
        rows = [rows[0], rows[2], *rows[3:]]
    elif change == "px abc":
        rows = _edit(rows, 1, "px", "abc", header)
    elif change == "valid yes":
        rows = _edit(rows, 0, "valid", "yes", header)
    elif change == "finger F4":
        rows = _edit(rows, 2, "finger", "F4", header)
    elif change == "short row":
        rows[1] = rows[1][:5]
    elif change == "long normal":
        rows = _edit(rows, 0, "nx", "2.0", header)
    elif change == "no header column":
        header = [h if h != "nz" else "nzz" for h in header]
    path = _write(tmp_path / "bad.csv", header, rows)
    with pytest.raises(ContactsFileError, match=message):
        read_contacts(path)
    assert main(["identify", "--contacts", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.csv" in err


def test_an_invalid_finger_may_have_empty_cells_and_flags_that_do_not_apply_are_refused(
        exported, tmp_path, capsys):
    header, rows = exported
    rows = [list(r) for r in rows[:3]]
    rows[1][header.index("valid")] = "0"
    for c in ("px", "py", "pz", "nx", "ny", "nz", "force"):
        rows[1][header.index(c)] = ""
    path = _write(tmp_path / "two.csv", header, rows)
    (grasp,) = read_contacts(path)
    assert grasp.contacts.valid.tolist() == [True, False, True]
    assert main(["identify", "--contacts", str(path), "--physics"]) == 2
    assert "exclude each other" in capsys.readouterr().err
    assert main(["identify"]) == 2
    assert "--object is required" in capsys.readouterr().err


def test_json_lines_on_standard_input(tmp_path, capsys, monkeypatch):
    import io

    db = load(default_path(HELDOUT), check=False)
    lines = [json.dumps({"fingers": db.outcome(i).contacts.to_json()}) for i in db.rows_of("025_mug")[:20]]
    lines.insert(1, "")  # blank lines are skipped
    monkeypatch.setattr("sys.stdin", io.StringIO("\n".join(lines) + "\n"))
    assert main(["identify", "--contacts", "-", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["decision"] == "025_mug" and out["grasp_labels"][0] == "line 1"
    monkeypatch.setattr("sys.stdin", io.StringIO('{"fingers": [{"name": "F1", "valid": 1}]}\n'))
    assert main(["identify", "--contacts", "-"]) == 2
    assert "standard input: line 1: F1: valid must be true or false" in capsys.readouterr().err
