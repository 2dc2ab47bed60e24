"""A user's catalogue file (issue 16): its format, the models generated from scans, the
open catalogue beside the built-in twenty, and one clear error per bad entry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from pydrake.geometry import Convex
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from haptic_drake import catalog
from haptic_drake.assets.locate import models_dir
from haptic_drake.assets.user_models import mesh_facts
from haptic_drake.config import ApproachConfig
from haptic_drake.data import provenance
from haptic_drake.catalog import user_model_hashes
from haptic_drake.object_catalog import (
    CatalogError,
    CatalogObject,
    MeshFileError,
    ObjectCatalog,
    read_catalog,
    write_catalog,
)
from tests.support.scan import scan_like_cylinder


def _catalogue(tmp_path: Path, **fields) -> Path:
    scan = tmp_path / "scans" / "can.stl"
    scan.parent.mkdir(exist_ok=True)
    scan_like_cylinder(scan)
    entry = CatalogObject(id="901_scan_can", alias="scan_can", mesh="scans/can.stl",
                          units="mm", mass=0.3)
    for k, v in fields.items():
        setattr(entry, k, v)
    path = tmp_path / "mine.yaml"
    write_catalog(path, ObjectCatalog(objects=[entry], sets={"mine": ["scan_can", "mug"]}))
    return path


def _plant_with(url: str):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001), builder)
    (instance,) = Parser(plant).AddModels(url=url)
    plant.Finalize()
    return plant, scene_graph, instance


def test_a_scan_becomes_a_model_in_the_users_cache_with_its_frame_at_the_bottom_centre(tmp_path):
    path = _catalogue(tmp_path)
    catalog.use_catalog(path)
    info = catalog.resolve_object("scan_can")
    assert info.ycb_id == "901_scan_can" and not info.builtin
    model = Path(info.model_file)
    assert model.parent.parent == tmp_path / "mine_models"  # next to the catalogue file
    assert models_dir() not in model.parents  # never into the installed package
    np.testing.assert_allclose(info.size, (0.07, 0.07, 0.09), atol=4e-4)
    facts = mesh_facts(info)
    assert facts["inertia_source"].startswith("convex hull")  # the hole: not watertight
    assert any("duplicate vertices" in r for r in facts["repairs"])  # the soup's seams
    np.testing.assert_allclose(facts["offset_m"], (-0.12, 0.04, -0.30), atol=4e-4)
    # A plain Drake model: it loads by file:// URL in anyone's diagram.
    plant, scene_graph, instance = _plant_with(info.model_url)
    body = plant.GetBodyByName("901_scan_can", instance)
    assert body.default_mass() == pytest.approx(0.3)
    vertices = trimesh.load(str(model.with_suffix(".obj")), force="mesh").vertices
    assert vertices[:, 2].min() == pytest.approx(0.0, abs=1e-6)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    np.testing.assert_allclose((low + high)[:2] / 2, 0.0, atol=1e-6)
    # The catalogue's set names its own object and a built-in one.
    assert [o.ycb_id for o in catalog.resolve_objects("mine")] == ["901_scan_can", "025_mug"]
    assert [o.ycb_id for o in catalog.resolve_objects("paper5,901")][-1] == "901_scan_can"


def test_the_built_in_twenty_are_unchanged_and_need_no_user_catalogue():
    assert len(catalog.all_objects()) == 20
    assert catalog.resolve_object("mug").model_url == "package://haptic_drake/ycb/025_mug/025_mug.sdf"
    assert all(o.builtin for o in catalog.OBJECTS)


def test_a_watertight_mesh_gets_its_own_volumes_inertia_and_a_compliant_one_its_hull(tmp_path):
    mesh = trimesh.creation.box(extents=(0.05, 0.04, 0.03))
    mesh.export(str(tmp_path / "brick.obj"))
    entries = [
        CatalogObject(id="box_rigid", mesh="brick.obj", mass=0.1),
        CatalogObject(id="box_soft", mesh="brick.obj", mass=0.1, contact="compliant",
                      hydroelastic_modulus=2e5, stance_rpy_deg=[90.0, 0.0, 0.0]),
    ]
    path = tmp_path / "c.yaml"
    write_catalog(path, ObjectCatalog(objects=entries))
    catalog.use_catalog(path)
    rigid, soft = catalog.resolve_object("box_rigid"), catalog.resolve_object("box_soft")
    assert mesh_facts(rigid)["inertia_source"] == "mesh volume (watertight)"
    np.testing.assert_allclose(soft.size, (0.05, 0.03, 0.04), atol=1e-6)  # stood on its side
    plant, scene_graph, instance = _plant_with(rigid.model_url)
    inertia = plant.GetBodyByName("box_rigid", instance).default_rotational_inertia()
    about_bottom = 0.1 * (0.04**2 + 0.03**2) / 12 + 0.1 * 0.015**2  # Drake's: about Bo
    assert inertia.get_moments()[0] == pytest.approx(about_bottom, rel=1e-5)
    plant, scene_graph, instance = _plant_with(soft.model_url)
    inspector = scene_graph.model_inspector()
    (gid,) = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("box_soft", instance))
    assert isinstance(inspector.GetShape(gid), Convex)  # Drake 1.51: compliant = convex
    props = inspector.GetProximityProperties(gid)
    assert props.GetProperty("hydroelastic", "hydroelastic_modulus") == pytest.approx(2e5)


def test_user_models_are_hashed_like_the_built_in_ones_and_only_count_for_their_databases(tmp_path):
    catalog.use_catalog(_catalogue(tmp_path))
    hashes = user_model_hashes()
    assert sorted(hashes) == ["ycb/901_scan_can/901_scan_can.obj", "ycb/901_scan_can/901_scan_can.sdf"]
    installed = provenance.installed_model_hashes()
    assert set(hashes) <= set(installed)
    paper5 = provenance.object_model_hashes(installed, catalog.OBJECT_SETS["paper5"])
    assert not any(k.startswith("ycb/901") for k in paper5)  # other databases stay valid
    before = dict(hashes)
    catalog.forget_catalogs()
    assert user_model_hashes() == before  # rebuilt or not, the same bytes


def test_the_model_is_rebuilt_when_the_entry_changes(tmp_path):
    path = _catalogue(tmp_path)
    catalog.use_catalog(path)
    first = user_model_hashes()
    text = path.read_text().replace("mass: 0.3", "mass: 0.35")
    path.write_text(text)
    assert user_model_hashes() != first
    assert catalog.resolve_object("scan_can").mass == pytest.approx(0.35)


@pytest.mark.parametrize("change, message", [
    ({"units": "m"}, r"can\.stl: 90\.2\d m across with units: m .*; with units: mm it is 90\.2\d mm "
                     "across: set units to mm if that is the mesh file's own length unit"),
    ({"mass": 0.0}, "object 901_scan_can: mass must be > 0"),
    ({"contact": "compliant"}, "compliant object needs hydroelastic_modulus"),
    ({"contact": "jelly"}, "contact must be rigid or compliant"),
    ({"inertia": [1e-4, 1e-4, 5e-4, 0, 0, 0]}, "inertia is not a physical one"),
    ({"mesh": "scans/missing.obj"}, r"mesh file .*missing\.obj does not exist"),
    ({"mesh": "scans/can.txt"}, "must be one of .obj"),
    ({"id": "mug"}, "the name 'mug' is already a built-in object"),
    ({"stance_rpy_deg": [90.0]}, "stance_rpy_deg must be"),
    ({"approach": ApproachConfig(height=0.05)}, "object 901_scan_can: approach: top approach height 0.05 m"),
])
def test_each_bad_entry_gets_one_clear_line(tmp_path, change, message):
    path = _catalogue(tmp_path)
    text = read_catalog(path)
    for k, v in change.items():
        setattr(text.objects[0], k, v)
    from haptic_drake.object_catalog import catalog_yaml

    path.write_text(catalog_yaml(text))
    catalog.use_catalog(path)
    with pytest.raises(CatalogError, match=message) as err:
        catalog.resolve_object("scan_can")
    assert "\n" not in str(err.value)


def test_a_garbled_mesh_file_and_a_bad_catalogue_file_are_named(tmp_path):
    (tmp_path / "bad.obj").write_text("v 1 2\nf 1 2 9\n")
    path = tmp_path / "c.yaml"
    path.write_text("objects:\n- id: junk\n  mesh: bad.obj\n  mass: 0.1\n")
    catalog.use_catalog(path)
    with pytest.raises(MeshFileError, match=r"mesh file .*bad\.obj"):
        catalog.resolve_object("junk")
    path.write_text("objects:\n- id: junk\n  weight: 3\n")
    catalog.forget_catalogs()
    with pytest.raises(CatalogError, match=r"catalogue file .*c\.yaml.*weight"):
        catalog.resolve_object("junk")
    catalog.use_catalog(tmp_path / "nothing.yaml")
    with pytest.raises(CatalogError, match="nothing.yaml: no such file"):
        catalog.resolve_object("junk")


def test_a_model_taken_as_it_is(tmp_path):
    mug = models_dir() / "ycb" / "025_mug"
    for name in ("025_mug.sdf", "025_mug.obj"):
        (tmp_path / name.replace("025_mug", "my_mug")).write_text(
            (mug / name).read_text().replace("025_mug.obj", "my_mug.obj"))
    path = tmp_path / "c.yaml"
    write_catalog(path, ObjectCatalog(objects=[CatalogObject(
        id="my_mug", model="my_mug.sdf", mass=0.118, size=[0.117, 0.093, 0.0813], body="025_mug")]))
    catalog.use_catalog(path)
    info = catalog.resolve_object("my_mug")
    assert info.body == "025_mug" and info.model_file == str(tmp_path / "my_mug.sdf")
    assert user_model_hashes() == {  # the model, and the mesh it names
        f"ycb/my_mug/{name}": provenance.hashlib.sha256((tmp_path / name).read_bytes()).hexdigest()
        for name in ("my_mug.sdf", "my_mug.obj")}


def test_a_dense_scan_gets_a_simplified_collision_mesh_and_keeps_its_visual(tmp_path):
    dense = trimesh.creation.cylinder(radius=0.033, height=0.1, sections=250).subdivide().subdivide()
    dense.export(str(tmp_path / "dense.obj"))
    entries = [CatalogObject(id="dense", mesh="dense.obj", mass=0.3),
               CatalogObject(id="dense_full", mesh="dense.obj", mass=0.3, contact_resolution=0.0)]
    path = tmp_path / "c.yaml"
    write_catalog(path, ObjectCatalog(objects=entries))
    catalog.use_catalog(path)
    simplified, full = catalog.resolve_object("dense"), catalog.resolve_object("dense_full")
    facts = mesh_facts(simplified)
    assert facts["faces"] == 16000 and 400 < facts["collision_faces"] < 2000
    assert mesh_facts(full)["collision_faces"] == 16000
    assert sorted(k.split("/")[-1] for k in user_model_hashes() if "/dense/" in k) == [
        "dense.obj", "dense.sdf", "dense_collision.obj"]
    plant, scene_graph, instance = _plant_with(simplified.model_url)
    inspector = scene_graph.model_inspector()
    (gid,) = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("dense", instance))
    assert str(inspector.GetShape(gid).source().path()).endswith("dense_collision.obj")
    collision = trimesh.load(str(tmp_path / "c_models" / "dense" / "dense_collision.obj"), force="mesh")
    radial = np.hypot(collision.vertices[:, 0], collision.vertices[:, 1])
    side = (collision.vertices[:, 2] > 1e-3) & (collision.vertices[:, 2] < 0.099)
    np.testing.assert_allclose(radial[side], 0.033, atol=1e-5)  # its vertices are the scan's


def test_a_gltf_scene_is_joined_into_one_object(tmp_path):
    body = trimesh.creation.box(extents=(0.05, 0.04, 0.03))
    knob = trimesh.creation.box(extents=(0.01, 0.01, 0.01),
                                transform=trimesh.transformations.translation_matrix([0, 0, 0.02]))
    trimesh.Scene([body, knob]).export(str(tmp_path / "two.glb"))
    path = tmp_path / "c.yaml"
    write_catalog(path, ObjectCatalog(objects=[CatalogObject(id="knobbed", mesh="two.glb", mass=0.1)]))
    catalog.use_catalog(path)
    info = catalog.resolve_object("knobbed")
    np.testing.assert_allclose(info.size, (0.05, 0.04, 0.04), atol=1e-6)
    assert mesh_facts(info)["faces"] == 24


def test_the_built_in_twenty_are_entries_of_the_packages_catalogue_file():
    from pydrake.common.yaml import yaml_load_typed

    parsed = yaml_load_typed(schema=ObjectCatalog, filename=str(models_dir() / "objects.yaml"))
    assert [e.id for e in parsed.objects] == [o.ycb_id for o in catalog.OBJECTS]
    for entry, info in zip(parsed.objects, catalog.OBJECTS):
        assert (entry.alias, entry.mass, tuple(entry.size)) == (info.alias, info.mass, info.size)
        assert info.model_url == f"package://haptic_drake/{entry.model}"  # taken as it is
    assert {k: tuple(v) for k, v in parsed.sets.items()} == catalog.OBJECT_SETS


def test_haptic_drake_cache_moves_the_generated_models(tmp_path, monkeypatch):
    path = _catalogue(tmp_path)
    monkeypatch.setenv("HAPTIC_DRAKE_CACHE", str(tmp_path / "cache"))
    catalog.use_catalog(path)
    model = Path(catalog.resolve_object("scan_can").model_file)
    assert model.parent.parent.parent == tmp_path / "cache"
    assert model.parent.parent.name.startswith("mine-")  # the catalogue's stem and path hash
    assert not (tmp_path / "mine_models").exists()
