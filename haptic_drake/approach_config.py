"""How the hand approaches an object: one object's approach (:class:`ApproachConfig`), the
grasp actions every object is grasped with (:class:`GraspAction`), and the measured
policy that places the palm by the object's measured top (:class:`ApproachPolicy`);
beside them the per-object approaches of database studies (tuned by object identity,
never used in recognition).

No ``from __future__ import annotations`` here: pydrake's YAML reads real field types.
"""

from dataclasses import dataclass
from typing import Dict, List

from haptic_drake import hand_geometry
from haptic_drake.object_info import ObjectInfo
from haptic_drake.config_checks import choice
from haptic_drake.errors import ConfigError

APPROACH_DIRECTIONS = ("top", "side")

# Hand geometry behind the approach rules (metres), from the model generator.
PALM_RADIUS: float = hand_geometry.PALM_GEOMETRY[0].radius
"""Radius of the palm's cylindrical lower body about the palm axis (44.5 mm)."""
_FINGERTIP = hand_geometry.DISTAL_GEOMETRY[-1]
FINGER_REACH: float = (
    hand_geometry.PROXIMAL_TO_DISTAL[0] + _FINGERTIP.center[0] + _FINGERTIP.radius
    - (hand_geometry.PALM_SURFACE_HEIGHT - hand_geometry.F3_PROXIMAL_ORIGIN[2])
)
"""How far a straightened finger reaches in front of the palm surface (124.5 mm): the
proximal link (69.9 mm) plus the distal link to its fingertip (58.2 mm), from proximal
axes 3.6 mm behind the surface."""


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


@dataclass
class GraspAction:
    """One way to grasp, the same for every object: a top grasp with F1/F2 spread
    ``spread_deg`` and the palm surface ``above_top`` above the object's *measured* top
    (touched by the guarded approach, :class:`~haptic_drake.procedures_config.ProbeConfig`;
    a camera's :class:`~haptic_drake.sim.pose_sensor.ObjectTopSensor` with vision), never
    lower than the policy's ``floor_height``. Its index in ``scene.actions`` is what flows
    through the diagram (``grasp_action``) and the database (``action_index``)."""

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
    end of the approach, ``measured_top`` the palm height at the guarded approach's first
    touch (found when the cycle starts: each cycle's descent in the closed loop; a camera's
    ObjectTopSensor with ``grasp.probe: null`` or ``loop.vision``)."""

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


def __getattr__(name: str):
    """``per_object_approaches`` moved to :mod:`haptic_drake.config` (it reads the active
    user catalogue); it still resolves here, by name and with a DeprecationWarning."""
    if name == "per_object_approaches":
        import importlib
        import warnings

        warnings.warn("haptic_drake.approach_config.per_object_approaches is deprecated: "
                      "import it from haptic_drake.config", DeprecationWarning, stacklevel=2)
        return importlib.import_module("haptic_drake.config").per_object_approaches
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
