"""Dataclass configs, loadable and dumpable with ``pydrake.common.yaml``.

No ``from __future__ import annotations`` here: pydrake's YAML reads real field types.

Configs are plain (non-frozen) dataclasses so ``yaml_load_typed`` can fill them; treat a
loaded config as read-only and derive variants with ``dataclasses.replace``.

:func:`load_config` is the one loader: every problem with a file (missing, bad YAML, an
unknown field, a value of the wrong type, an impossible combination caught by a
``validate()`` method) is a :class:`~haptic_drake.errors.ConfigError` naming the file.
Before any ``validate()`` rule, :func:`~haptic_drake.config_checks.check_fields` walks the
whole config: every float finite (NaN passes every ``x <= 0`` rule) and every enum-like
string one of its values, the plant's included (:data:`PLANT_CHOICES`).
"""

import math
from dataclasses import MISSING, dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Dict, List, TypeVar

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

from haptic_drake.assets import barrett
from haptic_drake.catalog import ObjectInfo, resolve_object
from haptic_drake.config_checks import check_fields, choice, infinite_ok, register_choices
from haptic_drake.errors import ConfigError, UnknownObjectError

# Binary-exact step: every controller period below is an integer multiple of it.
DEFAULT_TIME_STEP = 1.0 / 512.0

APPROACH_DIRECTIONS = ("top", "side")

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

# Hand geometry behind the approach rules (metres), from the model generator.
PALM_RADIUS: float = barrett.PALM_GEOMETRY[0].radius
"""Radius of the palm's cylindrical lower body about the palm axis (44.5 mm)."""
_FINGERTIP = barrett.DISTAL_GEOMETRY[-1]
FINGER_REACH: float = (
    barrett.PROXIMAL_TO_DISTAL[0] + _FINGERTIP.center[0] + _FINGERTIP.radius
    - (barrett.PALM_SURFACE_HEIGHT - barrett.F3_PROXIMAL_ORIGIN[2])
)
"""How far a straightened finger reaches in front of the palm surface (124.5 mm): the
proximal link (69.9 mm) plus the distal link to its fingertip (58.2 mm), from proximal
axes 3.6 mm behind the surface."""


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


