"""Near-twin groups of the built-in objects: how the evaluation *shows* its confusions.

For display only (one confusion figure per group, readable at its size): recognition never
sees these groups, and an object of no group (a user's) is simply in none.
"""

from __future__ import annotations

from collections.abc import Sequence

NEAR_TWIN_GROUPS: dict[str, tuple[str, ...]] = {
    "balls": ("054_softball", "055_baseball", "056_tennis_ball", "057_racquetball",
              "058_golf_ball", "017_orange"),
    "cans": ("002_master_chef_can", "005_tomato_soup_can", "007_tuna_fish_can",
             "010_potted_meat_can"),
    "boxes": ("004_sugar_box", "008_pudding_box", "009_gelatin_box", "036_wood_block",
              "061_foam_brick", "077_rubiks_cube"),
    "cups": ("065-a_cups", "065-j_cups", "025_mug", "002_master_chef_can"),
}
"""Objects whose three fingertip contacts look alike (docs/evaluation.md): round things of
64-74 mm, cylinders, boxes, and the cups with the master chef can (its twin)."""


def groups_in(objects: Sequence[str]) -> dict[str, tuple[str, ...]]:
    """The groups with at least two of ``objects`` (tested objects), restricted to them."""
    present = set(objects)
    out = {}
    for name, members in NEAR_TWIN_GROUPS.items():
        kept = tuple(o for o in members if o in present)
        if len(kept) >= 2:
            out[name] = kept
    return out


def group_figure_name(group: str) -> str:
    return f"confusion_group_{group}.png"
