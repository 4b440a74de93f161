"""What every profile shares: typed settings fields, TOML reading, validation and --set."""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Iterable
from dataclasses import field
from importlib import resources
from pathlib import Path
from typing import Any

#: The processes a profile can be for: filament, powder bed, resin.
PROCESSES = ("fdm", "sls", "msla")

__all__ = ["PROCESSES", "ProfileError", "build_profile", "build_section", "builtin_profiles",
           "check_value", "is_builtin", "override", "parse_overrides", "profile_process",
           "read_profile_data", "section_values", "setting", "unit_of", "describe_overrides"]


class ProfileError(Exception):
    """A profile or override is invalid; the message names the file and key."""


def setting(default: Any, doc: str, lo: float | None = None, hi: float | None = None,
            above: float | None = None, choices: tuple[str, ...] | None = None) -> Any:
    """A settings field: its default, what it means, and the range or choices it takes."""
    meta = {"doc": doc, "min": lo, "max": hi, "above": above, "choices": choices}
    return field(default=default, metadata=meta)


def check_value(where: str, f: dataclasses.Field, value: Any) -> Any:
    """Validate one value against its field's type and range; return it converted."""
    # Annotations are strings here (postponed evaluation); every setting is one of four.
    kind = {"float": float, "int": int, "bool": bool, "str": str}[str(f.type)]
    if kind is bool:
        if not isinstance(value, bool):
            raise ProfileError(f"{where}: expected true or false (got {value!r})")
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ProfileError(f"{where}: expected an integer (got {value!r})")
    elif kind is float:
        if (isinstance(value, bool) or not isinstance(value, int | float)
                or not math.isfinite(value)):
            raise ProfileError(f"{where}: expected a number (got {value!r})")
        value = float(value)
    elif kind is str and not isinstance(value, str):
        raise ProfileError(f"{where}: expected a string (got {value!r})")
    m = f.metadata
    if m.get("min") is not None and value < m["min"]:
        raise ProfileError(f"{where}: must be at least {m['min']:g} (got {value!r})")
    if m.get("max") is not None and value > m["max"]:
        raise ProfileError(f"{where}: must be at most {m['max']:g} (got {value!r})")
    if m.get("above") is not None and value <= m["above"]:
        raise ProfileError(f"{where}: must be above {m['above']:g} (got {value!r})")
    if m.get("choices") and value not in m["choices"]:
        raise ProfileError(f"{where}: must be one of {', '.join(m['choices'])} (got {value!r})")
    return value