@dataclass
class ApproachConfig:
    """How the hand reaches one object.

    ``top``: palm facing down, the wrist descends vertically; ``height`` is the height of
    the palm surface above the support at the end of the approach.
    ``side``: palm facing the object's vertical axis, fingers closing horizontally;
    ``height`` is the palm-centre height above the support and ``reach`` the distance
    from the object's axis to the palm surface at the end of the approach. Its fingers
    travel further than a top approach's: give it the later read (``cycle: {close_time:
    0.75, hold_time: 0.125}``), since at the default 0.6875 s one may not have arrived.
    """

    direction: str = choice("top", APPROACH_DIRECTIONS, "approach direction")
    height: float = 0.12
    reach: float = 0.05
    standoff: float = 0.03
    """Distance the wrist travels along the approach axis (m)."""
    spread_deg: float = 0.0
    """F1/F2 spread (0: F1, F2 opposite F3; 60: a tripod)."""
    palm_offset: float = 0.0
    """Shift of the palm centre along the palm's +y (toward F3), m, to centre the grasp."""

    def validate(self, obj: ObjectInfo) -> None:
        """Reject an approach that cannot grasp ``obj`` whatever the yaw.

        Rules from the scene geometry (W z up, support at z = 0, object axis at the origin):
        ``top``: the palm surface must start above the object (height > object height)
        and the fingertips must reach below its top (height < object height + finger
        reach). ``side``: the palm-centre height must be at least the palm radius (the
        palm's body would cut into the support) and at most the object height (the palm
        centre and F3 would close above the object); the palm surface must stay outside
        the object's narrowest half-width (reach > min(size x, size y) / 2) and the
        fingertips must reach its near side (reach < that half-width + finger reach).
        """
        where = f"scene.approaches.{obj.ycb_id}"
        if self.direction not in APPROACH_DIRECTIONS:
            raise ConfigError(
                f"{where}: unknown approach direction {self.direction!r}; "
                f"use one of {', '.join(APPROACH_DIRECTIONS)}"
            )
        if self.standoff < 0:
            raise ConfigError(f"{where}: standoff must be >= 0, got {self.standoff:g} m")
        if not 0.0 <= self.spread_deg <= 180.0:
            raise ConfigError(f"{where}: spread_deg must be in [0, 180], got {self.spread_deg:g}")
        if self.direction == "top":
            self._validate_top(where, obj)
        else:
            self._validate_side(where, obj)

    def _validate_top(self, where: str, obj: ObjectInfo) -> None:
        low, high = obj.height, obj.height + FINGER_REACH
        if not low < self.height < high:
            raise ConfigError(
                f"{where}: top approach height {self.height:g} m must be between the object "
                f"height {low:g} m and {high:g} m (object height + finger reach): the palm "
                "would start inside the object or the fingers close above it"
            )

    def _validate_side(self, where: str, obj: ObjectInfo) -> None:
        if not PALM_RADIUS <= self.height <= obj.height:
            raise ConfigError(
                f"{where}: side approach height {self.height:g} m (palm centre) must be "
                f"between the palm radius {PALM_RADIUS:g} m and the object height "
                f"{obj.height:g} m: the palm would hit the support or close above the object"
            )
        half = min(obj.size[0], obj.size[1]) / 2
        if not half < self.reach < half + FINGER_REACH:
            raise ConfigError(
                f"{where}: side approach reach {self.reach:g} m must be between the object's "
                f"half-width {half:g} m and {half + FINGER_REACH:g} m (+ finger reach): the "
                "palm would end inside the object or the fingers short of it"
            )


def _default_approaches() -> Dict[str, ApproachConfig]:
    # Top grasps, spread 0 (F1, F2 opposite F3), heights chosen by measurement
    # (docs/grasp_tuning.md): all three fingers on the object at every yaw tried.
    return {
        "007_tuna_fish_can": ApproachConfig(height=0.125),
        "025_mug": ApproachConfig(height=0.125),
        "024_bowl": ApproachConfig(height=0.13),
        "055_baseball": ApproachConfig(height=0.135),
        "061_foam_brick": ApproachConfig(height=0.125),
        # The fifteen more of ycb20 (benchmarks/tune_approach.py, docs/grasp_tuning.md):
        # three fingers at 12 of 12 yaws each, the two boxes below at 72 of 72.
        "058_golf_ball": ApproachConfig(height=0.12),
        "057_racquetball": ApproachConfig(height=0.125),
        "056_tennis_ball": ApproachConfig(height=0.125),
        "054_softball": ApproachConfig(height=0.125),
        "017_orange": ApproachConfig(height=0.125),
        "005_tomato_soup_can": ApproachConfig(height=0.146),
        "002_master_chef_can": ApproachConfig(height=0.184),
        # Spread: at spread 0, F1 or F2 passed beside a box edge at diagonal yaws.
        "010_potted_meat_can": ApproachConfig(height=0.123, spread_deg=30.0),
        "009_gelatin_box": ApproachConfig(height=0.12),
        "008_pudding_box": ApproachConfig(height=0.125),
        # Lying flat (38 mm tall; see the catalogue for why not upright).
        "004_sugar_box": ApproachConfig(height=0.12, spread_deg=15.0),
        "077_rubiks_cube": ApproachConfig(height=0.125),
        "036_wood_block": ApproachConfig(height=0.235),
        "065-a_cups": ApproachConfig(height=0.125),
        "065-j_cups": ApproachConfig(height=0.125),
    }


def per_object_approaches() -> Dict[str, ApproachConfig]:
    """The per-object approaches (tuned by object identity): the built-in objects', and
    the active user catalogue's objects' (each entry's own, or derived from its size:
    haptic_drake.object_catalog). Only for database studies (``collect --approach
    per-object``): the default is the measured policy (:class:`ApproachPolicy`), which
    does not know the object."""
    from haptic_drake.object_catalog import user_approaches

    return _default_approaches() | user_approaches()


