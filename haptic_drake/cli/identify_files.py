"""Deprecated location: ``identify`` as functions of file names lives in the library, at
:mod:`haptic_drake.diagrams.from_files`; re-exported here."""

from haptic_drake.diagrams.from_files import *  # noqa: F401,F403
from haptic_drake.diagrams.from_files import _leave_out, pose_config_for  # noqa: F401
