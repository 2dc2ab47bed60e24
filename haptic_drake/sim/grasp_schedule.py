"""What the hand is told at each moment of one grasp cycle (pure functions of the cycle
time: :func:`grip_setpoint`, :func:`wrist_setpoint`, :func:`cycle_setpoints`) and which
approach each action of a scene has (:class:`ActionPlan`): shared by the database grasp's
:class:`~haptic_drake.sim.grasp.GraspSequencer` and the closed loop's
:class:`~haptic_drake.sim.cycle.GraspCycler`, and importable from
:mod:`haptic_drake.sim.grasp` too.
"""

from __future__ import annotations

import math

import numpy as np

from haptic_drake.config import (
    ApproachConfig,
    ApproachPolicy,
    GraspAction,
    GraspConfig,
    GraspCycleConfig,
)
from haptic_drake.errors import ConfigError
from haptic_drake.sim.scene import GraspScene


def smoothstep(s: float) -> tuple[float, float]:
    """(value, d value / d s) of the cubic smoothstep on [0, 1]."""
    s = min(max(float(s), 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s)


def grip_setpoint(tau: float, cycle: GraspCycleConfig, approach: ApproachConfig) -> np.ndarray:
    """Grip command (4) at cycle time ``tau``: closed from close_start to the read."""
    closing = cycle.close_start <= tau < cycle.read_time
    motor = math.radians(cycle.grip_closed_deg) if closing else 0.0
    return np.array([motor, motor, motor, math.radians(approach.spread_deg)])


def close_together(tau: float, cycle: GraspCycleConfig, grip: np.ndarray, speed: float,
                   step: float) -> np.ndarray:
    """The grip command ``tau`` s into a grasp cycle, with its close (a step to closed)
    made a ramp at the motors' full ``speed`` (rad/s) that leads by two plant ``step``s:
    a finger that starts from open moves exactly as on the step (its motor slews at
    full speed either way), one still opening from the last grasp (after the gentle
    release F3 can be 0.1 rad from open at the close) joins the others instead of
    leading them and pushing the object alone."""
    if not cycle.close_start <= tau < cycle.read_time:
        return grip
    ramp = speed * (tau - cycle.close_start + 2.0 * step)
    out = grip.copy()
    out[:3] = np.minimum(grip[:3], ramp)
    return out


def wrist_setpoint(
    tau: float, cycle: GraspCycleConfig, approach: ApproachConfig, yaw: float,
    offset: float = 0.0,
) -> np.ndarray:
    """Wrist desired state (yaw, approach, their rates) at cycle time ``tau``; ``offset``
    (m along the approach axis) shifts the whole cycle: the measured approach height
    (:func:`approach_offset`)."""
    t_retreat = cycle.read_time + cycle.release_time
    if tau < t_retreat:
        s, ds = smoothstep(tau / cycle.approach_time)
        slide, rate = approach.standoff * s, approach.standoff * ds / cycle.approach_time
    else:
        s, ds = smoothstep((tau - t_retreat) / cycle.retreat_time)
        slide, rate = approach.standoff * (1.0 - s), -approach.standoff * ds / cycle.retreat_time
    return np.array([yaw, offset + slide, 0.0, rate])


def cycle_setpoints(
    tau: float, cycle: GraspCycleConfig, approach: ApproachConfig, yaw: float,
    offset: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Grip command and wrist desired state at cycle time ``tau``: the whole schedule."""
    return grip_setpoint(tau, cycle, approach), wrist_setpoint(tau, cycle, approach, yaw, offset)


def approach_offset(policy: ApproachPolicy, action: GraspAction, measured_top: float) -> float:
    """The wrist offset along the (downward) approach axis that puts the palm surface at
    the policy's height for ``measured_top``, from the floor height the palm is welded at
    (negative: higher)."""
    return policy.floor_height - policy.palm_height(action, measured_top)


class ActionPlan:
    """The approach of each action of a scene: the measured policy's (one per action,
    spread from the action, height from the measured top) or an object's own (one action,
    no offset). Shared by the GraspSequencer and the GraspCycler."""

    def __init__(self, approach: ApproachConfig, policy: ApproachPolicy | None = None,
                 actions: list[GraspAction] | None = None):
        self.policy, self.actions = policy, list(actions or [])
        self.measured = policy is not None
        self.approaches = ([policy.approach(a) for a in self.actions] if self.measured
                           else [approach])

    @classmethod
    def of(cls, scene: GraspScene, config: GraspConfig) -> ActionPlan:
        if scene.measured:
            return cls(scene.approach, config.scene.policy, config.scene.actions)
        return cls(scene.approach)

    def __len__(self) -> int:
        return len(self.approaches)

    def index(self, action: float) -> int:
        """The action index a ``grasp_action`` value or a pose names (checked)."""
        k = int(round(float(action)))
        if not 0 <= k < len(self.approaches):
            what = (f"{len(self.approaches)} actions" if self.measured
                    else "one action (the object's own approach)")
            raise ConfigError(f"action index {action!r} out of range: the scene has {what}")
        return k

    def wrist_for_palm(self, k: int, palm_height: float) -> float:
        """The wrist's approach position (m) that puts action ``k``'s palm surface at
        ``palm_height`` (m above the support; the measured policy only)."""
        return self.policy.floor_height + self.approaches[k].standoff - float(palm_height)

    def offset(self, k: int, measured_top: float) -> float:
        """Wrist offset of action ``k`` for ``measured_top`` (0 for an object's own)."""
        if not self.measured:
            return 0.0
        return approach_offset(self.policy, self.actions[k], measured_top)
