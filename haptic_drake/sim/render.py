"""A picture of a grasp, headless: the hand and the object at the read, with each
finger's contact point and the object's normal there drawn on top.

Drake's ``RenderEngineVtk`` renders offscreen (no GPU, no display needed); the contact
markers are projected with the camera's own intrinsics and drawn with matplotlib (Agg),
so they stay visible when a finger hides the contact. The scene is rebuilt here for the
picture only (its own diagram, nothing added to the simulated one), and posed from the
plant positions the simulation had at the read.

Ctrl-C is held while the picture is made (:mod:`haptic_drake.interrupts`) and raised
before the file is written: trimesh, which the OBJ reader loads, swallows a
KeyboardInterrupt in its import guards, and an interrupted render must stop with no
picture, never finish as if nothing happened. The PNG is written atomically.
"""

from __future__ import annotations

import io
import math
import tempfile
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    GeometryInstance,
    LightParameter,
    MakeRenderEngineVtk,
    Mesh,
    RenderCameraCore,
    RenderEngineVtkParams,
    Role,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import FINGER_NAMES, FingerContacts
from haptic_drake.errors import OutputPathError
from haptic_drake.fileio import atomic_write_bytes
from haptic_drake.interrupts import interrupts_held
from haptic_drake.sim.scene import GraspScene, add_grasp_scene

FINGER_COLOURS = ("#1f77b4", "#2ca02c", "#ff7f0e")
NORMAL_LENGTH = 0.03
PNG_KEY = "haptic-drake grasp"
"""The PNG text chunk that records what the picture shows (:func:`picture_record`)."""


def picture_record(object_name: str, contacts: FingerContacts, title: str | None) -> str:
    """What a picture shows, as JSON in its PNG text (object, title, the contacts as
    ``grasp --json`` prints them): a committed picture can be checked against a fresh
    run of its command instead of going stale unseen."""
    import json

    return json.dumps({"object": object_name, "title": title, "fingers": contacts.to_json()},
                      sort_keys=True)
"""Drawn length of a contact normal (m)."""
LIGHTS = [
    LightParameter(type="directional", frame="world", direction=[-0.3, 0.4, -1.0], intensity=0.8),
    LightParameter(type="directional", frame="camera", direction=[0.0, 0.0, 1.0], intensity=0.6),
]
"""Sun from above plus a headlight (VTK's default, the headlight alone, leaves the table black)."""


def look_at(eye: np.ndarray, target: np.ndarray) -> RigidTransform:
    """Camera pose X_WC looking from ``eye`` at ``target`` with W +z up in the image
    (Drake camera frame: +z out of the lens, +x right, +y down)."""
    z = target - eye
    z = z / np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x = x / np.linalg.norm(x)
    return RigidTransform(RotationMatrix(np.column_stack([x, np.cross(z, x), z])), eye)


def _with_normals(path: Path, folder: Path) -> Path:
    """A copy of an OBJ with vertex normals (VTK refuses OBJs without them)."""
    from haptic_drake.assets.ycb.obj_io import read_obj  # trimesh: only under interrupts_held

    out = folder / path.name
    out.write_text(read_obj(path).export(file_type="obj", include_normals=True))
    return out


def _renderable(scene: GraspScene, folder: Path) -> None:
    """Swap every perception mesh whose OBJ has no normals for a copy that has them."""
    sg, source = scene.scene_graph, scene.plant.get_source_id()
    inspector = sg.model_inspector()
    for gid in inspector.GetAllGeometryIds(Role.kPerception):
        shape = inspector.GetShape(gid)
        if not isinstance(shape, Mesh) or shape.extension() != ".obj":
            continue
        path = Path(shape.source().path())
        if any(line.startswith("vn ") for line in path.read_text().splitlines()):
            continue
        props = inspector.GetPerceptionProperties(gid)
        frame, X_FG = inspector.GetFrameId(gid), inspector.GetPoseInFrame(gid)
        sg.RemoveRole(source, gid, Role.kPerception)
        instance = GeometryInstance(X_FG, Mesh(str(_with_normals(path, folder)), shape.scale3()),
                                    inspector.GetName(gid) + "_render")
        instance.set_perception_properties(props)
        sg.RegisterGeometry(source, frame, instance)


