"""Issue 25 (items 6 and 7): ``objects add`` and the catalogue refuse bad input in one line
and leave nothing behind (no half model folder, no model without its entry); names that
would shadow the built-in objects are refused; a symlinked catalogue can be added to; the
simplified collision surface stays within 1 mm of the scan's."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from haptic_drake import catalog
from haptic_drake.cli import main
from haptic_drake.object_catalog import CatalogError, read_catalog


def _brick(folder: Path, name: str = "brick.ply") -> Path:
    mesh = folder / "meshes" / name
    mesh.parent.mkdir(exist_ok=True)
    trimesh.creation.box(extents=(0.06, 0.05, 0.04)).export(str(mesh))
    return mesh


def _add(cat: Path, *args: str) -> int:
    return main(["objects", "add", str(cat), *args])


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("haptic-drake: error: "), err
    return err


def _nothing_left(folder: Path) -> None:
    """No catalogue written and no model (nor its cache folder) beside it."""
    assert sorted(p.name for p in folder.iterdir()) == ["meshes"]


def test_a_model_file_that_is_not_xml_is_refused_by_add_and_by_check(tmp_path, capsys):
    bad = tmp_path / "meshes" / "bad.sdf"
    bad.parent.mkdir()
    bad.write_text("not xml at all\n")
    cat = tmp_path / "c.yaml"
    assert _add(cat, "--model", str(bad), "--id", "bad", "--mass", "0.1", "--size", "0.1", "0.1", "0.1") == 2
    assert f"object bad: model file {bad} is not XML (syntax error: line 1, column 0)" in _one_line(capsys)
    _nothing_left(tmp_path)
    cat.write_text("objects:\n- id: bad\n  model: meshes/bad.sdf\n  mass: 0.1\n  size: [0.1, 0.1, 0.1]\n")
    assert main(["objects", "check", str(cat), "--yaws", "0"]) == 2
    assert f"object bad: model file {bad} is not XML" in _one_line(capsys)


def test_a_model_file_drake_cannot_use_is_one_line(tmp_path, capsys):
    sdf = tmp_path / "meshes" / "part.sdf"
    sdf.parent.mkdir()
    sdf.write_text('<?xml version="1.0"?>\n<sdf version="1.9"><model name="part"><link name="part">'
                   "</link></model></sdf>\n")
    cat = tmp_path / "c.yaml"
    assert _add(cat, "--model", str(sdf), "--id", "part", "--body", "other", "--mass", "0.1",
                "--size", "0.1", "0.1", "0.1") == 2
    assert f"model file {sdf} has no body named 'other'" in _one_line(capsys)
    _nothing_left(tmp_path)
    sdf.write_text('<?xml version="1.0"?>\n<sdf version="1.9"><model><link name="part"/></model></sdf>\n')
    assert _add(cat, "--model", str(sdf), "--id", "part", "--mass", "0.1", "--size", "0.1", "0.1", "0.1") == 2
    assert f"model file {sdf}: Drake cannot load it" in _one_line(capsys)


def test_not_xml_names_the_file_and_the_root(tmp_path):
    from haptic_drake.object_catalog import _not_xml

    path = tmp_path / "x.sdf"
    path.write_text("not xml")
    assert _not_xml(path, "sdf").startswith("is not XML (syntax error: line 1")
    path.write_text("<robot name='r'/>")
    assert _not_xml(path, "sdf") == "is XML but its root is <robot>, not <sdf>"
    assert _not_xml(path, "robot") is None


@pytest.mark.parametrize("flags, message", [
    (["--stance-rpy-deg", "nan", "0", "0"], "stance_rpy_deg must be finite degrees, got nan, 0, 0"),
    (["--stance-rpy-deg", "0", "inf", "0"], "stance_rpy_deg must be finite degrees, got 0, inf, 0"),
    (["--inertia", "nan", "1e-4", "1e-4", "0", "0", "0"],
     "inertia is not finite (got nan, 0.0001, 0.0001, 0, 0, 0 kg m^2)"),
    (["--friction", "nan"], "friction must be a finite number >= 0, got nan"),
    (["--friction", "inf"], "friction must be a finite number >= 0, got inf"),
    (["--mass", "1e9"], "mass 1e+09 kg is more than the hand can hold (at most 6 kg"),
])
def test_a_non_finite_or_implausible_number_is_one_line_and_leaves_nothing(tmp_path, capsys, flags, message):
    mesh = _brick(tmp_path)
    mass = [] if "--mass" in flags else ["--mass", "0.1"]
    assert _add(tmp_path / "c.yaml", "--mesh", str(mesh), "--id", "b", *mass, *flags) == 2
    assert message in _one_line(capsys)
    _nothing_left(tmp_path)


def test_the_mass_bound_is_the_hands_payload(tmp_path, capsys):
    mesh = _brick(tmp_path)
    assert _add(tmp_path / "c.yaml", "--mesh", str(mesh), "--id", "heavy", "--mass", "6") == 0
    assert _add(tmp_path / "c.yaml", "--mesh", str(mesh), "--id", "heavier", "--mass", "6.01") == 2
    assert "mass 6.01 kg is more than the hand can hold" in _one_line(capsys)


@pytest.mark.parametrize("name, message", [
    ("24", "'24' is a built-in object's id number"),
    ("025", "'025' is a built-in object's id number"),
    ("65", "'65' is a built-in object's id number"),
    ("paper5", "'paper5' is a built-in object set's name"),
    ("YCB20", "'YCB20' is a built-in object set's name"),
    ("all", "'all' is a built-in object set's name"),
    ("bowl", "'bowl' is already a built-in object"),
    ("025_mug", "'025_mug' is already a built-in object"),
])
@pytest.mark.parametrize("field", ["--id", "--alias"])
def test_a_name_that_would_shadow_a_built_in_object_or_set_is_refused(tmp_path, capsys, name, message, field):
    mesh = _brick(tmp_path)
    ids = ["--id", name] if field == "--id" else ["--id", "my_brick", "--alias", name]
    assert _add(tmp_path / "c.yaml", "--mesh", str(mesh), *ids, "--mass", "0.1") == 2
    assert message in _one_line(capsys)
    _nothing_left(tmp_path)


def test_a_name_that_is_a_number_of_no_built_in_object_is_fine(tmp_path):
    assert _add(tmp_path / "c.yaml", "--mesh", str(_brick(tmp_path)), "--id", "901", "--mass", "0.1") == 0
    catalog.use_catalog(tmp_path / "c.yaml")
    assert catalog.resolve_object("901").ycb_id == "901"
    assert catalog.resolve_object("24").ycb_id == "024_bowl"


def test_a_missing_mass_says_it_is_missing(tmp_path):
    _brick(tmp_path)
    cat = tmp_path / "c.yaml"
    cat.write_text("objects:\n- id: b\n  mesh: meshes/brick.ply\n")
    with pytest.raises(CatalogError, match=r"c\.yaml: object b: mass is missing \(kg, > 0\)$"):
        read_catalog(cat)
    cat.write_text("objects:\n- id: b\n  mesh: meshes/brick.ply\n  mass: 0\n")
    with pytest.raises(CatalogError, match="object b: mass must be > 0 kg, got 0$"):
        read_catalog(cat)


def test_a_mesh_of_an_implausible_size_says_its_size_and_the_unit_that_fits(tmp_path, capsys):
    three_m = tmp_path / "meshes" / "big.obj"
    three_m.parent.mkdir()
    trimesh.creation.box(extents=(3000.0, 50.0, 40.0)).export(str(three_m))
    assert _add(tmp_path / "c.yaml", "--mesh", str(three_m), "--units", "mm", "--id", "b", "--mass", "0.1") == 2
    err = _one_line(capsys)
    assert ("big.obj: 3 m across with units: mm (3000 in the file's numbers), more than a "
            "hand-held object's 2 m; no unit (m, mm) makes it 5 mm to 2 m across") in err
    assert "set units to m" not in err
    tiny = tmp_path / "meshes" / "tiny.obj"
    trimesh.creation.box(extents=(0.3, 0.2, 0.1)).export(str(tiny))  # a 300 mm part, in m
    assert _add(tmp_path / "c.yaml", "--mesh", str(tiny), "--units", "mm", "--id", "t", "--mass", "0.1") == 2
    assert ("tiny.obj: 0.0003 m across with units: mm (0.3 in the file's numbers), less than a "
            "hand-held object's 5 mm; with units: m it is 300 mm across: set units to m") in _one_line(capsys)
    _nothing_left(tmp_path)


@pytest.mark.parametrize("suffix, kind", [(".stl", "STL"), (".obj", "OBJ"), (".ply", "PLY"), (".glb", "glTF binary (GLB)")])
def test_a_garbage_mesh_file_is_not_a_readable_file_of_its_format(tmp_path, capsys, suffix, kind):
    garbage = tmp_path / "meshes" / f"junk{suffix}"
    garbage.parent.mkdir()
    garbage.write_bytes(np.random.default_rng(0).integers(0, 256, 3000, dtype=np.uint8).tobytes())
    assert _add(tmp_path / "c.yaml", "--mesh", str(garbage), "--id", "j", "--mass", "0.1") == 2
    err = _one_line(capsys)
    assert f"mesh file {garbage}: not a readable {kind} file" in err
    assert "module" not in err
    _nothing_left(tmp_path)


def test_check_inertia_says_a_nan_inertia_is_not_finite():
    from haptic_drake.object_catalog import check_inertia

    with pytest.raises(CatalogError, match=r"^here: inertia is not finite \(got nan, 0, 0.0001, 0, 0, 0 kg m\^2\)$"):
        check_inertia([float("nan"), 0.0, 1e-4, 0.0, 0.0, 0.0], "here")


def _fail_on_write(monkeypatch, module: str, after: int) -> None:
    """Make ``module``'s atomic_write_text raise a full disk after ``after`` good writes."""
    import importlib

    from haptic_drake.fileio import DiskFullError

    target = importlib.import_module(module)
    real = target.atomic_write_text
    calls = []

    def write(path, text):
        calls.append(path)
        if len(calls) > after:
            raise DiskFullError(path, errno.ENOSPC)
        return real(path, text)

    monkeypatch.setattr(target, "atomic_write_text", write)


