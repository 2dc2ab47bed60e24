"""The protocol with several actions and the hand-state methods, on a synthetic 3-action
database (the worker's database loader is pointed at it), and the refusal of a
hand-state method on a committed (older) database before any trial."""

from __future__ import annotations

from pathlib import Path

import pytest

from haptic_drake.evaluation import worker
from haptic_drake.evaluation.parallel import run_specs
from haptic_drake.evaluation.protocol import DatabaseRef, ProtocolSpec, all_cells
from haptic_drake.evaluation.run import Options, plan
from haptic_drake.evaluation.summary import build_summary
from haptic_drake.errors import HapticDrakeError, UsageError
from haptic_drake.recognition.observations import MissingHandStateError
from tests.support.tiny_db import action_twins_database

RING = Path(__file__).resolve().parents[2] / "data" / "grasps_ring360.npz"
REF = DatabaseRef("synthetic_twins.npz", "0" * 64)


@pytest.fixture
def twins(monkeypatch):
    db = action_twins_database()
    monkeypatch.setattr(worker, "_database", lambda ref: db)
    monkeypatch.setattr(worker, "_TRAINED", type(worker._TRAINED)())
    monkeypatch.setattr(worker, "_RUNNERS", type(worker._RUNNERS)())
    return db


def test_cells_take_plus_methods_and_name_a_bad_one():
    cells = all_cells(("PN", "PN+height", "height+joints+palm"), ("passive",), ("votes",))
    assert [c.label for c in cells] == ["PN+passive+votes", "PN+height+passive+votes",
                                        "height+joints+palm+passive+votes"]
    with pytest.raises(UsageError, match="unknown method 'PN\\+width'"):
        all_cells(("PN+width",), ("passive",), ("votes",))


def test_the_protocol_runs_the_new_methods_over_several_actions(twins):
    cells = all_cells(("PN", "PN+height", "PN+joints"), ("passive", "infogain"),
                      ("votes", "naive_bayes"))
    spec = ProtocolSpec((REF,), REF, twins.objects, twins.objects, cells, trials=4, budget=30)
    spec.validate()
    (result,) = run_specs([spec], progress=False)
    summary = build_summary(result)
    by_label = {c["label"]: c for c in summary["cells"]}
    top = "0.99"
    for label, cell in by_label.items():
        assert "grasps_ignored" not in cell  # every synthetic grasp has three fingers
        per_action = cell["grasps_per_action"]
        assert set(per_action) == set(twins.objects)
        if "height" in label or "joints" in label:
            for o in twins.objects:  # the hand state tells the twins apart at once
                assert cell["per_object"][o][top]["error_pct"] == 0.0
        if label.startswith("PN+infogain"):
            # PN alone can only tell them with the separating action 1, and goes there.
            assert all(per_action[o][1] >= 4 for o in twins.objects)
            assert all(cell["per_object"][o][top]["error_pct"] == 0.0 for o in twins.objects)


def test_a_hand_method_on_a_committed_database_is_refused_naming_file_and_field():
    opts = Options(trials=1, train=(str(RING),), test=str(RING), methods=("PN", "PN+height"),
                   explorations=("passive",), likelihoods=("votes",), objects=("mug",))
    with pytest.raises(MissingHandStateError) as e:
        plan(opts)
    assert "grasps_ring360.npz" in str(e.value) and "palm_height" in str(e.value)
    assert isinstance(e.value, HapticDrakeError)


def test_a_near_twin_group_gets_its_own_confusion_figure(twins, tmp_path):
    from haptic_drake.evaluation.groups import groups_in
    from haptic_drake.evaluation.plots import FIGURES, write_figures

    cells = all_cells(("PN", "PN+height"), ("passive",), ("votes",))
    spec = ProtocolSpec((REF,), REF, twins.objects, twins.objects, cells, trials=2, budget=20)
    (result,) = run_specs([spec], progress=False)
    assert groups_in(twins.objects) == {"cups": ("065-a_cups", "002_master_chef_can")}
    written = {p.name for p in write_figures(build_summary(result), tmp_path)}
    assert written == {*FIGURES, "confusion_group_cups.png"}
    assert (tmp_path / "confusion_group_cups.png").read_bytes().startswith(b"\x89PNG")


def test_a_run_stands_beside_its_baseline_cell_by_cell(twins):
    import csv
    import io

    from haptic_drake.evaluation.compare import comparison_csv

    def summary(methods):
        cells = all_cells(methods, ("passive",), ("votes",))
        spec = ProtocolSpec((REF,), REF, twins.objects, twins.objects, cells, trials=2,
                            budget=15)
        return build_summary(run_specs([spec], progress=False)[0])

    rows = list(csv.DictReader(io.StringIO(comparison_csv(summary(("PN", "PN+height")),
                                                          summary(("PN",))))))
    assert len(rows) == 2 * 3  # two cells x (two objects + all)
    for row in rows:
        assert row["baseline_cell"] == "PN+passive+votes"
        if row["method"] == "PN":
            assert row["change_avg"] == "0" and row["change_error_pct"] == "0"
        else:  # the height tells the twins apart at once: fewer grasps, no error
            assert float(row["change_avg"]) < 0 and row["error_pct"] == "0"


def test_reproduce_refuses_a_baseline_that_is_not_a_summary(tmp_path, capsys):
    from haptic_drake.cli import main

    bad = tmp_path / "summary.json"
    bad.write_text("{}")
    assert main(["reproduce", "--train", str(RING), "--test", str(RING), "--methods", "PN",
                 "--explorations", "passive", "--likelihoods", "votes", "--objects", "mug",
                 "--trials", "1", "--baseline", str(bad), "--out", str(tmp_path / "out"),
                 "--no-progress"]) == 2
    assert "not a reproduce summary" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
