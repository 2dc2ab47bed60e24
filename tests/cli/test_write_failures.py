"""What the command line does when its output cannot be written, or its work is cut short:
an export never replaces its input, a --render folder is checked before the physics and
a failed picture never hides the result, a full disk is one line, a closed pipe a quiet
exit, Ctrl-C during the render stops it, a forbidden --meshcat is bad input; and the
examples report bad input as the CLI does.

The physics is replaced by doubles (a synthetic grasp, a made-up physics trial): these
tests are about the command line, not the simulation.
"""

from __future__ import annotations

import errno
import json
import os
import runpy
import signal
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from haptic_drake.catalog import OBJECTS
from haptic_drake.cli import main
from haptic_drake.contact_types import GraspPose
from tests.support.synthetic import synthetic_grasp

ROOT = Path(__file__).resolve().parents[2]
SYNTHETIC = "tests.support.synthetic:synthetic_grasp"
UNWRITABLE = Path("/proc")
"""A folder nobody may create files in, root included (mode bits do not stop root)."""


def _one_error_line(err: str, *words: str) -> None:
    assert err.startswith("haptic-drake: error: ") and err.count("\n") == 1, err
    for word in words:
        assert word in err, (word, err)


@pytest.fixture(scope="module")
def tiny_db(tmp_path_factory) -> Path:
    """A real grasp database of 4 synthetic grasps of the mug."""
    path = tmp_path_factory.mktemp("db") / "tiny.npz"
    assert main(["collect", "--objects", "mug", "--poses", "ring:4", "--out", str(path),
                 "--grasp-fn", SYNTHETIC, "--no-progress"]) == 0
    return path


# --------------------------------------------------------------------------- db export


def test_an_export_never_writes_over_its_own_input(tiny_db, tmp_path, capsys):
    db = tmp_path / "h.npz"
    db.write_bytes(tiny_db.read_bytes())
    link = tmp_path / "link.npz"
    link.symlink_to(db)
    for target in (db, tmp_path / "." / "h.npz", link):
        for force in ([], ["--force"]):
            assert main(["db", "export", str(db), "--csv", str(target), *force]) == 2
            _one_error_line(capsys.readouterr().err, "is the database being exported")
    assert db.read_bytes() == tiny_db.read_bytes()


def test_an_export_replaces_another_database_only_with_force(tiny_db, tmp_path, capsys):
    other = tmp_path / "other.npz"
    other.write_bytes(tiny_db.read_bytes())
    assert main(["db", "export", str(tiny_db), "--csv", str(other)]) == 2
    _one_error_line(capsys.readouterr().err, "is a grasp database", "--force")
    assert other.read_bytes() == tiny_db.read_bytes()
    assert main(["db", "export", str(tiny_db), "--csv", str(other), "--force"]) == 0
    assert other.read_text().startswith("object,pose_index,")


def test_an_export_replaces_an_earlier_export_but_no_other_file(tiny_db, tmp_path, capsys):
    out, notes = tmp_path / "h.csv", tmp_path / "notes.txt"
    notes.write_text("mine\n")
    assert main(["db", "export", str(tiny_db), "--csv", str(out)]) == 0
    first = out.read_bytes()
    assert main(["db", "export", str(tiny_db), "--csv", str(out)]) == 0  # re-export: fine
    assert out.read_bytes() == first
    capsys.readouterr()
    assert main(["db", "export", str(tiny_db), "--csv", str(notes)]) == 2
    _one_error_line(capsys.readouterr().err, "notes.txt", "--force")
    assert notes.read_text() == "mine\n"


# --------------------------------------------------------------------------- --render


class FakeRunner:
    """GraspRunner's face, with the synthetic grasp instead of the physics."""

    def __init__(self, object_id, config=None, meshcat=None):
        from haptic_drake.config import GraspConfig

        self.object_id, self.config, self.last_wall_time = object_id, config or GraspConfig(), 0.1
        self.last_read_positions = None

    def run(self, pose: GraspPose):
        self.last_read_positions = np.zeros(3)
        return synthetic_grasp(self.object_id, pose, None)


