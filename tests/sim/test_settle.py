"""The settled read (``cycle.settle``): the detector's rule, the grasp that stops at it,
and its read time in the database."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

from haptic_drake.config import per_object_approaches
from haptic_drake.config import GraspConfig, SettleConfig, load_config
from haptic_drake.contact_types import FingerContacts, GraspPose
from haptic_drake.data import GraspDatabase, load
from haptic_drake.data.sweep import default_config_yaml
from haptic_drake.errors import ConfigError
from haptic_drake.sim.grasp import GraspRunner
from haptic_drake.sim.settle import NOT_SETTLED, SettleDetector
from tests.support.grasp_compare import contact_differences

STEP = 1.0 / 512.0


def _detector_run(speed: float, force: float, until: float = 0.5) -> float:
    """A detector fed a constant hand state (all joints at ``speed``) and constant forces."""
    config = SettleConfig()
    builder = DiagramBuilder()
    detector = builder.AddSystem(SettleDetector(config, 8, 8, STEP))
    state = builder.AddSystem(ConstantVectorSource(np.r_[np.zeros(8), np.full(8, speed)]))
    contacts = FingerContacts(np.zeros((3, 3)), np.zeros((3, 3)), np.full(3, force),
                              np.ones(3, bool))
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(contacts)))
    builder.Connect(state.get_output_port(), detector.GetInputPort("hand_state"))
    builder.Connect(source.get_output_port(), detector.GetInputPort("contacts"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(until)
    return detector.settled_time(detector.GetMyContextFromRoot(simulator.get_context()))


def test_the_detector_latches_after_the_quiet_checks_and_not_while_a_joint_moves():
    c = SettleConfig()
    # earliest: the first quiet check records the forces; `checks` more find them steady.
    assert _detector_run(0.0, 2.0) == pytest.approx(c.earliest + c.checks * c.check_period)
    assert _detector_run(2.0 * c.joint_speed, 2.0) == NOT_SETTLED


def test_a_check_period_off_the_plant_step_is_one_clear_error():
    with pytest.raises(ConfigError, match="check_period .* multiple of the plant time_step"):
        SettleDetector(SettleConfig(check_period=0.003), 8, 8, STEP)
    with pytest.raises(ConfigError, match="cycle.settle"):
        load_config(GraspConfig, text="probe: null\ncycle: {settle: {checks: 0}}")
    with pytest.raises(ConfigError, match="check_period .* multiple"):  # before any build
        load_config(GraspConfig, text="probe: null\ncycle: {settle: {check_period: 0.003}}")


def test_the_settled_read_with_the_probe_is_one_clear_error():
    """The settled read is for the fixed approaches (per-object or ``probe: null``)."""
    with pytest.raises(ConfigError, match="cycle.settle .* the probe cannot be combined"):
        load_config(GraspConfig, text="cycle: {settle: {}}")
    load_config(GraspConfig, text="probe: null\ncycle: {settle: {}}")


def test_the_default_stays_the_fixed_read_and_its_config_text():
    """The committed databases record the default config's YAML: settle must not enter it."""
    assert GraspConfig().cycle.settle is None
    assert "settle:" not in default_config_yaml()  # (the weigh's settle_time is another key)
    assert GraspRunner("tuna_can").parts.settle is None


@pytest.fixture(scope="module")
def mug_reads():
    # The mug's own approach, on which the settled read was measured (docs/grasp_tuning.md,
    # "Speed levers"); with the measured policy (1 mm higher) it does not settle
    # before the fixed read at yaw 0 (docs/database.md, "Approach and actions").
    fixed = GraspConfig()
    fixed.scene.approaches = per_object_approaches()
    settled = GraspConfig()
    settled.scene.approaches = per_object_approaches()
    settled.cycle.settle = SettleConfig()
    fixed_runner, settled_runner = GraspRunner("mug", fixed), GraspRunner("mug", settled)
    pose = GraspPose(yaw_deg=0.0)
    return (fixed_runner.run(pose, full_cycle=False), settled_runner.run(pose, full_cycle=False),
            settled_runner)


def test_the_settled_read_is_earlier_and_within_the_convergence_bar(mug_reads):
    fixed, settled, _ = mug_reads
    assert fixed.read_time is None
    assert settled.status == fixed.status == "ok"
    assert 0.5 < settled.read_time < GraspConfig().cycle.read_time
    shift_mm, turn_deg = contact_differences([fixed], [settled])
    assert shift_mm.max() < 1.0 and turn_deg.max() < 1.0


def test_a_settled_grasp_still_runs_its_whole_cycle(mug_reads):
    runner = mug_reads[2]
    outcome = runner.run(GraspPose(yaw_deg=0.0), full_cycle=True)
    assert outcome.read_time == mug_reads[1].read_time  # the same, deterministic read
    # The per-object approach has no probe: the cycle, the weigh, the squeeze and the
    # lowering (1.0625 + 0.203125 + 0.078125 + 0.1015625 s), then the release and the retreat.
    assert runner.parts.sequencer.times.end == pytest.approx(1.4453125)
    assert runner.simulator.get_context().get_time() == pytest.approx(
        runner.parts.sequencer.times.end)


def test_the_read_time_goes_into_the_database_and_older_files_still_load(mug_reads, tmp_path):
    fixed, settled, _ = mug_reads
    meta = {"pose_set": "ring:1"}
    db = GraspDatabase.from_outcomes(["025_mug"], [(0, 0, settled)], meta)
    np.testing.assert_array_equal(db.read_time, [settled.read_time])
    assert db.outcome(0).read_time == settled.read_time
    old = GraspDatabase.from_outcomes(["025_mug"], [(0, 0, fixed)], meta)
    assert old.read_time is None and not old.equals(db, metadata=False)
    both = GraspDatabase.concatenate(["025_mug"], [old, db], meta)
    assert np.isnan(both.read_time).sum() == 1
    for name, d in (("settled", db), ("fixed", old)):
        d.metadata.update(_provenance())
        d.save(tmp_path / f"{name}.npz")
        back = load(tmp_path / f"{name}.npz")
        assert back.equals(d, metadata=False)  # (save adds the format keys)
    assert "read_time" not in np.load(tmp_path / "fixed.npz").files  # the format of old files


def _provenance() -> dict:
    from haptic_drake.data import provenance
    from haptic_drake.data.sweep import drake_grasp

    return provenance.provenance(None, drake_grasp)


def test_the_closed_loop_refuses_the_settled_read():
    """Its cycles follow a fixed period: a settled read it would ignore is one clear error."""
    from haptic_drake.config import ApproachConfig
    from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig

    cycle = GraspConfig().cycle
    cycle.settle = SettleConfig()
    with pytest.raises(ConfigError, match="cycle.settle .* closed loop"):
        GraspCycler(cycle, LoopCycleConfig(), ApproachConfig(), 0.05)


def test_a_settled_sweep_records_its_read_times(tmp_path):
    from haptic_drake.data import collect

    config = GraspConfig(probe=None)  # the settled read is for the fixed approach
    config.cycle.settle = SettleConfig()
    db = collect(["tuna_can"], "ring:1", tmp_path / "db.npz", config=config, progress=False)
    assert db.read_time is not None and 0.5 < db.read_time[0] <= config.cycle.read_time
    assert "settle:" in db.metadata["config_yaml"]
    np.testing.assert_array_equal(load(tmp_path / "db.npz").read_time, db.read_time)
