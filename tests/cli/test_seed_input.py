"""identify --seed: a seed numpy cannot take is one line and exit 2, before any work."""

from __future__ import annotations

import pytest

from haptic_drake.diagrams import from_files as diagrams
from haptic_drake.cli import main


@pytest.mark.parametrize("physics", [[], ["--physics"]])
def test_a_negative_seed_is_refused_before_any_work(capsys, monkeypatch, physics):
    def no_work(*args, **kwargs):
        raise AssertionError("the seed must be refused before training or physics")

    monkeypatch.setattr(diagrams, "identify_from_files", no_work)
    monkeypatch.setattr(diagrams, "identify_in_physics_from_files", no_work)
    assert main(["identify", "--object", "mug", *physics, "--seed", "-1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "haptic-drake: error: --seed must be >= 0, got -1"
