"""A fast, deterministic stand-in for the physics grasp: a test double, not part of the package.

``synthetic_grasp`` has the grasp-function signature of :mod:`haptic_drake.data.sweep`, so
sweeps, resume, executors and the CLI can be tested in milliseconds per grasp. It is
top-level in an importable module (``tests`` is a package at the repository root), so
spawned worker processes and Dask workers can unpickle it. From a source checkout:

    haptic-drake collect --objects mug --poses ring:12 --out /tmp/dry.npz \\
        --grasp-fn tests.support.synthetic:synthetic_grasp
"""

from __future__ import annotations

import functools
import hashlib
import math
import time
from typing import Any

import numpy as np

from haptic_drake.catalog import resolve_object
from haptic_drake.failures import SimulationFailure
from haptic_drake.contact_types import (
    FINGER_NAMES,
    FingerContacts,
    GraspOutcome,
    GraspPose,
)


@functools.lru_cache(maxsize=16)
def _options(config_yaml: str | None) -> tuple[float, tuple[float, ...], float]:
    data: Any = None
    if config_yaml:
        from pydrake.common.yaml import yaml_load_data

        data = yaml_load_data(config_yaml)
    data = data if isinstance(data, dict) else {}
    fraction = float(data.get("synthetic_no_contact_fraction", 0.05))
    fail_yaws = tuple(float(y) for y in data.get("synthetic_fail_yaws", []) or [])
    return fraction, fail_yaws, float(data.get("synthetic_delay_s", 0.0))


def _rot_z(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def synthetic_grasp(object_id: str, pose: GraspPose, config_yaml: str | None) -> GraspOutcome:
    """Contacts on the ellipsoid inscribed in the object's bounding box, seen from the hand.

    Config YAML keys (all optional): ``synthetic_no_contact_fraction`` (default 0.05) of
    grasps lose one finger (picked by a hash of object and pose, so identical in every
    process); a grasp whose yaw is in ``synthetic_fail_yaws`` raises SimulationFailure, to
    exercise the failure path; ``synthetic_delay_s`` (default 0) sleeps that long per grasp,
    so that a test can act in the middle of a sweep (kill a worker).
    """
    fraction, fail_yaws, delay = _options(config_yaml)
    if delay > 0:
        time.sleep(delay)
    if any(abs(pose.yaw_deg - y) < 1e-9 for y in fail_yaws):
        raise SimulationFailure(f"synthetic simulation failure at yaw {pose.yaw_deg} deg")
    info = resolve_object(object_id)
    semi = np.array(info.size) / 2.0
    centre_O = np.array([0.0, 0.0, info.height / 2.0])
    R_PO = _rot_z(pose.object_yaw_deg - pose.yaw_deg)
    p_PO = _rot_z(-pose.yaw_deg) @ np.array([pose.object_dx, pose.object_dy, 0.0])
    p_PO = p_PO + np.array([0.0, 0.0, 0.12])
    position, normal = np.zeros((3, 3)), np.zeros((3, 3))
    for f, azimuth in enumerate((150.0, 210.0, 0.0)):  # F1, F2 side by side; F3 opposite
        d_O = R_PO.T @ (_rot_z(azimuth) @ np.array([1.0, 0.0, 0.0]))
        q_O = centre_O + d_O / math.sqrt(float(np.sum((d_O / semi) ** 2)))
        n_O = (q_O - centre_O) / semi**2
        position[f] = R_PO @ q_O + p_PO
        normal[f] = R_PO @ (n_O / np.linalg.norm(n_O))
    phase = math.radians(pose.yaw_deg)
    force = np.array(
        [1.0 + 0.5 * (1.0 + math.sin(phase + 2.0 * math.pi * f / 3.0)) for f in range(3)]
    )
    valid = np.ones(3, dtype=bool)
    digest = hashlib.sha256(
        repr(
            (object_id, pose.yaw_deg, pose.object_dx, pose.object_dy, pose.object_yaw_deg)
        ).encode()
    ).digest()
    status, reason = "ok", ""
    if int.from_bytes(digest[:8], "big") / 2.0**64 < fraction:
        lost = digest[8] % 3
        valid[lost], position[lost], normal[lost], force[lost] = False, np.nan, np.nan, 0.0
        status, reason = "no_contact", f"{FINGER_NAMES[lost]} does not touch the object"
    X_PO = np.eye(4)
    X_PO[:3, :3], X_PO[:3, 3] = R_PO, p_PO
    return GraspOutcome(
        object_id, pose, FingerContacts(position, normal, force, valid), status, reason, X_PO
    )
