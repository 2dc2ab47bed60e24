"""The walk every config gets before its own rules: floats finite, enum strings known.

Each of the issue's four examples (a bogus contact model, NaN times and angles, an
infinite feature step) is one ConfigError naming the file and the dotted field; and
every float field of every config is covered, not only those four.
"""

from __future__ import annotations

import dataclasses

import pytest
from pydrake.multibody.plant import ApplyMultibodyPlantConfig, MultibodyPlant, MultibodyPlantConfig

from haptic_drake.cli import main
from haptic_drake.config import per_object_approaches
from haptic_drake.config import PLANT_CHOICES, GraspConfig, load_config
from haptic_drake.config_checks import check_fields
from haptic_drake.errors import ConfigError
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.sim.cycle import LoopCycleConfig


def _write(tmp_path, text: str):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("schema, text, field, problem", [
    (GraspConfig, "scene: {plant: {contact_model: bogus}}", "scene.plant.contact_model",
     "unknown contact_model 'bogus'; choose one of point, hydroelastic"),
    (GraspConfig, "cycle: {hold_time: .nan}", "cycle.hold_time", "must be a finite number"),
    (GraspConfig, "cycle: {grip_closed_deg: .nan}", "cycle.grip_closed_deg",
     "must be a finite number"),
    (RecognitionConfig, "features: {distance_step_mm: .inf}", "features.distance_step_mm",
     "must be a finite number, got inf"),
])
def test_the_issue_examples_are_one_error_naming_file_and_field(tmp_path, schema, text, field,
                                                                problem):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_config(schema, path=path)
    assert str(err.value).startswith(f"config file {path}: {field}")
    assert problem in str(err.value)


def _float_paths(config, prefix=()):
    """Dotted paths of every float field (one approach entry stands for all of them)."""
    if dataclasses.is_dataclass(config):
        items = [(f.name, getattr(config, f.name)) for f in dataclasses.fields(config)]
    elif isinstance(config, MultibodyPlantConfig):
        items = [(f.name, getattr(config, f.name)) for f in type(config).__fields__]
    elif isinstance(config, dict):
        items = list(config.items())[:1]
    else:
        return []
    out = []
    for name, value in items:
        if isinstance(value, float):
            out.append((*prefix, name))
        else:
            out += _float_paths(value, (*prefix, name))
    return out


def _yaml(path: tuple[str, ...], value: str) -> str:
    text = f"{path[-1]}: {value}"
    for name in reversed(path[:-1]):
        text = f"{name}: {{{text}}}"
    return text


# With the per-object approaches (empty by default) so that one approach entry is walked.
GRASP_FLOATS = _float_paths(dataclasses.replace(GraspConfig(), scene=dataclasses.replace(
    GraspConfig().scene, approaches=per_object_approaches())))
RECOGNITION_FLOATS = _float_paths(RecognitionConfig())


def test_the_walk_sees_every_part():
    names = {".".join(p) for p in GRASP_FLOATS + RECOGNITION_FLOATS}
    for expected in ("scene.plant.time_step", "scene.plant.penetration_allowance",
                     "scene.table.object_feet.radius", "scene.hand.period",
                     "scene.approaches.007_tuna_fish_can.height", "scene.object_resolution_hint",
                     "cycle.hold_time", "contacts.min_force", "threshold",
                     "likelihood.evidence_per_grasp", "noise.position_mm"):
        assert expected in names


@pytest.mark.parametrize("schema, path", [(GraspConfig, p) for p in GRASP_FLOATS]
                         + [(RecognitionConfig, p) for p in RECOGNITION_FLOATS],
                         ids=lambda v: ".".join(v) if isinstance(v, tuple) else v.__name__)
def test_every_float_field_refuses_nan_and_minus_inf(schema, path):
    field = ".".join(path)
    for value in (".nan", "-.inf"):
        with pytest.raises(ConfigError, match=rf"^config text: {field} must be a finite number"):
            load_config(schema, text=_yaml(path, value))


def test_inf_only_where_it_means_something():
    rigid = load_config(GraspConfig, text="scene: {table: {hydroelastic_modulus: .inf}}")
    assert rigid.scene.table.rigid
    with pytest.raises(ConfigError, match=r"scene.table.hydroelastic_modulus must be a finite "
                                          r"number or .inf, got nan"):
        load_config(GraspConfig, text="scene: {table: {hydroelastic_modulus: .nan}}")
    with pytest.raises(ConfigError, match="scene.table.object_feet.hydroelastic_modulus must be "
                                          "a finite number, got inf"):
        load_config(GraspConfig, text="scene: {table: {object_feet: {hydroelastic_modulus: .inf}}}")


@pytest.mark.parametrize("text, message", [
    ("cycle: {grip_closed_deg: -50}", "cycle.grip_closed_deg must be in (0, 140] (0 open, 140 the "
     "proximal joint's limit), got -50"),
    ("cycle: {grip_closed_deg: 0}", "cycle.grip_closed_deg must be in (0, 140]"),
    ("cycle: {grip_closed_deg: 140.5}", "cycle.grip_closed_deg must be in (0, 140]"),
    ("cycle: {approach_time: 0}", "cycle.approach_time must be > 0 s, got 0"),
    ("cycle: {close_time: -1}", "cycle.close_time must be > 0 s, got -1"),
    ("cycle: {release_time: -0.25}", "cycle.release_time must be > 0 s, got -0.25"),
    ("cycle: {retreat_time: 0}", "cycle.retreat_time must be > 0 s, got 0"),
    ("cycle: {close_start: -0.1}", "cycle.close_start must be >= 0 s, got -0.1"),
    ("cycle: {hold_time: -0.01}", "cycle.hold_time must be >= 0 s, got -0.01"),
])
def test_cycle_fields_out_of_range_name_the_dotted_field(tmp_path, text, message):
    """The proximal joint closes over 0-140 deg (haptic_drake/assets/barrett.py): a grip
    target outside it is refused, as every cycle time that cannot run."""
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_config(GraspConfig, path=path)
    assert str(err.value).startswith(f"config file {path}: {message}")


