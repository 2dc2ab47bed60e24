"""The pose from touch: pose tables, symmetry found from the data, the belief over
(object, object yaw), the PoseBeliefClassifier, and the replay loop on it."""

from __future__ import annotations

import numpy as np
import pytest

from haptic_drake.contact_types import FingerContacts
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.classifier import GraspCountError
from haptic_drake.recognition.pose_belief import (
    PoseBeliefConfig,
    grasp_log_likelihood,
    uniform_belief,
    update,
    yaw_error,
    yaw_estimates,
)
from haptic_drake.recognition.pose_classifier import PoseBeliefClassifier, train_pose_table
from haptic_drake.recognition.pose_tables import (
    PoseTableConfig,
    PoseTableError,
    build_pose_table,
    ring_step_deg,
)
from tests.support.tiny_db import TinyDatabase, ring_database, triangle_grasp

YAWS = 72  # a 5-degree ring
ROUND, BOX, RAMP = "024_bowl", "004_sugar_box", "025_mug"
"""Synthetic shapes under catalogue names (the replay resolves names in the catalogue)."""


def _shapes():
    """(width, depth) m by hand yaw relative to the object (deg)."""
    return {
        ROUND: lambda yaw: (0.03, 0.06),                                     # any yaw
        BOX: lambda yaw: (0.03 + 0.03 * np.cos(np.radians(yaw)) ** 2, 0.06),  # 180 deg
        # none: the width tells the yaw to 30 deg, the depth (a sawtooth) within that
        RAMP: lambda yaw: (0.02 + 0.05 * yaw / 360.0, 0.04 + 0.04 * (6 * yaw % 360) / 360),
    }


@pytest.fixture(scope="module")
def ring():
    return ring_database(_shapes(), YAWS)


@pytest.fixture(scope="module")
def trained(ring):
    recognizer = Recognizer.train(ring, seed=0)
    return recognizer, train_pose_table(recognizer, [ring])


def test_the_grid_is_the_rings_and_symmetry_comes_from_the_data(trained):
    _, table = trained
    assert table.bin_deg == pytest.approx(5.0) and table.num_bins == YAWS
    symmetry = dict(zip(table.objects, table.symmetry.tolist()))
    assert symmetry == {ROUND: YAWS, BOX: 2, RAMP: 1}
    assert table.collapsed.tolist() == [True, False, False]
    assert table.period_deg[1] == pytest.approx(180.0)


def test_a_grasp_scores_its_own_relative_yaw_and_the_object_yaw_behind_it(ring, trained):
    recognizer, table = trained
    k = ring.objects.index(RAMP)
    row = int(np.flatnonzero(ring.object_index == k)[20])  # relative yaw 100 deg
    keys = recognizer.sample_keys(ring.position[row], ring.normal[row], ring.valid[row],
                                  np.random.default_rng(1))
    _, rel = table.log_likelihood(keys)
    assert abs(int(np.argmax(rel[k])) - 20) <= 1
    log_l = grasp_log_likelihood(table, keys, np.radians(100.0 + 35.0))  # object at 35 deg
    assert int(np.argmax(log_l[k])) == int(np.argmax(rel[k])) - 13


def _grasp(shape, relative_deg: float):
    p, n = triangle_grasp(*shape(relative_deg % 360.0), 0.0)
    return p, n, np.ones(3, bool)


@pytest.mark.parametrize("name, truth", [(RAMP, 237.0), (BOX, 61.0)])
def test_the_belief_finds_the_object_yaw_modulo_its_period(trained, name, truth):
    recognizer, table = trained
    k = table.objects.index(name)
    rng = np.random.default_rng(4)
    belief = uniform_belief(table)
    for g, relative in enumerate((12.0, 143.0, 251.0, 300.0)):  # off the 5-degree grid
        p, n, v = _grasp(_shapes()[name], relative)
        keys = recognizer.sample_keys(p, n, v, rng)
        belief = update(belief, table, keys, np.radians(relative + truth), PoseBeliefConfig(),
                        first=g == 0)
    assert int(np.argmax(belief.sum(axis=1))) == k
    estimate, spread = yaw_estimates(belief, table)
    period = np.radians(table.period_deg[k])
    assert np.degrees(yaw_error(estimate[k], np.radians(truth), period)) < 5.0
    assert 0.0 < spread[k] < np.radians(10.0)
    assert np.isnan(estimate[table.objects.index(ROUND)])


