"""The contract battery over every kind of run a user composes: station kind (physics,
replay) x ``between`` x strategy, each built by the four calls (``make_station``,
``train``, ``make_recognition_loop``, ``initialize``) and run by a plain ``AdvanceTo``:

- a cloned Context continues identically,
- two seeds give two different runs,
- ``AdvanceTo(N * period)`` gives ``identify``'s N grasps, beliefs and object poses (for
  ``reset`` and ``shuffle`` the station's ObjectPlacer puts the object back inside the
  diagram, so a plain ``AdvanceTo`` moves it as ``identify --physics`` does).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from haptic_drake.diagrams import make_recognition_loop, make_station, train
from haptic_drake.diagrams.from_files import identify_from_files, identify_in_physics_from_files
from haptic_drake.scenario import DEFAULT_POSE_SOURCE, Scenario
from haptic_drake.sim.station import initialize

pytestmark = pytest.mark.slow

RING = Path(__file__).resolve().parents[1] / "data" / "grasps_paper5_ring120x3.npz"
SURE = 1.0 - 1e-12
GRASPS = 2
KINDS = [("physics", between, strategy) for between in ("keep", "reset", "shuffle")
         for strategy in ("passive", "active")] + [("replay", "keep", s) for s in ("passive", "active")]


def _scenario(kind: str, between: str, strategy: str, seed: int = 1) -> Scenario:
    s = Scenario(object="foam_brick", train=[str(RING)], seed=seed, between=between,
                 exploration=strategy, replay=str(RING) if kind == "replay" else None)
    return replace(s, recognition=replace(s.recognition, threshold=SURE))


_LOOPS: dict = {}


def _loop(kind: str, between: str, strategy: str):
    key = (kind, between, strategy)
    if key not in _LOOPS:
        scenario = _scenario(*key)
        station = make_station(scenario)
        _LOOPS[key] = (station, make_recognition_loop(station, train(scenario), scenario))
    return _LOOPS[key]


def _after(simulator: Simulator, station, grasps: int) -> None:
    s = station.schedule
    simulator.AdvanceTo((grasps - 1) * s.period + s.classify_offset + 1e-9)


def _observed(loop, context) -> tuple:
    """What a run has done: the belief, the grasps used, the state of every system."""
    classifier = loop.classifier
    ctx = classifier.GetMyContextFromRoot(context)
    state = context.get_discrete_state()
    return (classifier.belief(ctx).tolist(), classifier.grasps_used(ctx),
            [state.get_vector(i).CopyToVector().tolist() for i in range(state.num_groups())])


def _assert_same(a: tuple, b: tuple) -> None:
    """Two observed runs are exactly equal; a state's NaN (an unset reading such as the
    touch height before a touch) equals a NaN at the same place."""
    assert a[:2] == b[:2] and len(a[2]) == len(b[2])
    for i, (x, y) in enumerate(zip(a[2], b[2])):
        np.testing.assert_array_equal(np.array(x), np.array(y), err_msg=f"state group {i}")


def _run(kind, between, strategy, seed, grasps=GRASPS):
    station, loop = _loop(kind, between, strategy)
    simulator = Simulator(loop.diagram)
    initialize(loop.diagram, simulator.get_mutable_context(), seed)
    _after(simulator, station, grasps)
    return simulator, loop


@pytest.mark.parametrize("kind, between, strategy", KINDS)
def test_a_cloned_context_continues_identically(kind, between, strategy):
    simulator, loop = _run(kind, between, strategy, seed=1, grasps=1)
    station = loop.station
    clone = Simulator(loop.diagram, simulator.get_context().Clone())
    _after(simulator, station, GRASPS)
    _after(clone, station, GRASPS)
    _assert_same(_observed(loop, simulator.get_context()), _observed(loop, clone.get_context()))


@pytest.mark.parametrize("kind, between, strategy", KINDS)
def test_two_seeds_give_two_runs(kind, between, strategy):
    runs = []
    for seed in (1, 2):
        simulator, loop = _run(kind, between, strategy, seed)
        runs.append(_observed(loop, simulator.get_context()))
    assert runs[0][1] == runs[1][1] == GRASPS
    with pytest.raises(AssertionError):  # a NaN != NaN would make any two runs differ
        _assert_same(runs[0], runs[1])


def _identify(kind, between, strategy, seed):
    if kind == "replay":
        trial, _ = identify_from_files("foam_brick", exploration=strategy, train=[RING], seed=seed,
                                       budget=GRASPS, threshold=SURE, pose_source=DEFAULT_POSE_SOURCE)
    else:
        trial, _ = identify_in_physics_from_files(
            "foam_brick", exploration=strategy, train=[RING], seed=seed, budget=GRASPS,
            threshold=SURE, between=between, pose_source=DEFAULT_POSE_SOURCE)
    return trial


@pytest.mark.parametrize("kind, between, strategy", KINDS)
def test_advance_to_n_periods_is_identifys_n_grasps(kind, between, strategy):
    station, loop = _loop(kind, between, strategy)
    simulator = Simulator(loop.diagram)
    context = simulator.get_mutable_context()
    initialize(loop.diagram, context, 1)
    beliefs, poses = [], []
    for k in range(1, GRASPS + 1):
        if kind == "physics":  # where the object lies as the grasp latches (placed or not)
            timing = station.cycler.timing
            simulator.AdvanceTo((k - 1) * timing.period + timing.first_latch + 1e-9)
            scene = station.scene
            X_WO = scene.plant.GetFreeBodyPose(scene.plant.GetMyContextFromRoot(context),
                                               scene.object_body)
            poses.append(X_WO.translation().tolist())
        _after(simulator, station, k)
        beliefs.append(loop.classifier.belief(loop.classifier.GetMyContextFromRoot(context)).tolist())
    trial = _identify(kind, between, strategy, 1)
    assert beliefs == trial.beliefs  # bit for bit
    if poses:
        np.testing.assert_allclose(poses, [p[:3] for p in trial.object_poses], atol=1e-9)