def test_the_fully_closed_grip_is_allowed():
    assert load_config(GraspConfig, text="cycle: {grip_closed_deg: 140}").cycle.grip_closed_deg == 140


def test_configs_built_in_python_are_walked_too():
    config = GraspConfig()
    config.cycle.hold_time = float("nan")
    with pytest.raises(ConfigError, match="^cycle.hold_time must be a finite number"):
        config.validate()
    loop = LoopCycleConfig(clearance=float("inf"))
    with pytest.raises(ConfigError, match="^loop.clearance must be a finite number"):
        loop.validate()
    with pytest.raises(ConfigError, match="^threshold must be a finite number"):
        RecognitionConfig(threshold=float("nan")).validate()
    recognition = RecognitionConfig()
    recognition.noise.normal_deg = float("nan")
    with pytest.raises(ConfigError, match="^noise.normal_deg must be a finite number"):
        recognition.validate()


@pytest.mark.parametrize("field, choices", sorted(PLANT_CHOICES.items()))
def test_plant_choices_are_what_drake_accepts(field, choices):
    for value in choices:  # every listed value builds a plant
        ApplyMultibodyPlantConfig(MultibodyPlantConfig(**{field: value}), MultibodyPlant(0.001))
        check_fields(MultibodyPlantConfig(**{field: value}), "scene.plant")  # and we accept it
    with pytest.raises(RuntimeError):  # and Drake knows no "bogus" either
        ApplyMultibodyPlantConfig(MultibodyPlantConfig(**{field: "bogus"}), MultibodyPlant(0.001))
    with pytest.raises(ConfigError, match=rf"scene.plant.{field}: unknown {field} 'bogus'"):
        load_config(GraspConfig, text=f"scene: {{plant: {{{field}: bogus}}}}")


def test_tamsi_is_refused_with_the_reason():
    with pytest.raises(ConfigError, match="scene.plant.discrete_contact_approximation: .*'tamsi'.*"
                                          "sap, similar, lagged.*without SAP"):
        load_config(GraspConfig, text="scene: {plant: {discrete_contact_approximation: tamsi}}")


@pytest.mark.parametrize("schema, text, problem", [
    (RecognitionConfig, "features: {method: PPN}", "features.method: unknown method 'PPN'"),
    (RecognitionConfig, "likelihood: {name: knn}", "likelihood.name: unknown likelihood 'knn'"),
    (GraspConfig, "scene: {approaches: {025_mug: {direction: below}}}",
     "scene.approaches.025_mug.direction: unknown approach direction 'below'; choose one of "
     "top, side"),
])
def test_own_enum_fields_name_the_dotted_field(schema, text, problem):
    with pytest.raises(ConfigError, match=problem):
        load_config(schema, text=text)


BOGUS = "scene: {plant: {contact_model: bogus}}\n"


def _one_error_line(capsys, *words: str) -> None:
    captured = capsys.readouterr()
    assert captured.err.startswith("haptic-drake: error: ") and captured.err.count("\n") == 1, \
        captured.err
    for word in words:
        assert word in captured.err


def test_grasp_with_a_bad_config_exits_2_with_one_line(capsys, tmp_path):
    path = _write(tmp_path, BOGUS)
    assert main(["grasp", "--object", "mug", "--config", str(path)]) == 2
    _one_error_line(capsys, str(path), "scene.plant.contact_model", "'bogus'")


def test_collect_with_a_bad_config_exits_2_before_any_grasp(capsys, tmp_path, monkeypatch):
    from haptic_drake.data import sweep

    def no_sweep(*args, **kwargs):
        raise AssertionError("the sweep started: a grasp would run")

    monkeypatch.setattr(sweep, "collect", no_sweep)
    for text, field in ((BOGUS, "scene.plant.contact_model"),
                        ("cycle: {grip_closed_deg: .nan}\n", "cycle.grip_closed_deg")):
        path = _write(tmp_path, text)
        out = tmp_path / "db.npz"
        argv = ["collect", "--objects", "mug", "--poses", "ring:2", "--out", str(out),
                "--config", str(path), "--no-progress"]
        assert main(argv) == 2
        _one_error_line(capsys, str(path), field)
        assert not out.exists() and not sweep.parts_dir(out).exists()


def test_collect_refuses_a_bad_config_object_before_any_grasp(tmp_path, monkeypatch):
    """The API path: a GraspConfig built in Python is checked in the main process, not
    in each worker after the sweep started."""
    from haptic_drake.data import sweep

    def no_grasp(*args, **kwargs):
        raise AssertionError("a grasp ran")

    monkeypatch.setattr(sweep, "run_chunk", no_grasp)
    config = GraspConfig()
    config.cycle.grip_closed_deg = float("nan")
    out = tmp_path / "db.npz"
    with pytest.raises(ConfigError, match="^cycle.grip_closed_deg must be a finite number"):
        sweep.collect("mug", "ring:2", out, config=config, progress=False)
    assert not out.exists() and not sweep.parts_dir(out).exists()
