"""The endpoints of OctoPrint's REST API that a slicer needs, as small frozen values.

Moonraker answers the same ones when its configuration has ``[octoprint_compat]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from printers.octoprint.errors import ConfigError, NotFound, Rejected
from printers.octoprint.http import Transport
from printers.octoprint.multipart import encode
from printers.octoprint.settings import ServerSettings

__all__ = ["JobState", "OctoPrint", "PrinterState", "Temperature", "Uploaded"]

#: Job states in which the printer is busy with a job (OctoPrint's state strings).
ACTIVE_STATES = ("printing", "pausing", "paused", "resuming", "cancelling", "finishing",
                 "starting", "printing from sd", "sending file to sd",
                 "transferring file to sd")


@dataclass(frozen=True)
class Temperature:
    """One heater: ``name`` as the server says (``tool0``, ``bed``), degrees C."""

    name: str
    actual: float | None
    target: float | None


@dataclass(frozen=True)
class PrinterState:
    """What ``/api/printer`` says: the connection state and the heaters.

    ``operational`` is false when the server has no printer connected (it answers 409).
    """

    text: str
    operational: bool
    busy: bool
    error: str
    temperatures: tuple[Temperature, ...]


@dataclass(frozen=True)
class JobState:
    """What ``/api/job`` says about the current job.

    Attributes
    ----------
    state : str
        OctoPrint's state text (``Operational``, ``Printing``, ``Cancelling``, ``Error: ..``).
    path : str | None
        The selected file's path on the server.
    completion : float | None
        Percent of the file's bytes printed.
    filepos : int | None
        Bytes of the file read so far.
    print_time, print_time_left : float | None
        Seconds printed, and the server's estimate of the seconds left.
    """

    state: str
    path: str | None
    completion: float | None
    filepos: int | None
    print_time: float | None
    print_time_left: float | None

    @property
    def active(self) -> bool:
        """Whether a job is running (or paused) on the printer."""
        return self.state.lower().split(":")[0].strip() in ACTIVE_STATES

    @property
    def failed(self) -> bool:
        """Whether the printer is in an error state or gone."""
        return self.state.lower().startswith(("error", "offline"))


@dataclass(frozen=True)
class Uploaded:
    """The path the server stored an upload under, and whether it was selected and
    started (as the server says; assumed as asked when it does not say)."""

    path: str
    selected: bool
    printing: bool


class OctoPrint:
    """A client of one OctoPrint (or Moonraker) server.

    Parameters
    ----------
    transport : Transport | ServerSettings
        How to reach it; settings get a transport of their own.
    """

    def __init__(self, transport: Transport | ServerSettings) -> None:
        self.transport = transport if isinstance(transport, Transport) else Transport(transport)

    @property
    def url(self) -> str:
        """The server's address (never with the key)."""
        return self.transport.settings.url

    def version(self) -> dict[str, Any]:
        """``/api/version``: the server's name and API version (checks the key too)."""
        return self.transport.request("GET", "/api/version").json() or {}

    def printer(self) -> PrinterState:
        """The printer's state; a server without a connected printer answers 409."""
        try:
            data = self.transport.request("GET", "/api/printer").json() or {}
        except Rejected as exc:
            if exc.status != 409:
                raise
            return PrinterState("not connected", False, False, str(exc), ())
        state = data.get("state") or {}
        flags = state.get("flags") or {}
        busy = any(flags.get(k) for k in ("printing", "paused", "pausing", "cancelling",
                                          "resuming", "finishing"))
        temps = tuple(Temperature(name, _number(t.get("actual")), _number(t.get("target")))
                      for name, t in sorted((data.get("temperature") or {}).items())
                      if isinstance(t, dict))
        return PrinterState(str(state.get("text") or ""), bool(flags.get("operational")),
                            busy, str(state.get("error") or ""), temps)

    def job(self) -> JobState:
        """The current job."""
        data = self.transport.request("GET", "/api/job").json() or {}
        job = data.get("job") or {}
        file = job.get("file") or {}
        progress = data.get("progress") or {}
        filepos = progress.get("filepos")
        return JobState(str(data.get("state") or ""), file.get("path") or file.get("name"),
                        _number(progress.get("completion")),
                        int(filepos) if isinstance(filepos, int | float) else None,
                        _number(progress.get("printTime")),
                        _number(progress.get("printTimeLeft")))

    def upload(self, name: str, data: bytes, *, folder: str = "", select: bool = False,
               start: bool = False) -> Uploaded:
        """Upload ``data`` as ``name`` into ``folder`` of the server's local storage,
        optionally selecting and starting it in the same request (as Moonraker needs).

        A started upload is not sent twice after a failure that may have reached the
        server: it could start the print twice.
        """
        fields = {"select": _flag(select or start), "print": _flag(start)}
        if folder:
            fields["path"] = folder
        try:
            body, content_type = encode("file", name, data, fields)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        reply = self.transport.request("POST", "/api/files/local", body=body,
                                       content_type=content_type, retry_sent=not start)
        answer = reply.json() or {}
        local = (answer.get("files") or {}).get("local") or {}
        path = local.get("path") or local.get("name") or "/".join(filter(None, (folder, name)))
        return Uploaded(str(path), bool(answer.get("effectiveSelect", select or start)),
                        bool(answer.get("effectivePrint", start)))

    def download(self, path: str) -> bytes:
        """The bytes of a file on the server's local storage."""
        return self.transport.request("GET", f"/downloads/files/local/{path}").body

    def exists(self, path: str) -> bool:
        """Whether ``path`` is a file or folder on the server's local storage."""
        try:
            self.transport.request("GET", f"/api/files/local/{path}")
        except NotFound:
            return False
        return True

    def delete(self, path: str) -> None:
        """Delete a file from the server's local storage."""
        self.transport.request("DELETE", f"/api/files/local/{path}")

    def cancel(self) -> None:
        """Cancel the running job."""
        self.transport.request("POST", "/api/job", payload={"command": "cancel"},
                               retry_sent=True)


def _flag(value: bool) -> str:
    return "true" if value else "false"


def _number(value: Any) -> float | None:
    if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return None

