"""Upload a G-code program and optionally start it, leaving nothing half-done behind."""

from __future__ import annotations

from dataclasses import dataclass

from printers.octoprint.api import OctoPrint
from printers.octoprint.errors import (
    PrinterBusy,
    Rejected,
    ServerError,
    Unreachable,
    UploadInterrupted,
)

__all__ = ["Sent", "send"]


@dataclass(frozen=True)
class Sent:
    """An upload the server holds: its path there, its size in bytes, whether it runs."""

    path: str
    size: int
    started: bool


def send(client: OctoPrint, name: str, data: bytes, *, folder: str = "",
         start: bool = False) -> Sent:
    """Upload ``data`` as ``name`` (into ``folder``) and, with ``start``, print it.

    Raises
    ------
    Unreachable, Forbidden
        The server cannot be reached or refuses the key (asked before uploading).
    PrinterBusy
        ``start`` was asked and the printer is not operational or busy: nothing is
        uploaded (or, should the server refuse to start the upload after all, the upload
        is deleted again so that nothing stays selected).
    UploadInterrupted
        The upload broke off; a partial file found on the server is deleted, and the
        message says so or says that it is still there.
    """
    client.version()  # the address and the key, before any upload
    if start:
        _check_ready(client)
    path = "/".join(filter(None, (folder, name)))
    existed = _exists(client, path)  # a file found after a failure is then not ours alone
    try:
        uploaded = client.upload(name, data, folder=folder, start=start)
    except Unreachable as exc:
        if not exc.reached:
            raise
        if start and _running(client, path):  # the reply was lost, the print is on
            return Sent(path, len(data), True)
        raise UploadInterrupted(f"the upload of {path} broke off: {exc}; "
                                f"{_clean_up(client, path, existed)}") from None
    if start and not uploaded.printing:
        state = _describe(client)
        left = ("the upload was deleted again" if _delete(client, uploaded.path)
                else f"delete {uploaded.path} on the server")
        raise PrinterBusy(f"the server did not start {uploaded.path} ({state}); {left}")
    return Sent(uploaded.path, len(data), uploaded.printing)


def _check_ready(client: OctoPrint) -> None:
    printer = client.printer()
    if not printer.operational:
        state = _state_text(printer.text, printer.error)
        raise PrinterBusy(f"the printer is not operational ({state}): nothing was uploaded; "
                          "connect it on the server first")
    job = client.job()
    if printer.busy or job.active:
        what = f" {job.path}" if job.path else ""
        raise PrinterBusy(f"the printer is busy ({job.state.lower()}{what}): nothing was "
                          "uploaded; wait for the job to end or cancel it")


def _state_text(text: str, error: str) -> str:
    return f"{text}: {error}" if error and error not in text else (text or "unknown state")


def _describe(client: OctoPrint) -> str:
    try:
        job = client.job()
    except ServerError:
        return "state unknown"
    return f"printer {job.state.lower() or 'state unknown'}"


def _running(client: OctoPrint, path: str) -> bool:
    try:
        job = client.job()
    except ServerError:
        return False
    return job.active and job.path == path


def _exists(client: OctoPrint, path: str) -> bool | None:
    """Whether ``path`` is on the server; ``None`` when it does not say (OctoPrint answers
    500 for a file in a folder that does not exist)."""
    try:
        return client.exists(path)
    except Rejected:
        return None


def _clean_up(client: OctoPrint, path: str, existed: bool | None) -> str:
    """Delete a partial upload (never a file that was there before); say what is left."""
    try:
        if not client.exists(path):
            return "nothing was stored on the server"
        if existed is not False:
            return f"{path} on the server is the earlier file or a partial upload: check it"
        client.delete(path)
    except ServerError:
        return f"{path} may be on the server, partly uploaded: delete it there"
    return "the partial upload was deleted from the server"


def _delete(client: OctoPrint, path: str) -> bool:
    try:
        client.delete(path)
    except ServerError:
        return False
    return True
