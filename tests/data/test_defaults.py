"""Which committed databases a run uses by default: the setting (the approach policy's,
or the paper setting's per-object approaches) and the object set decide."""

from __future__ import annotations

import pytest

from haptic_drake.data import defaults
from haptic_drake.errors import UnknownObjectError
from haptic_drake.evaluation import run

PAPER5 = [None, [], ["mug"], ["paper5"], ["all"], ["tuna_can,bowl"]]
YCB20 = [["ycb20"], ["golf_ball"], ["mug", "058_golf_ball"]]


@pytest.mark.parametrize("objects", PAPER5)
def test_paper_objects_use_the_paper5_policy_databases(objects):
    assert not defaults.needs_ycb20(objects)
    assert [p.name for p in defaults.train_paths_for(objects)] == [defaults.PAPER5_RING]
    tests = defaults.test_paths_for(objects)
    assert (tests["ring"].name, tests["heldout"].name) == (defaults.PAPER5_RING,
                                                          defaults.PAPER5_HELDOUT)


@pytest.mark.parametrize("objects", PAPER5)
def test_the_paper_setting_gives_the_paper_databases(objects):
    assert [p.name for p in defaults.train_paths_for(objects, "paper")] == list(defaults.PAPER_TRAIN)
    assert defaults.test_paths_for(objects, "paper")["heldout"].name == defaults.HELDOUT


@pytest.mark.parametrize("objects", YCB20)
def test_other_objects_use_the_ycb20_databases(objects):
    assert defaults.needs_ycb20(objects)
    assert [p.name for p in defaults.train_paths_for(objects)] == [defaults.YCB20_POLICY_RING]
    tests = defaults.test_paths_for(objects)
    assert (tests["ring"].name, tests["heldout"].name) == (defaults.YCB20_POLICY_RING,
                                                          defaults.YCB20_POLICY_HELDOUT)
    assert [p.name for p in defaults.train_paths_for(objects, "paper")] == [defaults.YCB20_RING]
    paper = defaults.test_paths_for(objects, "paper")
    assert (paper["ring"].name, paper["heldout"].name) == (defaults.YCB20_RING,
                                                          defaults.YCB20_HELDOUT)


def test_every_default_database_is_committed():
    for setting in defaults.SETTINGS:
        for objects in (None, ["ycb20"]):
            paths = [*defaults.train_paths_for(objects, setting),
                     *defaults.test_paths_for(objects, setting).values()]
            assert all(p.is_file() for p in paths), paths


def test_reproduce_paths_follow_the_objects_and_keep_explicit_choices():
    assert run.test_path("heldout", ("ycb20",)).name == defaults.YCB20_POLICY_HELDOUT
    assert run.test_path("ring").name == defaults.PAPER5_RING
    assert run.test_path("ring", (), "paper").name == defaults.RING
    assert run.test_path("my.npz", ("ycb20",)).name == "my.npz"
    assert [p.name for p in run.train_paths(["a.npz"], ("ycb20",))] == ["a.npz"]


def test_an_unknown_setting_or_object_is_named():
    with pytest.raises(UnknownObjectError, match="teapot"):
        defaults.needs_ycb20(["teapot"])
    with pytest.raises(ValueError, match="unknown database setting 'old'"):
        defaults.train_paths_for(None, "old")
