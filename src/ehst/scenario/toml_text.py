"""A parsed scenario (as from ``tomllib``) written back as TOML text: the one writer, for the
scenario ``ehst identify`` writes and the tests' scenarios."""

from __future__ import annotations

import json
import re

__all__ = ["toml_text"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(name: str) -> str:
    return name if _BARE_KEY.match(name) else json.dumps(name)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (int, str)):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"no TOML for {value!r}")


def _is_table_array(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def toml_text(raw: dict, prefix: str = "") -> str:
    """``raw`` (as from ``tomllib``) as TOML: keys first, then tables, then arrays of tables;
    a component's ``parameters`` stay one inline table."""
    lines = []
    for key, value in raw.items():
        if not (isinstance(value, dict) and key != "parameters") and not _is_table_array(value):
            lines.append(f"{_key(key)} = {_value(value)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for key, value in raw.items():
        name = f"{prefix}{_key(key)}"
        if isinstance(value, dict) and key != "parameters":
            text += f"[{name}]\n" + toml_text(value, name + ".")
        elif _is_table_array(value):
            for item in value:
                text += f"[[{name}]]\n" + toml_text(item, name + ".")
    return text
