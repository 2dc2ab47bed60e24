"""The grasp scene: a Barrett hand on a position-controlled wrist above one YCB object.

World frame W: +z up, the support's top face is z = 0 and the object's nominal position
is the origin. The wrist is a chain world -> ``wrist_yaw`` (revolute about W z through
the origin) -> ``wrist_approach`` (prismatic along the approach axis) -> weld -> palm,
so the hand turns about the object's vertical axis by the paper's yaw phi and then
approaches it. Both wrist joints and the hand's joints are implicit-PD servos (SAP).

``planar=True`` (the closed loop's ``loop.follow``) puts two more servos before the yaw,
in their own model instance ``wrist_base``: world -> ``wrist_x`` -> ``wrist_y``
(prismatic along W x, W y) -> ``wrist_yaw``, so the hand can re-centre over an object
that moved and turn about it, as an arm would. The ``wrist`` instance (its state and
desired state) is the same either way; without it the model is unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    GeometryId,
    GeometrySet,
    ProximityProperties,
    RoleAssign,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import (
    Body,
    ModelInstanceIndex,
    PdControllerGains,
    PrismaticJoint,
    RevoluteJoint,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.framework import DiagramBuilder

from haptic_drake.assets import barrett, locate
from haptic_drake.catalog import ObjectInfo, resolve_object
from haptic_drake.config import (
    ApproachConfig,
    FeetConfig,
    HandConfig,
    SceneConfig,
    approach_object,
)
from haptic_drake.errors import ConfigError, ModelFileError
from haptic_drake.sim.hand import set_hand_gains


@dataclass(frozen=True)
class GraspScene:
    """Handles to what :func:`add_grasp_scene` built (valid for the builder's diagram)."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    hand: ModelInstanceIndex
    wrist: ModelInstanceIndex
    object_instance: ModelInstanceIndex
    object_info: ObjectInfo
    object_body: Body
    palm: Body
    yaw_joint: RevoluteJoint
    approach_joint: PrismaticJoint
    approach: ApproachConfig
    measured: bool = False
    """The approach is the measured policy's (``scene.policy``, ``scene.actions``): its
    height comes from the ObjectTopSensor; False: the object's own (``scene.approaches``)."""
    wrist_base: ModelInstanceIndex | None = None
    """The planar x/y servos' instance (``planar=True``), desired state [x, y, vx, vy]."""


# Per direction: palm orientation R_YP in the wrist-yaw frame and the approach axis
# (palm +z, exactly), the one place the directions differ.
_DIRECTIONS: dict[str, tuple[RotationMatrix, np.ndarray]] = {
    # Palm +z down; palm +y along -W y, so F3 sits on the -y side at yaw 0.
    "top": (RotationMatrix.MakeXRotation(np.pi), np.array([0.0, 0.0, -1.0])),
    # Palm +z along -W x (facing the object axis from +x), palm +x up, +y along W y:
    # every finger closes in a horizontal plane.
    "side": (
        RotationMatrix(np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])),
        np.array([-1.0, 0.0, 0.0]),
    ),
}


def _direction(approach: ApproachConfig) -> tuple[RotationMatrix, np.ndarray]:
    if approach.direction not in _DIRECTIONS:
        raise ConfigError(
            f"unknown approach direction {approach.direction!r}; use one of {', '.join(_DIRECTIONS)}"
        )
    return _DIRECTIONS[approach.direction]


def palm_surface_at_end(approach: ApproachConfig) -> np.ndarray:
    """Where the palm surface centre is (in Y at yaw 0) at the end of the approach."""
    if approach.direction == "top":
        return np.array([0.0, -approach.palm_offset, approach.height])
    return np.array([approach.reach, approach.palm_offset, approach.height])


def palm_pose_at_start(approach: ApproachConfig) -> RigidTransform:
    """Pose X_YP of the palm in the wrist-yaw frame Y (= W at yaw 0) before the approach:
    ``standoff`` back along the approach axis from the end pose, and the palm frame's
    origin (the mount face) PALM_SURFACE_HEIGHT behind its surface."""
    R, axis = _direction(approach)
    p = palm_surface_at_end(approach) - approach.standoff * axis - barrett.PALM_SURFACE_HEIGHT * axis
    return RigidTransform(R, p)