def _dense_box(path: Path) -> Path:
    """A scan-like box: 12288 triangles (so its collision is simplified), 0.1 mm noise."""
    box = trimesh.creation.box(extents=(0.16, 0.21, 0.06))
    for _ in range(5):
        box = box.subdivide()
    box.vertices += np.random.default_rng(0).normal(0.0, 1e-4, box.vertices.shape)
    path.parent.mkdir(exist_ok=True)
    box.export(str(path))
    return path


@pytest.mark.parametrize("after", [0, 3])  # the first file (collision), the last (facts)
def test_a_full_disk_while_the_model_is_written_leaves_no_model_folder(tmp_path, monkeypatch, capsys, after):
    ball = tmp_path / "meshes" / "ball.ply"  # 5120 triangles: collision, visual, SDF, facts
    ball.parent.mkdir()
    trimesh.creation.icosphere(subdivisions=4, radius=0.03).export(str(ball))
    _fail_on_write(monkeypatch, "haptic_drake.assets.user_models", after)
    assert _add(tmp_path / "c.yaml", "--mesh", str(ball), "--id", "ball", "--mass", "0.3") == 1
    assert "the disk is full" in _one_line(capsys)
    _nothing_left(tmp_path)


def test_a_full_disk_when_the_catalogue_is_written_leaves_no_model(tmp_path, monkeypatch, capsys):
    cat = tmp_path / "c.yaml"
    mesh = _brick(tmp_path)
    assert _add(cat, "--mesh", str(mesh), "--id", "first", "--mass", "0.1") == 0
    before = cat.read_text()
    _fail_on_write(monkeypatch, "haptic_drake.object_catalog", 0)
    assert _add(cat, "--mesh", str(mesh), "--id", "second", "--mass", "0.1") == 1
    assert "the disk is full" in capsys.readouterr().err
    assert cat.read_text() == before
    assert sorted(p.name for p in (tmp_path / "c_models").iterdir()) == ["first"]


