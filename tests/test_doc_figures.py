"""Figures the docs state about the closed loop's timing, checked against the code that
makes them (``LoopTiming``, the grasp cycle, the classifier's delay): a changed schedule
fails here until the docs say the new numbers."""

from __future__ import annotations

from pathlib import Path

import pytest

from haptic_drake.config import GraspConfig
from haptic_drake.diagrams import CLASSIFY_DELAY
from haptic_drake.sim.cycle import LoopCycleConfig, LoopTiming, loop_for

REPO = Path(__file__).resolve().parents[1]
CONFIG = GraspConfig()
CYCLE, LOOP = CONFIG.cycle, LoopCycleConfig()
PROCEDURES = (CONFIG.probe, CONFIG.weigh, CONFIG.squeeze)
"""The touch-only station's: the guarded descent, the weigh and the squeeze."""
TIMING = LoopTiming(loop_for(LOOP, "reset"), CYCLE, *PROCEDURES)
"""A reset (or shuffle) run's cycle: the ObjectPlacer's put-back before each latch."""
KEEP_PERIOD = LoopTiming(loop_for(LOOP, "keep"), CYCLE, *PROCEDURES).period
"""A keep run's cycle: the place and the gentle release (the default of identify --physics)."""


def s(x: float) -> str:
    """A time as the docs write it (every one is a short binary fraction)."""
    return f"{x:.10g}"


def in_64ths(x: float) -> str:
    assert abs(x * 64 - round(x * 64)) < 1e-12, x
    return f"{round(x * 64)}/64"


def _expected() -> dict[str, list[str]]:
    period, duration = TIMING.period, CYCLE.duration
    after_read = CYCLE.release_time + CYCLE.retreat_time  # the cycle's own opening time
    most_closed = 1.63  # rad, the foam brick's motors at the read (measured, see the doc)
    return {
        "docs/closed_loop.md": [
            f"cycle k, `T = {s(period)} s`",
            f"| k T + {in_64ths(TIMING.first_latch - LOOP.choose_lead)} | ExplorationController",
            f"| k T + {in_64ths(TIMING.first_latch)} | GraspCycler (discrete update)",
            f"| latch + 0 ... {in_64ths(LOOP.turn_time)} | | **turn**",
            f"| latch + {in_64ths(LOOP.turn_time)} ... {in_64ths(TIMING.grasp_start)} | | **probe**",
            f"| latch + {in_64ths(TIMING.grasp_start)} ... + {s(duration)} more | | **the grasp "
            f"cycle**: approach, close, hold, read at {s(CYCLE.read_time)} s into it",
            f"| k T + {s(TIMING.first_latch + TIMING.read)} | GraspCycler (unrestricted update)",
            f"| k T + {s(TIMING.first_latch + TIMING.read)} ... "
            f"{s(TIMING.first_latch + TIMING.released)} | | **weigh and squeeze**",
            f"| k T + {s(TIMING.first_latch + TIMING.released + CLASSIFY_DELAY)} | PPFClassifier",
            f"| k T + {s(TIMING.first_latch + TIMING.rise_start)} ... (k + 1) T | | **rise**",
            f"| k T ... k T + {in_64ths(TIMING.put_back)} | ObjectPlacer",
            f"waits there ({in_64ths(TIMING.put_back + 2 * LOOP.choose_lead)} s)",
            f"Why {s(period)} s and not the cycle's {s(duration)} s",
            f"{most_closed / CONFIG.scene.hand.finger_speed:.3f} s after the read, where the "
            f"cycle's release and retreat give {s(after_read)} s",
            f"the loop gives {s(period - TIMING.released + TIMING.grasp_start)} s",
            f"then opens and retracts (the loop cycle grows to {s(KEEP_PERIOD)} s)",
        ],
        "README.md": [f"loop cycle ({s(period)} s simulated", f"{s(KEEP_PERIOD)} s with `keep`'s"],
        "haptic_drake/cli/identify.py": [f"({s(KEEP_PERIOD)} s of simulated time per grasp with "
                                         f"keep, {s(period)} s with reset or shuffle"],
    }


@pytest.mark.parametrize("doc", sorted(_expected()))
def test_the_loop_timing_the_docs_state_is_the_codes(doc):
    text = " ".join((REPO / doc).read_text().split())
    missing = [want for want in _expected()[doc] if " ".join(want.split()) not in text]
    assert not missing, f"{doc} should say: {missing}"
