"""The one config loader and the rules that reject impossible scenes before any work."""

from __future__ import annotations

import pytest
from pydrake.systems.framework import DiagramBuilder

from haptic_drake.config import (
    per_object_approaches,
    FINGER_REACH,
    PALM_RADIUS,
    GraspConfig,
    SceneConfig,
    dump_config,
    load_config,
)
from haptic_drake.errors import ConfigError
from haptic_drake.sim.scene import add_grasp_scene


def test_defaults_are_valid_and_what_the_readme_says():
    """The documented physics (docs/physics.md, "The physics, in Drake terms"), read off the
    defaults and off an empty file, which keeps every default."""
    GraspConfig().validate()
    for config in (GraspConfig(), load_config(GraspConfig, text="")):
        plant = config.scene.plant
        assert plant.time_step == 1.0 / 512.0
        assert plant.discrete_contact_approximation == "similar"
        assert plant.contact_model == "hydroelastic_with_fallback"
        assert config.scene.hand_gravity is False


def test_a_file_changes_only_the_fields_it_names():
    loaded = load_config(GraspConfig, text="cycle:\n  hold_time: 0.2\n")
    assert loaded.cycle.hold_time == 0.2 != GraspConfig().cycle.hold_time
    loaded.cycle.hold_time = GraspConfig().cycle.hold_time
    assert dump_config(loaded) == dump_config(GraspConfig())


def test_a_changed_config_round_trips_through_its_yaml():
    """What a database records (``dump_config``) loads back as the same config: changed
    numbers, an option turned off (``null``), an enum and one object's approach."""
    config = GraspConfig()
    config.scene.approaches = per_object_approaches()
    config.cycle.hold_time = 0.125
    config.contacts.min_force = 0.1
    config.scene.table.object_feet = None
    config.scene.object_resolution_hint = None
    config.scene.plant.contact_model = "point"
    config.scene.approaches["025_mug"].spread_deg = 10.0
    text = dump_config(config)
    assert text != dump_config(GraspConfig())
    loaded = load_config(GraspConfig, text=text)
    assert dump_config(loaded) == text
    assert (loaded.cycle.hold_time, loaded.contacts.min_force) == (0.125, 0.1)
    assert loaded.scene.table.object_feet is None and loaded.scene.object_resolution_hint is None
    assert loaded.scene.plant.contact_model == "point"
    assert loaded.scene.approaches["025_mug"] == config.scene.approaches["025_mug"]
    assert loaded.scene.approaches["024_bowl"] == per_object_approaches()["024_bowl"]
    assert loaded.scene.actions == GraspConfig().scene.actions


def test_yaml_syntax_error_names_the_file_and_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("cycle:\n  hold_time: [0.1\n")
    with pytest.raises(ConfigError, match=rf"config file {path}: YAML syntax error: line \d+"):
        load_config(GraspConfig, path=path)


@pytest.mark.parametrize("text, problem", [
    ("cycle: {bogus: 1}", r"\['bogus'\] were unknown"),
    ("cycle: {hold_time: abc}", "could not convert"),
    ("- 1\n- 2\n", "root was a"),
])
def test_bad_fields_name_the_file(tmp_path, text, problem):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=rf"config file {path}: .*{problem}"):
        load_config(GraspConfig, path=path)
    with pytest.raises(ConfigError, match=rf"config text: .*{problem}"):
        load_config(GraspConfig, text=text)


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match=rf"config file {tmp_path / 'no.yaml'}: no such file"):
        load_config(GraspConfig, path=tmp_path / "no.yaml")
    with pytest.raises(ConfigError, match="cannot be read"):
        load_config(GraspConfig, path=tmp_path)  # a directory