def render_grasp(
    object_name: str, positions: np.ndarray, contacts: FingerContacts, path: str | Path,
    config: GraspConfig | None = None, size: tuple[int, int] = (800, 600),
    title: str | None = None, azimuth_deg: float = -20.0, elevation_deg: float = 18.0,
    planar: bool = False,
) -> Path:
    """Render the grasp scene of ``object_name`` posed at plant ``positions`` (as the
    simulation's plant had them at the read; same ``config`` and ``planar``, the following
    wrist's x/y servos of ``keep``) to a PNG at ``path``, with ``contacts`` (palm frame)
    drawn. The camera turns with the hand yaw, ``azimuth_deg`` from the hand's F1 -> F2
    axis, so that all three fingers show."""
    path = Path(path)
    if not path.parent.is_dir():
        raise OutputPathError(f"--render {path}: no such folder {path.parent}")
    with interrupts_held() as check:
        png = _picture(object_name, positions, contacts, config, size, title, azimuth_deg,
                       elevation_deg, planar, check)
        check()
    atomic_write_bytes(path, png)
    return path


def _picture(object_name: str, positions: np.ndarray, contacts: FingerContacts,
             config: GraspConfig | None, size: tuple[int, int], title: str | None,
             azimuth_deg: float, elevation_deg: float, planar: bool, check) -> bytes:
    """The PNG bytes of :func:`render_grasp`; ``check()`` raises a held Ctrl-C."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    check()
    config = config or GraspConfig()
    width, height = size
    builder = DiagramBuilder()
    scene = add_grasp_scene(builder, object_name, config.scene, planar=planar)
    plant = scene.plant
    positions = np.asarray(positions, dtype=float)
    if positions.shape != (plant.num_positions(),):
        wrist = "with" if planar else "without"
        raise ValueError(f"render: {positions.size} plant positions given, but the scene of "
                         f"{object_name} {wrist} the following wrist (planar={planar}) has "
                         f"{plant.num_positions()}")
    with tempfile.TemporaryDirectory() as folder:
        _renderable(scene, Path(folder))
        check()
        scene.scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams(lights=LIGHTS)))
        diagram, sensor, info = _camera_diagram(builder, scene, width, height)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, positions)

    X_WP = plant.EvalBodyPoseInWorld(plant_context, scene.palm)
    X_WO = plant.EvalBodyPoseInWorld(plant_context, scene.object_body)
    target = X_WO.translation() + [0.0, 0.0, 0.5 * scene.object_info.height]
    azimuth = scene.yaw_joint.get_angle(plant_context) + math.radians(azimuth_deg)
    el = math.radians(elevation_deg)
    eye = target + 0.5 * np.array([math.cos(el) * math.cos(azimuth),
                                   math.cos(el) * math.sin(azimuth), math.sin(el)])
    X_WC = look_at(eye, target)
    sensor_context = sensor.GetMyMutableContextFromRoot(context)
    sensor.SetX_PB(sensor_context, X_WC)
    image = np.asarray(sensor.color_image_output_port().Eval(sensor_context).data)[:, :, :3]
    check()

    fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image)
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    ax.axis("off")
    X_CW = X_WC.inverse()

    def pixel(p_W: np.ndarray) -> np.ndarray:
        p_C = X_CW.multiply(p_W)
        return np.array([info.focal_x() * p_C[0] / p_C[2] + info.center_x(),
                         info.focal_y() * p_C[1] / p_C[2] + info.center_y()])

    for i, name in enumerate(FINGER_NAMES):
        if not contacts.valid[i]:
            continue
        p_W = X_WP.multiply(contacts.position[i])
        n_W = X_WP.rotation().multiply(contacts.normal[i])
        a, b = pixel(p_W), pixel(p_W + NORMAL_LENGTH * n_W)
        colour = FINGER_COLOURS[i]
        ax.annotate("", xy=b, xytext=a,
                    arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2.5, "mutation_scale": 18})
        ax.plot(*a, "o", color=colour, ms=9, mec="white", mew=1.5)
        ax.text(*(b + (b - a) * 0.25), f"{name} {contacts.force[i]:.1f} N", color=colour,
                fontsize=11, fontweight="bold", ha="center", va="center",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75})
    if title:
        ax.text(10, 22, title, fontsize=12, color="black",
                bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": "none", "alpha": 0.8})
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={PNG_KEY: picture_record(
        object_name, contacts, title)})
    plt.close(fig)
    return buf.getvalue()


def _camera_diagram(builder: DiagramBuilder, scene: GraspScene, width: int, height: int):
    info = CameraInfo(width, height, math.radians(40.0))
    core = RenderCameraCore("vtk", info, ClippingRange(0.01, 5.0), RigidTransform())
    sensor = builder.AddNamedSystem("camera", RgbdSensor(
        scene.scene_graph.world_frame_id(), RigidTransform(),
        ColorRenderCamera(core, False), DepthRenderCamera(core, DepthRange(0.02, 4.0)),
    ))
    builder.Connect(scene.scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return builder.Build(), sensor, info

