"""A simulated Marlin printer behind a pseudo-terminal, paced to a baud rate."""

from __future__ import annotations

import contextlib
import logging
import os
import queue
import select
import threading
import time
import tty
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from types import TracebackType
from typing import IO

from printers.sim.faults import FaultInjector, FaultSpec
from printers.sim.firmware import Firmware, FirmwareSettings, LinkEvent
from printers.sim.machine import MachineSettings

__all__ = ["FirmwareSettings", "MachineSettings", "SimulatedPrinter", "SimulatorSettings"]

log = logging.getLogger(__name__)

#: Bits on the wire per byte with 8N1 framing (start, 8 data, stop).
BITS_PER_BYTE = 10


@dataclass(frozen=True)
class SimulatorSettings:
    """Everything the simulated printer can be configured with.

    Attributes
    ----------
    baud : int | None
        Serial speed; bytes cross the pseudo-terminal no faster than ``baud / 10`` per
        second in each direction. ``None`` disables pacing.
    faults : FaultSpec
        Faults to inject.
    firmware : FirmwareSettings
        Buffer sizes, replies, planner and heater model.
    """

    baud: int | None = 115200
    faults: FaultSpec = field(default_factory=FaultSpec)
    firmware: FirmwareSettings = field(default_factory=FirmwareSettings)


class _Pty:
    """One pseudo-terminal pair; the simulator keeps both ends open."""

    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        # Raw mode from the start, so nothing is echoed back before a host configures it.
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)

    def close(self) -> None:
        for fd in (self.master, self.slave):
            with contextlib.suppress(OSError):
                os.close(fd)


