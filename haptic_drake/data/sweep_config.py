"""What a sweep grasps with: the database grasp's default config, each object's own
approach for database studies (``--approach per-object``), the actions of a sweep, and
the config as the YAML a database records."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from haptic_drake.errors import HapticDrakeError, UsageError


APPROACH_CHOICES = ("policy", "per-object")
"""``policy``: the measured approach shared by every object (the default);
``per-object``: each object's own approach keyed by its id (database studies only)."""


def sweep_default_config(approach: str = "policy") -> Any:
    """The database grasp's default GraspConfig: the default scene and cycle; with
    ``approach="per-object"``, every object's own approach (``scene.approaches``)."""
    from haptic_drake.config import GraspConfig

    return with_approach(GraspConfig(), approach)


def with_approach(config: Any, approach: str) -> Any:
    """``config`` with the approach ``approach`` (one of :data:`APPROACH_CHOICES`)."""
    from haptic_drake.config import per_object_approaches

    if approach not in APPROACH_CHOICES:
        raise UsageError(f"unknown approach {approach!r}; use one of {', '.join(APPROACH_CHOICES)}")
    approaches = per_object_approaches() if approach == "per-object" else {}
    return replace(config, scene=replace(config.scene, approaches=approaches))


def default_config_yaml(objects: Sequence[str] | None = None, approach: str = "policy") -> str:
    """YAML of the physics grasp's default config (what a sweep without a config records),
    with the approaches of ``objects`` only (None: all). ``approach="per-object"``: the
    config of the databases collected with each object's own approach."""
    return physics_config_yaml(sweep_default_config(approach), objects)


def sweep_actions(config_yaml: str, objects: Sequence[str],
                  actions: Sequence[str] | None) -> tuple[str, list[str]]:
    """The physics sweep's actions: the config (YAML) with ``scene.actions`` cut down to
    the named ones in their order (None: all), and their names (what the database's
    ``actions`` records). Objects with their own approach have one action, ``per-object``.
    """
    from haptic_drake.config import GraspConfig, dump_config, load_config

    config = load_config(GraspConfig, text=config_yaml)
    own = [o for o in objects if o in config.scene.approaches]
    if own:
        if len(own) != len(objects):
            raise UsageError(
                f"objects {', '.join(own)} have their own approaches (scene.approaches) and "
                "the others not: collect them in separate databases")
        if actions is not None and list(actions) != ["per-object"]:
            raise UsageError("objects with their own approaches (--approach per-object) have "
                             "one action; drop --actions")
        return config_yaml, ["per-object"]
    if actions is None:
        return config_yaml, config.scene.action_names()
    if not actions or len(set(actions)) != len(actions):
        raise UsageError(f"--actions needs one or more distinct action names, got {list(actions)}")
    try:
        chosen = [config.scene.actions[config.scene.action_index(a)] for a in actions]
    except HapticDrakeError as e:
        raise UsageError(str(e)) from None
    config = replace(config, scene=replace(config.scene, actions=chosen))
    return dump_config(config), list(actions)


def physics_config_yaml(config: Any, objects: Sequence[str] | None) -> str:
    """A GraspConfig as the YAML a database records: its approaches cut down to the
    objects collected, so that tuning another object's approach leaves the database
    valid (what it records is exactly what its grasps used)."""
    from haptic_drake.config import dump_config

    if objects is not None:
        wanted = set(objects)
        keep = {k: v for k, v in config.scene.approaches.items() if k in wanted}
        config = replace(config, scene=replace(config.scene, approaches=keep))
    return dump_config(config)



def _physics_config(config: str | None) -> Any:
    from haptic_drake.config import GraspConfig, load_config

    return sweep_default_config() if config is None else load_config(GraspConfig, text=config)


def _config_to_yaml(config: Any, physics: bool, objects: Sequence[str]) -> str | None:
    """The config as the YAML to record; for the physics, validated (and canonical) first,
    with the approaches of ``objects`` only."""
    if config is None:
        return default_config_yaml(objects) if physics else None
    if not physics:
        if isinstance(config, str):
            return config  # a custom grasp function reads its own keys
        from haptic_drake.config import dump_config

        return dump_config(config)
    from haptic_drake.config import GraspConfig, load_config

    if isinstance(config, str):
        config = load_config(GraspConfig, text=config)
    else:
        config.validate()  # a config built in Python: NaN or a bogus plant string, say
    return physics_config_yaml(config, objects)
