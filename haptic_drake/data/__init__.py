"""Recorded grasps: pose sets, the grasp database format, its provenance, and the sweep.

``database`` is the ``.npz`` file (container, save, checks, CSV), ``database_load`` reads
it, ``database_summary`` is what ``db info`` says of it;
``provenance`` what a file records about how it was made; ``sweep`` the resumable
parallel sweep that writes it; ``poses`` the pose sets it runs.
"""

from haptic_drake.data.database import (
    CSV_COLUMNS,
    FORMAT_VERSION,
    GraspDatabase,
    GraspDatabaseError,
)
from haptic_drake.data.database_load import load
from haptic_drake.data.poses import PoseSet, PoseSetError, parse_pose_set
from haptic_drake.data.sweep import (
    DEFAULT_CHUNK_SIZE,
    ChunkResult,
    GraspFunctionError,
    GraspSetupError,
    ResumeError,
    SweepError,
    collect,
    drake_grasp,
    parts_dir,
    run_chunk,
)

__all__ = [
    "CSV_COLUMNS", "ChunkResult", "DEFAULT_CHUNK_SIZE", "FORMAT_VERSION", "GraspDatabase",
    "GraspDatabaseError", "GraspFunctionError", "GraspSetupError", "PoseSet", "PoseSetError",
    "ResumeError", "SweepError", "collect", "drake_grasp", "load", "parse_pose_set",
    "parts_dir", "run_chunk",
]
