"""What one recognition run gives back, in replay or in physics."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class TrialResult:
    """One recognition run: what was grasped, what the belief did, what was decided."""

    object: str
    objects: tuple[str, ...]
    decision: int
    """Index into ``objects``, -1 when the budget ran out first, or -2 "unknown" (the reject
    option, :mod:`haptic_drake.recognition.open_set`)."""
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
    actions: list[int] = field(default_factory=list)
    """Action index of each grasp (all 0 with one action)."""
    grasps_ignored: int = 0
    """Grasps with fewer than two valid fingers: no evidence, the belief left unchanged
    (the classifier's ``grasps_ignored``)."""
    fingers: list[int] = field(default_factory=list)
    """Physics only: how many fingers touched the object at each grasp's read (valid
    contacts, 0-3)."""
    wall_times_s: list[float] = field(default_factory=list)
    """Physics only: wall-clock seconds from one classifier update to the next (the first
    from the run's start): one loop cycle per grasp but the first."""
    unknown_beliefs: list[float] = field(default_factory=list)
    """P(unknown) after each grasp (zeros without the reject option)."""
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
    truth: str | None = None
    """The object a decision counts as correct for when it is not ``object`` itself (a
    scan of the sugar box replayed against the procedural one: ``004_sugar_box``; the
    ``--truth`` of ``identify``); None: ``object``. Scoring only: the run never sees it."""

    @property
    def decided(self) -> bool:
        """A decision was made: an object or "unknown" (False: the budget ran out)."""
        return self.decision != -1

    @property
    def unknown(self) -> bool:
        """The decision is "unknown" (none of the known objects)."""
        return self.decision == -2

    @property
    def decided_object(self) -> str | None:
        return self.objects[self.decision] if self.decision >= 0 else None

    @property
    def expected(self) -> str:
        """What a correct decision names: ``truth`` if given, else the object grasped."""
        return self.truth or self.object

    @property
    def correct(self) -> bool:
        """The expected object named, or "unknown" for one the training lacks."""
        if self.unknown:
            return self.expected not in self.objects
        return self.decided_object == self.expected

    @property
    def yaw_error_deg(self) -> float | None:
        """|estimate - true yaw| modulo the period (deg), for a correct decision with a
        yaw estimate; None otherwise."""
        if not self.correct or self.yaw_estimate_deg is None or self.object_yaw_deg is None:
            return None
        d = (self.yaw_estimate_deg - self.object_yaw_deg) % self.yaw_period_deg
        return float(min(d, self.yaw_period_deg - d))
