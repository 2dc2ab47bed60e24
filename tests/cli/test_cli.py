"""The haptic-drake command line: real grasps, JSON contract, one clear error per bad input."""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import haptic_drake
from haptic_drake.assets import locate as models
from haptic_drake.catalog import UnknownObjectError, known_names, resolve_object
from haptic_drake.cli import build_parser, main
from haptic_drake.sim.grasp import GraspRunner, validate_yaw
from haptic_drake.sim.scene import ModelFileError


def test_grasp_json_contract(capsys):
    assert main(["grasp", "--object", "mug", "--yaw-deg", "30", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # Every field README.md documents, and no other.
    assert set(out) == {"object", "yaw_deg", "status", "reason", "frame", "units", "fingers",
                        "wall_time_s"}
    assert out["object"] == "025_mug" and out["yaw_deg"] == 30.0
    assert out["status"] == "ok" and out["reason"] == "" and out["frame"] == "palm"
    assert out["units"] == {"position": "m", "force": "N"}
    assert 0 < out["wall_time_s"] < 120
    assert [f["name"] for f in out["fingers"]] == ["F1", "F2", "F3"]
    for finger in out["fingers"]:
        assert finger["valid"] is True
        assert len(finger["position"]) == 3 and len(finger["normal"]) == 3
        assert sum(v * v for v in finger["normal"]) == pytest.approx(1.0)
        assert finger["force"] > 0
    _the_committed_picture_shows(out)


def _the_committed_picture_shows(grasp: dict) -> None:
    """docs/grasp_mug.png is this grasp (README: `grasp --object mug --yaw-deg 30
    --render mug.png`): the contacts its PNG text records are those of the fresh run, so
    a change to the physics fails here instead of leaving the picture stale. Regenerate
    it with that command (`--render docs/grasp_mug.png`)."""
    from PIL import Image

    from haptic_drake.sim.render import PNG_KEY

    picture = Path(__file__).resolve().parents[2] / "docs" / "grasp_mug.png"
    with Image.open(picture) as image:
        record = json.loads(image.text[PNG_KEY])
    assert record["object"] == grasp["object"]
    assert record["title"] == f"025_mug, hand yaw 30 deg: {grasp['status']}"
    for drawn, fresh in zip(record["fingers"], grasp["fingers"], strict=True):
        assert drawn["name"] == fresh["name"] and drawn["valid"] == fresh["valid"]
        assert drawn["position"] == pytest.approx(fresh["position"], abs=1e-5), drawn["name"]
        assert drawn["normal"] == pytest.approx(fresh["normal"], abs=1e-4), drawn["name"]
        assert drawn["force"] == pytest.approx(fresh["force"], abs=0.01), drawn["name"]


def test_grasp_table_output(capsys):
    assert main(["grasp", "--object", "061_foam_brick", "--yaw-deg", "0"]) == 0
    out = capsys.readouterr().out
    assert "061_foam_brick at yaw 0 deg: ok" in out and out.count(" yes ") == 3


def test_unknown_object_lists_known_ones(capsys):
    assert main(["grasp", "--object", "teapot"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "teapot" in err
    for name in ("025_mug", "024_bowl", "055_baseball", "061_foam_brick", "007_tuna_fish_can"):
        assert name in err


@pytest.mark.parametrize("yaw", ["-1", "360", "nan", "1e9"])
def test_yaw_out_of_range(capsys, yaw):
    assert main(["grasp", "--object", "mug", "--yaw-deg", yaw]) == 2
    assert "yaw" in capsys.readouterr().err


def test_names_resolve_by_id_alias_and_number():
    assert resolve_object("MUG").ycb_id == "025_mug"
    assert resolve_object("25").ycb_id == "025_mug"
    assert resolve_object("055_baseball").alias == "baseball"
    assert len(known_names()) == 40  # 20 objects (ycb20), id and alias each
    with pytest.raises(UnknownObjectError):
        resolve_object("")
    with pytest.raises(ValueError):
        validate_yaw(float("inf"))


@pytest.fixture
def models_copy(tmp_path, monkeypatch) -> Path:
    """A private copy of the model folder that tests may break."""
    root = tmp_path / "models"
    shutil.copytree(models.models_dir(), root)
    monkeypatch.setattr(models, "models_dir", lambda: root)
    return root


def test_missing_model_file_is_named(models_copy):
    (models_copy / "ycb" / "025_mug" / "025_mug.sdf").unlink()
    with pytest.raises(ModelFileError, match="model file missing: .*025_mug.sdf"):
        GraspRunner("mug")


def test_malformed_model_file_is_named(models_copy):
    path = models_copy / "barrett" / "bh280.sdf"
    path.write_text(path.read_text()[:5000])
    with pytest.raises(ModelFileError, match="bh280.sdf"):
        GraspRunner("mug")


CONSOLE_SCRIPT = Path(sys.executable).parent / "haptic-drake"
"""The installed entry point (pyproject's [project.scripts]), next to this Python."""
VERBS = ("grasp", "identify", "models", "collect", "db", "db info", "db export", "db subset",
         "reproduce",
         "objects", "objects add", "objects check", "objects tune")
"""Every verb of the command line: none may go missing, and a new one must be added here."""


def _verbs(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every verb and sub-verb a parser knows, e.g. ('db', 'info')."""
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found.append(prefix + (name,))
                found += _verbs(sub, prefix + (name,))
    return found


def test_console_script_is_installed_and_lists_every_verb():
    assert CONSOLE_SCRIPT.is_file(), f"{CONSOLE_SCRIPT} missing: pip install -e . again"
    out = subprocess.run([str(CONSOLE_SCRIPT), "--help"], capture_output=True, text=True,
                         check=True).stdout
    for verb in ("grasp", "models", "collect", "db"):
        assert re.search(rf"^\s+{verb}\s", out, re.M), (verb, out)
    version = subprocess.run([str(CONSOLE_SCRIPT), "--version"], capture_output=True, text=True,
                             check=True).stdout
    assert version.strip() == f"haptic-drake {haptic_drake.__version__}"


@pytest.mark.parametrize("verb", VERBS)
def test_every_verb_has_help(verb):
    assert tuple(verb.split()) in _verbs(build_parser())
    done = subprocess.run([str(CONSOLE_SCRIPT), *verb.split(), "--help"], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"usage: haptic-drake {verb}")


def test_no_verb_goes_untested():
    """A verb added to the parser must be added to VERBS (and so to its --help test)."""
    assert {" ".join(v) for v in _verbs(build_parser())} == set(VERBS)


def test_example_runs(tmp_path, capsys):
    import runpy

    example = Path(__file__).resolve().parents[2] / "examples" / "grasp_ring.py"
    module = runpy.run_path(str(example))
    dot = tmp_path / "diagram.dot"
    assert module["main"](["--object", "tuna_can", "--yaws", "0,180", "--graphviz", str(dot)]) == 0
    out = capsys.readouterr().out
    assert out.count("F1-F2") == 2 and "contact_extractor" in dot.read_text()
