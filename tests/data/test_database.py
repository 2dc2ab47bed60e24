"""Grasp database: file format, load errors, the resumable sweep (local and Dask), CSV, pose sets.

Every sweep here runs the synthetic grasp of tests/support (milliseconds per grasp), never
the physics. Expected values come from somewhere other than the code under test: the
synthetic grasp called directly, the installed model files, git, docs/database.md.
"""

from __future__ import annotations

import csv
import dataclasses
import importlib.metadata
import json
import math
import multiprocessing
import os
import re
import shutil
import subprocess
import time
import zipfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import haptic_drake
from haptic_drake.assets import locate
from haptic_drake.cli import main
from haptic_drake.contact_types import GraspPose
from haptic_drake.data.database import (
    CSV_COLUMNS,
    FIELDS,
    FORMAT_VERSION,
    GraspDatabase,
    GraspDatabaseError,
)
from haptic_drake.data.database_load import load
from haptic_drake.data.poses import HELDOUT_MAX_OFFSET, PoseSetError, parse_pose_set
from haptic_drake.data.sweep import (
    GraspSetupError,
    ResumeError,
    SweepError,
    collect,
    parts_dir,
)
from tests.support.synthetic import synthetic_grasp

REPO = Path(__file__).resolve().parents[2]

OBJECTS = "mug,tuna_can"
POSES = "ring:12"  # yaws 0, 30, ..., 330
CHUNK = 5  # chunks per object: poses 0-4, 5-9, 10-11 -> 6 chunks in all
CONFIG = "synthetic_no_contact_fraction: 0.25\nsynthetic_fail_yaws: [90.0]\n"
STOP_ENV = "HAPTIC_DRAKE_TEST_STOP"


def hooked_grasp(object_id: str, pose: GraspPose, config_yaml: str | None):
    """The synthetic grasp, which stops the sweep where ``$HAPTIC_DRAKE_TEST_STOP`` says.

    ``interrupt:OBJECT:YAW`` raises KeyboardInterrupt (as Ctrl-C would); ``exit:OBJECT:YAW``
    kills the worker process outright after a second (so other chunks finish first).
    Top-level so that spawned worker processes can unpickle it.
    """
    how, _, where = os.environ.get(STOP_ENV, "").partition(":")
    if where == f"{object_id}:{pose.yaw_deg:g}":
        if how == "interrupt":
            raise KeyboardInterrupt
        if how == "exit":
            time.sleep(1.0)
            os._exit(3)
    return synthetic_grasp(object_id, pose, config_yaml)


def setup_failing_grasp(object_id: str, pose: GraspPose, config_yaml: str | None):
    raise GraspSetupError("no scene for you")


def _collect(out: Path, **kwargs) -> GraspDatabase:
    kwargs = {
        "grasp_fn": hooked_grasp,
        "config": CONFIG,
        "chunk_size": CHUNK,
        "progress": False,
        **kwargs,
    }
    return collect(OBJECTS, POSES, out, **kwargs)


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, GraspDatabase]:
    """An uninterrupted, in-process sweep: what every other route must reproduce."""
    out = tmp_path_factory.mktemp("ref") / "ref.npz"
    return out, _collect(out)


def _spawn_pool(workers: int = 2) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))


# --------------------------------------------------------------------------- contents


