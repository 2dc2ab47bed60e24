"""Every example runs: its --help, and a short run of each (the physics ones on the foam
brick for a grasp or two)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NAMES = sorted(p.stem for p in EXAMPLES.glob("*.py"))


def example(name: str):
    spec = importlib.util.spec_from_file_location(f"examples_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_issue_examples_exist():
    assert {"identify_in_physics", "compose_two_classifiers", "replay_one_object"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_help(name, capsys):
    with pytest.raises(SystemExit) as exit_:
        example(name).main(["--help"])
    assert exit_.value.code == 0
    assert "usage:" in capsys.readouterr().out


def test_replay_one_object(capsys):
    assert example("replay_one_object").main(["--object", "bowl", "--trials", "2"]) == 0
    assert "correct 2/2" in capsys.readouterr().out


def test_compose_two_classifiers(capsys):
    assert example("compose_two_classifiers").main(["--object", "foam_brick", "--grasps", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    header = lines[-3].split()
    assert [line.split()[1] for line in lines[-2:]] == ["PN", "P"]  # both beliefs logged
    beliefs = {line.split()[1]: dict(zip(header[2:], map(float, line.split()[2:])))
               for line in lines[-2:]}
    for belief in beliefs.values():  # one grasp names the brick, in both
        assert max(belief, key=belief.get) == "foam_brick"
    assert beliefs["PN"]["foam_brick"] > beliefs["P"]["foam_brick"]  # measured 0.82 and 0.48


def test_identify_in_physics(tmp_path, capsys):
    dot = tmp_path / "loop.dot"
    code = example("identify_in_physics").main(
        ["--object", "foam_brick", "--threshold", "0.8", "--budget", "2", "--graphviz", str(dot)])
    out = capsys.readouterr().out
    assert code == 0 and "decision: 061_foam_brick" in out and "(correct)" in out
    assert "ppf_classifier" in dot.read_text()
