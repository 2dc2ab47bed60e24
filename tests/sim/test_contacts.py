"""ContactExtractor alone: pure reduction rules, and a tiny real plant (a populated
ContactResults cannot be built by hand in Python, so the plant makes one)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pytest
from pydrake.geometry import AddRigidHydroelasticProperties, Box, ProximityProperties
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.framework import DiagramBuilder

from haptic_drake.config import ContactConfig, SceneConfig
from haptic_drake.contact_types import FingerContacts
from haptic_drake.sim.contacts import ContactExtractor, reduce_patches
from haptic_drake.sim.scene import add_barrett_hand


def test_reduce_keeps_strongest_patch_per_finger_and_drops_grazing():
    finger = np.array([0, 0, 2, 1])
    points = np.arange(12.0).reshape(4, 3)
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    forces = np.array([1.0, 3.0, 2.0, 0.01])
    c = reduce_patches(finger, points, normals, forces, min_force=0.05)
    assert c.valid.tolist() == [True, False, True]
    np.testing.assert_array_equal(c.position[0], points[1])
    assert c.force[0] == 3.0 and c.force[1] == 0.0
    assert np.isnan(c.position[1]).all() and np.isnan(c.normal[1]).all()


def _rigid_props() -> ProximityProperties:
    props = ProximityProperties()
    AddRigidHydroelasticProperties(0.01, props)
    return props


TOP_OF_F3 = 0.0754 + 0.015
"""F3's proximal inner face is the plane z = 0.0904 for y in [0.055, 0.125], |x| < 0.01."""


@dataclass(frozen=True)
class Pressed:
    contacts: FingerContacts
    touching: frozenset[tuple[str, str]]
    """Body-name pairs in the plant's contact results, each sorted."""
    probe_order: frozenset[str]
    """For point contacts with the probe: "A" or "B", the probe's side of each pair."""


def _add_probe(plant):
    probe = plant.AddRigidBody("probe", plant.AddModelInstance("probe"), SpatialInertia(
        0.05, np.zeros(3), UnitInertia.SolidBox(0.03, 0.03, 0.02)))
    plant.RegisterCollisionGeometry(probe, RigidTransform(), Box(0.03, 0.03, 0.02), "probe", _rigid_props())
    return probe


def _touching(plant, plant_context, results) -> tuple[set, set]:
    """Body-name pairs in contact, and the probe's side (A/B) of its point pairs."""
    inspector = plant.get_geometry_query_input_port().Eval(plant_context).inspector()

    def body_name(geometry_id) -> str:
        return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name()

    pairs, probe_order = set(), set()
    for k in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(k)
        a, b = plant.get_body(info.bodyA_index()).name(), plant.get_body(info.bodyB_index()).name()
        pairs.add(tuple(sorted((a, b))))
        probe_order |= {"A"} if a == "probe" else {"B"} if b == "probe" else set()
    for k in range(results.num_hydroelastic_contacts()):
        surface = results.hydroelastic_contact_info(k).contact_surface()
        pairs.add(tuple(sorted((body_name(surface.id_M()), body_name(surface.id_N())))))
    return pairs, probe_order


