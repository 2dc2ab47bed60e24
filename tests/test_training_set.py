"""Several training databases are one training set: the union of their objects, whatever
order they are given in; and databases made with other model files than the installed
ones are refused by a physics run (unless allowed) and noted by a replay.

Small synthetic databases only (tests/support): nothing here runs the physics, and no
test touches a real model file (the installed hashes are monkeypatched).
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest

from haptic_drake.cli import main
from haptic_drake.data import load, provenance, sweep
from haptic_drake.data.training import (
    ModelMismatchError,
    model_mismatch,
    training_objects,
    training_order,
)
from haptic_drake.diagrams import (
    TrialResult,
    identify_from_files,
    identify_in_physics_from_files,
    make_replay,
    pose_ring,
    train_recognition,
)
from haptic_drake.errors import ConfigError
from haptic_drake.evaluation.run import Options, plan
from haptic_drake.evaluation.summary import protocol_entry
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.config import NoiseConfig, RecognitionConfig
from tests.support.synthetic import synthetic_grasp
from tests.support.tiny_db import ring_database

DATA = Path(__file__).resolve().parents[1] / "data"
CONFIG = RecognitionConfig(noise=NoiseConfig(samples=5))
TUNA, MUG, GOLF = "007_tuna_fish_can", "025_mug", "058_golf_ball"


def _small() -> object:
    """Two objects, ring of 12."""
    return ring_database({TUNA: lambda yaw: (0.03, 0.06), MUG: lambda yaw: (0.04, 0.05)}, 12)


def _big() -> object:
    """The same two (other grasps) and one more, ring of 12."""
    return ring_database({MUG: lambda yaw: (0.045, 0.05), TUNA: lambda yaw: (0.03, 0.065),
                          GOLF: lambda yaw: (0.02, 0.03)}, 12)


def _tables_equal(a: Recognizer, b: Recognizer) -> None:
    assert a.objects == b.objects
    np.testing.assert_array_equal(a.table.keys, b.table.keys)
    np.testing.assert_array_equal(a.table.counts, b.table.counts)
    assert a.table.metadata == b.table.metadata


def test_both_orders_train_the_same_table_over_every_object():
    small, big = _small(), _big()
    one = Recognizer.train([small, big], CONFIG, seed=3)
    other = Recognizer.train([big, small], CONFIG, seed=3)
    _tables_equal(one, other)
    assert set(one.objects) == {TUNA, MUG, GOLF}
    # Each object's table holds every database's grasps of it: more keys than one alone.
    alone = Recognizer.train([big], CONFIG, seed=3)
    mug = one.objects.index(MUG)
    assert one.table.totals[mug] > alone.table.totals[alone.objects.index(MUG)]


@pytest.mark.parametrize("strategy", ["passive", "active"])
def test_train_recognition_is_order_free_and_takes_the_ring_that_holds_them_all(strategy):
    small, big = _small(), _big()
    one = train_recognition([small, big], CONFIG, strategy)
    other = train_recognition([big, small], CONFIG, strategy)
    _tables_equal(one[0], other[0])
    np.testing.assert_array_equal(one[2], other[2])
    if strategy == "active":
        np.testing.assert_array_equal(one[1].likelihood, other[1].likelihood)
        assert one[1].likelihood.shape[1:] == (3, 3)
    assert pose_ring([small, big]) is big


def test_active_needs_one_ring_holding_every_object():
    small, other = _small(), ring_database({GOLF: lambda yaw: (0.02, 0.03)}, 12)
    with pytest.raises(ConfigError, match="needs a ring .* holds every trained object"):
        train_recognition([small, other], CONFIG, "active")
    recognizer, _, yaws = train_recognition([small, other], CONFIG, "passive")
    assert set(recognizer.objects) == {TUNA, MUG, GOLF} and len(yaws) == 12


def test_the_test_database_may_hold_any_subset():
    small, big = _small(), _big()
    for train in ([small, big], [big, small]):
        runner = make_replay(train, small, CONFIG).runner
        result = runner.run(MUG, seed=1, budget=5)
        assert set(result.objects) == {TUNA, MUG, GOLF} and result.grasps >= 1


def test_the_committed_ring_stays_first():
    """The committed results were trained ring first: the canonical order keeps that."""
    ring, jitter = load(DATA / "grasps_ring360.npz", check=False), load(
        DATA / "grasps_jitter360.npz", check=False)
    assert training_order([jitter, ring]) == [ring, jitter]
    assert training_objects([jitter, ring]) == ring.objects


# --- files: identify, reproduce, the physics' model check --------------------------------


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Synthetic-grasp databases: A (tuna, mug), B (tuna, mug, golf ball)."""
    root = tmp_path_factory.mktemp("train")
    a, b = root / "a.npz", root / "b.npz"
    sweep.collect([TUNA, MUG], "ring:12", a, grasp_fn=synthetic_grasp, progress=False)
    sweep.collect([TUNA, MUG, GOLF], "ring:12", b, grasp_fn=synthetic_grasp, progress=False)
    return a, b