def test_sweep_writes_every_grasp_in_order(reference):
    path, db = reference
    assert path.is_file() and not parts_dir(path).exists()
    assert db.objects == ("025_mug", "007_tuna_fish_can")
    assert len(db) == 24
    np.testing.assert_array_equal(db.object_index, np.repeat([0, 1], 12))
    np.testing.assert_array_equal(db.pose_index, np.tile(np.arange(12), 2))
    np.testing.assert_array_equal(db.yaw_deg, np.tile(np.arange(12) * 30.0, 2))
    assert set(db.status) == {"ok", "no_contact", "sim_failure"}
    meta = db.metadata
    assert meta["pose_set"] == "ring:12" and meta["config_yaml"] == CONFIG
    assert meta["grasp_function"] == f"{__name__}:hooked_grasp"
    assert meta["format_version"] == FORMAT_VERSION
    assert meta["objects"] == list(db.objects)
    assert meta["drake_version"] == importlib.metadata.version("drake")
    assert meta["package_version"] == haptic_drake.__version__
    # Hashes of the files on disk, computed here, not by the code under test.
    assert meta["model_hashes"] == _hash_model_files()
    assert {"barrett/bh280.sdf", "ycb/025_mug/025_mug.sdf"} <= set(meta["model_hashes"])
    # A commit of this checkout (HEAD may move on while the tests run).
    assert re.fullmatch("[0-9a-f]{40}", meta["git_revision"])
    subprocess.run(["git", "cat-file", "-e", meta["git_revision"] + "^{commit}"], cwd=REPO,
                   check=True)


def _hash_model_files() -> dict[str, str]:
    import hashlib

    root = locate.models_dir()
    files = sorted(p for p in root.rglob("*") if p.suffix in (".sdf", ".obj"))
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


def test_failed_grasp_is_recorded_with_its_reason(reference):
    _, db = reference
    failed = np.flatnonzero(db.status == "sim_failure")
    np.testing.assert_array_equal(db.yaw_deg[failed], [90.0, 90.0])
    for i in failed:
        assert db.reason[i] == "SimulationFailure: synthetic simulation failure at yaw 90.0 deg"
        assert not db.valid[i].any() and np.isnan(db.position[i]).all()
        assert np.isnan(db.X_PO[i]).all() and (db.force[i] == 0).all()
    lost = db.status == "no_contact"
    assert (db.valid[lost].sum(axis=1) == 2).all()
    assert np.isnan(db.position[~db.valid]).all() and np.isfinite(db.position[db.valid]).all()


def _direct_statuses(object_id: str) -> list[str]:
    """What the synthetic grasp gives for each pose of the sweep, called directly."""
    statuses = []
    for pose in parse_pose_set(POSES).poses:
        try:
            statuses.append(synthetic_grasp(object_id, pose, CONFIG).status)
        except RuntimeError:
            statuses.append("sim_failure")
    return statuses


def test_info_counts_per_object(reference):
    _, db = reference
    info = db.info()
    assert info["grasps"] == 24
    for row, object_id in zip(info["objects"], ("025_mug", "007_tuna_fish_can")):
        expected = _direct_statuses(object_id)
        assert row["object"] == object_id and row["grasps"] == 12
        assert row["sim_failure"] == 1  # yaw 90 fails
        assert "failures" not in row  # one count per status (the CLI's JSON keeps an alias)
        for status in ("ok", "no_contact", "sim_failure"):
            assert row[status] == expected.count(status), status
        assert row["all_valid_fraction"] == expected.count("ok") / 12  # ok: all three touch
    assert 0 < sum(r["no_contact"] for r in info["objects"]) < 22  # the test sees both kinds


def test_format_info_compares_with_the_installed_models(reference):
    _, db = reference
    text = db.format_info(locate.model_hashes())
    assert "025_mug" in text and "match the installed models" in text
    altered = {**locate.model_hashes(), "barrett/bh280.sdf": "0" * 64}
    text = db.format_info(altered)
    assert "DIFFER from installed: changed: barrett/bh280.sdf" in text


# --------------------------------------------------------------------------- files


def test_save_load_round_trip(reference, tmp_path):
    path, db = reference
    assert load(path).equals(db)
    copy = db.save(tmp_path / "copy.npz")
    again = load(copy, expect_config_yaml=CONFIG, expect_model_hashes=_hash_model_files())
    assert again.equals(db)
    assert again.outcome(3).pose == db.pose(3) == GraspPose(90.0)
    with np.load(copy, allow_pickle=False) as npz:  # plain numpy reads it, no pickle
        assert json.loads(str(npz["metadata"][()]))["pose_set"] == "ring:12"
        assert npz["status"].dtype.kind == "U"


