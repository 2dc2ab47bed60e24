"""``identify --help`` says what the defaults are today (haptic_drake.data.defaults), not
what they were before the approach policy (the ring and jittered ring)."""

from __future__ import annotations

import pytest

from haptic_drake.cli import main
from haptic_drake.data.defaults import PAPER5_RING, PAPER_TRAIN, YCB20_POLICY_RING


def test_identify_help_names_the_default_training_databases(capsys):
    with pytest.raises(SystemExit):
        main(["identify", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert f"data/{PAPER5_RING}" in text and f"data/{YCB20_POLICY_RING}" in text
    assert "jittered" not in text and not any(name in text for name in PAPER_TRAIN)
