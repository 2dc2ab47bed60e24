"""Dataclass configs, loadable and dumpable with ``pydrake.common.yaml``.

No ``from __future__ import annotations`` here: pydrake's YAML reads real field types.

Configs are plain (non-frozen) dataclasses so ``yaml_load_typed`` can fill them; treat a
loaded config as read-only and derive variants with ``dataclasses.replace``.

:func:`load_config` (:mod:`haptic_drake.config_io`) is the one loader: every problem with a file (missing, bad YAML, an
unknown field, a value of the wrong type, an impossible combination caught by a
``validate()`` method) is a :class:`~haptic_drake.errors.ConfigError` naming the file.
Before any ``validate()`` rule, :func:`~haptic_drake.config_checks.check_fields` walks the
whole config: every float finite (NaN passes every ``x <= 0`` rule) and every enum-like
string one of its values, the plant's included (:data:`PLANT_CHOICES`).
"""

import math
from dataclasses import dataclass, field
from typing import Dict, List

from pydrake.multibody.plant import MultibodyPlantConfig

from haptic_drake.approach_config import (  # noqa: F401 (names of this module before)
    APPROACH_DIRECTIONS,
    FINGER_REACH,
    PALM_RADIUS,
    ApproachConfig,
    ApproachPolicy,
    GraspAction,
    _default_approaches,
    default_actions,
)
from haptic_drake import hand_geometry
from haptic_drake.catalog import ObjectInfo, resolve_object, user_approaches
from haptic_drake.config_checks import check_fields, infinite_ok, register_choices
from haptic_drake.config_io import dump_config, load_config  # noqa: F401 (the config's loader)
from haptic_drake.errors import ConfigError, UnknownObjectError
from haptic_drake.procedures_config import (  # noqa: F401 (part of the schema)
    ProbeConfig, SqueezeConfig, WeighConfig, WristSensorConfig,
)

# Binary-exact step: every controller period below is an integer multiple of it.
DEFAULT_TIME_STEP = 1.0 / 512.0

PLANT_CHOICES = {
    "contact_model": ("point", "hydroelastic", "hydroelastic_with_fallback"),
    "discrete_contact_approximation": ("sap", "similar", "lagged"),
    "contact_surface_representation": ("triangle", "polygon"),
}
"""The values Drake accepts for the plant's string fields (``tests/test_config_checks.py``
checks them against Drake), less Drake's ``tamsi`` and ``""`` approximation: with them Drake
ignores the hand's finger couplers (``drake:mimic``; only a log warning in the middle of the
build), and the implicit-PD servos are SAP's (the plant config's comment below)."""
_SAP_ONLY = "tamsi and '' cannot run the hand: Drake ignores its finger couplers without SAP"
for _field, _values in PLANT_CHOICES.items():
    register_choices(MultibodyPlantConfig, _field, _values,
                     note=_SAP_ONLY if _field == "discrete_contact_approximation" else None)

def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        time_step=DEFAULT_TIME_STEP,
        # SAP family (needed for implicit PD and coupler constraints); 'similar' couples
        # friction and normal force properly, the safe choice for grasping (drake#21225).
        discrete_contact_approximation="similar",
        # 'point' is 2.5-4.7x faster with three fingers on every object, but its contact
        # points are poorer (docs/grasp_tuning.md).
        contact_model="hydroelastic_with_fallback",
    )


def _scene_approaches() -> Dict[str, ApproachConfig]:
    """None: every object is grasped by the measured policy (``scene.policy``)."""
    return {}


@dataclass
class FeetConfig:
    """Three small compliant feet the scene adds to a *rigid* object's body at build time
    (the model files are unchanged); the object's own geometry is then filtered against
    the table, so it stands on three small patches instead of its whole bottom."""

    size: float = 0.006
    """Side of a square foot (m)."""
    thickness: float = 0.0015
    """Height of a foot (m); its bottom is flush with the object's bottom (z = 0 in O)."""
    radius: float = 0.035
    """Distance of the feet from the object's axis (m): under the tuna can's and the
    mug's bottoms and on the bowl's foot ring (35-42.5 mm)."""
    hydroelastic_modulus: float = 1e7
    dissipation: float = 5.0
    """Hunt-Crossley dissipation (s/m); the friction is the object's own."""

    def validate(self) -> None:
        if min(self.size, self.thickness, self.radius, self.hydroelastic_modulus) <= 0:
            raise ConfigError(
                "scene.table.object_feet: size, thickness, radius and hydroelastic_modulus must be > 0")
        if self.dissipation < 0:
            raise ConfigError("scene.table.object_feet: dissipation must be >= 0")