def test_a_leftover_of_a_killed_build_is_removed_by_the_next_build(tmp_path):
    from haptic_drake.assets.model_cache import model_folder

    cache = tmp_path / "c_models"
    dead = 2**22 + 12345  # above Linux's default pid_max (2^22): no such process
    (cache / f".b.partial-{dead}").mkdir(parents=True)
    (cache / f".b.partial-{dead}" / "b_collision.obj").write_text("v 0 0 0\n")
    (cache / f".other.partial-{dead}").mkdir()  # another id's: removed too
    (cache / f".b.partial-{os.getppid()}").mkdir()  # a live process's build: kept
    with model_folder(cache / "b") as stage:
        (stage / "b.sdf").write_text("x")
    assert sorted(p.name for p in cache.iterdir()) == [f".b.partial-{os.getppid()}", "b"]


def test_add_writes_through_a_symlinked_catalogue(tmp_path, capsys):
    real = tmp_path / "real" / "objects.yaml"
    real.parent.mkdir()
    mesh = _brick(tmp_path)
    assert _add(real, "--mesh", str(mesh), "--id", "first", "--mass", "0.1") == 0
    link = tmp_path / "a" / "b" / "objects.yaml"  # at another depth: relative paths differ
    link.parent.mkdir(parents=True)
    link.symlink_to(os.path.relpath(real, link.parent))
    assert _add(link, "--mesh", str(mesh), "--id", "second", "--mass", "0.2") == 0, capsys.readouterr().err
    assert link.is_symlink() and link.resolve() == real.resolve()
    entries = read_catalog(real).objects
    assert [(e.id, e.mesh) for e in entries] == [("first", "../meshes/brick.ply"), ("second", "../meshes/brick.ply")]
    catalog.use_catalog(link)
    assert catalog.resolve_object("second").model_file == str(real.parent / "objects_models" / "second" / "second.sdf")


