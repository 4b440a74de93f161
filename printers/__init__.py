"""Streaming G-code to Marlin-style printers over USB serial, and a simulated printer.

This package streams any G-code; it does not depend on the modeller or the slicer.
:mod:`printers.octoprint` uploads G-code to print servers (OctoPrint, Moonraker) instead.
"""

from printers.host.api import stream
from printers.host.errors import (
    AckedLine,
    ConnectionFailed,
    FirmwareError,
    JobAborted,
    PortBusy,
    PortError,
    PortNotFound,
    PortPermissionDenied,
    PrinterDisconnected,
    PrinterError,
    PrinterNotResponding,
    PrinterReset,
    ResendLimitExceeded,
    ResendWindowExceeded,
)
from printers.host.job import PrintJob
from printers.host.sender import Sender
from printers.host.settings import (
    FlowMode,
    JobStatus,
    Progress,
    SenderState,
    StreamResult,
    StreamSettings,
)
from printers.sim.faults import FaultSpec
from printers.sim.firmware import FirmwareSettings
from printers.sim.machine import MachineSettings
from printers.sim.printer import SimulatedPrinter, SimulatorSettings

__all__ = [
    "AckedLine",
    "ConnectionFailed",
    "FaultSpec",
    "FirmwareError",
    "FirmwareSettings",
    "FlowMode",
    "JobAborted",
    "JobStatus",
    "MachineSettings",
    "PortBusy",
    "PortError",
    "PortNotFound",
    "PortPermissionDenied",
    "PrintJob",
    "PrinterDisconnected",
    "PrinterError",
    "PrinterNotResponding",
    "PrinterReset",
    "Progress",
    "ResendLimitExceeded",
    "ResendWindowExceeded",
    "Sender",
    "SenderState",
    "SimulatedPrinter",
    "SimulatorSettings",
    "StreamResult",
    "StreamSettings",
    "stream",
]
