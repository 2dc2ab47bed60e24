"""``db subset``: the grasps of some objects as a database of their own, bit for bit the
rows a collect of just those objects writes."""

from __future__ import annotations

import pytest

from haptic_drake.cli import main
from haptic_drake.data import load
from haptic_drake.data.defaults import default_path
from haptic_drake.data.subset import only_objects
from haptic_drake.errors import UnknownObjectError, UsageError


def test_the_paper_five_of_the_ycb20_ring_are_the_paper_ring_grasp_for_grasp():
    # Both committed rings were collected separately with the same config per object:
    # the subset of the larger is the smaller, row for row.
    ycb20 = load(default_path("grasps_ycb20_ring360.npz"), check=False)
    paper = load(default_path("grasps_ring360.npz"), check=False)
    subset = only_objects(ycb20, list(paper.objects))
    assert subset.objects == paper.objects
    assert subset.equals(paper, metadata=False)


def test_the_verb_writes_a_loadable_database_and_refuses_to_overwrite(tmp_path, capsys):
    src = default_path("grasps_ycb20_heldout30.npz")
    out = tmp_path / "paper5.npz"
    assert main(["db", "subset", str(src), "--objects", "paper5", "--out", str(out)]) == 0
    db = load(out, check=False)
    assert len(db.objects) == 5 and len(db) == 5 * 30
    assert db.metadata["objects"] == list(db.objects)
    assert main(["db", "subset", str(src), "--objects", "mug", "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["db", "subset", str(src), "--objects", "mug", "--out", str(out), "--force"]) == 0
    assert load(out, check=False).objects == ("025_mug",)


def test_an_object_the_database_lacks_is_named():
    paper = load(default_path("grasps_heldout100.npz"), check=False)
    with pytest.raises(UnknownObjectError, match="no grasps of 002_master_chef_can"):
        only_objects(paper, ["master_chef_can"])


@pytest.mark.parametrize("objects", ["", ",", " , "])
def test_an_empty_object_list_is_refused_not_read_as_every_object(tmp_path, capsys, objects):
    src = default_path("grasps_heldout100.npz")
    out = tmp_path / "none.npz"
    assert main(["db", "subset", str(src), "--objects", objects, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("haptic-drake: error: --objects") and err.count("\n") == 1, err
    assert "names no object" in err and not out.exists()
    with pytest.raises(UsageError, match="objects is empty"):
        only_objects(load(src, check=False), [])


@pytest.mark.parametrize("name", ["y.txt", "y", "y.npz.bak"])
def test_an_out_that_is_no_npz_is_refused_before_reading(tmp_path, capsys, name):
    src = default_path("grasps_heldout100.npz")
    out = tmp_path / name
    assert main(["db", "subset", str(src), "--objects", "mug", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (f"haptic-drake: error: {out}: a grasp database is an .npz file; "
                   "give a file name ending in .npz\n")
    assert list(tmp_path.iterdir()) == []