def test_save_is_atomic(reference, tmp_path, monkeypatch):
    _, db = reference
    path = db.save(tmp_path / "db.npz")
    before = path.read_bytes()

    def broken(f, **arrays):
        f.write(b"PK\x03\x04 half a file")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        db.save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["db.npz"]


def test_config_mismatch_is_named(reference):
    path, _ = reference
    other = CONFIG.replace("0.25", "0.5")
    with pytest.raises(GraspDatabaseError, match=r"other config .*synthetic_no_contact_fraction"):
        load(path, expect_config_yaml=other)


def test_model_mismatch_names_the_files(reference):
    path, db = reference
    hashes = {"barrett/bh280.sdf": "0" * 64, "ycb/new/new.sdf": "1" * 64}
    with pytest.raises(GraspDatabaseError) as err:
        load(path, expect_model_hashes=hashes)
    message = str(err.value)
    assert "other models" in message and "changed: barrett/bh280.sdf" in message
    # Another object's model is no concern of this database (mug and tuna can only).
    assert "ycb/new/new.sdf" not in message
    assert load(path, expect_model_hashes=hashes, check=False).equals(db)


def test_models_of_other_objects_do_not_matter(reference):
    """Adding objects to the catalogue (ycb20) leaves databases made before valid; a
    missing or changed model of the database's own objects still fails the check."""
    path, db = reference
    installed = locate.model_hashes()
    more = {**installed, "ycb/058_golf_ball/058_golf_ball.sdf": "2" * 64}
    assert load(path, expect_model_hashes=more).equals(db)
    assert db.model_mismatch(more) is None
    own = {k: v for k, v in installed.items() if k != "ycb/025_mug/025_mug.obj"}
    assert "ycb/025_mug/025_mug.obj" in db.model_mismatch(own)
    with pytest.raises(GraspDatabaseError, match="025_mug.obj"):
        load(path, expect_model_hashes=own)


def test_other_format_version_is_refused(reference, tmp_path):
    _, db = reference
    future = dataclasses.replace(db, metadata={**db.metadata, "format_version": 99})
    path = future.save(tmp_path / "future.npz")
    with pytest.raises(GraspDatabaseError, match="format version 99.*reads version 1"):
        load(path, check=False)


def test_missing_field_is_named(reference, tmp_path):
    path, _ = reference
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files if k != "force"}
    np.savez(tmp_path / "partial.npz", **arrays)
    with pytest.raises(GraspDatabaseError, match=r"missing field\(s\) force"):
        load(tmp_path / "partial.npz", check=False)


@pytest.mark.parametrize("keep", [0.0, 0.1, 0.5, 0.9, 0.999])
def test_truncated_file_is_refused(reference, tmp_path, keep):
    data = reference[0].read_bytes()
    path = tmp_path / "cut.npz"
    path.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(GraspDatabaseError, match="empty file|corrupt or truncated|not a grasp"):
        load(path, check=False)


def test_corrupt_bytes_are_refused(reference, tmp_path):
    data = bytearray(reference[0].read_bytes())
    # Inside the contact positions' compressed bytes (the middle of the file can fall in
    # a member's local header, which the zip reader does not check).
    with zipfile.ZipFile(reference[0]) as archive:
        member = archive.getinfo("position.npy")
    start = member.header_offset + 30 + len(member.filename) + len(member.extra)
    middle = start + member.compress_size // 2
    data[middle : middle + 16] = bytes(b ^ 0xFF for b in data[middle : middle + 16])
    path = tmp_path / "flipped.npz"
    path.write_bytes(bytes(data))
    with pytest.raises(GraspDatabaseError, match="corrupt or truncated"):
        load(path, check=False)