@dataclass
class TableConfig:
    """The support: a box whose top face is the plane z = 0.

    Default: a compliant table, on which a rigid object's whole bottom rests (260-330
    contact polygons for the tuna, mug and bowl: most of a resting step's cost). A rigid
    table (``hydroelastic_modulus: .inf``) under a rigid object would fall back to point
    contact on the object's hull, so use it with ``object_feet``; compliant objects
    (baseball, foam brick) get no feet and rest on it with their own geometry.
    """

    size_x: float = 0.5
    size_y: float = 0.5
    thickness: float = 0.05
    hydroelastic_modulus: float = infinite_ok(1e7)
    """Pa; ``.inf`` makes the table rigid hydroelastic."""
    dissipation: float = 5.0
    friction: float = 0.6
    object_feet: FeetConfig | None = field(default_factory=FeetConfig)
    """Stand rigid objects on three compliant feet (None: on their own bottoms). On by
    default: 1.2-1.6x faster grasps of the rigid tuna can, mug and bowl, contacts within
    1.1 mm / 1.3 deg of those without feet and converged (docs/grasp_tuning.md)."""

    @property
    def rigid(self) -> bool:
        return math.isinf(self.hydroelastic_modulus)

    def validate(self) -> None:
        if min(self.size_x, self.size_y, self.thickness, self.hydroelastic_modulus) <= 0:
            raise ConfigError("scene.table: sizes, thickness and hydroelastic_modulus must be > 0")
        if self.object_feet is not None:
            self.object_feet.validate()


@dataclass
class WristConfig:
    """Implicit-PD gains of the position-controlled wrist (yaw and approach joints)."""

    yaw_kp: float = 3000.0
    yaw_kd: float = 60.0
    approach_kp: float = 2e4
    approach_kd: float = 400.0
    planar_kp: float = 2e6
    """The planar x/y servos (only in a station that follows the object, ``loop.follow``):
    stiff, as an arm holding its position is. At 2e4 N/m (kd 400) the hand yielded
    0.1-0.24 mm sideways while it turned, and the tuna can's ``tripod`` grasp then put F3
    6 mm higher, near the rim, than the database grasp; under ``keep`` the can took about
    twice the grasps (13.2 against 6.8 with ``shuffle``, PN passive). At 2e6 (kd 4e4) the
    following station grasps as the database's within 0.04 mm at three yaws, and the can
    takes 6.4 (docs/grasp_tuning.md)."""
    planar_kd: float = 4e4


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

    def validate(self, time_step: float) -> None:
        """Reject gains and a period the driver cannot use with a plant of ``time_step``."""
        gains = (self.proximal_kp, self.distal_kp, self.spread_kp)
        if min(gains) <= 0 or min(self.proximal_kd, self.distal_kd, self.spread_kd) < 0:
            raise ConfigError("scene.hand: every kp must be > 0 and every kd >= 0")
        if min(self.breakaway_torque, self.finger_speed, self.spread_speed) <= 0:
            raise ConfigError("scene.hand: breakaway_torque, finger_speed, spread_speed must be > 0")
        ratio = self.period / time_step
        if round(ratio) < 1 or not math.isclose(ratio, round(ratio), rel_tol=0, abs_tol=1e-9):
            # A period off the plant's grid adds simulator steps and shifts the updates.
            raise ConfigError(
                f"scene.hand.period {self.period:g} s is not an integer multiple of the "
                f"plant time_step {time_step:.9g} s"
            )