def test_identify_on_several_databases_either_order(files):
    a, b = files
    one, setup_one = identify_from_files("golf_ball", train=[a, b], budget=8, seed=2)
    other, setup_other = identify_from_files("golf_ball", train=[b, a], budget=8, seed=2)
    assert set(one.objects) == {TUNA, MUG, GOLF}
    assert one == other
    assert setup_one.replay_path == setup_other.replay_path == b  # the one holding it
    assert setup_one.model_mismatch is None


def test_reproduce_plans_the_union_either_order(files):
    a, b = files
    specs = [plan(Options(trials=1, test=str(a), train=train, methods=("P",),
                          explorations=("passive",), likelihoods=("votes",)))[0]
             for train in ((str(a), str(b)), (str(b), str(a)))]
    assert specs[0].known == specs[1].known and set(specs[0].known) == {TUNA, MUG, GOLF}
    assert specs[0].objects == (TUNA, MUG)  # the test database's: a subset
    golf = plan(Options(trials=1, test=str(b), train=(str(a), str(b)), objects=("golf_ball",),
                        methods=("P",), explorations=("active",), likelihoods=("votes",)))[0]
    assert golf.objects == (GOLF,)


def _installed_with_a_changed_mug(monkeypatch) -> dict[str, str]:
    installed = dict(provenance.installed_model_hashes())
    installed["ycb/025_mug/025_mug.sdf"] = "0" * 64
    monkeypatch.setattr(provenance, "installed_model_hashes", lambda: installed)
    return installed


def test_model_mismatch_names_the_database_object_and_file(files, monkeypatch):
    a, b = files
    db = load(a, check=False)
    assert model_mismatch([(str(a), db)]) is None
    _installed_with_a_changed_mug(monkeypatch)
    line = model_mismatch([(str(a), db), (str(a), db)])
    assert line.count("\n") == 0 and line.count(str(a)) == 1
    assert f"{a}: 025_mug (changed: ycb/025_mug/025_mug.sdf)" in line
    golf_only = load(b, check=False)  # holds the mug too: named as well
    assert "025_mug" in model_mismatch([(str(b), golf_only)])


def _no_physics(*args, **kwargs):
    raise AssertionError("the physics loop was built")


def test_physics_refuses_other_models_before_building_anything(files, monkeypatch):
    import haptic_drake.diagrams.physics as physics

    a, _ = files
    _installed_with_a_changed_mug(monkeypatch)
    monkeypatch.setattr(physics, "make_physics_loop", _no_physics)
    with pytest.raises(ModelMismatchError, match=r"025_mug \(changed: ycb/025_mug/025_mug.sdf\)"
                                                 r".*--allow-model-mismatch"):
        identify_in_physics_from_files("tuna_can", train=[a], budget=1)


