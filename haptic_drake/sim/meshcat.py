"""Meshcat, started only where Drake's network policy allows it.

``DRAKE_ALLOW_NETWORK`` that forbids Meshcat makes Drake raise a RuntimeError that reads
like a simulation failure; here it is bad input, refused before any work, with the value
that would allow it.
"""

from __future__ import annotations

import os
import sys
from typing import Any

from haptic_drake.errors import UsageError

MESHCAT_HINT = ("DRAKE_ALLOW_NETWORK={value} forbids Meshcat's network access; add meshcat "
                "(DRAKE_ALLOW_NETWORK={allow}) or unset it")


def meshcat_allowed(value: str | None) -> bool:
    """Drake's rule for ``DRAKE_ALLOW_NETWORK`` (common/network_policy.h): unset or empty
    allows everything, ``none`` nothing, otherwise a colon list of components."""
    if not value:
        return True
    return "meshcat" in value.split(":")


def start_meshcat() -> Any:
    """Start Meshcat, or refuse (bad input, before any work) when the environment forbids
    it: Drake would raise a RuntimeError that reads like a simulation failure."""
    value = os.environ.get("DRAKE_ALLOW_NETWORK")
    if not meshcat_allowed(value):
        parts = [p for p in (value or "").split(":") if p and p != "none"]
        raise UsageError("--meshcat: " + MESHCAT_HINT.format(
            value=value, allow=":".join([*parts, "meshcat"])))
    from pydrake.geometry import StartMeshcat

    meshcat = StartMeshcat()
    print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    return meshcat
