"""One scenario file: loaded and dumped with the project's config loading and checks,
taken by identify (replay and --physics), flags overriding its fields, --dump."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from haptic_drake.cli import main
from haptic_drake.errors import ConfigError, UnknownObjectError
from haptic_drake.scenario import (
    DEFAULT_EXPLORATION, DEFAULT_LIKELIHOOD, DEFAULT_METHOD, Scenario, dump_scenario, load_scenario,
)

RING = Path(__file__).resolve().parents[1] / "data" / "grasps_ring360.npz"
SCENARIO = f"""\
object: mug
exploration: active
seed: 3
budget: 4
train: [{RING}]
loop:
  turn_time: 0.125
recognition:
  threshold: 0.95
  features:
    method: P
"""


def test_a_scenario_loads_dumps_and_loads_back_the_same():
    scenario = load_scenario(text=SCENARIO)
    assert (scenario.object, scenario.seed, scenario.budget) == ("mug", 3, 4)
    assert scenario.loop.turn_time == 0.125 and scenario.recognition.threshold == 0.95
    assert scenario.recognition.features.method == "P"
    text = dump_scenario(scenario)
    assert dump_scenario(load_scenario(text=text)) == text
    assert load_scenario().exploration == Scenario().exploration == DEFAULT_EXPLORATION


@pytest.mark.parametrize("text,field", [
    ("exploration: bogus", "exploration"),
    ("between: drop", "between"),
    ("loop: {turn_time: .nan}", "loop.turn_time"),
    ("loop: {turn_time: 0.1}", "loop.turn_time"),
    ("recognition: {threshold: 1.5}", "threshold"),
    ("budget: 0", "budget"),
    ("seed: -1", "seed"),
])
def test_a_bad_field_is_one_config_error_naming_it(text, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        load_scenario(text=text)


def test_identify_dump_is_the_scenario_with_the_flags_given_over_it(tmp_path, capsys):
    path = tmp_path / "run.yaml"
    path.write_text(SCENARIO)
    assert main(["identify", "--scenario", str(path), "--seed", "5", "--threshold", "0.9",
                 "--dump"]) == 0
    dumped = load_scenario(text=capsys.readouterr().out)
    assert (dumped.seed, dumped.recognition.threshold) == (5, 0.9)  # the flags
    assert (dumped.exploration, dumped.budget, dumped.loop.turn_time) == ("active", 4, 0.125)
    assert dumped.recognition.features.method == "P"  # the file's (no --method given)


def test_identify_without_a_scenario_dumps_the_default_run_and_paper_the_papers(capsys):
    assert main(["identify", "--object", "mug", "--dump"]) == 0
    dumped = load_scenario(text=capsys.readouterr().out)
    assert (dumped.recognition.features.method, dumped.exploration,
            dumped.recognition.likelihood.name) == (
        DEFAULT_METHOD, DEFAULT_EXPLORATION, DEFAULT_LIKELIHOOD)
    assert dumped.seed == 0 and dumped.object == "mug"
    assert main(["identify", "--object", "mug", "--paper", "--dump"]) == 0
    paper = load_scenario(text=capsys.readouterr().out)
    assert (paper.recognition.features.method, paper.exploration,
            paper.recognition.likelihood.name) == ("PN", "passive", "votes")
    assert [Path(t).name for t in paper.train] == ["grasps_ring360.npz", "grasps_jitter360.npz"]


def test_identify_runs_a_scenario(tmp_path, capsys):
    path = tmp_path / "run.yaml"
    path.write_text(SCENARIO.replace("exploration: active", "exploration: passive"))
    code = main(["identify", "--scenario", str(path), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code in (0, 1)
    assert (out["method"], out["threshold"], out["seed"], out["budget"]) == ("P", 0.95, 3, 4)
    assert out["train"] == [str(RING)] and out["grasps"] <= 4


def test_identify_physics_takes_the_scenarios_physics_and_loop_timing(tmp_path, monkeypatch):
    import haptic_drake.diagrams.physics as physics

    seen = {}

    class Stop(Exception):
        pass

    def capture(train_dbs, object_name, config, strategy, threshold, **kwargs):
        seen.update(kwargs, config=config, strategy=strategy)
        raise Stop

    monkeypatch.setattr(physics, "make_physics_loop", capture)
    path = tmp_path / "run.yaml"
    path.write_text(SCENARIO + "grasp:\n  cycle:\n    hold_time: 0.125\n")
    with pytest.raises(Stop):
        main(["identify", "--physics", "--scenario", str(path)])
    assert seen["loop"].turn_time == 0.125 and seen["grasp_config"].cycle.hold_time == 0.125
    assert seen["config"].threshold == 0.95 and seen["strategy"] == "active"


def test_collect_takes_the_scenarios_grasp_config_and_objects(tmp_path, capsys):
    from haptic_drake.data import load

    path = tmp_path / "run.yaml"
    path.write_text("objects: tuna_can\ngrasp:\n  contacts:\n    min_force: 0.25\n")
    assert main(["collect", "--scenario", str(path), "--dump"]) == 0
    dumped = load_scenario(text=capsys.readouterr().out)
    assert dumped.objects == "tuna_can" and dumped.grasp.contacts.min_force == 0.25
    assert main(["collect", "--scenario", str(path), "--objects", "mug", "--dump"]) == 0
    assert load_scenario(text=capsys.readouterr().out).objects == "mug"
    out = tmp_path / "db.npz"
    assert main(["collect", "--scenario", str(path), "--poses", "ring:2", "--no-progress",
                 "--grasp-fn", "tests.support.synthetic:synthetic_grasp", "--out", str(out)]) == 0
    db = load(out, check=False)
    assert tuple(db.objects) == ("007_tuna_fish_can",) and "min_force: 0.25" in db.metadata["config_yaml"]


def test_reproduce_takes_the_scenarios_recognition_seed_and_budget(tmp_path, capsys):
    path = tmp_path / "run.yaml"
    path.write_text("seed: 7\nbudget: 9\nrecognition:\n  noise:\n    position_mm: 2.5\n")
    assert main(["reproduce", "--scenario", str(path), "--budget", "11", "--dump"]) == 0
    dumped = load_scenario(text=capsys.readouterr().out)
    assert (dumped.seed, dumped.budget, dumped.recognition.noise.position_mm) == (7, 11, 2.5)
    from haptic_drake.cli import build_parser
    from haptic_drake.cli.reproduce import options
    from haptic_drake.evaluation.run import canonical_command, resolve_config

    opts = options(build_parser().parse_args(["reproduce", "--scenario", str(path)]))
    assert (opts.first_seed, opts.budget) == (7, 9)
    assert resolve_config(opts).noise.position_mm == 2.5
    assert f"--scenario {path}" in canonical_command(opts)


def test_the_pose_source_and_its_config_are_scenario_fields(tmp_path, capsys):
    """``pose_source`` and ``pose`` (the pose belief's config) load from a scenario file,
    the flag overrides the field, and ``--dump`` shows them."""
    import json

    from haptic_drake.cli import main
    from haptic_drake.scenario import dump_scenario, load_scenario

    path = tmp_path / "run.yaml"
    path.write_text("object: mug\nexploration: active\npose_source: touch\n"
                    "pose: {drift_deg: 2.0, table: {smooth_deg: 3.0}}\nbudget: 3\n")
    scenario = load_scenario(path)
    assert scenario.pose_source == "touch" and scenario.pose.drift_deg == 2.0
    assert scenario.pose.table.smooth_deg == 3.0
    assert "pose_source: touch" in dump_scenario(scenario)
    assert main(["identify", "--scenario", str(path), "--json"]) in (0, 1)
    assert json.loads(capsys.readouterr().out)["pose_source"] == "touch"
    main(["identify", "--scenario", str(path), "--pose-source", "sensor", "--json"])
    assert json.loads(capsys.readouterr().out)["pose_source"] == "sensor"
    bad = tmp_path / "bad.yaml"
    bad.write_text("pose_source: camera\n")
    with pytest.raises(Exception, match="pose_source must be touch or sensor"):
        load_scenario(bad)


def test_a_scenarios_catalogue_makes_its_objects_known_and_the_flag_replaces_it(tmp_path):
    """``catalog:`` in a scenario is ``--catalog``: a user object it lists can be the
    scenario's object; a ``--catalog`` flag wins over it."""
    import argparse

    from haptic_drake import catalog
    from haptic_drake.cli.catalog_option import load_scenario_option
    from haptic_drake.object_catalog import CatalogObject, ObjectCatalog, write_catalog
    from tests.support.scan import scan_like_cylinder

    scan_like_cylinder(tmp_path / "can.stl")
    mine = tmp_path / "mine.yaml"
    write_catalog(mine, ObjectCatalog(objects=[CatalogObject(
        id="901_scan_can", alias="scan_can", mesh="can.stl", units="mm", mass=0.3)]))
    with pytest.raises(UnknownObjectError, match="scan_can"):  # unknown without the catalogue
        load_scenario(text="object: scan_can\n")
    scenario = load_scenario(text=f"catalog: {mine}\nobject: scan_can\n")
    assert catalog.active_catalog() == mine.resolve()
    assert "catalog:" in dump_scenario(scenario)
    other = tmp_path / "other.yaml"
    write_catalog(other, ObjectCatalog(objects=[]))
    path = tmp_path / "run.yaml"
    path.write_text(f"catalog: {mine}\n")
    flagged = load_scenario_option(argparse.Namespace(scenario=path, catalog=other))
    assert flagged.catalog == str(other) and catalog.active_catalog() == other.resolve()