def build_section(source: str, sec: str, data: Any, base: Any) -> Any:
    """``base`` (a settings dataclass) with the TOML table ``data`` of section ``sec`` applied.

    Every key is checked against the field's type and range from its metadata; the
    errors name ``source``, the section and the key.
    """
    cls = type(base)
    if not isinstance(data, dict):
        raise ProfileError(f"{source} [{sec}]: expected a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    changes = {}
    for key, value in data.items():
        if key not in fields:
            raise ProfileError(f"{source} [{sec}] {key}: unknown key "
                               f"(expected one of: {', '.join(fields)})")
        changes[key] = check_value(f"{source} [{sec}] {key}", fields[key], value)
    return dataclasses.replace(base, **changes)


def builtin_profiles() -> dict[str, str]:
    """Names of the built-in profiles mapped to their machine's name and process.

    For example ``{"prusa-mk3s": "Original Prusa i3 MK3S (fdm)"}``.
    """
    out = {}
    for entry in sorted(resources.files("profiles").iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            machine = str(data.get("machine", {}).get("name", ""))
            out[entry.name[:-5]] = f"{machine} ({data.get('process', 'fdm')})"
    return out


#: How the source of a built-in profile starts.
BUILTIN = "profiles/"


def is_builtin(source: str) -> bool:
    """Whether ``source`` (as :func:`read_profile_data` names it) is a built-in profile."""
    name = source[len(BUILTIN):].removesuffix(".toml")
    return source.startswith(BUILTIN) and name in builtin_profiles()


def read_profile_data(name_or_path: str) -> tuple[dict[str, Any], str]:
    """The parsed TOML of a built-in profile (by name) or a file (by path), and its source.

    The top-level ``process`` key (``fdm`` when absent) says which pipeline reads it.
    """
    path = Path(name_or_path)
    if name_or_path.endswith(".toml") or path.exists():
        if not path.is_file():
            raise ProfileError(f"{name_or_path}: no such profile file")
        text, source = path.read_text(encoding="utf-8"), str(path)
    else:
        res = resources.files("profiles") / f"{name_or_path}.toml"
        if not res.is_file():
            known = ", ".join(builtin_profiles())
            raise ProfileError(f"unknown profile {name_or_path!r} (built-in: {known})")
        text, source = res.read_text(encoding="utf-8"), f"{BUILTIN}{name_or_path}.toml"
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"{source}: {exc}") from None


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word is a string


def parse_overrides(overrides: list[str], keys: Iterable[str]) -> dict[str, dict[str, Any]]:
    """``--set key=value`` items as ``{section: {name: value}}``.

    ``keys`` are the profile's ``section.name`` keys; an item's key is one of
    them, or a name only one section has. Values are read as TOML, a bare word
    as a string.
    """
    by_key: dict[str, list[str]] = {}
    for full in keys:
        by_key.setdefault(full.split(".", 1)[1], []).append(full)
    data: dict[str, dict[str, Any]] = {}
    for item in overrides:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ProfileError(f"--set {item}: expected KEY=VALUE")
        if "." not in key:
            matches = by_key.get(key, [])
            if len(matches) != 1:
                hint = "ambiguous, use one of " + ", ".join(matches) if matches else "unknown key"
                raise ProfileError(f"--set {key}: {hint}")
            key = matches[0]
        sec, _, name = key.partition(".")
        data.setdefault(sec, {})[name] = _parse_value(text.strip())
    return data




def profile_process(data: dict[str, Any], source: str) -> str:
    """The top-level ``process`` of parsed profile ``data`` (``fdm`` when absent)."""
    process = data.get("process", "fdm")
    if process not in PROCESSES:
        raise ProfileError(f"{source} process: must be one of {', '.join(PROCESSES)} "
                           f"(got {process!r})")
    return str(process)


def section_values(profile: Any, sections: Iterable[str]) -> dict[str, Any]:
    """Every setting of ``profile``'s ``sections`` as ``{"section.key": value}``."""
    out: dict[str, Any] = {}
    for sec in sections:
        for f in dataclasses.fields(getattr(profile, sec)):
            out[f"{sec}.{f.name}"] = getattr(getattr(profile, sec), f.name)
    return out


def build_profile(data: dict[str, Any], source: str, base: Any, sections: Iterable[str],
                  unknown: str = "unknown section") -> Any:
    """``base`` (a profile dataclass) with parsed TOML ``data`` applied, section by section.

    ``name`` is the profile's name, ``process`` is skipped (the caller checked
    it); any other top-level key must be one of ``sections``, or the error says
    ``unknown`` and lists them.
    """
    sections = tuple(sections)
    changes: dict[str, Any] = {}
    for sec, body in data.items():
        if sec == "process":
            continue
        if sec == "name":
            if not isinstance(body, str):
                raise ProfileError(f"{source} name: expected a string")
            changes["name"] = body
            continue
        if sec not in sections:
            raise ProfileError(f"{source} [{sec}]: {unknown} "
                               f"(expected one of: {', '.join(sections)})")
        changes[sec] = build_section(source, sec, body, getattr(base, sec))
    return dataclasses.replace(base, **changes)


def override(profile: Any, overrides: list[str], sections: Iterable[str],
             unknown: str = "unknown section") -> Any:
    """``profile`` with ``--set key=value`` items applied (not yet validated as a whole)."""
    sections = tuple(sections)
    data = parse_overrides(overrides, section_values(profile, sections))
    for sec in data:
        if sec not in sections:
            raise ProfileError(f"--set {sec}: {unknown}")
    changes = {sec: build_section("--set", sec, body, getattr(profile, sec))
               for sec, body in data.items()}
    return dataclasses.replace(profile, **changes)


_UNIT = re.compile(r"(?:,| in) (mm/s\^2|mm/s|mm\^2|mm\^3|mm|s|g/cm\^3|g|m|degrees Celsius|"
                   r"degrees|px|%)(?=$|[ ,;.)(])")


def unit_of(cls: type, name: str) -> str:
    """The unit of setting ``name`` of the settings class ``cls``, from its documentation
    (its own line, else the class's), or ``""``."""
    doc = next(f.metadata.get("doc", "") for f in dataclasses.fields(cls) if f.name == name)
    for text in (doc, (cls.__doc__ or "").strip().splitlines()[0].rstrip(".")):
        m = _UNIT.search(text)
        if m:
            return m.group(1)
    return ""


def describe_overrides(profile: Any, overrides: list[str], sections: Iterable[str]) -> list[str]:
    """What each ``--set`` item set, as ``[section] key = value (unit)``, so a bare key that
    named another setting than meant is seen at once."""
    out = []
    keys = section_values(profile, sections)
    for item in overrides:  # one at a time, so the lines come in the order given
        for sec, body in parse_overrides([item], keys).items():
            cls = type(getattr(profile, sec))
            for key in body:
                value = getattr(getattr(profile, sec), key)
                shown = (str(value).lower() if isinstance(value, bool)
                         else f'"{value}"' if isinstance(value, str) else f"{value:g}"
                         if isinstance(value, float) else str(value))
                unit = unit_of(cls, key)
                out.append(f"[{sec}] {key} = {shown}" + (f" ({unit})" if unit else ""))
    return out