def test_not_a_database_is_refused(tmp_path):
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"this is not a grasp database\n" * 10)
    with pytest.raises(GraspDatabaseError, match="not a .npz"):
        load(garbage)
    npy = tmp_path / "array.npy"
    np.save(npy, np.zeros(3))
    with pytest.raises(GraspDatabaseError, match="single .npy array"):
        load(npy)
    other = tmp_path / "other.npz"
    np.savez(
        other,
        metadata=np.array(json.dumps({"format": "something else"})),
        **{k: np.zeros(1) for k in FIELDS if k != "metadata"},
    )
    with pytest.raises(GraspDatabaseError, match="format 'something else'"):
        load(other)
    with pytest.raises(GraspDatabaseError, match="no such file"):
        load(tmp_path / "missing.npz")
    with pytest.raises(GraspDatabaseError, match="not a file"):
        load(tmp_path)


def _documented_csv_header() -> list[str]:
    text = (REPO / "docs" / "database.md").read_text()
    (line,) = [ln.strip() for ln in text.splitlines() if ln.strip().startswith("object,pose_index")]
    return line.split(",")


def test_csv_has_one_row_per_finger(reference, tmp_path):
    _, db = reference
    path = db.to_csv(tmp_path / "db.csv")
    with open(path, newline="") as f:
        header = next(csv.reader(f))
        f.seek(0)
        rows = list(csv.DictReader(f))
    assert header == _documented_csv_header() == list(CSV_COLUMNS)  # what docs/database.md promises
    assert len(rows) == 3 * len(db)

    def number(cell: str) -> float:
        return math.nan if cell == "" else float(cell)

    for i, row in enumerate(rows):
        g, f = divmod(i, 3)
        assert row["object"] == db.objects[db.object_index[g]] and row["finger"] == f"F{f + 1}"
        assert int(row["pose_index"]) == db.pose_index[g]
        for column in ("yaw_deg", "object_dx", "object_dy", "object_yaw_deg"):
            assert float(row[column]) == getattr(db, column)[g], column  # full precision
        assert row["valid"] == str(int(db.valid[g, f]))
        cells = [number(row[c]) for c in ("px", "py", "pz", "nx", "ny", "nz")]
        np.testing.assert_array_equal(cells[:3], db.position[g, f])  # NaN (empty) == NaN
        np.testing.assert_array_equal(cells[3:], db.normal[g, f])
        assert float(row["force"]) == db.force[g, f]
        assert row["status"] == db.status[g] and row["reason"] == db.reason[g]
        if not db.valid[g, f]:
            assert row["px"] == row["nz"] == "" and float(row["force"]) == 0.0
    assert {row["status"] for row in rows} == {"ok", "no_contact", "sim_failure"}


# --------------------------------------------------------------------------- sweep


def _saved(out: Path) -> tuple[list[str], list[str]]:
    """The chunk files and the single-grasp files an unfinished sweep of ``out`` kept."""
    parts = parts_dir(out)
    return (sorted(p.name for p in parts.glob("*.npz")),
            sorted(p.name for p in (parts / "grasps").glob("*.npz")))


def test_interrupted_sweep_resumes_to_the_same_database(reference, tmp_path, monkeypatch):
    out = tmp_path / "db.npz"
    monkeypatch.setenv(STOP_ENV, "interrupt:025_mug:210")  # pose 7: inside the second chunk
    with pytest.raises(KeyboardInterrupt):
        _collect(out)
    assert not out.exists()
    assert _saved(out) == (["000-025_mug-00000.npz"],  # the first chunk, and the second's
                           ["000-025_mug-00001.000005.npz", "000-025_mug-00001.000006.npz"])
    monkeypatch.delenv(STOP_ENV)
    with pytest.raises(ResumeError, match="unfinished sweep; pass resume=True to finish"):
        _collect(out)
    assert _collect(out, resume=True).equals(reference[1])
    assert load(out).equals(reference[1]) and not parts_dir(out).exists()