@dataclass
class SettleConfig:
    """The settled read: the contacts are read once the grasp has settled, at the latest
    at the cycle's fixed ``read_time`` (``haptic_drake.sim.settle.SettleDetector``).

    Settled means: at ``checks`` checks in a row, ``check_period`` apart and none before
    ``earliest``, every hand joint turns slower than ``joint_speed`` and no finger's
    contact force changes faster than ``force_rate``. The thresholds are measured
    (docs/grasp_tuning.md, "Speed levers and convergence"): a closing finger turns at 2.45 rad/s, a
    finger that has stopped on the object at 0.005 rad/s or less.
    """

    joint_speed: float = 0.05
    """rad/s: every hand joint (spread, proximal, distal) slower than this."""
    force_rate: float = 10.0
    """N/s: every finger's normal force changes slower than this between two checks."""
    checks: int = 3
    """Consecutive quiet checks needed."""
    check_period: float = 1.0 / 256.0
    """s; a multiple of the plant step."""
    earliest: float = 0.25
    """No check before this (s into the cycle): the hand starts at rest."""

    def validate(self) -> None:
        check_fields(self, "cycle.settle")
        if min(self.joint_speed, self.force_rate, self.check_period) <= 0 or self.checks < 1:
            raise ConfigError(
                "cycle.settle: joint_speed, force_rate and check_period must be > 0, checks >= 1")
        if self.earliest < 0:
            raise ConfigError("cycle.settle: earliest must be >= 0")

    def validate_step(self, time_step: float) -> None:
        """The checks must fall on the plant's steps."""
        for name in ("check_period", "earliest"):
            value = getattr(self, name)
            ratio = value / time_step
            if not math.isclose(ratio, round(ratio), rel_tol=0, abs_tol=1e-9):
                raise ConfigError(f"cycle.settle.{name} {value:g} s must be a multiple of the "
                                  f"plant time_step {time_step:.9g} s")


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
    close_time: float = 0.625
    """Time from the start of closing to the start of the hold."""
    hold_time: float = 0.0625
    """The read at 0.6875 s (was 0.875 s) is 1.2-1.45x faster with contacts within
    0.4 mm / 0.9 deg of the later read; at 0.625 s the fingers are still closing and
    contacts move 3-7 mm (docs/grasp_tuning.md)."""
    release_time: float = 0.25
    """Opening time before the retreat: 0.25 s (0.6 rad of motor) frees even the light
    foam brick wedged diagonally between F1 and F2; 0.125 s let the hand carry it off."""
    retreat_time: float = 0.125
    grip_closed_deg: float = 140.0
    """Motor target when closing, in proximal-joint degrees: (0, 140], 140 = fully closed
    (the proximal joint's limit, ``hand_geometry.PROXIMAL_LIMIT``)."""
    settle: SettleConfig | None = None
    """None (default): read at ``read_time``. A :class:`SettleConfig`: read as soon as the
    grasp has settled, ``read_time`` at the latest (the database records when). Not for
    the closed loop, whose cycle keeps its fixed schedule."""

    @property
    def read_time(self) -> float:
        """When the contacts are read: the end of the hold."""
        return self.close_start + self.close_time + self.hold_time

    @property
    def duration(self) -> float:
        return self.read_time + self.release_time + self.retreat_time

    def validate(self) -> None:
        """One clear error, naming the dotted field, for a schedule that cannot run or a
        grip the hand cannot make."""
        check_fields(self, "cycle")
        for name in ("approach_time", "close_time", "release_time", "retreat_time"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"cycle.{name} must be > 0 s, got {getattr(self, name):g}")
        for name in ("close_start", "hold_time"):
            if getattr(self, name) < 0:
                raise ConfigError(f"cycle.{name} must be >= 0 s, got {getattr(self, name):g}")
        closed = math.degrees(hand_geometry.PROXIMAL_LIMIT)  # the motor's range, proximal units
        if not 0.0 < self.grip_closed_deg <= closed:
            raise ConfigError(f"cycle.grip_closed_deg must be in (0, {closed:g}] (0 open, "
                              f"{closed:g} the proximal joint's limit), got "
                              f"{self.grip_closed_deg:g}")
        if self.read_time <= self.approach_time:
            raise ConfigError(
                f"grasp cycle: contacts would be read at {self.read_time:g} s, before the "
                f"approach ends at {self.approach_time:g} s"
            )
        if self.settle is not None:
            self.settle.validate()


@dataclass
class ContactConfig:
    """How the ContactExtractor turns contact patches into one contact per finger."""

    min_force: float = 0.05
    """Patches with a smaller normal force (N) are ignored as grazing contacts."""

    def validate(self) -> None:
        check_fields(self, "contacts")
        if not self.min_force >= 0:
            raise ConfigError(f"contacts.min_force must be >= 0, got {self.min_force:g} N")


