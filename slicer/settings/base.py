"""What every profile shares: typed settings fields, TOML reading, validation and --set."""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Iterable
from importlib import resources
from pathlib import Path
from typing import Any

#: The processes a profile can be for: filament, powder bed, resin.
PROCESSES = ("fdm", "sls", "msla")

__all__ = ["PROCESSES", "ProfileError", "build_profile", "build_section", "builtin_profiles",
           "check_value", "is_builtin", "override", "parse_overrides", "parse_toml",
           "profile_process", "read_profile_data", "section_values", "setting", "short", "shown",
           "unit_of", "describe_overrides"]


class ProfileError(Exception):
    """A profile or override is invalid; the message names the file and key."""


def setting(default: Any, doc: str, lo: float | None = None, hi: float | None = None,
            above: float | None = None, choices: tuple[str, ...] | None = None,
            zero: bool = False, lines: bool = False, field: bool = False) -> Any:
    """A settings field: its default, what it means, and the range or choices it takes.

    ``lo`` and ``hi`` bound a number (``above`` excludes its bound); ``zero`` also
    allows 0 below ``lo``, for settings where 0 means "off" or "the default". A
    string is one line of text unless ``lines`` (G-code scripts). A number with
    ``field`` also takes a named field as a string (:mod:`slicer.settings.density`).
    """
    meta = {"doc": doc, "min": lo, "max": hi, "above": above, "choices": choices, "zero": zero,
            "lines": lines, "field": field}
    return dataclasses.field(default=default, metadata=meta)


#: Line breaks and other control characters, refused in one-line strings.
_CONTROL = re.compile(r"[\x00-\x1f\x7f\u2028\u2029\x85]")

#: The longest value, in characters, that an error message repeats in full.
SHOWN_CHARS = 60