def approach_axis(approach: ApproachConfig) -> np.ndarray:
    """Unit direction (in W at yaw 0) in which the wrist moves toward the object."""
    return _direction(approach)[1].copy()


def _add_table(plant: MultibodyPlant, config: SceneConfig) -> GeometryId:
    t = config.table
    props = ProximityProperties()
    if not t.rigid:
        AddCompliantHydroelasticProperties(
            resolution_hint=1.0, hydroelastic_modulus=t.hydroelastic_modulus, properties=props
        )
    else:
        AddRigidHydroelasticProperties(resolution_hint=1.0, properties=props)
    AddContactMaterial(
        dissipation=t.dissipation,
        friction=CoulombFriction(t.friction, t.friction),
        properties=props,
    )
    X_WT = RigidTransform([0.0, 0.0, -t.thickness / 2])
    shape = Box(t.size_x, t.size_y, t.thickness)
    table = plant.RegisterCollisionGeometry(plant.world_body(), X_WT, shape, "table", props)
    plant.RegisterVisualGeometry(plant.world_body(), X_WT, shape, "table_visual",
                                 np.array([0.55, 0.45, 0.35, 1.0]))
    return table


FOOT_PREFIX = "foot_"
"""Name prefix of the feet :func:`_add_object_feet` adds to an object's body."""


def is_compliant(properties: ProximityProperties) -> bool:
    """Whether proximity properties are compliant hydroelastic (only those carry a
    modulus; the compliance type itself is not readable from Python)."""
    return properties.HasProperty("hydroelastic", "hydroelastic_modulus")


def _replace_resolution_hint(
    plant: MultibodyPlant, scene_graph: SceneGraph, geometries: list[GeometryId], hint: float
) -> None:
    """Give ``geometries`` (those with a hint) resolution hint ``hint``, in the model."""
    inspector = scene_graph.model_inspector()
    for gid in geometries:
        props = ProximityProperties(inspector.GetProximityProperties(gid))
        if props.HasProperty("hydroelastic", "resolution_hint"):
            props.UpdateProperty("hydroelastic", "resolution_hint", hint)
            scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)


def feet_radius(feet: FeetConfig, footprint: tuple[float, float]) -> float:
    """Distance of the feet from the object's axis: the configured radius, pulled in on
    a small footprint so that every foot lies a foot's width inside it (a 58 mm cube,
    a 66 mm soup can)."""
    return min(feet.radius, min(footprint) / 2 - feet.size)


def _add_object_feet(
    plant: MultibodyPlant, scene_graph: SceneGraph, body: Body, config: SceneConfig,
    footprint: tuple[float, float],
) -> bool:
    """Three compliant feet under a rigid object's body; whether it added them. A
    compliant object gets none, nor does a sphere (it touches the table in one small
    patch, so there is nothing to save). The object's own geometry must then be filtered
    against the table (:func:`_stand_on_feet`) after ``Finalize``, which drops filters
    declared before it."""
    t, feet = config.table, config.table.object_feet
    inspector = scene_graph.model_inspector()
    own = list(plant.GetCollisionGeometriesForBody(body))
    if any(is_compliant(inspector.GetProximityProperties(g))
           or isinstance(inspector.GetShape(g), Sphere) for g in own):
        return False
    radius = feet_radius(feet, footprint)
    material = inspector.GetProximityProperties(own[0])
    friction = material.GetPropertyOrDefault(
        "material", "coulomb_friction", CoulombFriction(t.friction, t.friction))
    for i, angle in enumerate(np.radians([90.0, 210.0, 330.0])):
        props = ProximityProperties()
        AddCompliantHydroelasticProperties(
            resolution_hint=1.0, hydroelastic_modulus=feet.hydroelastic_modulus, properties=props)
        AddContactMaterial(dissipation=feet.dissipation, friction=friction, properties=props)
        X_BF = RigidTransform([radius * np.cos(angle), radius * np.sin(angle),
                               feet.thickness / 2])
        plant.RegisterCollisionGeometry(
            body, X_BF, Box(feet.size, feet.size, feet.thickness), f"{FOOT_PREFIX}{i}", props)
    return True


