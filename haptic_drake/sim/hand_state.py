"""HandStateExtractor: what the hand and its arm measure at a grasp, beyond the contacts.

A real BH8-280 on an arm knows three things about the object that its fingertip contacts
do not say (issue: the near-twins), and each comes from a sensor the robot has:

- **palm height**: the palm surface centre's height above the support, from the arm's
  kinematics: here the wrist's approach-joint encoder and the scene's fixed geometry
  (the carriage-to-palm weld and the approach axis); the support's top is W z = 0.
- **finger joints**: proximal and distal angles of F1, F2, F3, the hand's encoders.
- **palm contact**: whether the palm's face touched the object, as the BH8-280's palm
  tactile pad tells: a contact (hydroelastic or point) of at least ``min_force`` between
  the palm plate and the object. The palm body's other parts (the F3 knuckle post, the
  spine and lower body behind the plate) carry no pad and do not count.

Nothing here uses the object's identity: the object body only names which contacts are
with the object (as the ContactExtractor's do).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.multibody.tree import Body, ModelInstanceIndex, PrismaticJoint
from pydrake.systems.framework import Context, LeafSystem

from haptic_drake.assets import barrett
from haptic_drake.config import ContactConfig
from haptic_drake.contact_types import FINGER_NAMES, HandReading


def palm_pad_index() -> int:
    """Index, among the palm's collision primitives (``barrett.PALM_GEOMETRY``, in model
    order), of the palm plate: the box whose top face is the palm surface."""
    for i, shape in enumerate(barrett.PALM_GEOMETRY):
        if isinstance(shape, barrett.Box) and math.isclose(
                shape.center[2] + shape.size[2] / 2, barrett.PALM_SURFACE_HEIGHT, abs_tol=1e-9):
            return i
    raise ValueError("the hand model has no palm plate at the palm surface")


def instance_position_indices(plant: MultibodyPlant, instance: ModelInstanceIndex,
                              joint_names: list[str]) -> np.ndarray:
    """Where each named joint's position sits in ``plant.get_state_output_port(instance)``
    (the instance's positions in increasing plant order)."""
    positions = sorted(
        plant.get_joint(j).position_start() + k
        for j in plant.GetJointIndices(instance)
        for k in range(plant.get_joint(j).num_positions())
    )
    return np.array([positions.index(plant.GetJointByName(name, instance).position_start())
                     for name in joint_names])


def palm_height_model(plant: MultibodyPlant, hand: ModelInstanceIndex,
                      approach: PrismaticJoint) -> tuple[float, float]:
    """(z0, a): the palm surface centre is at height ``z0 + a * q`` above the support for
    approach-joint position q (m). The other wrist joints turn about W z (the scene's wrist
    yaw) and leave heights alone. From the model's geometry, once."""
    context = plant.CreateDefaultContext()
    approach.set_translation(context, 0.0)
    surface = plant.GetFrameByName("palm_surface", hand)
    z0 = float(surface.CalcPoseInWorld(context).translation()[2])
    R_WF = approach.frame_on_parent().CalcRotationMatrixInWorld(context)
    return z0, float((R_WF.matrix() @ approach.translation_axis())[2])


class HandStateExtractor(LeafSystem):
    """The hand's reading: palm height, finger joint angles, palm contact.

    Input ports:
        hand_state: ``plant.get_state_output_port(hand)`` (the finger encoders).
        wrist_state: ``plant.get_state_output_port(wrist)`` (the approach joint's encoder).
        contact_results: ``plant.get_contact_results_output_port()`` (the palm pad).
    Output ports:
        hand_reading: :class:`~haptic_drake.contact_types.HandReading` (m, rad).
    Parameters: the finalized plant, the hand and wrist instances, the wrist's approach
        joint (prismatic), the object body (to tell its contacts), and a
        :class:`ContactConfig` (its ``min_force`` for the palm pad).
    """

    def __init__(
        self, plant: MultibodyPlant, hand: ModelInstanceIndex, wrist: ModelInstanceIndex,
        approach_joint: PrismaticJoint, object_body: Body, config: ContactConfig | None = None,
    ):
        super().__init__()
        self._min_force = (config or ContactConfig()).min_force
        self._z0, self._axis_z = palm_height_model(plant, hand, approach_joint)
        self._approach_q = int(instance_position_indices(plant, wrist, [approach_joint.name()])[0])
        names = [f"{f}_{kind}_joint" for f in FINGER_NAMES for kind in ("proximal", "distal")]
        self._finger_q = instance_position_indices(plant, hand, names)
        palm = plant.GetBodyByName(barrett.PALM, hand)
        self._pad = plant.GetCollisionGeometriesForBody(palm)[palm_pad_index()]
        self._object_geometries = frozenset(plant.GetCollisionGeometriesForBody(object_body))
        if not self._object_geometries:
            raise ValueError(f"object body {object_body.name()!r} has no collision geometry")

        nq_hand = plant.num_positions(hand) + plant.num_velocities(hand)
        nq_wrist = plant.num_positions(wrist) + plant.num_velocities(wrist)
        self._hand_state = self.DeclareVectorInputPort("hand_state", nq_hand)
        self._wrist_state = self.DeclareVectorInputPort("wrist_state", nq_wrist)
        self._contact_results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self.DeclareAbstractOutputPort(
            "hand_reading",
            lambda: AbstractValue.Make(HandReading()),
            self._calc_reading,
            prerequisites_of_calc={
                self._hand_state.ticket(), self._wrist_state.ticket(),
                self._contact_results.ticket(),
            },
        )

    def palm_height(self, approach_q: float) -> float:
        """Palm surface centre above the support (m) at approach-joint position q (m)."""
        return self._z0 + self._axis_z * approach_q

    def _palm_contact(self, results: ContactResults) -> bool:
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            ids = (surface.id_M(), surface.id_N())
            if self._pad in ids and (ids[0] in self._object_geometries
                                     or ids[1] in self._object_geometries):
                # The force along the patch's mean normal: grazing patches stay out.
                n = surface.num_faces()
                areas = np.fromiter((surface.area(f) for f in range(n)), float, n)
                normal = areas @ np.array([surface.face_normal(f) for f in range(n)])
                norm = np.linalg.norm(normal)
                force = abs(info.F_Ac_W().translational() @ normal) / norm if norm > 0 else 0.0
                if force >= self._min_force:
                    return True
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = info.point_pair()
            ids = (pair.id_A, pair.id_B)
            if self._pad in ids and (ids[0] in self._object_geometries
                                     or ids[1] in self._object_geometries):
                if abs(info.contact_force() @ pair.nhat_BA_W) >= self._min_force:
                    return True
        return False

    def _calc_reading(self, context: Context, output: AbstractValue) -> None:
        q_hand = self._hand_state.Eval(context)
        q_wrist = self._wrist_state.Eval(context)
        output.set_value(HandReading(
            palm_height=self.palm_height(float(q_wrist[self._approach_q])),
            finger_joints=np.array(q_hand[self._finger_q], dtype=float).reshape(3, 2),
            palm_contact=self._palm_contact(self._contact_results.Eval(context)),
        ))
