"""Seeds of the random choices: whole numbers >= 0, kept exact end to end.

numpy's ``SeedSequence`` takes any non-negative Python int; a seed that went through a
float (a Drake vector, JSON as a double) would lose its low bits above 2**53 and two
seeds would give one run. So the systems keep seeds as Python ints (abstract
parameters), and every entry point checks them here first.
"""

from __future__ import annotations

import numpy as np

from haptic_drake.errors import UsageError


def validate_seed(seed: object, what: str = "seed") -> int:
    """``seed`` as an exact int, or one :class:`UsageError` naming ``what``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise UsageError(f"{what} must be a whole number >= 0, got {seed!r}")
    if seed < 0:
        raise UsageError(f"{what} must be >= 0, got {seed}")
    return int(seed)
