"""Does an object stand on the table? The stand test of ``haptic-drake objects check``.

The object stands alone in the grasp scene (the hand waits with its open fingertips clear
above the object's top, whatever its height), started tipped about x onto its lower
edge, and must right itself. How far it is tipped is judged by its own physics: its
stability margin, ``atan(d / h)`` for a centre of mass ``h`` up and ``d`` inside the edge
it pivots on (its feet's outer edge when the scene stands it on feet, else its base's),
is how far it can tip and still fall back. A uniform 70 x 230 mm cylinder on its base has
17 deg (on the scene's feet, 8.6 deg), a cone on its tip 0. The tip is
:data:`START_TILT_DEG`, or half the margin if that is smaller, so a tall narrow object is
not pushed past what it could stand; an object with under :data:`MIN_MARGIN_DEG` does not
stand. Tall objects fall back slowly (a 300 mm cylinder takes about 1 s to right itself
from 3 deg), so the settle runs until the object rests upright, up to
:data:`SETTLE_TIME`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

START_TILT_DEG = 3.0
"""It starts this tipped (about x, resting on its lower edge), or half its stability
margin if that is smaller: standing, it rights itself (to within half the tip)."""
MIN_MARGIN_DEG = 1.0
"""An object that tips over past less than this (deg) does not stand (a cone on its tip)."""
SETTLE_TIME = 2.5
"""The longest it is left to right itself (simulated s); it stops once it rests upright."""
SETTLE_STEP = 0.1
"""How often (simulated s) the settle looks whether it rests upright yet."""
RESTING_SPEED = 0.05
"""Below this (rad/s and m/s) it is at rest."""
MAX_SETTLE_MOVE = 0.005
"""It must slide less than this (m) on the table."""
MAX_SETTLE_TILT_DEG = 1.5
"""It must end less tilted than this (deg), and than half its tip."""
HAND_CLEARANCE = 0.02
"""The hand waits with its open fingertips this far (m), plus the approach standoff,
above the object's top."""


def support_edge(scene: Any, feet_size: float) -> float:
    """The y (object frame, m) of the edge the object pivots on when tipped about x toward
    -y: its feet's outer edge if the scene stood it on feet, else its base's (a user
    mesh's ``base_radius``: 0 on a point), else its footprint's."""
    from haptic_drake.sim.scene import FOOT_PREFIX

    inspector = scene.scene_graph.model_inspector()
    feet = [inspector.GetPoseInFrame(g).translation()[1]
            for g in scene.plant.GetCollisionGeometriesForBody(scene.object_body)
            if inspector.GetName(g).split("::")[-1].startswith(FOOT_PREFIX)]
    if feet:
        return float(min(feet)) - feet_size / 2
    info = scene.object_info
    return -(info.base_radius if info.base_radius is not None else info.size[1] / 2)


def stability_margin_deg(com: Any, edge_y: float) -> float:
    """How far (deg) the object tips about x before its centre of mass passes over the
    edge it pivots on: atan(horizontal distance / height)."""
    return math.degrees(math.atan2(max(0.0, float(com[1]) - edge_y), max(float(com[2]), 1e-9)))


def settle(object_id: str) -> dict[str, Any]:
    """Stand the object on the table alone, tipped (module doc), and let it right itself:
    its centre of mass height and margin, the tip, how far it moved and how tilted it
    ended, ``ok`` and the ``problem`` (None if it stands)."""
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from haptic_drake.catalog import resolve_object
    from haptic_drake.config import FINGER_REACH, GraspConfig
    from haptic_drake.sim.scene import add_grasp_scene

    config = GraspConfig().scene
    info = resolve_object(object_id)
    # The policy welds the palm at its floor height (+ standoff): raised over the object.
    floor = max(config.policy.floor_height, info.height + FINGER_REACH + HAND_CLEARANCE)
    config = dataclasses.replace(config, policy=dataclasses.replace(config.policy, floor_height=floor))
    builder = DiagramBuilder()
    scene = add_grasp_scene(builder, object_id, config)
    com = scene.object_body.default_com()
    margin = stability_margin_deg(com, support_edge(scene, config.table.object_feet.size))
    facts = {"com_height_mm": 1000 * float(com[2]), "margin_deg": margin}
    if margin < MIN_MARGIN_DEG:
        return {**facts, "ok": False, "problem": (
            f"it does not stand: its centre of mass, {1000 * float(com[2]):.0f} mm up, is over "
            f"the edge of what it stands on (it tips over past {margin:.1f} deg; give it a stance)")}
    tip = min(START_TILT_DEG, margin / 2)
    simulator = Simulator(builder.Build())
    context = scene.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    tilt0 = math.radians(tip)
    start = RigidTransform(RollPitchYaw(tilt0, 0.0, 0.0),
                           [0.0, 0.0, info.size[1] / 2 * math.sin(tilt0) + 1e-4])
    scene.plant.SetFreeBodyPose(context, scene.object_body, start)
    limit = min(MAX_SETTLE_TILT_DEG, tip / 2)
    t = 0.0
    while t < SETTLE_TIME:
        t = min(SETTLE_TIME, t + SETTLE_STEP)
        try:
            simulator.AdvanceTo(t)
        except RuntimeError as err:
            return {**facts, "ok": False,
                    "problem": f"the settle failed: {' '.join(str(err).split())[:200]}"}
        moved, tilt, speed = _state(scene, context)
        if tilt > margin or (tilt < limit and speed < RESTING_SPEED):
            break  # fallen past its edge, or resting upright
    ok = moved < MAX_SETTLE_MOVE and tilt < limit
    problem = None if ok else (f"it does not stand: tipped {tip:.3g} deg (its margin "
                               f"{margin:.1f} deg), it ended {tilt:.1f} deg tilted, moved "
                               f"{1000 * moved:.1f} mm in {t:.1f} s (give it a stance)")
    return {**facts, "tip_deg": tip, "time_s": round(t, 3), "moved_mm": 1000 * moved,
            "tilt_deg": tilt, "ok": ok, "problem": problem}


def _state(scene: Any, context: Any) -> tuple[float, float, float]:
    """How far the object moved on the table (m), its tilt (deg) and its speed."""
    X = scene.plant.EvalBodyPoseInWorld(context, scene.object_body)
    V = scene.plant.EvalBodySpatialVelocityInWorld(context, scene.object_body)
    moved = float(np.linalg.norm(X.translation()[:2]))
    tilt = float(np.degrees(np.arccos(np.clip(X.rotation().matrix()[2, 2], -1.0, 1.0))))
    speed = max(float(np.linalg.norm(V.rotational())), float(np.linalg.norm(V.translational())))
    return moved, tilt, speed