def _footprint(info: ObjectInfo) -> tuple[float, float]:
    """Where feet may go: the footprint, or a user object's base (its ``base_radius``)."""
    if info.base_radius is None:
        return info.size[0], info.size[1]
    return 2 * info.base_radius, 2 * info.base_radius


def _has_base(info: ObjectInfo, feet: FeetConfig) -> bool:
    """Whether feet fit under the object's base, a foot's width in from its edge (feet
    outside what it stands on would hold up an object that falls over: a cone on its tip
    then rests on its own geometry)."""
    return feet_radius(feet, _footprint(info)) >= feet.size


def _stand_on_feet(scene_graph: SceneGraph, plant: MultibodyPlant, body: Body, table: GeometryId) -> None:
    inspector = scene_graph.model_inspector()
    own = [g for g in plant.GetCollisionGeometriesForBody(body)
           if not inspector.GetName(g).split("::")[-1].startswith(FOOT_PREFIX)]
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(GeometrySet(table), GeometrySet(own)))


PLANAR_RANGE = 0.25
"""Travel of the planar wrist servos either side of the nominal axis (m): the table's half size."""


def _add_planar_base(plant: MultibodyPlant, config: SceneConfig) -> tuple[ModelInstanceIndex, Any]:
    """World -> x -> y slides (instance ``wrist_base``); returns the y link's frame."""
    base = plant.AddModelInstance("wrist_base")
    inertia = SpatialInertia(0.2, np.zeros(3), UnitInertia.SolidSphere(0.02))
    parent = plant.world_frame()
    w = config.wrist
    for name, axis in (("wrist_x", [1.0, 0.0, 0.0]), ("wrist_y", [0.0, 1.0, 0.0])):
        link = plant.AddRigidBody(f"{name}_link", base, inertia)
        joint = plant.AddJoint(PrismaticJoint(name, parent, link.body_frame(), axis,
                                              -PLANAR_RANGE, PLANAR_RANGE))
        actuator = plant.AddJointActuator(name, joint)
        actuator.set_controller_gains(PdControllerGains(p=w.planar_kp, d=w.planar_kd))
        parent = link.body_frame()
    return base, parent


def _add_wrist(plant: MultibodyPlant, config: SceneConfig, approach: ApproachConfig,
               parent=None):
    wrist = plant.AddModelInstance("wrist")
    inertia = SpatialInertia(0.2, np.zeros(3), UnitInertia.SolidSphere(0.02))
    yaw_link = plant.AddRigidBody("wrist_yaw_link", wrist, inertia)
    carriage = plant.AddRigidBody("wrist_carriage", wrist, inertia)
    yaw = plant.AddJoint(RevoluteJoint(
        "wrist_yaw", parent or plant.world_frame(), yaw_link.body_frame(), [0.0, 0.0, 1.0],
        damping=0.0))
    slide = plant.AddJoint(PrismaticJoint(
        "wrist_approach", yaw_link.body_frame(), carriage.body_frame(),
        approach_axis(approach), -0.5, 0.5))
    w = config.wrist
    for joint, kp, kd in ((yaw, w.yaw_kp, w.yaw_kd), (slide, w.approach_kp, w.approach_kd)):
        actuator = plant.AddJointActuator(joint.name(), joint)
        actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
    return wrist, carriage, yaw, slide


def _parse_model(parser: Parser, url: str) -> list[ModelInstanceIndex]:
    path = locate.resolve_url(url)  # FileNotFoundError naming the file if it is missing
    try:
        return parser.AddModels(url=url)
    except RuntimeError as err:
        raise ModelFileError(f"malformed model file {path}: {err}") from None


def _object_body(plant: MultibodyPlant, info: ObjectInfo, obj: ModelInstanceIndex) -> Body:
    """The object's body in its model (a user's model may name it otherwise: its entry's
    ``body``)."""
    if not plant.HasBodyNamed(info.body, obj):
        names = [plant.get_body(b).name() for b in plant.GetBodyIndices(obj)]
        raise ModelFileError(
            f"model {info.model_url} has no body {info.body!r} (its bodies: {', '.join(names)}); "
            "name the object's body in its catalogue entry (body: ...)")
    return plant.GetBodyByName(info.body, obj)


