"""Connection settings of a print server, from a small TOML file and the command line."""

from __future__ import annotations

import math
import tomllib
import urllib.parse
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from printers.octoprint.errors import ConfigError

__all__ = ["RANGES", "ServerSettings", "check_url", "load_server_settings"]

#: The range (lowest, highest, unit) of every numeric setting.
RANGES: dict[str, tuple[float, float, str]] = {
    "timeout": (1.0, 600.0, "s"),
    "retries": (0, 10, ""),
    "backoff": (0.0, 60.0, "s"),
    "poll_interval": (0.1, 60.0, "s"),
}


@dataclass(frozen=True)
class ServerSettings:
    """Where the print server is and how to talk to it.

    Attributes
    ----------
    url : str
        ``http://`` or ``https://`` address of OctoPrint (or Moonraker), without a path
        beyond the one it is served under.
    api_key : str
        Sent only in the ``X-Api-Key`` header; left out of ``repr`` so that it is never
        printed with the settings.
    folder : str
        Folder on the server to upload into ("" for the top).
    cafile : Path | None
        A PEM certificate (or bundle) to trust for HTTPS, e.g. the server's self-signed one.
    timeout : float
        Seconds to wait for each connection and reply.
    retries : int
        Further attempts after a transient network error or a 502, 503 or 504; never after
        another 4xx or 5xx.
    backoff : float
        Seconds before the first retry, doubled before each next one.
    poll_interval : float
        Seconds between two job status requests while watching.
    """

    url: str
    api_key: str = field(default="", repr=False)
    folder: str = ""
    cafile: Path | None = None
    timeout: float = 30.0
    retries: int = 3
    backoff: float = 0.5
    poll_interval: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "url", check_url(self.url))
        object.__setattr__(self, "folder", _check_folder(self.folder))
        for name, (lo, hi, unit) in RANGES.items():
            value = getattr(self, name)
            if not (isinstance(value, int | float) and not isinstance(value, bool)
                    and math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"{name}: expected {lo:g} to {hi:g} {unit}".rstrip()
                                 + f" (got {value!r})")
            if name == "retries" and not isinstance(value, int):
                raise ValueError(f"retries: expected a whole number (got {value!r})")
        if self.cafile is not None and not Path(self.cafile).is_file():
            raise ValueError(f"cafile: no such file {str(self.cafile)!r}")
        if any(c in self.api_key for c in "\r\n\0"):
            raise ValueError("api_key: must be one line")  # the key itself is not shown


def check_url(url: str) -> str:
    """Return ``url`` without a trailing slash; ``ValueError`` unless it is an http(s)
    address with a host and no user name or password in it."""
    parts = urllib.parse.urlsplit(url.strip())
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise ValueError(f"host: expected an http:// or https:// address (got {url!r})")
    if parts.username or parts.password:
        raise ValueError("host: put the API key in api_key or FREPSLICE_API_KEY, not in "
                         "the address")
    if parts.query or parts.fragment:
        raise ValueError(f"host: expected no query or fragment (got {url!r})")
    try:
        parts.port  # noqa: B018 -- raises on a port that is not a number
    except ValueError:
        raise ValueError(f"host: bad port in {url!r}") from None
    return urllib.parse.urlunsplit(parts._replace(path=parts.path.rstrip("/")))


def _check_folder(folder: str) -> str:
    parts = [p for p in folder.strip().strip("/").split("/") if p]
    if any(p in (".", "..") for p in parts):
        raise ValueError(f"folder: expected a folder below the server's top (got {folder!r})")
    return "/".join(parts)


#: Keys of the settings file and the field each sets.
_KEYS = {"host": "url", "api_key": "api_key", "folder": "folder", "cafile": "cafile",
         **{name: name for name in RANGES}}


def load_server_settings(config: Path | None, overrides: Mapping[str, Any]) -> ServerSettings:
    """Read ``config`` (TOML; skipped when ``None``), then apply ``overrides``.

    Parameters
    ----------
    config : Path | None
        A file of the keys ``host``, ``api_key``, ``folder``, ``cafile``, ``timeout``,
        ``retries``, ``backoff`` and ``poll_interval``; ``cafile`` is relative to it.
    overrides : Mapping[str, Any]
        The same keys from the command line; ``None`` values are left out.

    Raises
    ------
    ConfigError
        Naming the file (or ``command line``) and key of an unknown key or bad value.
    """
    values: dict[str, Any] = {}
    where: dict[str, str] = {}
    if config is not None:
        for key, value in _read(config).items():
            if key not in _KEYS:
                raise ConfigError(f"{config}: unknown key {key!r} (expected one of "
                                  f"{', '.join(_KEYS)})")
            if key == "cafile" and isinstance(value, str):
                value = config.parent / Path(value).expanduser()
            values[_KEYS[key]], where[_KEYS[key]] = value, str(config)
    for key, value in overrides.items():
        if value is not None:
            values[_KEYS[key]], where[_KEYS[key]] = value, "command line"
    if "url" not in values:
        raise ConfigError("no print server: give --host URL" + (
            f" or set host in {config}" if config is not None else ""))
    for name, value in values.items():
        expected = str if name in ("url", "api_key", "folder") else None
        if expected is not None and not isinstance(value, expected):
            raise ConfigError(f"{where[name]}: {_key_of(name)}: expected a string")
    try:
        return ServerSettings(**values)
    except (TypeError, ValueError) as exc:
        name = str(exc).split(":", 1)[0]
        origin = where.get(_KEYS.get(name, name), "command line")
        raise ConfigError(f"{origin}: {exc}") from None


def _key_of(name: str) -> str:
    return next(k for k, v in _KEYS.items() if v == name)


def _read(path: Path) -> dict[str, Any]:
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None