@functools.lru_cache(maxsize=None)
def pressed(contact_model: str, object_first: bool, apart: bool = False) -> Pressed:
    """Hand welded at the world origin, open; a free rigid box (the object) pressed 1 mm
    into F3's proximal link (``apart``: 0.3 m away from everything), and a world-fixed
    block pressing on F1's proximal link (not the object). ``object_first`` adds the box
    before the hand, so its geometry id is the lower one: Drake then makes it A of a
    point pair (else B)."""
    builder = DiagramBuilder()
    # Live (unsampled) ports: the contact results of the configuration we set, no stepping.
    config = SceneConfig().plant
    config.use_sampled_output_ports = False
    config.contact_model = contact_model
    plant, _ = AddMultibodyPlant(config, builder)
    probe = _add_probe(plant) if object_first else None
    hand = add_barrett_hand(plant, weld_palm_to_world=True)
    probe = probe or _add_probe(plant)
    plant.set_gravity_enabled(hand, False)
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform([-0.025, -0.09, TOP_OF_F3 + 0.006 - 0.001]),
        Box(0.02, 0.02, 0.012), "fixed_block", _rigid_props())
    plant.Finalize()
    extractor = builder.AddSystem(ContactExtractor(plant, hand, probe, ContactConfig(min_force=0.0)))
    builder.Connect(plant.get_contact_results_output_port(), extractor.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), extractor.GetInputPort("body_poses"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetFreeBodyPose(plant_context, probe, RigidTransform(
        [0.0, 0.09, TOP_OF_F3 + 0.01 - 0.001 + (0.3 if apart else 0.0)]))
    contacts = extractor.GetOutputPort("contacts").Eval(extractor.GetMyContextFromRoot(context))
    results = plant.get_contact_results_output_port().Eval(plant_context)
    pairs, probe_order = _touching(plant, plant_context, results)
    return Pressed(contacts, frozenset(pairs), frozenset(probe_order))


MODELS = ["hydroelastic_with_fallback", "point"]
CASES = [(m, first) for m in MODELS for first in (True, False)]


@pytest.mark.parametrize("contact_model, object_first", CASES)
def test_object_contact_on_f3_in_palm_frame(contact_model, object_first):
    c = pressed(contact_model, object_first).contacts
    assert c.valid.tolist() == [False, False, True]
    # The box's bottom face touches F3 from above: point on that face, normal pointing
    # out of the box (down, into the finger), force pressing the finger.
    assert c.position[2][2] == pytest.approx(0.0904, abs=1.5e-3)
    assert abs(c.position[2][0]) < 0.011 and 0.06 < c.position[2][1] < 0.12
    np.testing.assert_allclose(c.normal[2], [0, 0, -1], atol=1e-3)
    assert c.force[2] > 0.0


def test_point_contact_cases_put_the_object_on_both_sides_of_the_pair():
    assert pressed("point", True).probe_order == {"A"}
    assert pressed("point", False).probe_order == {"B"}


def test_both_contact_models_give_the_same_normal_and_finger():
    hydro, point = pressed(MODELS[0], False).contacts, pressed("point", False).contacts
    np.testing.assert_array_equal(hydro.valid, point.valid)
    np.testing.assert_allclose(hydro.normal[2], point.normal[2], atol=1e-6)


@pytest.mark.parametrize("contact_model, object_first", CASES)
def test_contacts_with_anything_but_the_object_are_ignored(contact_model, object_first):
    p = pressed(contact_model, object_first)
    # F1 really presses the fixed block (a world geometry, not the object) ...
    assert any(pair in p.touching for pair in (("F1_proximal", "world"), ("F1_distal", "world")))
    assert ("F3_proximal", "probe") in p.touching
    # ... and the extractor reports nothing for F1.
    assert not p.contacts.valid[0]
    assert np.isnan(p.contacts.position[0]).all() and p.contacts.force[0] == 0.0


@pytest.mark.parametrize("contact_model", MODELS)
def test_no_finger_on_the_object_gives_no_contact_not_a_faked_one(contact_model):
    """The object out of reach (F1 still presses the fixed block): every finger is
    reported invalid, with no position or normal and no force, in the JSON too."""
    p = pressed(contact_model, False, apart=True)
    assert not any("probe" in pair for pair in p.touching)
    assert any("world" in pair for pair in p.touching)  # the fixed block is touched
    c = p.contacts
    assert c.num_valid == 0 and not c.valid.any()
    assert np.isnan(c.position).all() and np.isnan(c.normal).all() and (c.force == 0).all()
    assert [(f["valid"], f["position"], f["normal"], f["force"]) for f in c.to_json()] == [
        (False, None, None, 0.0)] * 3


def test_extractor_rejects_body_without_geometry():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(SceneConfig().plant, builder)
    hand = add_barrett_hand(plant)
    ghost = plant.AddRigidBody("ghost", plant.AddModelInstance("ghost"), SpatialInertia(0.1, np.zeros(3), UnitInertia.SolidSphere(0.01)))
    plant.Finalize()
    with pytest.raises(ValueError, match="ghost"):
        ContactExtractor(plant, hand, ghost)
