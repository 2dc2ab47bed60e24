"""What happens to the object between two grasps of the closed loop.

- ``keep``: nothing: it stays wherever the last grasp left it (the realistic case; it
  drifts, since each grasp lifts it 10-20 mm and drops it again).
- ``reset``: back to its nominal pose (on the wrist's yaw axis, yaw 0), at rest.
- ``shuffle``: put down at rest at a random offset, uniform in a disc of
  ``loop.shuffle_radius`` (5 mm) round the nominal position, and a random yaw in [0, 360) deg, as if
  a person put it back; drawn from ``(run seed, grasp number)``, so a run repeats.

``reset`` and ``shuffle`` also place the object before the first grasp (``shuffle``
shuffles it); ``keep`` starts it at its nominal pose. Placing is the world acting on
the object, not a decision of the robot: before the first grasp
:func:`~haptic_drake.sim.station.initialize` sets it in the start state; between grasps
the station's :class:`~haptic_drake.sim.placer.ObjectPlacer` carries it there with
forces while the hand waits lifted clear (a Drake system cannot set another's state).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Body
from pydrake.systems.framework import Context

from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import GraspPose
from haptic_drake.errors import ConfigError
from haptic_drake.sim.loop_config import LoopCycleConfig
from haptic_drake.sim.scene import object_pose

BETWEEN = ("keep", "reset", "shuffle")
SHUFFLE_RADIUS = LoopCycleConfig.shuffle_radius
"""Largest planar offset of a shuffled object from its nominal position (m): the default
of ``loop.shuffle_radius``, which a station uses."""


def validate_between(name: str) -> None:
    if name not in BETWEEN:
        raise ConfigError(f"unknown --between {name!r}; choose one of {', '.join(BETWEEN)}")


def grasp_config_for(config: GraspConfig, between: str) -> GraspConfig:
    """``config`` for a run with ``between``: for ``keep``, without the object feet.

    The feet (``scene.table.object_feet``) stand a rigid object on three small patches
    by filtering its own geometry against the table, which holds only while it stands
    upright on them. ``reset`` and ``shuffle`` always put it back upright; under ``keep``
    a grasp may tip it onto an edge or its side, and its own geometry would then pass
    through the table (the potted meat can ended upside down inside it, held up by
    its feet). So ``keep``'s objects rest on their own geometry, as a real one does:
    slower steps, contacts within 1.1 mm / 1.3 deg of the feet's (docs/closed_loop.md).
    A :class:`~haptic_drake.sim.station.GraspStation` applies it (and ``loop_for``) for
    its ``between``, so ``identify --physics`` and a loop built by hand get the same.
    """
    validate_between(between)
    if between != "keep" or config.scene.table.object_feet is None:
        return config
    table = replace(config.scene.table, object_feet=None)
    return replace(config, scene=replace(config.scene, table=table))


def placement(between: str, seed: int, grasp: int,
              radius: float = SHUFFLE_RADIUS) -> GraspPose | None:
    """Where to put the object before grasp number ``grasp`` (0 = the first), as the
    object fields of a :class:`GraspPose`; None: leave it where it is."""
    validate_between(between)
    if between == "keep":
        return GraspPose(0.0) if grasp == 0 else None
    if between == "reset":
        return GraspPose(0.0)
    rng = np.random.default_rng([int(seed), int(grasp), 5])
    r, angle, yaw = radius * math.sqrt(rng.random()), 2 * math.pi * rng.random(), 360 * rng.random()
    return GraspPose(0.0, object_dx=r * math.cos(angle), object_dy=r * math.sin(angle),
                     object_yaw_deg=yaw)


def place_object(plant: MultibodyPlant, plant_context: Context, body: Body,
                 pose: GraspPose) -> None:
    """Put the object down at ``pose`` (its object fields), at rest."""
    plant.SetFreeBodyPose(
        plant_context, body, object_pose(pose.object_dx, pose.object_dy, pose.object_yaw_deg)
    )
    plant.SetFreeBodySpatialVelocity(plant_context, body, SpatialVelocity.Zero())