class NoPhysics:
    def __init__(self, *args, **kwargs):
        raise AssertionError("the physics started, but the input was bad")


def test_grasp_render_into_an_unwritable_folder_is_refused_before_the_physics(
        monkeypatch, capsys):
    import haptic_drake.sim.grasp as grasp

    monkeypatch.setattr(grasp, "GraspRunner", NoPhysics)
    assert main(["grasp", "--object", "mug", "--render", str(UNWRITABLE / "x.png")]) == 2
    _one_error_line(capsys.readouterr().err, "--render", str(UNWRITABLE))


def _render_fails(*args, **kwargs):
    raise OSError(errno.EROFS, os.strerror(errno.EROFS))


def test_a_grasp_picture_that_cannot_be_written_after_all_comes_after_the_result(
        monkeypatch, capsys, tmp_path):
    import haptic_drake.sim.grasp as grasp
    import haptic_drake.sim.render as render

    monkeypatch.setattr(grasp, "GraspRunner", FakeRunner)
    monkeypatch.setattr(render, "render_grasp", _render_fails)
    picture = tmp_path / "x.png"
    assert main(["grasp", "--object", "mug", "--json", "--render", str(picture)]) == 1
    captured = capsys.readouterr()
    assert json.loads(captured.out)["object"] == "025_mug"  # the result, whole
    _one_error_line(captured.err, "--render", str(picture), "Read-only file system")
    assert not picture.exists()


def _physics_trial(*args, **kwargs):
    """identify_in_physics_from_files' (trial, setup), made up."""
    objects = ("025_mug", "024_bowl")
    trial = SimpleNamespace(
        object="025_mug", objects=objects, decided_object="025_mug", decided=True,
        correct=True, grasps=1, poses_deg=[10.0], beliefs=[[0.99, 0.01]],
        object_poses=[[0.0] * 6], wall_times_s=[0.1])
    runner = SimpleNamespace(last_read_positions=np.zeros(3), last_read_contacts=None,
                             parts=SimpleNamespace(config=None,
                                                   scene=SimpleNamespace(wrist_base=None)))
    setup = SimpleNamespace(
        runner=runner, threshold=0.9, strategy="passive", train_paths=[],
        config=SimpleNamespace(features=SimpleNamespace(method="PN"),
                               likelihood=SimpleNamespace(name="votes")))
    return trial, setup


def test_an_identify_picture_that_cannot_be_written_comes_after_the_decision(
        monkeypatch, capsys, tmp_path):
    import haptic_drake.diagrams.from_files as diagrams
    import haptic_drake.sim.render as render

    monkeypatch.setattr(diagrams, "identify_in_physics_from_files", _physics_trial)
    monkeypatch.setattr(render, "render_grasp", _render_fails)
    picture = tmp_path / "x.png"
    assert main(["identify", "--physics", "--object", "mug", "--render", str(picture)]) == 1
    captured = capsys.readouterr()
    assert "decision: 025_mug after 1 grasps" in captured.out
    assert captured.err.endswith("Read-only file system\n")
    assert captured.err.splitlines()[-1].startswith("haptic-drake: error: --render: ")


def test_identify_render_into_an_unwritable_folder_is_refused_before_the_physics(
        monkeypatch, capsys):
    import haptic_drake.diagrams.from_files as diagrams

    monkeypatch.setattr(diagrams, "identify_in_physics_from_files", NoPhysics)
    assert main(["identify", "--physics", "--object", "mug",
                 "--render", str(UNWRITABLE / "x.png")]) == 2
    _one_error_line(capsys.readouterr().err, "--render")


