"""The connection handshake: greeting, line-number reset and M115 capabilities."""

from __future__ import annotations

import logging
import queue
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from printers.host.errors import ConnectionFailed, PrinterDisconnected
from printers.host.settings import StreamSettings
from printers.host.workers import Event, LinkLost, Received
from printers.protocol import Capability, FirmwareInfo, Ok, Start, format_line, parse_reply

__all__ = ["FirmwareDescription", "handshake"]

log = logging.getLogger(__name__)

#: The hello: a numbered line-number reset, which the firmware accepts whatever it expects.
HELLO = format_line(0, "M110 N0")


@dataclass(frozen=True)
class FirmwareDescription:
    """What the firmware said about itself in its M115 reply."""

    name: str
    capabilities: dict[str, bool] = field(hash=False)

    def has(self, capability: str) -> bool:
        """Return True if ``Cap:<capability>:1`` was reported."""
        return self.capabilities.get(capability, False)


def handshake(
    events: queue.Queue[Event],
    write: Callable[[bytes], None],
    settings: StreamSettings,
    port: str,
    clock: Callable[[], float] = time.monotonic,
) -> FirmwareDescription:
    """Greet the printer and read its capabilities.

    Sends ``N0 M110 N0*125`` and ``M115`` and waits for the ``FIRMWARE_NAME`` reply and
    the ``ok`` after it; the firmware runs lines in order, so no stray ``ok`` of an earlier
    hello can come after that. A ``start`` (the board rebooting as the port opens) restarts
    the exchange, since the bootloader ate what was sent before.

    Raises
    ------
    ConnectionFailed
        No usable answer after ``settings.connect_attempts`` attempts.
    PrinterDisconnected
        The port failed while connecting.
    """
    attempts = restarts = 0
    info: FirmwareInfo | None = None
    caps: dict[str, bool] = {}
    while attempts < settings.connect_attempts:
        attempts += 1
        write(f"{HELLO}\nM115\n".encode("ascii"))
        deadline = clock() + settings.connect_timeout
        info, caps = None, {}
        restarted = False
        while not restarted:
            try:
                event = events.get(timeout=max(deadline - clock(), 0.0))
            except queue.Empty:
                break
            if isinstance(event, LinkLost):
                raise PrinterDisconnected(f"lost {port} while connecting: {event.error}")
            if not isinstance(event, Received):
                continue
            reply = parse_reply(event.text)
            if isinstance(reply, Start):
                log.info("printer booted; greeting it again")
                restarts += 1
                if restarts <= 5:
                    attempts -= 1  # a reboot is an answer, not a failed attempt
                restarted = True
            elif isinstance(reply, FirmwareInfo):
                info, caps = reply, {}
            elif isinstance(reply, Capability):
                caps[reply.name] = reply.enabled
            elif isinstance(reply, Ok) and info is not None:
                log.info("connected to %s", info.name or "unknown firmware")
                return FirmwareDescription(info.name, caps)
    raise ConnectionFailed(
        f"no answer from a Marlin-style printer on {port} after {attempts} attempts "
        "(check the baud rate, and that the printer is on)"
    )