class _FakeRunner:
    """Stands in for the physics loop's runner: one decided grasp, no plant."""

    last_read_positions = None

    def run(self, **kwargs) -> TrialResult:
        return TrialResult(object=TUNA, objects=(TUNA, MUG), decision=0, grasps=1,
                           poses_deg=[0.0], beliefs=[[0.995, 0.005]],
                           object_poses=[[0.0] * 6], wall_times_s=[0.1])


def _fake_physics(train_dbs, object_name, config, strategy, threshold, **kwargs):
    from haptic_drake.diagrams import PhysicsSetup

    return PhysicsSetup(_FakeRunner(), config, strategy, 0.99)


def _cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def test_identify_physics_cli_refuses_or_warns(files, monkeypatch):
    import haptic_drake.diagrams.physics as physics

    a, _ = files
    _installed_with_a_changed_mug(monkeypatch)
    monkeypatch.setattr(physics, "make_physics_loop", _no_physics)
    argv = ["identify", "--physics", "--object", "tuna_can", "--train", str(a), "--json"]
    code, out, err = _cli(argv)
    assert code == 2 and out == ""
    assert err.startswith("haptic-drake: error: ") and err.count("\n") == 1, err
    assert "025_mug" in err and "ycb/025_mug/025_mug.sdf" in err

    monkeypatch.setattr(physics, "make_physics_loop", _fake_physics)
    code, out, err = _cli([*argv, "--allow-model-mismatch"])
    assert code == 0
    assert err.startswith("haptic-drake: warning: ") and err.count("\n") == 1, err
    assert "ycb/025_mug/025_mug.sdf" in err
    assert "ycb/025_mug/025_mug.sdf" in json.loads(out)["model_mismatch"]


def test_replay_goes_on_with_a_note(files, monkeypatch):
    a, b = files
    code, out, err = _cli(["identify", "--object", "golf_ball", "--train", str(a), "--train",
                           str(b), "--budget", "4", "--json"])
    assert code in (0, 1) and err == "" and json.loads(out)["model_mismatch"] is None
    _installed_with_a_changed_mug(monkeypatch)
    code, out, err = _cli(["identify", "--object", "golf_ball", "--train", str(a), "--train",
                           str(b), "--budget", "4", "--json"])
    assert code in (0, 1)
    assert err.startswith("haptic-drake: note: ") and err.count("\n") == 1, err
    note = json.loads(out)["model_mismatch"]
    assert f"{a}: 025_mug" in note and f"{b}: 025_mug" in note


def test_reproduce_notes_the_mismatch_on_stderr_and_in_the_summary(files, monkeypatch):
    a, b = files
    _installed_with_a_changed_mug(monkeypatch)
    notes: list[str] = []
    spec, dbs = plan(Options(trials=1, test=str(a), train=(str(a), str(b)), methods=("P",),
                             explorations=("passive",), likelihoods=("votes",),
                             note=notes.append))
    assert len(notes) == 1 and "ycb/025_mug/025_mug.sdf" in notes[0]
    entry = protocol_entry(spec, dbs)["model_mismatch"]
    assert "a.npz: 025_mug (changed: ycb/025_mug/025_mug.sdf)" in entry
    assert str(a.parent) not in entry  # file names only: the summary is machine-independent


class _Built(Exception):
    """Stops a physics run at the diagram build, with what it was trained with."""

    def __init__(self, recognizer):
        self.recognizer = recognizer


def _stop_at_build(recognizer, object_name, *args, **kwargs):
    raise _Built(recognizer)


def test_physics_trains_on_the_union_either_order(files, monkeypatch):
    import haptic_drake.diagrams.physics as physics

    a, b = files
    monkeypatch.setattr(physics, "build_physics_loop_diagram", _stop_at_build)
    trained = []
    for train in ([a, b], [b, a]):
        with pytest.raises(_Built) as built:
            identify_in_physics_from_files("golf_ball", train=train, budget=1,
                                           exploration="active")
        trained.append(built.value.recognizer)
    _tables_equal(*trained)
    assert set(trained[0].objects) == {TUNA, MUG, GOLF}
