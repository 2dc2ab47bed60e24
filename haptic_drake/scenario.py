"""One scenario file: everything a run is made of, in one YAML (``manipulation``'s
``Scenario`` is the model).

A scenario gathers the config roots a run needs, which had to be combined by hand: the
scene, physics and grasp cycle (``grasp``: a :class:`~haptic_drake.config.GraspConfig`),
the closed loop's timing (``loop``: a :class:`~haptic_drake.sim.loop_config.LoopCycleConfig`),
recognition (``recognition``: method, likelihood, noise, threshold: a
:class:`~haptic_drake.recognition.config.RecognitionConfig`), the exploration, the
between-grasp placement, the seed, the grasp budget and the databases. Every section is
the file of its own config as it stands, so existing config files keep working: indent
one under ``grasp:`` or ``recognition:``. Missing keys keep their defaults.

``identify --scenario FILE`` (with or without ``--physics``), ``collect --scenario`` and
``reproduce --scenario`` take it; a flag given on the command line overrides its field;
``--dump`` prints the effective scenario and stops.

No ``from __future__ import annotations`` here: pydrake's YAML reads real field types.
"""

from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

from haptic_drake.config import GraspConfig, dump_config, load_config
from haptic_drake.config_checks import choice
from haptic_drake.errors import ConfigError
from haptic_drake.exploration.strategies import STRATEGIES
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.recognition.pose_belief import PoseBeliefConfig
from haptic_drake.sim.loop_config import LoopCycleConfig
from haptic_drake.sim.placement import BETWEEN


DEFAULT_METHOD = "PN+height+joints+weight"
DEFAULT_EXPLORATION = "infogain"
DEFAULT_LIKELIHOOD = "naive_bayes"
"""The default run (``identify``, and a :class:`Scenario` that does not say): the best
measured touch-only combination of method, exploration and likelihood on the default
databases (docs/evaluation.md, "The default setting")."""
DEFAULT_POSE_SOURCE = "touch"
"""Where active and infogain take the object's yaw from unless a run says: the pose
belief from touch, so a physics station holds no pose sensor (docs/recognition.md, "Pose
from touch", has the measurement)."""
PAPER_METHOD, PAPER_EXPLORATION, PAPER_LIKELIHOOD = "PN", "passive", "votes"
"""The paper's setting (``identify --paper``, ``reproduce``'s protocol)."""


def default_recognition() -> RecognitionConfig:
    """The default run's recognition: :data:`DEFAULT_METHOD` with :data:`DEFAULT_LIKELIHOOD`."""
    config = RecognitionConfig()
    config.features.method = DEFAULT_METHOD
    config.likelihood.name = DEFAULT_LIKELIHOOD
    return config


@dataclass
class Scenario:
    """A whole run, as one YAML file (see the module doc)."""

    object: Optional[str] = None
    """The object to identify (YCB id or alias); ``identify`` needs it, from here or
    ``--object``."""
    objects: Optional[str] = None
    """``collect``'s object set (default: its own)."""
    grasp: GraspConfig = field(default_factory=GraspConfig)
    loop: LoopCycleConfig = field(default_factory=LoopCycleConfig)
    recognition: RecognitionConfig = field(default_factory=default_recognition)
    """Default: :data:`DEFAULT_METHOD` and :data:`DEFAULT_LIKELIHOOD`."""
    exploration: str = choice(DEFAULT_EXPLORATION, STRATEGIES, "exploration")
    between: str = choice("keep", BETWEEN, "between")
    seed: int = 0
    budget: Optional[int] = None
    """Most grasps per trial (default: the verb's own)."""
    pose_source: Optional[str] = DEFAULT_POSE_SOURCE
    """Where active and infogain take the object's yaw from: ``touch`` (the default, as
    ``identify``: the pose belief; a physics station then has no pose sensor, and a
    replay keeps the object still so the belief can follow it) or ``sensor`` (the pose
    belief runs beside, the yaw is the ObjectYawSensor's); null: no pose belief, the
    sensor's yaw (the scenarios before the pose belief)."""
    pose: Optional[PoseBeliefConfig] = None
    """The pose belief's settings; unset: derived from ``between`` (``shuffle``: the
    object put down anew before every grasp)."""
    catalog: Optional[str] = None
    """A user catalogue file (docs/objects.md) whose objects are known beside the
    built-in twenty, as ``--catalog`` makes them (process-wide, when the scenario is
    validated: :func:`load_scenario` does it); unset: the ``--catalog`` or
    ``HAPTIC_DRAKE_CATALOG`` in effect. A ``--catalog`` flag replaces it."""
    train: List[str] = field(default_factory=list)
    """Training databases (default: the committed ring of the approach policy)."""
    replay: Optional[str] = None
    """``identify`` without ``--physics``: the grasps to recognise."""

    def validate(self) -> None:
        if self.catalog is not None:  # its objects must be known before the object is read
            from haptic_drake.catalog import use_catalog

            use_catalog(self.catalog)
        self.grasp.validate()
        self.loop.validate(self.grasp.scene.plant.time_step)
        self.recognition.validate()
        if self.seed < 0:
            raise ConfigError(f"seed must be >= 0, got {self.seed}")
        if self.budget is not None and self.budget < 1:
            raise ConfigError(f"budget must be >= 1 grasp, got {self.budget}")
        if self.pose_source not in (None, "touch", "sensor"):
            raise ConfigError(f"pose_source must be touch or sensor, got {self.pose_source!r}")
        if self.pose is not None:
            self.pose.validate()
        if self.object is not None:
            from haptic_drake.catalog import resolve_object

            resolve_object(self.object)


def load_scenario(path: "str | Path | None" = None, text: "str | None" = None) -> Scenario:
    """A validated Scenario from a YAML file or text (the defaults if neither); errors
    name the file and the dotted field."""
    return load_config(Scenario, path=path, text=text)


def dump_scenario(scenario: Scenario) -> str:
    """The scenario as YAML text that :func:`load_scenario` reads back to the same."""
    return dump_config(scenario)
