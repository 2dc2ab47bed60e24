"""The grasp station: one sub-diagram with dotted ports, its default Context the start of
a run, the replay station behind the same ports, and initialize()."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from haptic_drake.contact_types import GraspPose
from haptic_drake.data import load
from haptic_drake.diagrams import PHYSICS_OUTPUTS, build_physics_loop_diagram
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.sim.grasp import GraspRunner
from haptic_drake.sim.placement import placement
from haptic_drake.diagrams import ReplayStation
from haptic_drake.diagrams.replay_station import REPLAY_OUTPUTS
from haptic_drake.sim.station import (
    STATION_INPUTS,
    STATION_OUTPUTS,
    GraspStation,
    initialize,
)

RING = Path(__file__).resolve().parents[2] / "data" / "grasps_ring360.npz"
BRICK = "061_foam_brick"


def _ports(system) -> tuple[list[str], list[str]]:
    return ([system.get_input_port(i).get_name() for i in range(system.num_input_ports())],
            [system.get_output_port(i).get_name() for i in range(system.num_output_ports())])


@functools.cache
def station(between: str = "reset") -> GraspStation:
    """The plain station (``reset``: the database's grasp, on the feet); the default,
    ``keep``, adds what holds the object over a run."""
    return GraspStation(BRICK, between=between)


def test_the_station_exports_dotted_ports_and_the_replay_station_the_same():
    inputs, outputs = _ports(station())
    assert inputs == list(STATION_INPUTS) and outputs == list(STATION_OUTPUTS)
    replay_inputs, replay_outputs = _ports(ReplayStation(load(RING, check=False), BRICK))
    assert replay_inputs == inputs
    assert replay_outputs == list(REPLAY_OUTPUTS)
    shared = {"contacts", "grasp_count", "object_yaw", "hand.reading", "hand.action"}
    assert shared <= set(replay_outputs) and shared <= set(outputs)


def test_the_replay_stations_old_home_still_gives_it_with_a_warning():
    import haptic_drake.sim
    import haptic_drake.sim.station

    with pytest.deprecated_call(match="import it from haptic_drake.diagrams"):
        assert haptic_drake.sim.station.ReplayStation is ReplayStation
    with pytest.deprecated_call():
        assert haptic_drake.sim.ReplayStation is ReplayStation
    with pytest.raises(AttributeError):
        haptic_drake.sim.station.NoSuchStation  # noqa: B018


def test_keep_adds_the_following_wrists_reading():
    inputs, outputs = _ports(station())
    keep = _ports(station("keep"))
    assert keep == (inputs, [*outputs, "object_centre"])  # the following wrist's reading


def test_the_default_context_is_the_start_of_a_run():
    s = station()
    context = s.CreateDefaultContext()
    scene = s.scene
    plant_context = scene.plant.GetMyContextFromRoot(context)
    spread = math.radians(scene.approach.spread_deg)
    assert scene.yaw_joint.get_angle(plant_context) == 0.0
    # Touch only: the palm at the guarded approach's start height, nothing known yet.
    assert s.top_sensor is None and s.cycler.lift == 0.0
    assert scene.approach_joint.get_translation(plant_context) == s.cycler.start_offset
    palm = s.hand_state.GetOutputPort("hand_reading").Eval(
        s.hand_state.GetMyContextFromRoot(context)).palm_height
    assert palm == pytest.approx(s.config.probe.start_height, abs=1e-12)
    for finger in ("F1", "F2"):
        joint = scene.plant.GetJointByName(f"{finger}_spread_joint", scene.hand)
        assert joint.get_angle(plant_context) == spread
    X_WO = scene.plant.GetFreeBodyPose(plant_context, scene.object_body)
    np.testing.assert_array_equal(X_WO.GetAsMatrix4(), np.eye(4))
    driver_state = s.driver.GetMyContextFromRoot(context).get_discrete_state(0).get_value()
    np.testing.assert_array_equal(driver_state[:4], [0.0, 0.0, 0.0, spread])
    np.testing.assert_array_equal(
        s.GetOutputPort("wrist.state").Eval(context), [0.0, s.cycler.start_offset, 0.0, 0.0])


@pytest.mark.slow
def test_a_default_context_of_the_station_grasps_like_the_grasp_runner():
    s = station()
    simulator = Simulator(s)
    context = simulator.get_mutable_context()
    yaw_deg = 30.0
    s.GetInputPort("wrist.yaw_command").FixValue(context, [math.radians(yaw_deg)])
    t = s.cycler.timing
    simulator.AdvanceTo(t.first_latch + t.read + 1e-9)
    assert s.GetOutputPort("grasp_count").Eval(context)[0] == 1
    live = s.GetOutputPort("contacts").Eval(context)
    recorded = GraspRunner(BRICK).run(GraspPose(yaw_deg)).contacts
    assert live.num_valid == recorded.num_valid == 3
    np.testing.assert_allclose(live.position, recorded.position, atol=1e-9)
    np.testing.assert_allclose(live.normal, recorded.normal, atol=1e-9)


def test_initialize_seeds_every_system_and_places_a_shuffled_object():
    ring = load(RING, check=False)
    recognizer = Recognizer.train(ring, RecognitionConfig(), seed=0)
    parts = build_physics_loop_diagram(recognizer, BRICK, between="shuffle")
    assert _ports(parts.diagram)[1] == list(PHYSICS_OUTPUTS)
    context = parts.diagram.CreateDefaultContext()
    initialize(parts.diagram, context, seed=7)
    for system in (parts.classifier, parts.controller):
        ctx = system.GetMyContextFromRoot(context)
        assert ctx.get_abstract_parameter(0).get_value() == 7
    drawn = placement("shuffle", 7, 0)
    X_WO = parts.scene.plant.GetFreeBodyPose(
        parts.scene.plant.GetMyContextFromRoot(context), parts.scene.object_body)
    np.testing.assert_allclose(X_WO.translation()[:2], [drawn.object_dx, drawn.object_dy])
