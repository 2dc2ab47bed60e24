"""Dask preload for the test cluster's processes: exit when the test process dies.

``dask scheduler --preload tests.support.cluster_preload`` (and ``dask worker``) run
``dask_setup`` at start; the pid to follow comes from ``HAPTIC_TEST_PARENT_PID``, so that a
killed pytest leaves no scheduler or worker behind (the fixture's ``finally`` tears them
down in every other case).
"""

from __future__ import annotations

import os

from haptic_drake.executors import exit_with_parent


def dask_setup(_server: object) -> None:
    parent = os.environ.get("HAPTIC_TEST_PARENT_PID")
    if parent:
        exit_with_parent(int(parent))
