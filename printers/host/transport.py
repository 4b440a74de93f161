"""Byte transports to a printer: the ``Transport`` protocol and its pyserial implementation."""

from __future__ import annotations

import errno
import logging
from typing import Protocol

import serial

from printers.host.errors import PortBusy, PortError, PortNotFound, PortPermissionDenied

__all__ = ["SerialTransport", "Transport", "open_serial"]

log = logging.getLogger(__name__)


class Transport(Protocol):
    """A byte stream to a printer."""

    @property
    def name(self) -> str:
        """Human-readable port name, for messages."""
        ...

    def write(self, data: bytes) -> None:
        """Write every byte; raise on a broken link."""
        ...

    def read(self, timeout: float) -> bytes:
        """Return available bytes, blocking up to ``timeout`` s; ``b''`` on timeout."""
        ...

    def close(self) -> None:
        """Release the port."""
        ...


class SerialTransport:
    """A :class:`Transport` over a pyserial port."""

    def __init__(self, port: serial.Serial) -> None:
        self._port = port

    @property
    def name(self) -> str:
        """The device path."""
        return str(self._port.port)

    def write(self, data: bytes) -> None:
        """Write ``data`` and wait until the OS has taken it."""
        self._port.write(data)

    def read(self, timeout: float) -> bytes:
        """Return what arrives within ``timeout`` seconds (at least one byte, or none)."""
        self._port.timeout = timeout
        data: bytes = self._port.read(max(1, self._port.in_waiting))
        return data

    def close(self) -> None:
        """Close the port; a blocked :meth:`read` returns."""
        try:
            self._port.cancel_read()
        except (AttributeError, OSError, serial.SerialException):
            pass  # not every platform can cancel a read; close is enough there
        self._port.close()


def open_serial(port: str, baud: int) -> SerialTransport:
    """Open ``port`` exclusively at ``baud``, mapping failures to :class:`PortError`.

    Raises
    ------
    PortNotFound, PortBusy, PortPermissionDenied, PortError
        With a one-line message naming the port.
    """
    try:
        handle = serial.Serial(port, baud, timeout=0.5, write_timeout=30, exclusive=True)
    except serial.SerialException as exc:
        raise _port_error(port, exc) from exc
    except ValueError as exc:
        raise PortError(f"cannot open {port}: {exc}") from exc
    log.info("opened %s at %d baud", port, baud)
    return SerialTransport(handle)


def _port_error(port: str, exc: serial.SerialException) -> PortError:
    code = exc.errno
    text = str(exc)
    if code == errno.ENOENT or "No such file" in text:
        return PortNotFound(f"port {port} not found (is the printer plugged in and powered?)")
    if code in (errno.EACCES, errno.EPERM):
        return PortPermissionDenied(
            f"no permission to open {port} (add yourself to the 'dialout' group, then log in again)"
        )
    if code in (errno.EBUSY, errno.EAGAIN) or "exclusively lock" in text:
        return PortBusy(f"port {port} is busy (another program, e.g. OctoPrint, is using it)")
    return PortError(f"cannot open {port}: {text}")