def test_moved_forgets_the_yaw_but_keeps_the_object(trained):
    recognizer, table = trained
    k = table.objects.index(RAMP)
    p, n, v = _grasp(_shapes()[RAMP], 90.0)
    keys = recognizer.sample_keys(p, n, v, np.random.default_rng(0))
    belief = update(uniform_belief(table), table, keys, np.radians(90.0), PoseBeliefConfig(), True)
    moved = update(belief, table, np.zeros(0, np.int64), 0.0, PoseBeliefConfig(moved=1.0), False)
    assert moved.sum(axis=1) == pytest.approx(belief.sum(axis=1))
    assert np.ptp(moved[k]) == pytest.approx(0.0, abs=1e-15)


def test_step_of_the_ring_and_a_grid_that_does_not_divide_360():
    assert ring_step_deg(np.arange(0.0, 360.0, 10.0)) == pytest.approx(10.0)
    ring = ring_database(_shapes(), 12)
    recognizer = Recognizer.train(ring, seed=0)
    with pytest.raises(PoseTableError, match="divide 360"):
        build_pose_table([ring], ring.objects, recognizer.config.features,
                         recognizer.config.noise, 0, PoseTableConfig(bin_deg=7.0))


def _contacts(ring, row):
    return FingerContacts(ring.position[row].copy(), ring.normal[row].copy(),
                          ring.force[row].copy(), ring.valid[row].copy())


def test_the_system_updates_once_per_grasp_and_names_its_ports(ring, trained):
    recognizer, table = trained
    system = PoseBeliefClassifier(recognizer, table, poll_period=1.0, poll_offset=0.5)
    names = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    assert names == ["belief", "object_yaw_estimate", "object_yaw_spread", "object_yaw",
                     "pose_belief", "grasps_used"]
    context = system.CreateDefaultContext()
    k = ring.objects.index(RAMP)
    row = int(np.flatnonzero(ring.object_index == k)[6])  # relative 30 deg
    system.GetInputPort("contacts").FixValue(context, _contacts(ring, row))
    system.GetInputPort("hand_yaw").FixValue(context, [np.radians(30.0 + 20.0)])
    system.GetInputPort("object_belief").FixValue(context, [0.1, 0.8, 0.1])
    count = system.GetInputPort("grasp_count")
    for grasps in (0.0, 1.0, 1.0):
        count.FixValue(context, [grasps])
        state = system.AllocateDiscreteVariables()
        system.CalcForcedDiscreteVariableUpdate(context, state)
        context.SetDiscreteState(state)
    assert system.grasps_used(context) == 1
    estimate = system.GetOutputPort("object_yaw_estimate").Eval(context)
    assert np.isnan(estimate[0]) and np.degrees(estimate[k]) == pytest.approx(20.0, abs=5.0)
    system.GetInputPort("object_belief").FixValue(context, [0.1, 0.1, 0.8])
    assert system.GetOutputPort("object_yaw").Eval(context)[0] == pytest.approx(estimate[k])
    joint = system.GetOutputPort("pose_belief").Eval(context)
    assert joint.shape == (3 * YAWS,) and joint.sum() == pytest.approx(1.0)
    count.FixValue(context, [3.0])
    with pytest.raises(GraspCountError, match="grow by one"):
        system.CalcForcedDiscreteVariableUpdate(context, system.AllocateDiscreteVariables())


def _held_out(seed: int = 0) -> TinyDatabase:
    """Off-grid relative yaws with the object turned (a held-out set of the ring's)."""
    rng = np.random.default_rng(seed)
    shapes = _shapes()
    rows = [(k, rng.uniform(0, 360), rng.uniform(0, 360)) for k in range(3) for _ in range(24)]
    grasps = [triangle_grasp(*shapes[list(shapes)[k]](rel), 0.0) for k, rel, _ in rows]
    oyaw = np.array([o for _, _, o in rows])
    return TinyDatabase(
        objects=tuple(shapes), object_index=np.array([k for k, _, _ in rows]),
        yaw_deg=np.array([r for _, r, _ in rows]) + oyaw, object_yaw_deg=oyaw,
        position=np.array([g[0] for g in grasps]), normal=np.array([g[1] for g in grasps]),
        valid=np.ones((len(rows), 3), bool), metadata={"pose_set": "heldout:test"})


