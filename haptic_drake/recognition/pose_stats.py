"""The yaw error of the pose belief over many trials (what ``reproduce --pose-source``
reports beside the grasps)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def error_stats(errors: Sequence[float]) -> dict[str, Any]:
    """Median, 90th percentile and count of yaw errors (deg); None for an empty set."""
    e = np.asarray([x for x in errors if x is not None], dtype=float)
    if e.size == 0:
        return {"trials": 0, "median": None, "p90": None}
    return {"trials": int(e.size), "median": round(float(np.median(e)), 4),
            "p90": round(float(np.percentile(e, 90)), 4)}


def yaw_error_summary(records: Sequence[Any], cells: Sequence[Any],
                      objects: Sequence[str]) -> dict[str, Any]:
    """Per cell label, per object (and ``all``): :func:`error_stats` of the records'
    ``yaw_error_deg`` (objects whose yaw means nothing have none and are left out)."""
    out: dict[str, Any] = {}
    for cell in cells:
        recs = [r for r in records if r.cell == cell]
        per = {o: error_stats([r.yaw_error_deg for r in recs if r.object == o])
               for o in objects}
        per = {o: s for o, s in per.items() if s["trials"]}
        per["all"] = error_stats([r.yaw_error_deg for r in recs])
        out[cell.label] = per
    return out
