"""The checks every config gets whatever its own rules: one walk over its dataclass tree.

Why a walk and not more ``validate()`` rules: a YAML ``.nan`` passes every rule written as
``if x <= 0: raise`` (NaN compares false) and ``.inf`` passes every ``x > 0``, so NaN
reached the simulator as a raw Drake failure or a database of ``sim_failure`` grasps; and a
misspelt Drake enum string (``contact_model: bogus``) was caught only when the plant was
built, mid-run. Walking the tree once, before any ``validate()`` rule, catches both in
every config (new fields included) and names the dotted field.

What a field allows is declared where it is defined: :func:`choice` and
:func:`infinite_ok` give a dataclass field its metadata; :func:`register_choices` does the
same for a field of a class that cannot carry metadata (Drake's ``MultibodyPlantConfig``,
whose C++ fields pydrake lists in ``__fields__``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from haptic_drake.errors import ConfigError

_CHOICES = "choices"
_LABEL = "label"
_NOTE = "note"
_INFINITE = "infinite_ok"

_REGISTERED: dict[tuple[type, str], dict[str, Any]] = {}


def choice(default: str, choices: tuple[str, ...], label: str | None = None) -> Any:
    """A string field that must be one of ``choices`` (``label`` names it in the error)."""
    meta: dict[str, Any] = {_CHOICES: tuple(choices)}
    if label is not None:
        meta[_LABEL] = label
    return dataclasses.field(default=default, metadata=meta)


def infinite_ok(default: float) -> Any:
    """A float field for which ``.inf`` means something (a rigid table); NaN never does."""
    return dataclasses.field(default=default, metadata={_INFINITE: True})


def register_choices(cls: type, name: str, choices: tuple[str, ...],
                     note: str | None = None) -> None:
    """Declare the values of field ``name`` of a class that has no dataclass metadata;
    ``note`` says why a value the class itself accepts is left out."""
    _REGISTERED[(cls, name)] = {_CHOICES: tuple(choices), **({_NOTE: note} if note else {})}


def check_fields(config: Any, prefix: str = "") -> None:
    """Every float finite (or ``+inf`` where declared) and every declared choice one of its
    values, in ``config`` and everything it holds.

    Raises:
        ConfigError: naming the first bad field by its dotted path (``prefix`` first).
    """
    _check(config, prefix, {})


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _check(value: Any, path: str, meta: Mapping[str, Any]) -> None:
    if isinstance(value, bool) or value is None:
        return
    if isinstance(value, float):
        _check_float(value, path, meta)
    elif isinstance(value, str):
        _check_choice(value, path, meta)
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            _check(getattr(value, f.name), _join(path, f.name), f.metadata)
    elif hasattr(type(value), "__fields__"):  # a pydrake binding of a C++ config struct
        for f in type(value).__fields__:
            _check(getattr(value, f.name), _join(path, f.name),
                   _REGISTERED.get((type(value), f.name), {}))
    elif isinstance(value, Mapping):
        for key, item in value.items():
            _check(item, _join(path, str(key)), {})
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _check(item, f"{path}[{i}]", {})


def _check_float(value: float, path: str, meta: Mapping[str, Any]) -> None:
    if math.isfinite(value) or (value == math.inf and meta.get(_INFINITE)):
        return
    allowed = "a finite number or .inf" if meta.get(_INFINITE) else "a finite number"
    raise ConfigError(f"{path} must be {allowed}, got {value}")


def _check_choice(value: str, path: str, meta: Mapping[str, Any]) -> None:
    choices = meta.get(_CHOICES)
    if choices is None or value in choices:
        return
    label = meta.get(_LABEL, path.rsplit(".", 1)[-1])
    note = f" ({meta[_NOTE]})" if _NOTE in meta else ""
    raise ConfigError(
        f"{path}: unknown {label} {value!r}; choose one of {', '.join(choices)}{note}"
    )
