"""Serial input of the simulated Marlin: the receive ring, line checks and resend requests."""

from __future__ import annotations

import enum
import logging
from collections import deque
from typing import TYPE_CHECKING

from printers.protocol import checksum
from printers.sim.faults import FaultInjector

if TYPE_CHECKING:
    from printers.sim.firmware import FirmwareSettings

__all__ = ["ERR_CHECKSUM", "ERR_LINE_NO", "ERR_NO_CHECKSUM", "LinkEvent", "SerialInput"]

log = logging.getLogger(__name__)

ERR_LINE_NO = "Line Number is not Last Line Number+1"
ERR_CHECKSUM = "checksum mismatch"
ERR_NO_CHECKSUM = "No Checksum with line number"


class LinkEvent(enum.Enum):
    """What the firmware asks of the serial link."""

    DISCONNECT = "disconnect"


class SerialInput:
    """The part of :class:`~printers.sim.firmware.Firmware` that reads the serial line.

    As in Marlin's ``get_serial_commands()``: bytes wait in a ring of ``rx_buffer - 1``;
    a complete line moves into a command slot when one is free; a numbered line must be
    ``last_N + 1`` and carry a good checksum, else the ring is drained and the line asked
    for again. The attributes below belong to the firmware.
    """

    settings: FirmwareSettings
    faults: FaultInjector
    outbox: deque[str]
    link_event: LinkEvent | None
    overrun_bytes: int
    rx: bytearray
    line: bytearray
    discard_partial: bool
    queue: deque[tuple[str, int | None]]
    current: object | None
    last_n: int
    killed: bool
    booted: bool
    boot_done: float | None

    def reset(self, now: float) -> None:
        raise NotImplementedError

    def _kill(self) -> None:
        raise NotImplementedError

    def receive(self, data: bytes, now: float) -> None:
        """Take bytes that have just crossed the wire; bytes beyond a full ring are lost."""
        if self.killed or self.link_event is not None:
            return
        if not self.booted:
            if self.boot_done is None:
                self.boot_done = now + self.settings.boot_time
            return  # the bootloader swallows what arrives while it runs
        self._pump(now)
        space = self.settings.rx_buffer - 1 - len(self.rx)
        if len(data) > space:
            self.overrun_bytes += len(data) - space
            log.debug("rx overrun: %d bytes lost", len(data) - space)
            data = data[: max(space, 0)]
        self.rx += data
        self._pump(now)

    def _pump(self, now: float) -> None:
        """Move complete lines from the ring into free command slots (Marlin's get_serial)."""
        # The command being run keeps its slot until its ok, as in Marlin's ring buffer.
        while self.rx and self._queued() < self.settings.bufsize and self.link_event is None:
            end = min((i for i in (self.rx.find(b"\n"), self.rx.find(b"\r")) if i >= 0),
                      default=-1)  # fmt: skip
            if end < 0:
                if not self.discard_partial:
                    self.line += self.rx
                self.rx.clear()
                return
            chunk = bytes(self.rx[:end])
            del self.rx[: end + 1]
            if self.discard_partial:
                self.discard_partial = False
                continue
            raw = bytes(self.line) + chunk
            self.line.clear()
            if raw.strip():
                self._accept_line(raw, now)

    def _accept_line(self, raw: bytes, now: float) -> None:
        text = self.faults.corrupt(raw).decode("ascii", "replace").lstrip(" ")
        text = text.split(";", 1)[0].rstrip()
        if not text:
            return
        if not text.startswith("N"):
            self._enqueue(text.split("*", 1)[0].strip(), None)
            return
        npos = 0
        if "M110" in text:
            second = text.find("N", 4)
            npos = second if second >= 0 else 0
        number = _strtol(text[npos + 1 :])
        if number != self.last_n + 1 and "M110" not in text:
            self._line_error(ERR_LINE_NO)
            return
        star = text.rfind("*")
        if star < 0:
            self._line_error(ERR_NO_CHECKSUM)
            return
        if _strtol(text[star + 1 :]) != checksum(text[:star]) or self.faults.spurious_resend():
            self._line_error(ERR_CHECKSUM)
            return
        if self._fault_at(number, now):
            return
        self.last_n = number
        body = text[:star].split(None, 1)
        # ADVANCED_OK echoes the N the line starts with (for "N101 M110 N100", 101).
        self._enqueue(body[1].strip() if len(body) > 1 else "", _strtol(text[1:]))

    def _fault_at(self, number: int, now: float) -> bool:
        if self.faults.once_at("disconnect", number):
            self.link_event = LinkEvent.DISCONNECT
            return True
        if self.faults.once_at("reset", number):
            self.reset(now)
            return True
        if self.faults.once_at("thermal", number):
            self.outbox.append("Error:Thermal Runaway, system stopped! Heater_ID: 0")
            self._kill()
            return True
        return False

    def _line_error(self, message: str) -> None:
        self.outbox.append(f"Error:{message}, Last Line: {self.last_n}")
        # Marlin drains the ring; a line cut in two by the drain is unusable, so its tail
        # is skipped (Marlin would try to run it as an un-numbered command).
        self.discard_partial = bool(self.rx) and self.rx[-1:] not in (b"\n", b"\r")
        self.rx.clear()
        self.line.clear()
        self.outbox.append(f"Resend: {self.last_n + 1}")
        if self.settings.ok_after_resend:
            self.outbox.append("ok")

    def _queued(self) -> int:
        return len(self.queue) + (self.current is not None)

    def _enqueue(self, command: str, number: int | None) -> None:
        if command:
            self.queue.append((command, number))


def _strtol(text: str) -> int:
    """Parse a leading integer as C ``strtol`` does (0 if there is none)."""
    text = text.lstrip()
    end = 1 if text[:1] in ("-", "+") else 0
    while end < len(text) and text[end].isdigit():
        end += 1
    try:
        return int(text[:end])
    except ValueError:
        return 0