def test_grasp_refuses_a_missing_catalogue_even_for_a_built_in_object(tmp_path, capsys):
    assert main(["grasp", "--catalog", str(tmp_path / "missing.yaml"), "--object", "mug"]) == 2
    err = _one_line(capsys)
    assert err == f"haptic-drake: error: catalogue file {tmp_path / 'missing.yaml'}: no such file\n"
    assert capsys.readouterr().out == ""  # no grasp ran


def test_the_distance_to_a_surface_is_exact_on_a_box():
    from haptic_drake.assets.mesh_distance import distance_to_surface

    half = np.array([0.08, 0.105, 0.03])
    points = np.random.default_rng(1).uniform(-0.15, 0.15, (3000, 3))
    q = np.abs(points) - half
    analytic = np.where(np.all(q <= 0, axis=1), -q.max(axis=1), np.linalg.norm(np.maximum(q, 0.0), axis=1))
    box = trimesh.creation.box(extents=2 * half)
    np.testing.assert_allclose(distance_to_surface(points, box), analytic, atol=1e-12)


def test_the_distance_to_a_surface_with_a_few_large_triangles_is_the_brute_force_one():
    from haptic_drake.assets.mesh_distance import closest_on_triangles, distance_to_surface

    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.03)  # 1280 small triangles
    cap = trimesh.Trimesh([[-0.2, -0.2, -0.05], [0.2, -0.2, -0.05], [0.0, 0.3, -0.05]], [[0, 1, 2]])
    mesh = trimesh.util.concatenate([ball, cap])
    points = np.random.default_rng(2).uniform(-0.1, 0.1, (300, 3))
    tri = mesh.triangles
    p = np.repeat(points, len(tri), axis=0)
    t = np.tile(tri, (len(points), 1, 1))
    brute = np.linalg.norm(p - closest_on_triangles(p, t[:, 0], t[:, 1], t[:, 2]), axis=1)
    np.testing.assert_allclose(distance_to_surface(points, mesh), brute.reshape(len(points), -1).min(axis=1),
                               atol=1e-12)


@pytest.mark.slow
def test_a_scanned_boxs_collision_mesh_stays_within_1_mm_of_its_surface(tmp_path, capsys):
    """4 mm clustering cuts the box's corners by 1.5 mm; the spacing is refined to 2 mm."""
    box = _dense_box(tmp_path / "meshes" / "box.obj")
    # As the file has it (the resting pose found without a stance tilts the noisy box by
    # 0.04 deg, which moves the clustering grid: tested on its own in test_objects_cli).
    assert _add(tmp_path / "c.yaml", "--mesh", str(box), "--id", "box", "--mass", "0.3",
                "--stance-rpy-deg", "0", "0", "0") == 0
    collision = trimesh.load(str(tmp_path / "c_models" / "box" / "box_collision.obj"), force="mesh")
    assert len(collision.faces) < 12288
    # Distances from the collision surface (where the fingers touch) to the box, exactly.
    points, _ = trimesh.sample.sample_surface(collision, 50000, seed=0)
    centred = points - [0.0, 0.0, 0.03]  # the model frame: footprint centre, bottom at z = 0
    depth = np.min(np.array([0.08, 0.105, 0.03]) - np.abs(centred), axis=1)
    assert np.abs(depth).max() < 1e-3  # clustered at 4 mm: 1.73 mm (measured on the base)
    assert "collision: simplified to 2 mm" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGINT", "SIGKILL"])
def test_ctrl_c_or_kill_during_add_leaves_no_model_and_no_entry(tmp_path, sig):
    import signal
    import subprocess
    import sys
    import time

    box = _dense_box(tmp_path / "meshes" / "box.obj")  # a few seconds to build
    cat = tmp_path / "c.yaml"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    proc = subprocess.Popen([sys.executable, "-m", "haptic_drake", "objects", "add", str(cat), "--mesh",
                             str(box), "--id", "box", "--mass", "0.3"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    cache = tmp_path / "c_models"
    deadline = time.monotonic() + 60
    while not (cache.exists() and any(cache.iterdir())) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)  # the build has started writing
    assert proc.poll() is None, "the add ended before it could be interrupted"
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == (130 if sig == "SIGINT" else -signal.SIGKILL), err
    assert not cat.exists() and not (cache / "box").exists()
    if sig == "SIGINT":
        assert not cache.exists()  # nothing at all
        return
    assert [p.name for p in cache.iterdir()] == [f".box.partial-{proc.pid}"]  # hidden, named
    assert _add(cat, "--mesh", str(box), "--id", "box", "--mass", "0.3") == 0
    assert [p.name for p in cache.iterdir()] == ["box"]  # the next build removed it