def test_ctrl_c_at_the_start_of_the_render_stops_it_with_no_picture(monkeypatch, capsys,
                                                                     tmp_path):
    """The render loads trimesh, whose import guards catch BaseException: a Ctrl-C that
    lands there was swallowed and the picture written (exit 0). Here a stand-in for that
    code swallows the KeyboardInterrupt the same way."""
    import haptic_drake.sim.grasp as grasp
    import haptic_drake.sim.render as render
    from haptic_drake.sim.scene import add_grasp_scene

    real_renderable = render._renderable

    def swallowing_renderable(scene, folder):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10_000):  # the Python handler runs here
                pass
        except BaseException:  # what trimesh's `except BaseException` import guards do
            pass
        real_renderable(scene, folder)

    class Runner(FakeRunner):
        def run(self, pose):
            from pydrake.systems.framework import DiagramBuilder

            outcome = super().run(pose)
            scene = add_grasp_scene(DiagramBuilder(), self.object_id, self.config.scene)
            self.last_read_positions = scene.plant.GetPositions(
                scene.plant.CreateDefaultContext())
            return outcome

    monkeypatch.setattr(grasp, "GraspRunner", Runner)
    monkeypatch.setattr(render, "_renderable", swallowing_renderable)
    picture = tmp_path / "x.png"
    assert main(["grasp", "--object", "foam_brick", "--render", str(picture)]) == 130
    assert capsys.readouterr().err.endswith("haptic-drake: interrupted\n")
    assert not picture.exists()
    assert sorted(os.listdir(tmp_path)) == []  # no temporary file either


def test_ctrl_c_while_the_render_module_imports_is_an_interrupt_with_no_picture(
        monkeypatch, capsys, tmp_path):
    """A Ctrl-C in the first milliseconds of the render landed in pydrake's module
    imports, which pybind11 turns into "ImportError: initialization failed" (a traceback,
    exit 1, in 7 of 9 tries). A stand-in import does what pybind11 does."""
    import importlib.abc

    import haptic_drake.sim.grasp as grasp

    class InterruptedImport(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name == "haptic_drake.sim.render":
                try:
                    os.kill(os.getpid(), signal.SIGINT)
                    for _ in range(10_000):  # the Python handler runs here
                        pass
                except KeyboardInterrupt as e:
                    raise ImportError("initialization failed") from e
            return None  # the usual finders import it

    monkeypatch.setattr(grasp, "GraspRunner", FakeRunner)
    monkeypatch.delitem(sys.modules, "haptic_drake.sim.render", raising=False)
    monkeypatch.setattr(sys, "meta_path", [InterruptedImport(), *sys.meta_path])
    picture = tmp_path / "x.png"
    assert main(["grasp", "--object", "foam_brick", "--render", str(picture)]) == 130
    assert capsys.readouterr().err == "haptic-drake: interrupted\n"
    assert sorted(os.listdir(tmp_path)) == []


def test_an_error_a_library_raised_from_a_ctrl_c_is_an_interrupt(capsys):
    from haptic_drake.reporting import run_reporting

    def interrupted():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as e:
            raise ImportError("initialization failed") from e

    assert run_reporting(interrupted) == 130
    assert capsys.readouterr().err == "haptic-drake: interrupted\n"
    with pytest.raises(ImportError):  # an ImportError of its own stays a failure
        run_reporting(lambda: __import__("no_such_module_here"))


# --------------------------------------------------------------------------- disk full


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EDQUOT])
def test_a_full_disk_anywhere_is_one_line_naming_the_output(monkeypatch, capsys, tmp_path,
                                                            code):
    """Even raw (no file name) and wrapped in another error, as a worker's would be."""
    import haptic_drake.cli.database as database

    def export_fills_the_disk(args):
        try:
            raise OSError(code, os.strerror(code))
        except OSError as e:
            raise RuntimeError("the export failed") from e

    monkeypatch.setattr(database, "run_db_export", export_fills_the_disk)
    out = tmp_path / "h.csv"
    assert main(["db", "export", "any.npz", "--csv", str(out)]) == 1
    err = capsys.readouterr().err
    _one_error_line(err, f"cannot write {out}", " free")
    assert ("quota" if code == errno.EDQUOT else "the disk is full") in err


def test_an_atomic_write_on_a_full_disk_names_the_file_and_what_it_needed(tmp_path):
    from haptic_drake.fileio import DiskFullError, atomic_write

    target = tmp_path / "t.bin"

    def fills(f):
        f.write(b"x" * 5000)
        f.flush()
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    with pytest.raises(DiskFullError) as caught:
        atomic_write(target, fills)
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(target)
    message = str(caught.value)
    assert message.startswith(f"cannot write {target}: the disk is full (")
    assert "free; it filled after 5.0 kB of the file" in message
    assert os.listdir(tmp_path) == []  # the temporary file is gone