def shown(value: Any) -> str:
    """``repr(value)`` for an error message, cut short past :data:`SHOWN_CHARS` characters."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10 ** SHOWN_CHARS:
        try:
            return f"an integer of {len(str(abs(value)))} digits"
        except ValueError:  # past Python's conversion limit
            return f"an integer of more than {_MAX_DIGITS} digits"
    text = repr(value)
    if len(text) > SHOWN_CHARS:
        return f"{text[:SHOWN_CHARS - 20]}... ({len(text)} characters)"
    return text


def short(text: str) -> str:
    """``text`` (a key or an item as given) for an error message, cut short when long."""
    text = text.encode("unicode_escape").decode("ascii")  # line breaks and controls shown
    return text if len(text) <= SHOWN_CHARS else f"{text[:SHOWN_CHARS - 20]}..."


def _range(m: Any, unit: str) -> str:
    """The range a numeric field takes, e.g. ``1 to 1000 mm/s`` or ``0, or 10 to 1e+05``."""
    lo = m.get("min")
    lo_text = f"above {m['above']:g}" if m.get("above") is not None else \
        (f"{lo:g}" if lo is not None else "")
    hi = m.get("max")
    text = f"{lo_text} to {hi:g}" if lo_text and hi is not None else \
        (lo_text or (f"at most {hi:g}" if hi is not None else "any"))
    if m.get("zero"):
        text = f"0, or {text}"
    return f"{text} {unit}".rstrip()


def check_value(where: str, f: dataclasses.Field, value: Any, unit: str = "") -> Any:
    """Validate one value against its field's type and range; return it converted.

    ``unit`` (e.g. ``"mm/s"``) is named with the range an out-of-range value is told.
    """
    # Annotations are strings here (postponed evaluation); every setting is one of four.
    kind = {"float": float, "int": int, "bool": bool, "str": str}[str(f.type)]
    m = f.metadata
    if m.get("field") and isinstance(value, str):
        from slicer.settings.density import check_field  # the named fields' syntax

        return check_field(where, value)
    expected = f"expected {_range(m, unit)}"
    if kind is bool:
        if not isinstance(value, bool):
            raise ProfileError(f"{where}: expected true or false (got {shown(value)})")
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ProfileError(f"{where}: expected an integer (got {shown(value)})")
    elif kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ProfileError(f"{where}: expected a number (got {shown(value)})")
        if not isinstance(value, int) and not math.isfinite(value):
            raise ProfileError(f"{where}: expected a number (got {shown(value)})")
    elif kind is str and not isinstance(value, str):
        raise ProfileError(f"{where}: expected a string (got {shown(value)})")
    elif kind is str and not m.get("lines") and _CONTROL.search(value):
        # Names land in G-code comments and archive headers: a line break would start
        # a command there.
        raise ProfileError(f"{where}: expected one line of text (got {shown(value)})")
    if kind in (int, float) and not (m.get("zero") and value == 0):
        got = f"{expected}; got {shown(value)}"  # compared exactly: ints of any size
        zero = "0 or " if m.get("zero") else ""
        if m.get("min") is not None and value < m["min"]:
            raise ProfileError(f"{where}: must be {zero}at least {m['min']:g} ({got})")
        if m.get("max") is not None and value > m["max"]:
            raise ProfileError(f"{where}: must be at most {m['max']:g} ({got})")
        if m.get("above") is not None and value <= m["above"]:
            raise ProfileError(f"{where}: must be above {m['above']:g} ({got})")
    if kind is float:
        value = float(value)  # in range, so an integer converts
    if m.get("choices") and value not in m["choices"]:
        raise ProfileError(f"{where}: must be one of {', '.join(m['choices'])} "
                           f"(got {shown(value)})")
    return value


def build_section(source: str, sec: str, data: Any, base: Any) -> Any:
    """``base`` (a settings dataclass) with the TOML table ``data`` of section ``sec`` applied.

    Every key is checked against the field's type and range from its metadata; the
    errors name ``source``, the section and the key.
    """
    cls = type(base)
    if not isinstance(data, dict):
        raise ProfileError(f"{source} [{short(sec)}]: expected a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    changes = {}
    for key, value in data.items():
        if key not in fields:
            raise ProfileError(f"{source} [{sec}] {short(key)}: unknown key "
                               f"(expected one of: {', '.join(fields)})")
        changes[key] = check_value(f"{source} [{sec}] {key}", fields[key], value,
                                   unit_of(cls, key))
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


#: The largest profile file read, bytes: a whole printer's settings take a few KiB.
MAX_PROFILE_BYTES = 1 << 20


def read_profile_data(name_or_path: str) -> tuple[dict[str, Any], str]:
    """The parsed TOML of a built-in profile (by name) or a file (by path), and its source.

    The top-level ``process`` key (``fdm`` when absent) says which pipeline reads it.
    A file must be UTF-8 text of at most :data:`MAX_PROFILE_BYTES`.
    """
    path = Path(name_or_path)
    if name_or_path.endswith(".toml") or path.exists():
        if not path.is_file():
            raise ProfileError(f"{short(name_or_path)}: no such profile file")
        source = str(path)
        with path.open("rb") as handle:
            raw = handle.read(MAX_PROFILE_BYTES + 1)
        if len(raw) > MAX_PROFILE_BYTES:
            raise ProfileError(f"{source}: larger than {MAX_PROFILE_BYTES >> 20} MiB; "
                               "a profile holds a few KiB of settings")
    else:
        res = resources.files("profiles") / f"{name_or_path}.toml"
        if not res.is_file():
            known = ", ".join(builtin_profiles())
            raise ProfileError(f"unknown profile {shown(name_or_path)} (built-in: {known})")
        raw, source = res.read_bytes(), f"{BUILTIN}{name_or_path}.toml"
    return parse_toml(raw, source), source


def parse_toml(raw: bytes, source: str) -> dict[str, Any]:
    """The TOML document ``raw``; a ProfileError naming ``source`` and the line if it is
    not UTF-8 or not TOML."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ProfileError(f"{source}:{line}:{col}: not UTF-8 text (byte "
                           f"0x{raw[exc.start]:02x}); save the profile as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"{source}: {exc}") from None
    except ValueError:  # an integer past Python's 4300-digit conversion limit
        raise ProfileError(f"{source}:{_long_number(text)}: a number of more than "
                           f"{_MAX_DIGITS} digits") from None


#: Digits Python converts to an integer (``sys.get_int_max_str_digits``); tomllib stops there.
_MAX_DIGITS = 4300


def _long_number(text: str) -> str:
    """``line:col`` of the first run of more than :data:`_MAX_DIGITS` digits in ``text``."""
    m = re.search(r"[0-9_]{%d,}" % (_MAX_DIGITS + 1), text)
    if m is None:
        return "1:1"
    line = text.count("\n", 0, m.start()) + 1
    return f"{line}:{m.start() - (text.rfind(chr(10), 0, m.start()) + 1) + 1}"


def _parse_value(item: str, text: str) -> Any:
    """The value of ``--set`` item ``item``: ``text`` read as one TOML value, else as a bare
    word (a string)."""
    try:
        doc = tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        return text  # a bare word is a string
    except ValueError:
        raise ProfileError(f"--set {short(item)}: a number of more than {_MAX_DIGITS} "
                           "digits") from None
    if set(doc) != {"v"}:  # 'layer_height=0.2\nperimeters=3' would set one, drop the other
        raise ProfileError(f"--set {short(item)}: one value per --set (the value holds "
                           "more than one line); give each setting its own --set")
    return doc["v"]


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
            raise ProfileError(f"--set {short(item)}: expected KEY=VALUE")
        if "." not in key:
            matches = by_key.get(key, [])
            if len(matches) != 1:
                hint = "ambiguous, use one of " + ", ".join(matches) if matches else "unknown key"
                raise ProfileError(f"--set {short(key)}: {hint}")
            key = matches[0]
        sec, _, name = key.partition(".")
        data.setdefault(sec, {})[name] = _parse_value(item, text.strip())
    return data




def profile_process(data: dict[str, Any], source: str) -> str:
    """The top-level ``process`` of parsed profile ``data`` (``fdm`` when absent)."""
    process = data.get("process", "fdm")
    if process not in PROCESSES:
        raise ProfileError(f"{source} process: must be one of {', '.join(PROCESSES)} "
                           f"(got {shown(process)})")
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
            raise ProfileError(f"{source} [{short(sec)}]: {unknown} "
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
            raise ProfileError(f"--set {short(sec)}: {unknown}")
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