@pytest.mark.parametrize("strategy", ["active", "infogain"])
def test_with_the_sensor_the_pose_belief_changes_no_grasp(ring, strategy):
    from haptic_drake.diagrams.replay import make_replay

    held = _held_out()
    plain = make_replay([ring], held, strategy=strategy).runner
    with_pose = make_replay([ring], held, strategy=strategy, pose_source="sensor").runner
    for seed in range(3):
        a, b = plain.run(RAMP, seed=seed), with_pose.run(RAMP, seed=seed)
        assert a.rows == b.rows and a.beliefs == b.beliefs and a.pose_source is None
        assert b.pose_source == "sensor" and b.yaw_period_deg == pytest.approx(360.0)


def test_active_on_the_pose_from_touch_decides_and_knows_the_yaw(ring):
    from haptic_drake.diagrams.replay import make_replay

    runner = make_replay([ring], _held_out(), strategy="active", pose_source="touch").runner
    assert runner.parts.controller.HasInputPort("pose_belief")
    errors = []
    for seed in range(4):
        trial = runner.run(RAMP, seed=seed)
        assert trial.correct and trial.pose_source == "touch"
        errors.append(trial.yaw_error_deg)
    assert np.median(errors) < 5.0


def test_the_protocol_reports_the_yaw_error_per_cell_and_object():
    from haptic_drake.evaluation.protocol import Cell, TrialRecord
    from haptic_drake.evaluation.run import Options, canonical_command
    from haptic_drake.recognition.pose_stats import yaw_error_summary

    cell = Cell("PN", "active", "votes")
    records = [TrialRecord(cell, RAMP, s, 3, (1,), (RAMP,), yaw_error_deg=e)
               for s, e in enumerate((1.0, 2.0, 3.0, None))]
    records.append(TrialRecord(cell, ROUND, 0, 2, (1,), (ROUND,), yaw_error_deg=None))
    summary = yaw_error_summary(records, [cell], [RAMP, ROUND])
    assert summary[cell.label][RAMP] == {"trials": 3, "median": 2.0, "p90": 2.8}
    assert ROUND not in summary[cell.label] and summary[cell.label]["all"]["trials"] == 3
    assert canonical_command(Options(pose_source="touch")).endswith("--pose-source touch")
    assert "--pose-source" not in canonical_command(Options())


def test_a_multi_action_rings_pose_table_keys_each_action_apart(ring):
    """Action 1 grasps the ramp as action 0 does 90 deg further round: its keys carry the
    action (bits 48..55, as the object table's), so a grasp of either action scores its
    own relative yaw, not the other action's look-alike."""
    from dataclasses import replace as dc_replace

    shifted = ring_database({o: (lambda f: lambda yaw: f((yaw + 90.0) % 360.0))(f)
                             for o, f in _shapes().items()}, YAWS)
    both = dc_replace(
        ring, object_index=np.concatenate([ring.object_index, shifted.object_index]),
        yaw_deg=np.concatenate([ring.yaw_deg, shifted.yaw_deg]),
        position=np.concatenate([ring.position, shifted.position]),
        normal=np.concatenate([ring.normal, shifted.normal]),
        valid=np.concatenate([ring.valid, shifted.valid]),
        object_dx=None, object_dy=None, object_yaw_deg=None, force=None,
        action_index=np.repeat([0, 1], ring.object_index.size))
    recognizer = Recognizer.train(both, seed=0)
    table = train_pose_table(recognizer, [both])
    assert table.num_bins == YAWS and np.any(table.keys >> 48 == 1)
    k = both.objects.index(RAMP)
    for action, db in ((0, ring), (1, shifted)):
        row = int(np.flatnonzero(db.object_index == k)[20])  # relative yaw 100 deg
        keys = recognizer.sample_keys(db.position[row], db.normal[row], db.valid[row],
                                      np.random.default_rng(1), action)
        assert np.mean(table.key_index(keys) < table.keys.size) > 0.8  # trained keys
        _, rel = table.log_likelihood(keys)
        assert abs(int(np.argmax(rel[k])) - 20) <= 1
