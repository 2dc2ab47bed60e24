"""The small balls under the default ``keep``, through ``identify --physics`` itself: the
ball stays on the table and the first grasp holds it; every grasp holding it is a strict
xfail for the three smaller balls under the touch-only loop (docs/closed_loop.md)."""

from __future__ import annotations

import numpy as np
import pytest

from haptic_drake.catalog import resolve_object
from haptic_drake.config import GraspConfig

pytestmark = pytest.mark.slow

GRASPS = 6
"""Per ball (seed 0): at most six grasps (about 8 s a ball on the 2-core machine); the
30-grasp runs of three seeds are benchmarks/bench_closed_loop.py --keep-balls."""
SURE = 1.0 - 1e-12
TABLE_HALF = 0.5 * GraspConfig().scene.table.size_x
BALLS = ("golf_ball", "racquetball", "softball", "tennis_ball")

# Touch-only (the default loop), measured (seed 0): the first grasp holds every ball with
# three fingers, but the first place and release leave the three smaller balls 33-51 mm
# off and nothing is felt between a release and the next touch, so the follow does not
# find them: fingers [3, 0, 0, 0, 0, 0]. The softball stays (4-10 mm) and is decided in
# two grasps. (With loop.vision the golf and racquet balls are held on all six grasps,
# but the tennis ball is pushed off the table at the fourth: no path keeps all four.)
# What loses them is the release of the spread actions (benchmarks/bench_release.py): after
# spread30 the opening fingers carry the ball up and off, after the tripod they fling it;
# after spread0 it stays within 8 mm.
LOST = {"golf_ball", "racquetball", "tennis_ball"}
_RUNS: dict = {}


def centre(pose: list[float], axis_point: np.ndarray) -> np.ndarray:
    """The ball's centre (W, m) from X_WO [x, y, z, roll, pitch, yaw deg]."""
    from pydrake.math import RollPitchYaw

    R = RollPitchYaw(np.radians(pose[3:])).ToRotationMatrix().matrix()
    return np.asarray(pose[:3]) + R @ axis_point


def _run(ball: str):
    """``identify --physics`` on ``ball`` (keep), then put down and let go: (the trial,
    the ball's centre at each grasp's latch and at the end)."""
    if ball not in _RUNS:
        from haptic_drake.diagrams.from_files import identify_in_physics_from_files
        from haptic_drake.sim.pose_sensor import object_axis_point

        result, setup = identify_in_physics_from_files(ball, threshold=SURE, seed=0,
                                                       budget=GRASPS)
        runner, scene = setup.runner, setup.runner.parts.scene
        runner.simulator.AdvanceTo(result.grasps * runner.parts.cycler.timing.period)
        point = object_axis_point(scene.plant, scene.scene_graph, scene.object_body)
        centres = [*(centre(pose, point) for pose in result.object_poses),
                   runner.object_centre()]
        _RUNS[ball] = (result, centres)
    return _RUNS[ball]


@pytest.mark.parametrize("ball", BALLS)
def test_keep_leaves_the_ball_on_the_table_and_holds_it_first(ball):
    result, centres = _run(ball)
    assert result.fingers[0] == 3
    height = resolve_object(ball).height
    for c in centres:
        assert 0.0 < c[2] < height and np.all(np.abs(c[:2]) < TABLE_HALF), c


@pytest.mark.parametrize("ball", [
    pytest.param(b, marks=pytest.mark.xfail(strict=True, reason=(
        "touch-only keep loses the small ball: the spread30 release carries it off, and "
        "nothing is felt until the next touch"))) if b in LOST else b for b in BALLS])
def test_keep_holds_the_ball_on_every_grasp(ball):
    result, _ = _run(ball)
    assert min(result.fingers) >= 2, (result.actions, result.fingers)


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