def _scene_approaches() -> Dict[str, ApproachConfig]:
    """None: every object is grasped by the measured policy (``scene.policy``)."""
    return {}


@dataclass
class GraspAction:
    """One way to grasp, the same for every object: a top grasp with F1/F2 spread
    ``spread_deg`` and the palm surface ``above_top`` above the object's *measured* top
    (an :class:`~haptic_drake.sim.pose_sensor.ObjectTopSensor`), never lower than the
    policy's ``floor_height``. Its index in ``scene.actions`` is what flows through the
    diagram (``grasp_action``) and the database (``action_index``)."""

    name: str = "spread0"
    spread_deg: float = 0.0
    """F1/F2 spread (0: F1, F2 opposite F3; 60: a tripod)."""
    above_top: float = 0.045
    """Palm surface above the measured top at the end of the approach (m)."""

    def validate(self, where: str = "scene.actions") -> None:
        if not self.name or not self.name.replace("_", "").replace("-", "").isalnum():
            raise ConfigError(f"{where}: action name {self.name!r} must be a non-empty word "
                              "(letters, digits, '_' or '-')")
        if not 0.0 <= self.spread_deg <= 180.0:
            raise ConfigError(f"{where}: action {self.name}: spread_deg must be in [0, 180], "
                              f"got {self.spread_deg:g}")
        if not 0.0 <= self.above_top < FINGER_REACH:
            raise ConfigError(
                f"{where}: action {self.name}: above_top must be in [0, {FINGER_REACH:g}) m "
                f"(the finger reach), got {self.above_top:g}: the fingers would close above the top")


def default_actions() -> List[GraspAction]:
    """The action set shared by every object, chosen by measurement over ycb20 at 8 yaws
    (docs/database.md, "Approach and actions"), three spreads with the palm 45 mm above
    the measured top: ``spread0`` (F1, F2 opposite F3: three fingers on 154 of 160
    grasps, two on the potted meat can and the sugar box at diagonal yaws; converged on
    the tuna can), ``spread30`` (160 of 160) and ``tripod`` (60 deg: 139 of 160, it closes
    past the golf ball and the racquetball). A lower grasp (``above_top`` 25 mm) differs
    only on objects taller than 95 mm; add it in ``scene.actions`` where wanted."""
    return [
        GraspAction("spread0", 0.0, 0.045),
        GraspAction("spread30", 30.0, 0.045),
        GraspAction("tripod", 60.0, 0.045),
    ]


