"""What one recognition run gives back, in replay or in physics."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class TrialResult:
    """One recognition run: what was grasped, what the belief did, what was decided."""

    object: str
    objects: tuple[str, ...]
    decision: int
    """Index into ``objects``, or -1 when the budget ran out first."""
    grasps: int
    poses_deg: list[float] = field(default_factory=list)
    """Hand yaw of each grasp relative to the object, degrees."""
    rows: list[int] = field(default_factory=list)
    """Database row of each grasp."""
    beliefs: list[list[float]] = field(default_factory=list)
    """The belief after each grasp (each sums to 1)."""
    object_poses: list[list[float]] = field(default_factory=list)
    """Physics only: the object's pose X_WO before each grasp, as [x, y, z] (m) and
    [roll, pitch, yaw] (deg) about W's axes."""
    wall_times_s: list[float] = field(default_factory=list)
    """Physics only: wall-clock seconds from one classifier update to the next (the first
    from the run's start): one loop cycle per grasp but the first."""
    pose_source: str | None = None
    """Where the active strategies took the object's yaw from (``touch``, ``sensor``);
    None: no pose belief ran."""
    yaw_estimate_deg: float | None = None
    """The pose belief's yaw of the decided (else the most likely) object after the last
    grasp, deg in [0, its period); None without a pose belief or for an object whose yaw
    means nothing (one yaw class)."""
    yaw_spread_deg: float | None = None
    """Circular standard deviation of that yaw (deg, modulo the period)."""
    yaw_period_deg: float | None = None
    """That object's symmetry period found from the training data (deg; 360: none)."""
    object_yaw_deg: float | None = None
    """The object's true yaw at the last grasp (deg; from the replay or the plant), for
    the yaw error; never seen by the robot."""

    @property
    def decided(self) -> bool:
        return self.decision >= 0

    @property
    def decided_object(self) -> str | None:
        return self.objects[self.decision] if self.decided else None

    @property
    def correct(self) -> bool:
        return self.decided_object == self.object

    @property
    def yaw_error_deg(self) -> float | None:
        """|estimate - true yaw| modulo the period (deg), for a correct decision with a
        yaw estimate; None otherwise."""
        if not self.correct or self.yaw_estimate_deg is None or self.object_yaw_deg is None:
            return None
        d = (self.yaw_estimate_deg - self.object_yaw_deg) % self.yaw_period_deg
        return float(min(d, self.yaw_period_deg - d))