# --------------------------------------------------------------------------- closed pipe


class ClosedPipe:
    def write(self, text):
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    def flush(self):
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")


def test_a_closed_stdout_is_a_quiet_exit_141(monkeypatch, capsys, tiny_db):
    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    assert main(["db", "info", str(tiny_db)]) == 141
    assert capsys.readouterr().err == ""


def test_db_info_into_a_pipe_that_closed_exits_quietly(tiny_db):
    """`haptic-drake db info BIG.npz | head -1`, with the reader gone before the first
    line (so that the outcome does not hang on timing)."""
    proc = subprocess.Popen([sys.executable, "-m", "haptic_drake", "db", "info", str(tiny_db)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT,
                            env={**os.environ, "DRAKE_ALLOW_NETWORK": "package_map"})
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait() == 141 and err == "", err


# --------------------------------------------------------------------------- --meshcat


@pytest.mark.parametrize("argv", [["grasp", "--object", "mug", "--meshcat"],
                                  ["identify", "--physics", "--object", "mug", "--meshcat"]])
def test_meshcat_that_drake_allow_network_forbids_is_bad_input_before_any_work(
        monkeypatch, capsys, argv):
    import haptic_drake.diagrams.from_files as diagrams
    import haptic_drake.sim.grasp as grasp

    monkeypatch.setenv("DRAKE_ALLOW_NETWORK", "package_map")
    monkeypatch.setattr(grasp, "GraspRunner", NoPhysics)
    monkeypatch.setattr(diagrams, "identify_in_physics_from_files", NoPhysics)
    assert main(argv) == 2
    _one_error_line(capsys.readouterr().err, "--meshcat", "DRAKE_ALLOW_NETWORK=package_map",
                    "DRAKE_ALLOW_NETWORK=package_map:meshcat")


@pytest.mark.parametrize("value, allowed", [(None, True), ("", True), ("meshcat", True),
                                            ("lcm:meshcat", True), ("none", False),
                                            ("package_map", False), ("lcm", False)])
def test_meshcat_is_allowed_as_drake_reads_the_setting(value, allowed):
    from haptic_drake.sim.meshcat import meshcat_allowed

    assert meshcat_allowed(value) is allowed


# --------------------------------------------------------------------------- help, examples


def test_grasp_help_lists_every_catalogued_object(capsys):
    with pytest.raises(SystemExit):
        main(["grasp", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for o in OBJECTS:
        assert o.alias in text, o.alias
    assert f"{len(OBJECTS)} catalogued objects" in text


@pytest.mark.parametrize("name, argv, words", [
    ("replay_one_object", ["--object", "teapot"], ["unknown object 'teapot'"]),
    ("replay_one_object", ["--train", "missing.npz"], ["missing.npz", "no such file"]),
    ("grasp_ring", ["--object", "teapot"], ["unknown object 'teapot'"]),
    ("replay_one_object", ["--trials", "0"], ["--trials must be >= 1, got 0"]),
    ("grasp_ring", ["--yaws", "abc"], ["--yaws 'abc'", "comma-separated hand yaws"]),
    ("grasp_ring", ["--yaws", "0,720"], ["--yaws '0,720'", "[0, 360)"]),
    ("grasp_ring", ["--graphviz", "missing_dir/x.dot"], ["missing_dir", "does not exist"]),
    ("identify_in_physics", ["--graphviz", "missing_dir/x.dot"], ["missing_dir", "does not exist"]),
    ("compose_two_classifiers", ["--grasps", "0"], ["--grasps must be >= 1, got 0"]),
])
def test_the_examples_report_bad_input_as_the_cli_does(monkeypatch, capsys, name, argv,
                                                        words):
    script = ROOT / "examples" / f"{name}.py"
    monkeypatch.setattr(sys, "argv", [str(script), *argv])
    with pytest.raises(SystemExit) as exit_:
        runpy.run_path(str(script), run_name="__main__")
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{name}.py: error: ") and err.count("\n") == 1, err
    for word in words:
        assert word in err