@dataclass
class ApproachPolicy:
    """The one approach for every object that has no entry in ``scene.approaches``: a top
    approach with the same standoff and palm offset for all, the spread from the action,
    and the palm surface at ``max(floor_height, measured_top + action.above_top)`` at the
    end of the approach, ``measured_top`` from the diagram's ObjectTopSensor (read when
    the cycle starts: at each latch in the closed loop)."""

    standoff: float = 0.03
    """Distance the wrist travels along the approach axis (m)."""
    palm_offset: float = 0.0
    """Shift of the palm centre along the palm's +y (toward F3), m."""
    floor_height: float = 0.12
    """Lowest palm surface height (m): the straight open fingers reach FINGER_REACH
    (124.5 mm) in front of it, so lower the open fingertips would dig into the support."""

    def palm_height(self, action: GraspAction, measured_top: float) -> float:
        """The rule: the palm surface height at the end of the approach (m)."""
        return max(self.floor_height, float(measured_top) + action.above_top)

    def approach(self, action: GraspAction) -> ApproachConfig:
        """The ApproachConfig of ``action`` at the floor height (the reference pose the
        scene welds the palm at; the measured height is a wrist offset from it)."""
        return ApproachConfig(direction="top", height=self.floor_height, standoff=self.standoff,
                              spread_deg=action.spread_deg, palm_offset=self.palm_offset)

    def validate(self) -> None:
        if self.standoff < 0:
            raise ConfigError(f"scene.policy: standoff must be >= 0, got {self.standoff:g} m")
        if not self.floor_height > 0:
            raise ConfigError(f"scene.policy: floor_height must be > 0, got {self.floor_height:g} m")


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
    (the proximal joint's limit, ``barrett.PROXIMAL_LIMIT``)."""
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
        closed = math.degrees(barrett.PROXIMAL_LIMIT)  # the motor's range, proximal units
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

    def validate(self) -> None:
        """Every part's rules: one :class:`ConfigError` before any work starts (each
        part first walks its fields: :func:`~haptic_drake.config_checks.check_fields`)."""
        self.scene.validate()
        self.cycle.validate()
        self.contacts.validate()
        if self.cycle.settle is not None:
            self.cycle.settle.validate_step(self.scene.plant.time_step)


T = TypeVar("T")


def load_config(schema: "type[T]", path: "str | Path | None" = None, text: "str | None" = None) -> T:
    """Load a config from a YAML file (``path``) or string (``text``); missing keys keep
    their defaults, and the result is validated if the schema has ``validate()``.

    Raises:
        ConfigError: naming the file (or "config text") and the problem.
    """
    if path is not None:
        source = f"config file {path}"
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigError(f"{source}: no such file") from None
        except (OSError, UnicodeDecodeError) as err:
            raise ConfigError(f"{source}: cannot be read: {err}") from None
    elif text is not None:
        source = "config text"
    else:
        return schema()
    config = _parse(schema, text, source)
    try:
        check_fields(config)  # any schema, also one without validate()
        if hasattr(config, "validate"):
            config.validate()
    except ConfigError as err:
        raise ConfigError(f"{source}: {err}") from None
    return config


def _parse(schema: "type[T]", text: str, source: str) -> T:
    if not text.strip():
        return schema()  # an empty document keeps every default
    try:
        return yaml_load_typed(schema=schema, data=text, defaults=schema())
    except yaml.YAMLError as err:
        raise ConfigError(f"{source}: YAML syntax error: {_yaml_problem(err)}") from None
    except (RuntimeError, ValueError, TypeError) as err:
        # pydrake: RuntimeError for unknown fields or a wrong node kind, ValueError or
        # TypeError for a value it cannot convert.
        raise ConfigError(f"{source}: {err}") from None


def _yaml_problem(err: yaml.YAMLError) -> str:
    """One line: where in the document and what PyYAML found wrong."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or str(err)
    if mark is None:
        return " ".join(problem.split())
    context = getattr(err, "context", None)
    what = f"{context}, {problem}" if context else problem
    return f"line {mark.line + 1}, column {mark.column + 1}: {' '.join(what.split())}"


def dump_config(config) -> str:
    """The config as YAML text (stored next to results and in databases).

    A field set to None whose default is not None (``scene.table.object_feet: null``) is
    written as ``null``: pydrake's dump leaves it out, and loading the text back (as a
    sweep's workers do) would bring the default back."""
    text = yaml_dump_typed(config)
    nulls = _nulls_dropped_by_dump(config)
    if not nulls:
        return text
    data = yaml.safe_load(text)
    for path in nulls:
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = None
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)


def _nulls_dropped_by_dump(config, path: tuple = ()) -> list[tuple]:
    """Paths of the None fields of a dataclass tree whose defaults are not None."""
    found = []
    for f in fields(config) if is_dataclass(config) else ():
        value = getattr(config, f.name)
        if value is None:
            default = f.default_factory() if f.default_factory is not MISSING else f.default
            if default is not None:
                found.append((*path, f.name))
        elif is_dataclass(value):
            found += _nulls_dropped_by_dump(value, (*path, f.name))
        elif isinstance(value, dict):
            for key, item in value.items():
                found += _nulls_dropped_by_dump(item, (*path, f.name, key))
    return found