def add_barrett_hand(
    plant: MultibodyPlant, weld_palm_to_world: bool = False, gains: HandConfig | None = None
) -> ModelInstanceIndex:
    """Add the BH8-280 to any (unfinalized) plant, with the implicit-PD servos of its
    joints (``gains``: the kp/kd of a :class:`HandConfig`, its defaults if None);
    optionally weld its palm to the world at the world origin. The way to put the hand
    in your own diagram: drive it with :class:`BarrettHandDriver` or your own desired
    states (an unconnected desired-state port turns the servos off)."""
    parser = Parser(plant)
    locate.add_package(parser.package_map())
    (hand,) = _parse_model(parser, barrett.HAND_URL)
    set_hand_gains(plant, hand, gains or HandConfig())
    if weld_palm_to_world:
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(barrett.PALM, hand))
    return hand


def add_grasp_scene(
    builder: DiagramBuilder, object_name: str, config: SceneConfig | None = None,
    planar: bool = False,
) -> GraspScene:
    """Add plant + scene graph with hand, wrist, support and object; finalizes the plant.
    ``planar``: the wrist also slides in x and y (see the module doc)."""
    config = config or SceneConfig()
    info = resolve_object(object_name)
    for key in config.approaches:
        approach_object(key)  # an approach for an object not in the catalogue
    config.validate()  # every rule, before anything is built
    measured = info.ycb_id not in config.approaches
    # The policy's palm is welded at the floor height; the measured height is a wrist
    # offset from there (haptic_drake.sim.grasp.approach_offset).
    approach = (config.policy.approach(config.actions[0]) if measured
                else config.approaches[info.ycb_id])
    plant, scene_graph = AddMultibodyPlant(config.plant, builder)
    hand = add_barrett_hand(plant, gains=config.hand)
    parser = Parser(plant)
    locate.add_package(parser.package_map())
    (obj,) = _parse_model(parser, info.model_url)

    table = _add_table(plant, config)
    object_body = _object_body(plant, info, obj)
    if config.object_resolution_hint is not None:
        inspector = scene_graph.model_inspector()
        compliant = [g for g in plant.GetCollisionGeometriesForBody(object_body)
                     if is_compliant(inspector.GetProximityProperties(g))]
        _replace_resolution_hint(plant, scene_graph, compliant, config.object_resolution_hint)
    if config.hand_resolution_hint is not None:
        hand_geometries = [g for b in plant.GetBodyIndices(hand)
                           for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))]
        _replace_resolution_hint(plant, scene_graph, hand_geometries, config.hand_resolution_hint)
    on_feet = False
    if config.table.object_feet is not None and _has_base(info, config.table.object_feet):
        on_feet = _add_object_feet(plant, scene_graph, object_body, config, _footprint(info))
    base, base_frame = _add_planar_base(plant, config) if planar else (None, None)
    wrist, carriage, yaw, slide = _add_wrist(plant, config, approach, base_frame)
    palm = plant.GetBodyByName(barrett.PALM, hand)
    plant.WeldFrames(carriage.body_frame(), palm.body_frame(), palm_pose_at_start(approach))
    if not config.hand_gravity:
        plant.set_gravity_enabled(hand, False)
        plant.set_gravity_enabled(wrist, False)
        if base is not None:
            plant.set_gravity_enabled(base, False)
    plant.Finalize()
    if on_feet:
        _stand_on_feet(scene_graph, plant, object_body, table)
    return GraspScene(
        plant=plant, scene_graph=scene_graph, hand=hand, wrist=wrist, object_instance=obj,
        object_info=info, object_body=object_body, palm=palm,
        yaw_joint=yaw, approach_joint=slide, approach=approach, measured=measured,
        wrist_base=base,
    )


def object_pose(dx: float = 0.0, dy: float = 0.0, yaw_deg: float = 0.0) -> RigidTransform:
    """Initial pose X_WO of the object on the support (resting on z = 0)."""
    return RigidTransform(RollPitchYaw(0.0, 0.0, np.radians(yaw_deg)), [dx, dy, 0.0])
