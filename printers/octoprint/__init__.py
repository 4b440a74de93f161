"""Uploading G-code to print servers over HTTP: OctoPrint, and Moonraker's OctoPrint API.

Layered like the serial host: :mod:`~printers.octoprint.multipart` and
:mod:`~printers.octoprint.settings` are pure, :mod:`~printers.octoprint.http` is the
transport (retries, certificates), :mod:`~printers.octoprint.api` the server's endpoints, and
:mod:`~printers.octoprint.send` and :mod:`~printers.octoprint.watch` what a command does
with them. It shares nothing with the serial host and needs neither the modeller nor the
slicer.
"""

from printers.octoprint.api import JobState, OctoPrint, PrinterState, Temperature
from printers.octoprint.errors import (
    ConfigError,
    Forbidden,
    NotFound,
    PrinterBusy,
    Rejected,
    ServerError,
    Unreachable,
    UploadInterrupted,
)
from printers.octoprint.send import Sent, send
from printers.octoprint.settings import ServerSettings, load_server_settings
from printers.octoprint.watch import JobEnd, Outcome, follow

__all__ = [
    "ConfigError",
    "Forbidden",
    "JobEnd",
    "JobState",
    "NotFound",
    "OctoPrint",
    "Outcome",
    "PrinterBusy",
    "PrinterState",
    "Rejected",
    "Sent",
    "ServerError",
    "ServerSettings",
    "Temperature",
    "Unreachable",
    "UploadInterrupted",
    "follow",
    "load_server_settings",
    "send",
]
