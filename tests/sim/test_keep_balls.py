"""The small balls under the default ``keep``, through ``identify --physics`` itself: every
grasp has at least two fingers on the ball and the ball stays on the table, whatever
action the exploration chooses (docs/closed_loop.md, "With every action")."""

from __future__ import annotations

import numpy as np
import pytest

from haptic_drake.catalog import resolve_object
from haptic_drake.config import GraspConfig

pytestmark = pytest.mark.slow

GRASPS = 6
"""Per ball (seed 0): enough for the exploration to use spread0 and spread30 on every
ball and the tripod on the two it holds (about 8 s a ball on the 2-core machine); the
30-grasp runs of three seeds are benchmarks/bench_closed_loop.py --keep-balls."""
TABLE_HALF = 0.5 * GraspConfig().scene.table.size_x

# The actions the run grasps with: the tripod closes past the golf ball and the
# racquetball (0 fingers at every yaw of the ring), so it is never chosen for them.
USED = {"golf_ball": {0, 1}, "racquetball": {0, 1}, "tennis_ball": {0, 1, 2},
        "softball": {0, 1, 2}}


def centre(pose: list[float], axis_point: np.ndarray) -> np.ndarray:
    """The ball's centre (W, m) from X_WO [x, y, z, roll, pitch, yaw deg]."""
    from pydrake.math import RollPitchYaw

    R = RollPitchYaw(np.radians(pose[3:])).ToRotationMatrix().matrix()
    return np.asarray(pose[:3]) + R @ axis_point


@pytest.mark.parametrize("ball", sorted(USED))
def test_keep_holds_the_ball_with_every_action_it_chooses(ball):
    from haptic_drake.diagrams.from_files import identify_in_physics_from_files

    result, setup = identify_in_physics_from_files(ball, threshold=0.999999, seed=0,
                                                   budget=GRASPS)
    assert result.grasps == GRASPS
    assert min(result.fingers) >= 2, (result.actions, result.fingers)
    assert set(result.actions) == USED[ball]
    from haptic_drake.sim.pose_sensor import object_axis_point

    runner, scene = setup.runner, setup.runner.parts.scene
    runner.simulator.AdvanceTo(GRASPS * runner.parts.cycler.timing.period)  # put down, let go
    point = object_axis_point(scene.plant, scene.scene_graph, scene.object_body)
    height = resolve_object(ball).height
    for c in [*(centre(pose, point) for pose in result.object_poses), runner.object_centre()]:
        assert 0.0 < c[2] < height and np.all(np.abs(c[:2]) < TABLE_HALF), c


def test_after_a_gentle_release_the_fingers_close_together():
    """After the gentle release F3 was still 0.06 rad from open when the next close
    started and led the others by as much all the way in: it touched a small ball first
    and pushed it off centre. The keep close is a ramp at the motors' full speed that a
    finger still opening joins."""
    from pydrake.systems.analysis import Simulator

    from haptic_drake.sim.cycle import LoopCycleConfig, loop_for
    from haptic_drake.sim.placement import grasp_config_for
    from haptic_drake.sim.station import GraspStation

    station = GraspStation("golf_ball", config=grasp_config_for(GraspConfig(), "keep"),
                           loop=loop_for(LoopCycleConfig(), "keep"))
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("wrist.yaw_command").FixValue(context, [0.3])
    station.GetInputPort("hand.action_command").FixValue(context, [0.0])
    t = station.cycler.timing
    plant, hand = station.scene.plant, station.scene.hand
    simulator.AdvanceTo(t.period + t.first_latch + t.grasp_start + 0.3)  # the second close
    pc = plant.GetMyContextFromRoot(context)
    q = [plant.GetJointByName(f"{f}_proximal_joint", hand).get_angle(pc) for f in ("F1", "F2", "F3")]
    assert max(q) - min(q) < 0.002, q


def test_a_close_from_open_is_the_step_close_exactly():
    """The ramp leads the motors by two steps: fingers that start from open (the first
    grasp, as every database grasp) move exactly as on the step command."""
    from pydrake.systems.analysis import Simulator

    from haptic_drake.sim.cycle import LoopCycleConfig, loop_for
    from haptic_drake.sim.placement import grasp_config_for
    from haptic_drake.sim.station import GraspStation

    read = []
    for together in (True, False):
        station = GraspStation("tuna_can", config=grasp_config_for(GraspConfig(), "keep"),
                               loop=loop_for(LoopCycleConfig(), "keep"))
        if not together:
            station.cycler._close_speed = None  # the step close, as before
        simulator = Simulator(station)
        context = simulator.get_mutable_context()
        station.GetInputPort("wrist.yaw_command").FixValue(context, [0.3])
        station.GetInputPort("hand.action_command").FixValue(context, [2.0])
        t = station.cycler.timing
        simulator.AdvanceTo(t.first_latch + t.read + 1.0 / 512)
        read.append(station.GetOutputPort("contacts").Eval(context).position.copy())
    np.testing.assert_array_equal(read[0], read[1])