@dataclass
class SceneConfig:
    plant: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    table: TableConfig = field(default_factory=TableConfig)
    wrist: WristConfig = field(default_factory=WristConfig)
    hand: HandConfig = field(default_factory=HandConfig)
    approaches: Dict[str, ApproachConfig] = field(default_factory=_scene_approaches)
    """Per-object approaches, keyed by YCB id (empty by default): an object with an entry
    is grasped its own way (a database study, ``collect --approach per-object``; the
    databases collected before the policy record theirs), every other object by
    ``policy`` and ``actions``."""
    policy: ApproachPolicy = field(default_factory=ApproachPolicy)
    actions: List[GraspAction] = field(default_factory=default_actions)
    """The action set shared by every object (index = ``action_index``)."""
    hand_gravity: bool = False
    """The wrist stands for a gravity-compensated arm, so the hand feels no gravity."""
    object_resolution_hint: float | None = 0.01
    """Replaces the model file's ``mesh_resolution_hint`` (m) of a *compliant* object's
    collision geometry at build time (None: the model's own): the tet mesh of a sphere or
    cylinder (the baseball: 5 mm; boxes ignore it). Rigid objects keep theirs: a coarser
    tessellation of the rigid tuna can (6 mm to 10 mm) gained nothing measurable and
    turned its contact normals by up to 4.7 deg (docs/grasp_tuning.md)."""
    hand_resolution_hint: float | None = None
    """Replaces the resolution hint (m) of the hand's compliant cylinders (the fingertip
    caps, 10 mm, and the palm body, 15 mm; its boxes ignore it). None: the model's own."""

    def validate(self) -> None:
        """Reject a plant, hand or approach that cannot run, before anything is built."""
        check_fields(self, "scene")
        if not self.plant.time_step > 0:
            raise ConfigError(
                f"scene.plant.time_step must be > 0 (a discrete SAP plant), got {self.plant.time_step:g}"
            )
        self.hand.validate(self.plant.time_step)
        self.table.validate()
        for name in ("object_resolution_hint", "hand_resolution_hint"):
            hint = getattr(self, name)
            if hint is not None and not hint > 0:
                raise ConfigError(f"scene.{name} must be > 0 (or unset), got {hint:g} m")
        for key, approach in self.approaches.items():
            approach.validate(approach_object(key))
        self.policy.validate()
        if not self.actions:
            raise ConfigError("scene.actions: needs at least one action")
        for action in self.actions:
            action.validate()
        names = [a.name for a in self.actions]
        if len(set(names)) != len(names):
            raise ConfigError(f"scene.actions: action names must be distinct, got {names}")

    def action_names(self, object_id: str | None = None) -> List[str]:
        """The actions' names in index order; ``["per-object"]`` for an object grasped by
        its own approach (its one action)."""
        if object_id is not None and object_id in self.approaches:
            return ["per-object"]
        return [a.name for a in self.actions]

    def action_index(self, name: str) -> int:
        names = [a.name for a in self.actions]
        if name not in names:
            raise ConfigError(f"unknown action {name!r}; the actions are {', '.join(names)}")
        return names.index(name)


def per_object_approaches() -> Dict[str, ApproachConfig]:
    """The per-object approaches (tuned by object identity): the built-in objects', and
    the active user catalogue's objects' (each entry's own, or derived from its size:
    haptic_drake.catalog.user_approaches). Only for database studies (``collect --approach
    per-object``): the default is the measured policy (:class:`ApproachPolicy`), which
    does not know the object."""
    return _default_approaches() | user_approaches()


def approach_object(key: str) -> ObjectInfo:
    """The catalogued object an ``approaches`` key names; keys are YCB ids, so that a file
    cannot set the same object twice under two spellings."""
    try:
        info = resolve_object(key)
    except UnknownObjectError as err:
        raise ConfigError(f"scene.approaches: {err}") from None
    if key != info.ycb_id:
        raise ConfigError(
            f"scene.approaches: key {key!r} must be the YCB id {info.ycb_id!r}"
        )
    return info


@dataclass
class GraspConfig:
    """Everything that determines one physics grasp."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    cycle: GraspCycleConfig = field(default_factory=GraspCycleConfig)
    contacts: ContactConfig = field(default_factory=ContactConfig)
    probe: ProbeConfig | None = field(default_factory=ProbeConfig)
    """The guarded approach (the measured policy's top by touch); None: the top from
    the ``object_top`` input (a camera's: vision)."""
    weigh: WeighConfig | None = field(default_factory=WeighConfig)
    """The weigh after the read; None: none (no weight)."""
    squeeze: SqueezeConfig | None = field(default_factory=SqueezeConfig)
    """The squeeze after the weigh; None: none (no compliance)."""
    wrist_sensor: WristSensorConfig = field(default_factory=WristSensorConfig)

    def validate(self) -> None:
        """Every part's rules: one :class:`ConfigError` before any work starts (each
        part first walks its fields: :func:`~haptic_drake.config_checks.check_fields`)."""
        self.scene.validate()
        self.cycle.validate()
        self.contacts.validate()
        for part in (self.probe, self.weigh, self.squeeze, self.wrist_sensor):
            if part is not None:
                part.validate()
        if self.probe is not None and self.cycle.settle is not None and not self.scene.approaches:
            raise ConfigError("cycle.settle (the settled read) and the probe cannot be combined: "
                              "set probe: null or cycle.settle: null")
        if self.cycle.settle is not None:
            self.cycle.settle.validate_step(self.scene.plant.time_step)