def test_killed_worker_keeps_finished_chunks(reference, tmp_path, monkeypatch):
    out = tmp_path / "db.npz"
    monkeypatch.setenv(STOP_ENV, "exit:007_tuna_fish_can:300")  # pose 10: the last chunk
    with _spawn_pool() as pool, pytest.raises(SweepError, match="worker process died.*rerun with resume=True"):
        _collect(out, executor=pool)
    assert not out.exists()
    chunks, grasps = _saved(out)
    assert len(chunks) == 5 and "001-007_tuna_fish_can-00002.npz" not in chunks
    assert "001-007_tuna_fish_can-00002.000010.npz" not in grasps
    monkeypatch.delenv(STOP_ENV)
    assert _collect(out, resume=True).equals(reference[1])


def test_local_process_pool_equals_inline(reference, tmp_path):
    assert _collect(tmp_path / "db.npz", workers=2).equals(reference[1])


def test_resume_refuses_other_settings(tmp_path, monkeypatch):
    out = tmp_path / "db.npz"
    monkeypatch.setenv(STOP_ENV, "interrupt:007_tuna_fish_can:0")  # after the mug's chunks
    with pytest.raises(KeyboardInterrupt):
        _collect(out)
    monkeypatch.delenv(STOP_ENV)
    with pytest.raises(ResumeError, match="other config"):
        _collect(out, resume=True, config="synthetic_no_contact_fraction: 0.5\n")
    with pytest.raises(ResumeError, match="other chunking"):
        _collect(out, resume=True, chunk_size=4)
    with pytest.raises(ResumeError, match="other pose set"):
        collect(
            OBJECTS,
            "ring:10",
            out,
            grasp_fn=hooked_grasp,
            config=CONFIG,
            chunk_size=CHUNK,
            resume=True,
            progress=False,
        )
    with pytest.raises(ResumeError, match="other grasp function"):
        _collect(out, resume=True, grasp_fn=synthetic_grasp)
    assert _saved(out) == (["000-025_mug-00000.npz", "000-025_mug-00001.npz",
                            "000-025_mug-00002.npz"], [])  # nothing was lost


def test_resume_of_a_finished_sweep_does_nothing(reference, tmp_path):
    out = tmp_path / "done.npz"
    shutil.copy(reference[0], out)
    assert _collect(out, resume=True, grasp_fn=hooked_grasp).equals(reference[1])
    with pytest.raises(ResumeError, match="other config"):
        _collect(out, resume=True, config="x: 1\n")


def test_setup_error_stops_the_sweep(tmp_path):
    out = tmp_path / "db.npz"
    with pytest.raises(SweepError, match="GraspSetupError: no scene for you"):
        _collect(out, grasp_fn=setup_failing_grasp)
    assert not out.exists() and not parts_dir(out).exists()  # nothing finished: nothing kept


