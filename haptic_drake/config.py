"""Dataclass configs, loadable and dumpable with ``pydrake.common.yaml``.

No ``from __future__ import annotations`` here: pydrake's YAML reads real field types.

Configs are plain (non-frozen) dataclasses so ``yaml_load_typed`` can fill them; treat a
loaded config as read-only and derive variants with ``dataclasses.replace``.
"""

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, TypeVar

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

# Binary-exact step: every controller period below is an integer multiple of it.
DEFAULT_TIME_STEP = 1.0 / 512.0


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        time_step=DEFAULT_TIME_STEP,
        # SAP family (needed for implicit PD and coupler constraints); 'similar' couples
        # friction and normal force properly, the safe choice for grasping (drake#21225).
        discrete_contact_approximation="similar",
        contact_model="hydroelastic_with_fallback",
    )


@dataclass
class ApproachConfig:
    """How the hand reaches one object.

    ``top``: palm facing down, the wrist descends vertically; ``height`` is the height of
    the palm surface above the support at the end of the approach.
    ``side``: palm facing the object's vertical axis, fingers closing horizontally;
    ``height`` is the palm-centre height above the support and ``reach`` the distance
    from the object's axis to the palm surface at the end of the approach.
    """

    direction: str = "top"
    height: float = 0.12
    reach: float = 0.05
    standoff: float = 0.03
    """Distance the wrist travels along the approach axis (m)."""
    spread_deg: float = 0.0
    """F1/F2 spread (0: F1, F2 opposite F3; 60: a tripod)."""
    palm_offset: float = 0.0
    """Shift of the palm centre along the palm's +y (toward F3), m, to centre the grasp."""


def _default_approaches() -> Dict[str, ApproachConfig]:
    # Top grasps, spread 0 (F1, F2 opposite F3), heights chosen by measurement
    # (docs/grasp_tuning.md): all three fingers on the object at every yaw tried.
    return {
        "007_tuna_fish_can": ApproachConfig(height=0.125),
        "025_mug": ApproachConfig(height=0.125),
        "024_bowl": ApproachConfig(height=0.13),
        "055_baseball": ApproachConfig(height=0.135),
        "061_foam_brick": ApproachConfig(height=0.125),
    }


@dataclass
class TableConfig:
    """The support: a compliant box whose top face is the plane z = 0 (a rigid table
    under rigid objects would fall back to point contact on the objects' hulls)."""

    size_x: float = 0.5
    size_y: float = 0.5
    thickness: float = 0.05
    hydroelastic_modulus: float = 1e7
    dissipation: float = 5.0
    friction: float = 0.6


@dataclass
class WristConfig:
    """Implicit-PD gains of the position-controlled wrist (yaw and approach joints)."""

    yaw_kp: float = 3000.0
    yaw_kd: float = 60.0
    approach_kp: float = 2e4
    approach_kd: float = 400.0


@dataclass
class HandConfig:
    """Barrett hand drive: implicit-PD joint servos plus the TorqueSwitch clutch."""

    proximal_kp: float = 20.0
    proximal_kd: float = 0.2
    distal_kp: float = 5.0
    distal_kd: float = 0.03
    spread_kp: float = 50.0
    spread_kd: float = 0.5
    breakaway_torque: float = 0.5
    """Proximal torque (N m) at which the TorqueSwitch slips (GraspIt's model value)."""
    finger_speed: float = 2.45
    """Motor speed in proximal-joint units (rad/s): Barrett's default, ~1 s open to closed."""
    spread_speed: float = 4.4
    period: float = DEFAULT_TIME_STEP
    """Driver update period (s); an integer multiple of the plant step."""


@dataclass
class GraspCycleConfig:
    """Timing of one grasp cycle (s): approach, close, hold, read, release, retreat.

    The grip starts closing at ``close_start`` (0: together with the approach, which
    saves simulated time: the fingers need ~0.5 s to swing from open to the object, so
    they are still far from it when the approach ends). The contacts are read at the end
    of the hold, ``close_start + close_time + hold_time``.
    """

    approach_time: float = 0.125
    close_start: float = 0.0
    close_time: float = 0.75
    """Time from the start of closing to the start of the hold."""
    hold_time: float = 0.125
    release_time: float = 0.25
    """Opening time before the retreat: 0.25 s (0.6 rad of motor) frees even the light
    foam brick wedged diagonally between F1 and F2; 0.125 s let the hand carry it off."""
    retreat_time: float = 0.125
    grip_closed_deg: float = 140.0
    """Motor target when closing, in proximal-joint degrees (140 = fully closed)."""

    @property
    def read_time(self) -> float:
        """When the contacts are read: the end of the hold."""
        return self.close_start + self.close_time + self.hold_time

    @property
    def duration(self) -> float:
        return self.read_time + self.release_time + self.retreat_time

    def validate(self) -> None:
        """One clear error for a schedule that cannot run."""
        if min(self.approach_time, self.close_time, self.release_time, self.retreat_time) <= 0:
            raise ValueError("grasp cycle: approach, close, release and retreat times must be > 0")
        if self.close_start < 0 or self.hold_time < 0:
            raise ValueError("grasp cycle: close_start and hold_time must be >= 0")
        if self.read_time <= self.approach_time:
            raise ValueError(
                f"grasp cycle: contacts would be read at {self.read_time:g} s, before the "
                f"approach ends at {self.approach_time:g} s"
            )


@dataclass
class ContactConfig:
    """How the ContactExtractor turns contact patches into one contact per finger."""

    min_force: float = 0.05
    """Patches with a smaller normal force (N) are ignored as grazing contacts."""


@dataclass
class SceneConfig:
    plant: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    table: TableConfig = field(default_factory=TableConfig)
    wrist: WristConfig = field(default_factory=WristConfig)
    hand: HandConfig = field(default_factory=HandConfig)
    approaches: Dict[str, ApproachConfig] = field(default_factory=_default_approaches)
    hand_gravity: bool = False
    """The wrist stands for a gravity-compensated arm, so the hand feels no gravity."""


@dataclass
class GraspConfig:
    """Everything that determines one physics grasp."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    cycle: GraspCycleConfig = field(default_factory=GraspCycleConfig)
    contacts: ContactConfig = field(default_factory=ContactConfig)


T = TypeVar("T")


def load_config(schema: "type[T]", path: "str | Path | None" = None, text: "str | None" = None) -> T:
    """Load a config from a YAML file or string; missing keys keep their defaults."""
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"config file not found: {path}")
        return yaml_load_typed(schema=schema, filename=str(path), defaults=schema())
    if text is not None:
        return yaml_load_typed(schema=schema, data=text, defaults=schema())
    return schema()


def dump_config(config) -> str:
    """The config as YAML text (stored next to results and in databases)."""
    return yaml_dump_typed(config)


def replace(config: T, **changes) -> T:
    return dataclasses.replace(config, **changes)