class SimulatedPrinter:
    """A Marlin-like printer on a pseudo-terminal, for tests, benchmarks and dry runs.

    Parameters
    ----------
    settings : SimulatorSettings
        Link speed, faults and firmware model.
    log_path : str | None
        File that receives every executed command, one per line.
    link : str | None
        Symlink kept pointing at the current pseudo-terminal, so the port keeps its name
        when the simulated USB link drops and comes back.
    clock : Callable[[], float]
        Monotonic seconds.

    Examples
    --------
    >>> with SimulatedPrinter(SimulatorSettings(baud=None)) as printer:
    ...     printer.port.startswith("/dev/")
    True
    """

    def __init__(
        self,
        settings: SimulatorSettings | None = None,
        *,
        log_path: str | None = None,
        link: str | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.settings = settings or SimulatorSettings()
        self._clock = clock
        self._link = link
        self._log_path = log_path
        self._log_file: IO[str] | None = None
        self._faults = FaultInjector(self.settings.faults)
        self._executed: list[str] = []
        self._lock = threading.Lock()
        self._inbox: queue.Queue[tuple[int, float, bytes] | None] = queue.Queue()
        self._wake_r, self._wake_w = os.pipe()
        self._stopping = threading.Event()
        self._threads: list[threading.Thread] = []
        self._byte_time = BITS_PER_BYTE / self.settings.baud if self.settings.baud else 0.0
        self._pty = _Pty()
        self._generation = 0
        self.disconnects = 0
        self._reset_link_state()

    # -- public ------------------------------------------------------------------------
    @property
    def port(self) -> str:
        """The device path to open (the symlink if one was asked for)."""
        return self._link or self._pty.path

    @property
    def executed(self) -> list[str]:
        """A copy of the executed commands so far, in execution order, without N/checksum."""
        with self._lock:
            return list(self._executed)

    @property
    def dropped_oks(self) -> int:
        """How many ``ok`` replies the ``drop-ok`` fault has swallowed so far."""
        return self._faults.dropped_oks

    def start(self) -> SimulatedPrinter:
        """Start serving; returns ``self``."""
        if self._log_path:
            self._log_file = open(self._log_path, "w", encoding="ascii", buffering=1)  # noqa: SIM115
        self._update_link()
        self._threads = [
            threading.Thread(target=self._read_loop, name="sim-reader", daemon=True),
            threading.Thread(target=self._main_loop, name="sim-firmware", daemon=True),
        ]
        for thread in self._threads:
            thread.start()
        log.info("simulated printer on %s", self.port)
        return self

    def stop(self) -> None:
        """Stop serving and close the pseudo-terminal."""
        self._stopping.set()
        self._inbox.put(None)
        os.write(self._wake_w, b"x")
        for thread in self._threads:
            thread.join(timeout=5)
        self._pty.close()
        for fd in (self._wake_r, self._wake_w):
            with contextlib.suppress(OSError):
                os.close(fd)
        if self._log_file is not None:
            self._log_file.close()
        if self._link:
            with contextlib.suppress(OSError):
                os.unlink(self._link)

    def __enter__(self) -> SimulatedPrinter:
        return self.start()

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()

    # -- internals ---------------------------------------------------------------------
    def _reset_link_state(self) -> None:
        now = self._clock()
        self._wire: deque[tuple[float, bytes]] = deque()
        self._wire_free = now
        self._tx: deque[tuple[float, bytes]] = deque()
        self._tx_free = now
        self._firmware = Firmware(self.settings.firmware, self._faults, self._record, now)

    def _record(self, command: str) -> None:
        with self._lock:
            self._executed.append(command)
        if self._log_file is not None:
            self._log_file.write(command + "\n")

    def _update_link(self) -> None:
        if not self._link:
            return
        tmp = f"{self._link}.{os.getpid()}.tmp"
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        os.symlink(self._pty.path, tmp)
        os.replace(tmp, self._link)

    def _read_loop(self) -> None:
        while not self._stopping.is_set():
            generation, fd = self._generation, self._pty.master
            try:
                ready, _, _ = select.select([fd, self._wake_r], [], [])
                if self._wake_r in ready:
                    os.read(self._wake_r, 64)
                    continue
                data = os.read(fd, 4096)
            except OSError:
                continue  # the pty was swapped under us; pick up the new one
            self._inbox.put((generation, self._clock(), data))

    def _main_loop(self) -> None:
        while not self._stopping.is_set():
            now = self._clock()
            self._deliver(now)
            self._firmware.advance(now)
            self._queue_output(now)
            self._flush_output(now)
            if self._firmware.link_event is LinkEvent.DISCONNECT:
                self._replug()
                continue
            deadline = self._next_deadline(now)
            timeout = None if deadline is None else max(deadline - self._clock(), 0.0)
            try:
                item = self._inbox.get(timeout=timeout)
            except queue.Empty:
                continue
            if item is None:
                return
            self._accept(item)
            # Take whatever else is already waiting, to keep up at high rates.
            while True:
                try:
                    item = self._inbox.get_nowait()
                except queue.Empty:
                    break
                if item is None:
                    return
                self._accept(item)

    def _accept(self, item: tuple[int, float, bytes]) -> None:
        generation, at, data = item
        if generation != self._generation:
            return  # bytes of a link that has gone
        start = max(at, self._wire_free)
        self._wire.append((start, data))
        self._wire_free = start + len(data) * self._byte_time

    def _deliver(self, now: float) -> None:
        """Hand the firmware the bytes that have crossed the wire by ``now``."""
        while self._wire:
            start, data = self._wire[0]
            arrived = len(data) if self._byte_time == 0 else int((now - start) / self._byte_time)
            if arrived <= 0:
                return
            if arrived >= len(data):
                self._wire.popleft()
                self._firmware.receive(data, now)
                continue
            self._wire[0] = (start + arrived * self._byte_time, data[arrived:])
            self._firmware.receive(data[:arrived], now)
            return

    def _queue_output(self, now: float) -> None:
        outbox = self._firmware.outbox
        while outbox:
            data = (outbox.popleft() + "\n").encode("ascii")
            done = max(now, self._tx_free) + len(data) * self._byte_time
            self._tx.append((done, data))
            self._tx_free = done

    def _flush_output(self, now: float) -> None:
        chunks = []
        while self._tx and self._tx[0][0] <= now:
            chunks.append(self._tx.popleft()[1])
        if chunks:
            try:
                os.write(self._pty.master, b"".join(chunks))
            except OSError as exc:
                log.debug("simulator write failed: %s", exc)

    def _next_deadline(self, now: float) -> float | None:
        times = []
        if self._wire:
            start, data = self._wire[0]
            newline = data.find(b"\n")
            times.append(start + ((newline if newline >= 0 else len(data) - 1) + 1) * self._byte_time)
        if self._tx:
            times.append(self._tx[0][0])
        event = self._firmware.next_event(now)
        if event is not None:
            times.append(event)
        return min(times) if times else None

    def _replug(self) -> None:
        """Drop the USB link: the host sees the port vanish, a fresh board appears."""
        old = self._pty
        # The new port exists before the old one dies, so a host that reacts to the
        # disconnect at once can already find it.
        self._pty = _Pty()
        self._generation += 1
        self._update_link()
        self._reset_link_state()
        os.write(self._wake_w, b"x")
        old.close()
        self.disconnects += 1
        log.info("simulated disconnect; printer now on %s", self.port)