def test_hand_period_must_be_a_multiple_of_the_plant_step():
    ok = load_config(GraspConfig, text="scene: {hand: {period: 0.0078125}}")  # 4 steps of 1/512
    assert ok.scene.hand.period == 4 * ok.scene.plant.time_step
    for period in (0.003, 0.0005):
        with pytest.raises(ConfigError, match="period .* not an integer multiple .* 0.001953125"):
            load_config(GraspConfig, text=f"scene: {{hand: {{period: {period}}}}}")


@pytest.mark.parametrize("key", ["cup", "mug"])
def test_approach_keys_must_be_catalogued_ycb_ids(key):
    text = f"scene: {{approaches: {{{key}: {{height: 0.2}}}}}}"
    with pytest.raises(ConfigError, match=f"scene.approaches: .*'{key}'"):
        load_config(GraspConfig, text=text)


def test_add_grasp_scene_rejects_an_approach_for_an_unknown_object():
    config = SceneConfig()
    config.approaches["999_cup"] = per_object_approaches()["025_mug"]
    with pytest.raises(ConfigError, match="'999_cup'"):
        add_grasp_scene(DiagramBuilder(), "mug", config)


def test_add_grasp_scene_validates_the_scene():
    config = SceneConfig()
    config.hand.period = 0.003
    with pytest.raises(ConfigError, match="scene.hand.period"):
        add_grasp_scene(DiagramBuilder(), "mug", config)


@pytest.mark.parametrize("approach, problem", [
    # A side grasp with a height tuned for top grasps: the palm centre above the mug.
    ("{direction: side, height: 0.125, reach: 0.05}", "side approach height 0.125"),
    ("{direction: side, height: 0.04, reach: 0.05}", "side approach height 0.04"),
    ("{direction: side, height: 0.06, reach: 0.03}", "side approach reach 0.03"),
    ("{direction: side, height: 0.06, reach: 0.2}", "side approach reach 0.2"),
    ("{direction: top, height: 0.07}", "top approach height 0.07"),
    ("{direction: top, height: 0.25}", "top approach height 0.25"),
    ("{standoff: -0.01}", "standoff"),
])
def test_impossible_approaches_are_rejected(approach, problem):
    with pytest.raises(ConfigError, match=f"scene.approaches.025_mug: {problem}"):
        load_config(GraspConfig, text=f"scene: {{approaches: {{025_mug: {approach}}}}}")


def test_approach_rule_bounds_come_from_the_hand_model():
    assert PALM_RADIUS == pytest.approx(0.0445)
    assert FINGER_REACH == pytest.approx(0.0699 + 0.0582 - 0.0036, abs=2e-4)
    # The side grasp the tests run on the baseball passes.
    load_config(GraspConfig, text=(
        "scene: {approaches: {055_baseball: {direction: side, height: 0.047, reach: 0.04}}}"))


def test_speed_options_load_from_yaml_and_bad_values_are_rejected():
    config = load_config(GraspConfig, text=(
        "scene: {table: {hydroelastic_modulus: .inf, object_feet: {size: 0.008}},"
        " object_resolution_hint: 0.01, hand_resolution_hint: 0.02}"))
    table = config.scene.table
    assert table.rigid and table.object_feet.size == 0.008 and table.object_feet.thickness == 0.0015
    assert config.scene.object_resolution_hint == 0.01 and config.scene.hand_resolution_hint == 0.02
    assert dump_config(load_config(GraspConfig, text=dump_config(config))) == dump_config(config)
    for text, problem in (
        ("scene: {table: {object_feet: {size: 0}}}", "object_feet: size"),
        ("scene: {table: {object_feet: {dissipation: -1}}}", "dissipation must be >= 0"),
        ("scene: {table: {hydroelastic_modulus: 0}}", "hydroelastic_modulus must be > 0"),
        ("scene: {object_resolution_hint: 0}", "object_resolution_hint must be > 0"),
        ("scene: {hand_resolution_hint: -0.01}", "hand_resolution_hint must be > 0"),
    ):
        with pytest.raises(ConfigError, match=problem):
            load_config(GraspConfig, text=text)
