"""The catalogue's object sets: paper5 (the default, the committed databases' objects)
and ycb20 (every object), resolvable alone, in comma lists and mixed with names."""

from __future__ import annotations

import pytest

from haptic_drake.config import per_object_approaches
from haptic_drake.catalog import (
    DEFAULT_OBJECT_SET,
    OBJECT_SETS,
    OBJECTS,
    UnknownObjectError,
    known_names,
    object_set,
    resolve_object,
    resolve_objects,
)
from haptic_drake.cli import main
from haptic_drake.data import load

PAPER5 = ["007_tuna_fish_can", "025_mug", "024_bowl", "055_baseball", "061_foam_brick"]
SYNTHETIC = "tests.support.synthetic:synthetic_grasp"


def _ids(objs):
    return [o.ycb_id for o in objs]


def test_paper5_is_the_papers_five_in_order_and_the_default():
    assert DEFAULT_OBJECT_SET == "paper5"
    assert _ids(object_set("paper5")) == PAPER5
    assert _ids(resolve_objects("paper5")) == PAPER5
    assert _ids(resolve_objects(None)) == _ids(resolve_objects("")) == _ids(resolve_objects([])) == PAPER5
    assert _ids(resolve_objects("all")) == PAPER5  # as before: the committed databases' objects


def test_ycb20_is_the_whole_catalogue():
    assert len(OBJECTS) == 20
    assert _ids(resolve_objects("ycb20")) == _ids(OBJECTS) == list(OBJECT_SETS["ycb20"])
    assert _ids(resolve_objects("YCB20"))[:5] == PAPER5  # paper5 first, then the additions
    assert len({o.ycb_id for o in OBJECTS}) == len({o.alias for o in OBJECTS}) == 20


def test_lists_mixing_sets_and_names():
    assert _ids(resolve_objects("mug,bowl")) == ["025_mug", "024_bowl"]
    assert _ids(resolve_objects(["golf_ball", "paper5"])) == ["058_golf_ball", *PAPER5]
    assert _ids(resolve_objects("paper5,golf_ball,mug")) == [*PAPER5, "058_golf_ball"]
    assert _ids(resolve_objects(["paper5,ycb20"])) == _ids(OBJECTS)
    assert _ids(resolve_objects(" 58 , 77 ")) == ["058_golf_ball", "077_rubiks_cube"]


def test_single_names_and_errors():
    assert resolve_object("065-a_cups").alias == "cup_a"
    assert resolve_object("CUP_J").ycb_id == "065-j_cups"
    assert resolve_object("4").ycb_id == "004_sugar_box"
    assert len(known_names()) == 40
    with pytest.raises(UnknownObjectError, match="ambiguous"):
        resolve_object("65")  # both stacking cups
    with pytest.raises(UnknownObjectError, match="object sets: paper5, ycb20"):
        resolve_objects("paper6")
    with pytest.raises(UnknownObjectError, match="unknown object set"):
        object_set("mug")


def test_every_object_has_a_model_and_facts():
    for o in OBJECTS:
        assert 0.01 < o.mass < 1.0 and all(0.02 < s < 0.25 for s in o.size), o
        assert o.model_url.endswith(f"/{o.ycb_id}/{o.ycb_id}.sdf")


def test_collect_accepts_object_sets(tmp_path, capsys):
    out = tmp_path / "ycb20.npz"
    argv = ["collect", "--objects", "ycb20", "--poses", "ring:2", "--out", str(out),
            "--grasp-fn", SYNTHETIC, "--no-progress"]
    assert main(argv) == 0
    db = load(out, check=False)
    assert list(db.objects) == _ids(OBJECTS) and len(db) == 40
    mixed = tmp_path / "mixed.npz"
    assert main([*argv[:2], "paper5,golf_ball", *argv[3:5], "--out", str(mixed), *argv[7:]]) == 0
    assert list(load(mixed, check=False).objects) == [*PAPER5, "058_golf_ball"]


def test_help_names_the_sets(capsys):
    with pytest.raises(SystemExit):
        main(["collect", "--help"])
    text = capsys.readouterr().out
    assert "paper5" in text and "ycb20" in text


def test_every_ycb20_object_has_a_per_object_approach():
    """The tuned per-object approaches (docs/grasp_tuning.md) cover ycb20 (a database
    study's option); the default grasps every object by the measured policy."""
    from haptic_drake.config import GraspConfig

    assert set(per_object_approaches()) == set(OBJECT_SETS["ycb20"])
    assert GraspConfig().scene.approaches == {}
