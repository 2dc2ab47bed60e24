"""Interrupted, overlapping and failing sweeps: nothing finished is lost, nothing is mixed.

Every sweep here runs the synthetic grasp of tests/support (or :func:`slow_grasp`, the
same grasp that waits first and leaves a trace of the process that ran it), never the
physics, except one GraspRunner built to check which of its errors are data. The
expected database is always an uninterrupted run of the same grasp function.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from haptic_drake.cli import main
from haptic_drake.contact_types import GraspPose
from haptic_drake.data.database_load import load
from haptic_drake.data import sweep
from haptic_drake.data.lock import FolderLockedError, StaleLockWarning, folder_lock
from haptic_drake.data.sweep import ResumeError, collect, parts_dir
from haptic_drake.errors import ModelFileError, OutputPathError
from haptic_drake.failures import SimulationFailure, is_simulation_failure
from tests.support.synthetic import synthetic_grasp

REPO = Path(__file__).resolve().parents[2]
SLOW = f"{__name__}:slow_grasp"
DELAY_ENV = "HAPTIC_DRAKE_TEST_DELAY"  # seconds slow_grasp waits before each grasp
PIDS_ENV = "HAPTIC_DRAKE_TEST_PIDS"  # a folder: slow_grasp touches a file named by its pid
FAIL_ENV = "HAPTIC_DRAKE_TEST_RAISE"  # "KIND:YAW[:OBJECT]": slow_grasp raises there
SAP_MESSAGE = (
    "The SAP solver failed to converge at simulation time = 0.421875. Reasons for "
    "divergence and possible solutions include: ..."
)  # Drake 1.51.1's message (multibody/plant/sap_driver.cc)


def slow_grasp(object_id: str, pose: GraspPose, config_yaml: str | None):
    """The synthetic grasp after ``$HAPTIC_DRAKE_TEST_DELAY`` s, noting the process that ran
    it; raises what ``$HAPTIC_DRAKE_TEST_RAISE`` says at one yaw. Top-level: it pickles."""
    folder = os.environ.get(PIDS_ENV)
    if folder:
        Path(folder, str(os.getpid())).touch()
    kind, _, where = os.environ.get(FAIL_ENV, "").partition(":")
    yaw, _, only = where.partition(":")
    if yaw and float(yaw) == pose.yaw_deg and only in ("", object_id):
        if kind == "sap":
            raise RuntimeError(SAP_MESSAGE)
        if kind == "bug":
            raise RuntimeError(f"a bug in the grasp code at yaw {pose.yaw_deg:g}")
        if kind == "interrupt":
            raise KeyboardInterrupt
    time.sleep(float(os.environ.get(DELAY_ENV, "0")))
    return synthetic_grasp(object_id, pose, config_yaml)


def _argv(out: Path, poses: str = "ring:12", *extra: str) -> list[str]:
    return ["collect", "--objects", "mug,bowl", "--poses", poses, "--out", str(out),
            "--chunk-size", "5", "--grasp-fn", SLOW, "--no-progress", *extra]


def _members(path: Path) -> dict[str, bytes]:
    """Every array of a .npz, byte for byte (the zip's timestamps aside)."""
    with zipfile.ZipFile(path) as z:
        return {name: z.read(name) for name in z.namelist()}


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An uninterrupted sweep of slow_grasp (without delay): what every run must give."""
    out = tmp_path_factory.mktemp("ref") / "ref.npz"
    assert main(_argv(out)) == 0
    return out


def _saved_grasps(out: Path) -> int:
    parts = parts_dir(out)
    return sum(len(load(p, check=False)) for p in parts.glob("*.npz")) + len(
        list((parts / "grasps").glob("*.npz")))


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting for a reaper has ended)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True
    return state != "Z"


def _wait_for(condition, what: str, limit: float = 60.0) -> None:
    """Wait (bounded) for ``condition()``: an event, not a duration, is what is tested."""
    deadline = time.monotonic() + limit
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what} after {limit:g} s")
        time.sleep(0.05)


# --------------------------------------------------------------------------- overwrites


def test_collect_refuses_to_overwrite_an_existing_database(capsys, tmp_path, reference):
    out = tmp_path / "db.npz"
    out.write_bytes(reference.read_bytes())  # a 24-grasp database
    before = out.read_bytes()
    assert main(_argv(out, "ring:2")) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(out) in err and "--force" in err
    assert "a grasp database of 24 grasps" in err
    assert out.read_bytes() == before and not parts_dir(out).exists()
    assert main(_argv(out, "ring:2", "--force")) == 0
    assert len(load(out)) == 4


def test_collect_refuses_to_overwrite_any_other_file(capsys, tmp_path):
    notes = tmp_path / "notes.npz"  # named as a database, but not one
    notes.write_text("my notes\n")
    assert main(_argv(notes, "ring:2")) == 2
    err = capsys.readouterr().err
    assert str(notes) in err and "not a grasp database" in err
    # The command line names its flags, the library its keywords: each only its own.
    assert "pass --force to replace it, or choose another --out" in err and "=True" not in err
    assert notes.read_text() == "my notes\n" and sorted(tmp_path.iterdir()) == [notes]
    with pytest.raises(OutputPathError) as library:
        collect("mug", "ring:2", notes, grasp_fn=slow_grasp, progress=False)
    assert str(library.value).endswith("; pass force=True to replace it, or choose another out")
    assert "--" not in str(library.value)


def test_resuming_a_forced_sweep_needs_no_force(tmp_path, reference, monkeypatch):
    out = tmp_path / "db.npz"
    out.write_text("old results\n")
    monkeypatch.setenv(FAIL_ENV, "interrupt:240")
    assert main(_argv(out, "ring:12", "--force")) == 130
    assert out.read_text() == "old results\n"  # replaced only when the sweep completes
    monkeypatch.delenv(FAIL_ENV)
    assert main(_argv(out, "ring:12", "--resume")) == 0
    assert _members(out) == _members(reference)


def test_a_parts_folder_with_nothing_finished_never_replaces_the_database(tmp_path, reference):
    """What a run killed before its first grasp leaves (a lock and no grasp) beside a
    finished database: --resume finds the database finished, without --force nothing runs."""
    out = tmp_path / "db.npz"
    out.write_bytes(reference.read_bytes())
    (parts_dir(out) / "grasps").mkdir(parents=True)
    (parts_dir(out) / "lock").write_text("999999 elsewhere\n")
    with pytest.raises(OutputPathError, match="force=True"):
        collect("mug,bowl", "ring:12", out, grasp_fn=slow_grasp, chunk_size=5, progress=False)
    with pytest.warns(StaleLockWarning):
        db = collect("mug,bowl", "ring:12", out, grasp_fn=slow_grasp, chunk_size=5,
                     resume=True, progress=False)
    assert db.equals(load(reference)) and out.read_bytes() == reference.read_bytes()
    assert not parts_dir(out).exists()


# --------------------------------------------------------------------------- two runs, one output


def _hold_lock(folder: Path) -> subprocess.Popen:
    """Another process holding the lock of ``folder`` until its stdin closes."""
    code = ("import sys; from haptic_drake.data.lock import folder_lock\n"
            f"with folder_lock({str(folder)!r}):\n"
            "    print('locked', flush=True); sys.stdin.read()\n")
    holder = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline() == "locked\n"
    return holder


def test_a_second_sweep_on_one_output_is_refused_at_once(capsys, tmp_path, reference,
                                                         monkeypatch):
    out = tmp_path / "db.npz"
    monkeypatch.setenv(FAIL_ENV, "interrupt:150")  # leave chunks to resume
    assert main(_argv(out)) == 130
    monkeypatch.delenv(FAIL_ENV)
    saved = sorted(p.name for p in parts_dir(out).rglob("*.npz"))
    holder = _hold_lock(parts_dir(out))
    try:
        lock_file = parts_dir(out) / "lock"
        capsys.readouterr()
        for extra in ([], ["--resume"]):
            assert main(_argv(out, "ring:12", *extra)) == 2
            err = capsys.readouterr().err.strip()
            assert err.count("\n") == 0, err
            assert f"lock file {lock_file}" in err and f"process {holder.pid} " in err
        assert sorted(p.name for p in parts_dir(out).rglob("*.npz")) == saved  # untouched
        with pytest.raises(FolderLockedError):
            with folder_lock(parts_dir(out)):
                pass
    finally:
        holder.communicate("")
    assert main(_argv(out, "ring:12", "--resume")) == 0  # the lock is free again
    assert _members(out) == _members(reference)


def test_a_stale_lock_is_taken_over(tmp_path):
    folder = tmp_path / "parts"
    folder.mkdir()
    holder = _hold_lock(folder)
    holder.kill()  # SIGKILL: its lock file stays, naming it
    holder.wait()
    assert (folder / "lock").read_text().split()[0] == str(holder.pid)
    with pytest.warns(StaleLockWarning, match=f"process {holder.pid} .*ended"):
        with folder_lock(folder) as path:
            assert path.read_text().split()[0] == str(os.getpid())
    assert not (folder / "lock").exists()


def test_killing_collect_ends_its_workers_and_loses_no_finished_grasp(capsys, tmp_path):
    """``kill -9`` of the main process of ``collect --workers 2``: its workers exit, a
    concurrent run is refused meanwhile, and --resume (taking over the stale lock)
    gives the uninterrupted database."""
    out, pids = tmp_path / "db.npz", tmp_path / "pids"
    pids.mkdir()
    env = {**os.environ, DELAY_ENV: "0.2", PIDS_ENV: str(pids)}
    main_process = subprocess.Popen(
        [sys.executable, "-m", "haptic_drake", *_argv(out, "ring:40", "--workers", "2")],
        cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: len(list(pids.iterdir())) >= 2, "both workers to start grasps")
        _wait_for(lambda: _saved_grasps(out) >= 3, "some finished grasps")
        capsys.readouterr()
        assert main(_argv(out, "ring:40", "--resume")) == 2  # while it runs
        assert f"process {main_process.pid} " in capsys.readouterr().err
    finally:
        main_process.kill()
        main_process.wait()
    workers = [int(p.name) for p in pids.iterdir()]
    assert len(workers) == 2 and main_process.pid not in workers
    _wait_for(lambda: not any(_alive(pid) for pid in workers), "the workers to exit", 15.0)
    kept = _saved_grasps(out)
    assert 3 <= kept < 80
    capsys.readouterr()
    assert main(_argv(out, "ring:40", "--resume")) == 0
    err = capsys.readouterr().err  # the CLI says so in one line
    assert "haptic-drake: warning: taking over the stale lock" in err
    assert f"process {main_process.pid} " in err
    reference = tmp_path / "reference.npz"  # the same sweep, uninterrupted
    assert main(_argv(reference, "ring:40")) == 0
    assert _members(out) == _members(reference)


# ---------------------------------------------------------------- interrupted inside a chunk


def test_an_interrupt_inside_a_chunk_keeps_its_finished_grasps(capsys, tmp_path, reference,
                                                               monkeypatch):
    out = tmp_path / "db.npz"
    monkeypatch.setenv(FAIL_ENV, "interrupt:120")  # the mug's 5th grasp, 1st chunk
    assert main(_argv(out)) == 130
    assert _saved_grasps(out) == 4  # poses 0-3 of the chunk
    capsys.readouterr()
    assert main(_argv(out, "ring:12")) == 2  # without --resume: refused, named as a flag
    err = capsys.readouterr().err
    assert "holds an unfinished sweep; pass --resume to finish it" in err and "=True" not in err
    monkeypatch.setenv(FAIL_ENV, "bug:0:025_mug")  # stops the resume if pose 0 is redone
    assert main(_argv(out, "ring:12", "--resume")) == 0
    assert _members(out) == _members(reference)


# --------------------------------------------------------------------------- full disk


@pytest.mark.parametrize("failing", ["grasp", "database"])
def test_a_full_disk_is_one_line_and_keeps_finished_grasps(capsys, tmp_path, reference,
                                                           monkeypatch, failing):
    from haptic_drake.data import database

    out = tmp_path / "db.npz"
    real = database.atomic_write
    writes = []

    def full_disk(path, write):
        writes.append(Path(path))
        if (failing == "grasp" and len(writes) == 4) or (failing == "database" and path == out):
            def partial(f):
                f.write(b"\0" * 100)
                raise OSError(errno.ENOSPC, "No space left on device")
            return real(path, partial)
        return real(path, write)

    monkeypatch.setattr(database, "atomic_write", full_disk)
    assert main(_argv(out)) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert str(writes[-1]) in err and "B free" in err and "needs up to" in err
    assert "--resume" in err and not out.exists()
    assert _saved_grasps(out) == (3 if failing == "grasp" else 24)
    assert not list(tmp_path.rglob(".*.tmp"))  # no half-written file is left
    monkeypatch.setattr(database, "atomic_write", real)
    assert main(_argv(out, "ring:12", "--resume")) == 0
    assert _members(out) == _members(reference)


# --------------------------------------------------------------------------- failures: data or bug


def test_a_drake_solver_failure_is_recorded_as_data(tmp_path, monkeypatch):
    monkeypatch.setenv(FAIL_ENV, "sap:60")
    db = collect("mug", "ring:12", tmp_path / "db.npz", grasp_fn=slow_grasp, progress=False)
    failed = np.flatnonzero(db.status == "sim_failure")
    assert list(db.yaw_deg[failed]) == [60.0]
    assert db.reason[failed[0]] == f"RuntimeError: {SAP_MESSAGE}"
    assert is_simulation_failure(RuntimeError(SAP_MESSAGE))
    assert is_simulation_failure(SimulationFailure("the grasp function says so"))


@pytest.mark.parametrize("workers", [1, 2])
def test_a_bug_in_a_grasp_stops_the_sweep_with_its_traceback(tmp_path, monkeypatch, workers):
    out = tmp_path / "db.npz"
    monkeypatch.setenv(FAIL_ENV, "bug:150")  # the mug's 6th grasp
    with pytest.raises(RuntimeError, match="a bug in the grasp code at yaw 150") as caught:
        collect("mug", "ring:12", out, grasp_fn=slow_grasp, chunk_size=5, workers=workers,
                progress=False)
    assert type(caught.value) is RuntimeError  # its own type, not a SweepError
    notes = "\n".join(caught.value.__notes__)
    assert "tests.data.test_sweep_runs:slow_grasp for 025_mug at yaw 150" in notes
    assert "rerun with resume=True" in notes and "--resume" not in notes
    assert not out.exists()
    if workers == 1:
        assert _saved_grasps(out) == 5  # what finished before it is kept
        assert any(entry.name == "slow_grasp" for entry in caught.traceback)
    else:
        assert "raise RuntimeError(f\"a bug in the grasp code" in str(caught.value.__cause__)
    monkeypatch.delenv(FAIL_ENV)
    db = collect("mug", "ring:12", out, grasp_fn=slow_grasp, chunk_size=5, resume=True,
                 progress=False)
    assert "sim_failure" not in set(db.status)


@pytest.mark.parametrize(
    "error",
    [RuntimeError("an ordinary RuntimeError"), ValueError(SAP_MESSAGE),
     RuntimeError("Simulator stopped at time 0.5 because a user's system failed")],
)
def test_only_drake_solver_failures_are_simulation_failures(error):
    assert not is_simulation_failure(error)


@pytest.fixture(scope="module")
def mug_runner():
    from haptic_drake.sim.grasp import GraspRunner

    return GraspRunner("mug")


def test_grasp_runner_records_a_solver_failure_and_raises_anything_else(mug_runner,
                                                                         monkeypatch):
    class FailingSimulator:
        """The runner's simulator, whose AdvanceTo raises as Drake would."""

        def __init__(self, simulator, message):
            self._simulator, self._message = simulator, message

        def __getattr__(self, name):
            return getattr(self._simulator, name)

        def AdvanceTo(self, t):  # noqa: N802 (Drake's name)
            raise RuntimeError(self._message)

    real = mug_runner.simulator
    monkeypatch.setattr(mug_runner, "simulator", FailingSimulator(real, SAP_MESSAGE))
    outcome = mug_runner.run(GraspPose(0.0), full_cycle=False)
    assert outcome.status == "sim_failure" and outcome.reason == SAP_MESSAGE
    bug = "Failure at systems/framework/diagram.cc: bad port"
    monkeypatch.setattr(mug_runner, "simulator", FailingSimulator(real, bug))
    with pytest.raises(RuntimeError, match="bad port"):
        mug_runner.run(GraspPose(0.0), full_cycle=False)


# --------------------------------------------------------------------------- resume messages


def test_a_resume_refusal_says_what_differs_in_the_chunking(tmp_path, monkeypatch):
    out = tmp_path / "db.npz"
    monkeypatch.setenv(FAIL_ENV, "interrupt:0")  # stops at the bowl: the mug's chunks kept
    with pytest.raises(KeyboardInterrupt):
        collect("mug,bowl", "ring:12", out, grasp_fn=_stop_at_bowl, chunk_size=5,
                progress=False)
    monkeypatch.delenv(FAIL_ENV)
    # Other objects order: the objects say it; no "other chunking (chunk size 5, now 5)".
    with pytest.raises(ResumeError, match="other objects") as caught:
        collect("bowl,mug", "ring:12", out, grasp_fn=_stop_at_bowl, chunk_size=5,
                resume=True, progress=False)
    assert "chunk size 5, now 5" not in str(caught.value)
    # A chunk file that is no chunk of this sweep (renamed): says which it holds.
    parts = parts_dir(out)
    (parts / "000-025_mug-00000.npz").rename(parts / "000-025_mug-00007.npz")
    with pytest.raises(ResumeError) as caught:
        collect("mug,bowl", "ring:12", out, grasp_fn=_stop_at_bowl, chunk_size=5,
                resume=True, progress=False)
    message = str(caught.value)
    assert "000-025_mug-00007.npz holds 025_mug chunk 0, poses 0-4, chunk size 5" in message
    assert "no chunk of this sweep" in message and "chunk size 5, now 5" not in message
    with pytest.raises(ResumeError, match=r"other chunking \(chunk size 5, now 4\)"):
        collect("mug,bowl", "ring:12", out, grasp_fn=_stop_at_bowl, chunk_size=4,
                resume=True, progress=False)


def _stop_at_bowl(object_id: str, pose: GraspPose, config_yaml: str | None):
    if object_id == "024_bowl" and os.environ.get(FAIL_ENV):
        raise KeyboardInterrupt
    return synthetic_grasp(object_id, pose, config_yaml)


@pytest.mark.parametrize("error, setup", [(ModelFileError("malformed model file x.sdf"), True),
                                          (FileNotFoundError("no x.sdf"), True),
                                          (TypeError("a bug while building"), False)])
def test_only_an_unusable_model_or_config_is_a_setup_error(monkeypatch, error, setup):
    """Building the physics scene: a model file or config that cannot be used stops the
    sweep in one line (GraspSetupError); any other error is a bug and keeps its type."""
    import haptic_drake.sim.grasp

    def broken(*args, **kwargs):
        raise error

    monkeypatch.setattr(haptic_drake.sim.grasp, "GraspRunner", broken)
    monkeypatch.setattr(sweep, "_RUNNERS", {})
    expected = sweep.GraspSetupError if setup else type(error)
    with pytest.raises(expected, match=str(error).split(":")[0]):
        sweep.drake_grasp("025_mug", GraspPose(0.0), None)
