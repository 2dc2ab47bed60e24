"""The ObjectPlacer: the world's hand that puts the object back between grasps inside the
diagram (``reset``, ``shuffle``). Its runs under a plain ``AdvanceTo`` against
``identify --physics`` are in tests/test_station_battery.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from haptic_drake.errors import ConfigError
from haptic_drake.sim.placement import placement
from haptic_drake.sim.placer import ObjectPlacer
from haptic_drake.sim.scene import object_pose
from haptic_drake.sim.station import GraspStation, initialize

BRICK = "061_foam_brick"


def _station_loop(between: str, seed: int):
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", GraspStation(BRICK, between=between,
                                                             yaw_sensor=False))
    yaw = builder.AddSystem(ConstantVectorSource([0.7]))
    builder.Connect(yaw.get_output_port(), station.GetInputPort("wrist.yaw_command"))
    simulator = Simulator(builder.Build())
    initialize(simulator.get_system(), simulator.get_mutable_context(), seed)
    return station, simulator


@pytest.mark.slow
def test_the_placer_stands_a_fallen_object_up_where_the_shuffle_puts_it():
    station, simulator = _station_loop("shuffle", seed=4)
    timing, scene = station.cycler.timing, station.scene
    plant, body, context = scene.plant, scene.object_body, simulator.get_mutable_context()
    simulator.AdvanceTo(timing.period)  # the first grasp done; the put-back not yet latched
    plant_context = plant.GetMyMutableContextFromRoot(context)
    X = plant.GetFreeBodyPose(plant_context, body)
    plant.SetFreeBodyPose(plant_context, body, RigidTransform(  # fallen on its side
        RollPitchYaw(math.pi / 2, 0.0, 0.3), X.translation() + [0.02, -0.01, 0.04]))
    simulator.AdvanceTo(timing.period + timing.first_latch)  # the next latch
    goal = placement("shuffle", 4, 1)
    X_goal = object_pose(goal.object_dx, goal.object_dy, goal.object_yaw_deg)
    X = plant.GetFreeBodyPose(plant.GetMyContextFromRoot(context), body)
    assert math.hypot(*(X.translation() - X_goal.translation())[:2]) < 1e-6  # measured 2e-10
    assert abs(X.translation()[2] - X_goal.translation()[2]) < 5e-5  # the foam settles 14 um
    turn = X_goal.rotation().multiply(X.rotation().inverse()).ToAngleAxis().angle()
    assert turn < 1e-4  # upright, at the drawn yaw
    speed = np.linalg.norm(plant.EvalBodySpatialVelocityInWorld(
        plant.GetMyContextFromRoot(context), body).translational())
    assert speed < 1e-4  # let go at rest


def test_the_placer_pushes_only_during_its_put_back():
    station, simulator = _station_loop("reset", seed=0)
    placer, timing = station.placer, station.cycler.timing
    context = simulator.get_mutable_context()

    def forces():
        return placer.GetOutputPort("spatial_force").Eval(placer.GetMyContextFromRoot(context))

    assert forces() == []  # before the first put-back: the object lies where initialize put it
    assert placer.seed(placer.GetMyContextFromRoot(context)) == 0
    simulator.AdvanceTo(timing.period + 0.875 * timing.put_back)  # holding, settled
    (push,) = forces()
    assert push.body_index == station.scene.object_body.index()
    weight = station.scene.object_body.default_mass() * 9.81
    assert push.F_Bq_W.translational()[2] == pytest.approx(weight, rel=0.05)  # it carries it
    simulator.AdvanceTo(timing.period + timing.put_back)
    assert forces() == []  # let go: the grasp's hand is the only one on it


def test_keep_has_no_placer():
    station = GraspStation(BRICK, between="keep", yaw_sensor=False)
    assert station.placer is None
    with pytest.raises(ConfigError, match="keep"):
        ObjectPlacer(station.scene.plant, station.scene.object_body, "keep", 1.0, 0.25, 0.1)


def test_the_run_constants_are_loop_fields():
    """``loop.shuffle_radius`` and ``loop.classify_delay`` are the station's, not module
    globals: a wider disc places the object farther out, a later poll moves the schedule."""
    from haptic_drake.sim.loop_config import LoopCycleConfig

    wide = GraspStation(BRICK, between="shuffle", yaw_sensor=False,
                        loop=LoopCycleConfig(shuffle_radius=0.05, classify_delay=2.0 / 64.0))
    plain = GraspStation(BRICK, between="shuffle", yaw_sensor=False)
    for station, radius in ((wide, 0.05), (plain, 0.005)):
        context = station.CreateDefaultContext()
        initialize(station, context, seed=3)
        X = station.scene.plant.GetFreeBodyPose(
            station.scene.plant.GetMyContextFromRoot(context), station.scene.object_body)
        drawn = placement("shuffle", 3, 0, radius)
        np.testing.assert_allclose(X.translation()[:2], [drawn.object_dx, drawn.object_dy])
    assert math.hypot(drawn.object_dx, drawn.object_dy) > 0.0
    assert wide.schedule.classify_offset - plain.schedule.classify_offset == 1.0 / 64.0
    assert wide.placer.radius == 0.05  # and the put-backs draw from the same disc
    with pytest.raises(ConfigError, match="loop.classify_delay"):
        LoopCycleConfig(classify_delay=0.001).validate()
    with pytest.raises(ConfigError, match="loop.shuffle_radius"):
        LoopCycleConfig(shuffle_radius=-0.01).validate()


def test_the_seed_is_exact_beyond_a_doubles_integers():
    """Two seeds past 2**53 (one double) still shuffle differently: the seed is an int."""
    station = GraspStation(BRICK, between="shuffle", yaw_sensor=False)
    context = station.placer.CreateDefaultContext()
    station.placer.set_seed(context, 2**53 + 1)
    assert station.placer.seed(context) == 2**53 + 1
    assert placement("shuffle", 2**53, 1) != placement("shuffle", 2**53 + 1, 1)
