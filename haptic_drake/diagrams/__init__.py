"""The ready diagrams, by role: :mod:`~haptic_drake.diagrams.replay` (the paper's
protocol on recorded grasps), :mod:`~haptic_drake.diagrams.physics` (the closed loop on
the live plant), :mod:`~haptic_drake.diagrams.training` (what both are trained with) and
:mod:`~haptic_drake.diagrams.trial` (what a run gives back).

Every name ``from haptic_drake.diagrams import X`` gave when this was one module still
works from here. ``load_recognition_config`` now lives with the config it loads
(:mod:`haptic_drake.recognition.config`), and the ``identify`` functions of file names in
:mod:`~haptic_drake.diagrams.from_files`; they are re-exported (the latter lazily: it
imports the loops of this package).
"""

from __future__ import annotations

from typing import Any

# The systems and helpers the one module used to import are names users reached it by.
from haptic_drake.catalog import resolve_object
from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import FingerContacts
from haptic_drake.data.replay import RecordedGraspSource
from haptic_drake.diagrams.physics import (
    CLASSIFY_DELAY,
    PHYSICS_OUTPUTS,
    PHYSICS_SYSTEM_NAMES,
    PhysicsLoopDiagram,
    PhysicsLoopRunner,
    PhysicsSetup,
    build_physics_loop_diagram,
    make_physics_loop,
)
from haptic_drake.diagrams.replay import (
    GRASP_PERIOD,
    SYSTEM_NAMES,
    ReplayDiagram,
    ReplayRunner,
    ReplaySetup,
    build_replay_diagram,
    make_replay,
)
from haptic_drake.diagrams.replay_station import ReplayStation
from haptic_drake.diagrams.stop import StopRule
from haptic_drake.diagrams.training import pose_ring, train_recognition
from haptic_drake.diagrams.trial import TrialResult
from haptic_drake.errors import ConfigError, HapticDrakeError
from haptic_drake.exploration.controller import ExplorationController
from haptic_drake.exploration.predictions import predict_pose_likelihoods, ring_rows
from haptic_drake.exploration.strategies import PosePredictions, validate_strategy
from haptic_drake.recognition.classifier import PPFClassifier
from haptic_drake.recognition.config import (
    RecognitionConfig,
    load_recognition_config,
    validate_threshold,
)
from haptic_drake.recognition.recognizer import Recognizer
from haptic_drake.seeds import validate_seed
from haptic_drake.sim.contacts import ContactExtractor
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig, turn_lift
from haptic_drake.sim.hand import BarrettHandDriver
from haptic_drake.sim.placement import place_object, placement, validate_between
from haptic_drake.sim.pose_sensor import ObjectYawSensor, yaw_of
from haptic_drake.sim.scene import GraspScene, add_grasp_scene

from haptic_drake.diagrams.factory import (  # noqa: E402 (one scenario, one station, one loop)
    RecognitionLoop,
    Trained,
    make_recognition_loop,
    make_station,
    train,
)

_FROM_FILES = ("identify_from_files", "identify_in_physics_from_files")


def __getattr__(name: str) -> Any:
    if name in _FROM_FILES:
        from haptic_drake.diagrams import from_files

        return getattr(from_files, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
