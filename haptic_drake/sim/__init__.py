"""The physical side of the diagram: plant and scene, hand driver, contacts, grasp cycle,
and for the closed loop the back-to-back cycler, the object's pose sensors, what happens
to the object between grasps and the station that holds them all. (Pictures: :mod:`haptic_drake.sim.render`, imported on use.)"""

from haptic_drake.sim.contacts import ContactExtractor, reduce_patches
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig, LoopTiming, turn_lift
from haptic_drake.sim.grasp import (
    GraspDiagram,
    GraspRunner,
    GraspSequencer,
    build_grasp_diagram,
    validate_yaw,
)
from haptic_drake.sim.hand import BarrettHandDriver
from haptic_drake.sim.hand_state import HandStateExtractor
from haptic_drake.sim.placement import BETWEEN, place_object, placement
from haptic_drake.sim.pose_sensor import ObjectHeightSensor, ObjectYawSensor
from haptic_drake.sim.scene import (
    GraspScene,
    ModelFileError,
    add_barrett_hand,
    add_grasp_scene,
)
from haptic_drake.sim.station import GraspStation, initialize

__all__ = [
    "BETWEEN", "BarrettHandDriver", "ContactExtractor", "GraspCycler", "GraspDiagram",
    "GraspRunner", "GraspScene", "GraspSequencer", "LoopCycleConfig", "LoopTiming",
    "ModelFileError", "ObjectYawSensor", "add_barrett_hand", "add_grasp_scene",
    "build_grasp_diagram", "place_object", "placement", "reduce_patches", "turn_lift",
    "validate_yaw", "ObjectHeightSensor", "GraspStation", "initialize",
]
__all__ += ["HandStateExtractor"]
from haptic_drake.sim.wrist_ft import WristForceTorqueSensor, WristSensorConfig, vertical_load  # noqa: E402
__all__ += ["WristForceTorqueSensor", "WristSensorConfig", "vertical_load"]


def __getattr__(name: str):
    """``ReplayStation`` moved to :mod:`haptic_drake.diagrams` (deprecated here)."""
    if name == "ReplayStation":
        from haptic_drake.sim import station

        return station._moved(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
