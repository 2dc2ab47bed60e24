"""The one config loader: a YAML file or text into any config dataclass, and back.

No ``from __future__ import annotations`` here: pydrake's YAML reads real field types.
Every problem with a file (missing, bad YAML, an unknown field, a value of the wrong
type, an impossible combination caught by a ``validate()`` method) is a
:class:`~haptic_drake.errors.ConfigError` naming the file; before any ``validate()``
rule, :func:`~haptic_drake.config_checks.check_fields` walks the whole config.
"""

from dataclasses import MISSING, fields, is_dataclass
from pathlib import Path
from typing import TypeVar

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from haptic_drake.config_checks import check_fields
from haptic_drake.errors import ConfigError

T = TypeVar("T")


def load_config(schema: "type[T]", path: "str | Path | None" = None, text: "str | None" = None) -> T:
    """Load a config from a YAML file (``path``) or string (``text``); missing keys keep
    their defaults, and the result is validated if the schema has ``validate()``.

    Raises:
        ConfigError: naming the file (or "config text") and the problem.
    """
    if path is not None:
        source = f"config file {path}"
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigError(f"{source}: no such file") from None
        except (OSError, UnicodeDecodeError) as err:
            raise ConfigError(f"{source}: cannot be read: {err}") from None
    elif text is not None:
        source = "config text"
    else:
        return schema()
    config = _parse(schema, text, source)
    try:
        check_fields(config)  # any schema, also one without validate()
        if hasattr(config, "validate"):
            config.validate()
    except ConfigError as err:
        raise ConfigError(f"{source}: {err}") from None
    return config


def _parse(schema: "type[T]", text: str, source: str) -> T:
    if not text.strip():
        return schema()  # an empty document keeps every default
    try:
        return yaml_load_typed(schema=schema, data=text, defaults=schema())
    except yaml.YAMLError as err:
        raise ConfigError(f"{source}: YAML syntax error: {_yaml_problem(err)}") from None
    except (RuntimeError, ValueError, TypeError) as err:
        # pydrake: RuntimeError for unknown fields or a wrong node kind, ValueError or
        # TypeError for a value it cannot convert.
        raise ConfigError(f"{source}: {err}") from None


def _yaml_problem(err: yaml.YAMLError) -> str:
    """One line: where in the document and what PyYAML found wrong."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or str(err)
    if mark is None:
        return " ".join(problem.split())
    context = getattr(err, "context", None)
    what = f"{context}, {problem}" if context else problem
    return f"line {mark.line + 1}, column {mark.column + 1}: {' '.join(what.split())}"


def dump_config(config) -> str:
    """The config as YAML text (stored next to results and in databases).

    A field set to None whose default is not None (``scene.table.object_feet: null``) is
    written as ``null``: pydrake's dump leaves it out, and loading the text back (as a
    sweep's workers do) would bring the default back."""
    text = yaml_dump_typed(config)
    nulls = _nulls_dropped_by_dump(config)
    if not nulls:
        return text
    data = yaml.safe_load(text)
    for path in nulls:
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = None
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)


def _nulls_dropped_by_dump(config, path: tuple = ()) -> list[tuple]:
    """Paths of the None fields of a dataclass tree whose defaults are not None."""
    found = []
    for f in fields(config) if is_dataclass(config) else ():
        value = getattr(config, f.name)
        if value is None:
            default = f.default_factory() if f.default_factory is not MISSING else f.default
            if default is not None:
                found.append((*path, f.name))
        elif is_dataclass(value):
            found += _nulls_dropped_by_dump(value, (*path, f.name))
        elif isinstance(value, dict):
            for key, item in value.items():
                found += _nulls_dropped_by_dump(item, (*path, f.name, key))
    return found