def test_dask_cluster_sweep_equals_local(tmp_path):
    import distributed  # a test dependency: a missing one must fail, not skip
    local = collect(
        OBJECTS,
        POSES,
        tmp_path / "local.npz",
        grasp_fn=synthetic_grasp,
        config=CONFIG,
        chunk_size=CHUNK,
        progress=False,
    )
    with (
        distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0"
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = collect(
            OBJECTS,
            POSES,
            tmp_path / "dask.npz",
            executor=client.get_executor(),
            grasp_fn=synthetic_grasp,
            config=CONFIG,
            chunk_size=CHUNK,
            progress=False,
        )
    assert remote.equals(local)
    assert load(tmp_path / "dask.npz").equals(local)


# --------------------------------------------------------------------------- command line


def test_cli_collect_info_export(tmp_path, capsys):
    out, table = tmp_path / "db.npz", tmp_path / "db.csv"
    argv = [
        "collect",
        "--objects",
        "bowl",
        "--poses",
        "ring:6",
        "--out",
        str(out),
        "--grasp-fn",
        "tests.support.synthetic:synthetic_grasp",
        "--no-progress",
    ]
    assert main(argv) == 0
    assert main(argv + ["--resume"]) == 0
    capsys.readouterr()
    assert main(["db", "info", str(out), "--json", "--strict"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["grasps"] == 6 and info["objects"][0]["object"] == "024_bowl"
    assert info["models_match_installed"] is True and info["models_mismatch"] is None
    assert info["file"] == str(out)
    assert info["metadata"]["grasp_function"] == "tests.support.synthetic:synthetic_grasp"
    expected = [synthetic_grasp("024_bowl", p, None).status for p in parse_pose_set("ring:6").poses]
    entry = info["objects"][0]
    assert entry["ok"] == expected.count("ok") and entry["no_contact"] == expected.count("no_contact")
    assert entry["sim_failure"] == entry["failures"] == 0  # `failures`: the documented alias
    assert main(["db", "export", str(out), "--csv", str(table)]) == 0
    assert len(table.read_text().splitlines()) == 1 + 3 * 6
    (tmp_path / "bad.npz").write_bytes(b"nope")
    capsys.readouterr()
    assert main(["db", "info", str(tmp_path / "bad.npz")]) == 2
    assert main(["collect", "--poses", "ring:x", "--out", str(out)]) == 2
    assert "malformed pose set" in capsys.readouterr().err


# --------------------------------------------------------------------------- pose sets


def test_ring_pose_set():
    ring = parse_pose_set("ring")
    assert ring.spec == "ring:360" and len(ring) == 360
    assert [p.yaw_deg for p in ring.poses[:3]] == [0.0, 1.0, 2.0]
    assert [p.yaw_deg for p in parse_pose_set("ring:4").poses] == [0.0, 90.0, 180.0, 270.0]
    assert all(p == GraspPose(p.yaw_deg) for p in ring.poses)


@pytest.mark.parametrize(
    "spec",
    [
        "",
        "ring:",
        "ring:0",
        "ring:-3",
        "ring:1.5",
        "ring:4:2",
        "heldout:0",
        "heldout:5:x",
        "heldout:5:1:2",
        "circle:10",
        "ring 10",
    ],
)
def test_malformed_pose_set_is_refused(spec):
    with pytest.raises(PoseSetError, match=r"malformed pose set .* expected 'ring\[:L\]'"):
        parse_pose_set(spec)


def test_heldout_set_is_seeded_and_off_grid():
    a, b = parse_pose_set("heldout:200:7"), parse_pose_set("heldout:200:7")
    assert a.spec == "heldout:200:7" and a.poses == b.poses
    assert parse_pose_set("heldout:200:8").poses != a.poses
    assert parse_pose_set("heldout").spec == "heldout:100:0"
    yaw = np.array([p.yaw_deg for p in a.poses])
    assert ((yaw >= 0) & (yaw < 360)).all()
    assert (np.abs(yaw - np.round(yaw)) >= 0.1 - 1e-9).all()
    offset = np.hypot([p.object_dx for p in a.poses], [p.object_dy for p in a.poses])
    assert (offset <= HELDOUT_MAX_OFFSET).all() and offset.max() > 0.8 * HELDOUT_MAX_OFFSET
    turn = np.array([p.object_yaw_deg for p in a.poses])
    assert ((turn >= 0) & (turn < 360)).all() and np.ptp(turn) > 180


@pytest.mark.parametrize("changed, stops", [("ycb/058_golf_ball/058_golf_ball.sdf", False),
                                            ("ycb/025_mug/025_mug.sdf", True)])
def test_a_model_changed_mid_sweep_stops_it_only_if_its_grasps_use_it(
        tmp_path, monkeypatch, changed, stops):
    """Chunks are checked against the hand's and their own object's models, as databases."""
    from haptic_drake.data import provenance

    real = provenance.installed_model_hashes()
    calls = []

    def hashes():
        calls.append(1)  # the first call is the sweep's metadata; later ones are chunks
        return real if len(calls) == 1 else {**real, changed: "0" * 64}

    monkeypatch.setattr(provenance, "installed_model_hashes", hashes)
    if stops:
        with pytest.raises(SweepError, match="other model files"):
            _collect(tmp_path / "db.npz")
    else:
        assert _collect(tmp_path / "db.npz").position.shape[0] == 24
