"""Find a top approach that puts all three fingers on an object at every yaw tried.

The search behind ``haptic-drake objects tune`` (what ``benchmarks/tune_approach.py``
measured by hand for the built-in twenty): candidates over palm height above the object's
top, F1/F2 spread and palm offset, tried in order of preference (the size-derived default
first, then nearer heights before farther ones, spread 0 before a tripod), each over the
same hand yaws; the first candidate with every grasp three-fingered wins, else the one
with the highest rate (ties: the earlier). Deterministic: same object, same result.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from haptic_drake.catalog import ObjectInfo
from haptic_drake.config import ApproachConfig, GraspConfig
from haptic_drake.contact_types import GraspPose
from haptic_drake.errors import ConfigError

ABOVE_TOP = (0.045, 0.03, 0.06, 0.08)
"""Palm-surface heights above the object's top tried (m), the default's first."""
SPREADS = (0.0, 30.0)
PALM_OFFSETS = (0.0,)


@dataclass(frozen=True)
class TuneResult:
    approach: ApproachConfig
    rate: float
    tried: list[tuple[ApproachConfig, float]]
    """Every candidate tried, with its three-finger rate, in order."""


def candidates(info: ObjectInfo, above: Sequence[float] = ABOVE_TOP,
               spreads: Sequence[float] = SPREADS,
               palm_offsets: Sequence[float] = PALM_OFFSETS) -> list[ApproachConfig]:
    """Valid top approaches in order of preference (heights at least 125 mm, as the
    built-in objects' tuned ones all are)."""
    out = []
    for spread in spreads:
        for offset in palm_offsets:
            for a in above:
                approach = ApproachConfig(height=round(max(0.125, info.height + a), 4),
                                          spread_deg=spread, palm_offset=offset)
                try:
                    approach.validate(info)
                except ConfigError:
                    continue
                if approach not in out:
                    out.append(approach)
    return out


def tune_approach(info: ObjectInfo, yaws: Sequence[float], config: GraspConfig | None = None,
                  approaches: Sequence[ApproachConfig] | None = None,
                  progress: Callable[[ApproachConfig, float], None] | None = None) -> TuneResult:
    """Try ``approaches`` (default :func:`candidates`) at ``yaws`` (deg) until one puts
    three fingers on the object at every yaw; the best one found."""
    from haptic_drake.sim.grasp import GraspRunner

    base = config or GraspConfig()
    tried: list[tuple[ApproachConfig, float]] = []
    for approach in approaches if approaches is not None else candidates(info):
        scene = dataclasses.replace(base.scene, approaches={**base.scene.approaches,
                                                            info.ycb_id: approach})
        runner = GraspRunner(info.ycb_id, dataclasses.replace(base, scene=scene))
        ok = sum(runner.run(GraspPose(yaw_deg=y), full_cycle=False).status == "ok" for y in yaws)
        rate = ok / len(yaws)
        tried.append((approach, rate))
        if progress is not None:
            progress(approach, rate)
        if rate == 1.0:
            break
    if not tried:
        raise ConfigError(f"{info.ycb_id}: no valid top approach to try (is it {info.height:g} m tall?)")
    best = max(tried, key=lambda t: t[1])  # max keeps the first of equals
    return TuneResult(best[0], best[1], tried)
