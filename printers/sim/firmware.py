"""Marlin-like firmware logic of the simulated printer, driven by an external clock."""

from __future__ import annotations

import enum
import logging
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from printers.gcode import command_word, words
from printers.sim.faults import FaultInjector
from printers.sim.machine import Heater, MachineSettings, Planner
from printers.sim.serial import LinkEvent, SerialInput

__all__ = ["Firmware", "FirmwareSettings", "LinkEvent"]

log = logging.getLogger(__name__)

_LONG_DWELL_CODES = {"G28": None, "G29": 10.0}
_SILENT_CODES = {
    "G21", "M18", "M84", "M73", "M106", "M107", "M117", "M201", "M203", "M204", "M205",
    "M221", "M300", "M302", "M500", "M108", "M413", "M900", "M907", "G80",
    "G10", "G11",  # firmware retraction (FWRETRACT)
}  # fmt: skip


@dataclass(frozen=True)
class FirmwareSettings:
    """Serial-side parameters of the simulated firmware.

    Attributes
    ----------
    rx_buffer : int
        Size of the receive ring (Marlin ``RX_BUFFER_SIZE``); it holds one byte less.
    bufsize : int
        Command queue slots (Marlin ``BUFSIZE``); a line leaves the ring only into a free slot.
    ok_after_resend : bool
        Send ``ok`` after ``Resend:`` (Marlin 1.1.x and recent 2.x do).
    advanced_ok : bool
        Answer ``ok N<line> P<planner free> B<queue free>`` as Marlin's ``ok_to_send()``
        does: N is the number of the command being acknowledged (absent if it had none),
        P is ``BLOCK_BUFFER_SIZE - 1`` minus the planned moves, and B is ``BUFSIZE`` minus
        the queued commands, the acknowledged one still counted.
    autoreport_temp : bool
        Advertise and support ``M155``.
    reset_on_connect : bool
        Reboot on the first bytes received, as an AVR board does when opening the port
        toggles DTR: bytes arriving during the next ``boot_time`` seconds are lost, then
        ``start`` is printed.
    boot_time : float
        Seconds the bootloader takes (real boards: 0.5 to 2 s).
    keepalive : float
        Seconds between ``echo:busy: processing`` lines during a blocking command.
    machine : MachineSettings
        Planner and heater model.
    """

    rx_buffer: int = 128
    bufsize: int = 4
    ok_after_resend: bool = True
    advanced_ok: bool = False
    autoreport_temp: bool = True
    reset_on_connect: bool = True
    boot_time: float = 0.1
    keepalive: float = 2.0
    machine: MachineSettings = field(default_factory=MachineSettings)


class _Wait(enum.Enum):
    PLANNER_SLOT = "slot"
    IDLE_THEN_DWELL = "idle"
    DWELL = "dwell"
    HOTEND = "hotend"
    BED = "bed"


@dataclass
class _Running:
    command: str
    code: str
    wait: _Wait
    dwell: float = 0.0
    deadline: float = 0.0


class Firmware(SerialInput):
    """The serial protocol and command interpreter of a Marlin 2.x board.

    Bytes enter with :meth:`receive`; :meth:`advance` runs everything due by ``now``;
    replies collect in :attr:`outbox`; :meth:`next_event` says when to call again.
    """

    def __init__(
        self,
        settings: FirmwareSettings,
        faults: FaultInjector,
        on_executed: Callable[[str], None],
        now: float,
    ) -> None:
        self.settings = settings
        self.faults = faults
        self.on_executed = on_executed
        self.outbox: deque[str] = deque()
        self.link_event: LinkEvent | None = None
        self.overrun_bytes = 0
        self._power_on(now)

    # -- state -------------------------------------------------------------------------
    def _power_on(self, now: float) -> None:
        m = self.settings.machine
        self.rx = bytearray()
        self.line = bytearray()
        self.discard_partial = False
        self.queue: deque[tuple[str, int | None]] = deque()
        self.current: _Running | None = None
        self.serving: int | None = None  # line number of the command being run
        self.last_n = 0
        self.planner = Planner(m)
        self.hotend = Heater(m.hotend_rate, m, m.hotend_max)
        self.bed = Heater(m.bed_rate, m, m.bed_max)
        self.position = [0.0, 0.0, 0.0, 0.0]
        self.feedrate = 1500.0
        self.feed_factor = 1.0
        self.relative_xyz = False
        self.relative_e = False
        self.autoreport = 0.0
        self.next_report = now
        self.next_keepalive = now
        self.killed = False
        self.booted = not self.settings.reset_on_connect
        self.boot_done: float | None = None
        if self.booted:
            self._banner()

    def _banner(self) -> None:
        self.outbox.extend(
            ["start", "echo:Marlin 2.1.2 (frepslice simulator)",
             "echo: Last Updated: 2024-01-01 | Author: (frepslice)",
             "echo:Free Memory: 4096  PlannerBufferBytes: 1280"]
        )  # fmt: skip

    def reset(self, now: float) -> None:
        """Reboot: every queue, heater and position is lost; print the boot banner."""
        self._power_on(now)
        self.booted = True
        self._banner()

    def _kill(self) -> None:
        self.outbox.append("Error:Printer halted. kill() called!")
        self.killed = True
        self.hotend.target = self.bed.target = 0.0
        self.queue.clear()
        self.current = None

    # -- execution ---------------------------------------------------------------------
    def advance(self, now: float) -> None:
        """Run everything that can happen by ``now``."""
        if not self.booted and self.boot_done is not None and now >= self.boot_done:
            self.booted = True
            self._banner()
        if self.killed or not self.booted or self.link_event is not None:
            return
        self.hotend.update(now)
        self.bed.update(now)
        self.planner.retire(now)
        while True:
            if self.current is not None and not self._try_finish(now):
                break
            if self.current is None and self.queue:
                self._start(*self.queue.popleft(), now)
                self._pump(now)
                continue
            self._pump(now)
            if not self.queue or self.current is not None:
                break
        self._periodic(now)

    def _periodic(self, now: float) -> None:
        if self.autoreport > 0 and now >= self.next_report:
            self.outbox.append(" " + self._temperatures())
            self.next_report = now + self.autoreport
        if self.current is not None and now >= self.next_keepalive:
            if self.current.wait in (_Wait.HOTEND, _Wait.BED):
                self.outbox.append(" " + self._temperatures() + " W:?")
                self.next_keepalive = now + 1.0
            else:
                self.outbox.append("echo:busy: processing")
                self.next_keepalive = now + self.settings.keepalive

    def next_event(self, now: float) -> float | None:
        """Return the next time something happens without new input, or None."""
        if not self.booted:
            return self.boot_done
        if self.killed:
            return None
        times = [self.next_report] if self.autoreport > 0 else []
        run = self.current
        if run is not None:
            times.append(self.next_keepalive)
            if run.wait is _Wait.PLANNER_SLOT:
                times.append(self.planner.next_end() or now)
            elif run.wait is _Wait.IDLE_THEN_DWELL:
                times.append(self.planner.idle_at(now))
            elif run.wait is _Wait.DWELL:
                times.append(run.deadline)
            else:
                heater = self.hotend if run.wait is _Wait.HOTEND else self.bed
                times.append(now + heater.time_to_target())
        elif self.queue:
            times.append(now)
        return min(times) if times else None

    def _ok(self, extra: str = "") -> None:
        if self.faults.drop_ok():
            return
        if extra:
            self.outbox.append(f"ok {extra}")
        elif self.settings.advanced_ok:
            # Marlin prints the N of the command at the queue's read index, which still
            # occupies its slot until after the ok; the planner ring keeps one block unused.
            free = self.settings.machine.planner_blocks - 1 - len(self.planner._ends)
            queue_free = self.settings.bufsize - len(self.queue) - 1
            number = "" if self.serving is None else f"N{self.serving} "
            self.outbox.append(f"ok {number}P{max(free, 0)} B{queue_free}")
        else:
            self.outbox.append("ok")

    def _start(self, command: str, number: int | None, now: float) -> None:
        self.on_executed(command)
        self.serving = number
        code = command_word(command)
        params = words(command)
        self.next_keepalive = now + self.settings.keepalive
        if code in ("G0", "G1", "G2", "G3"):
            # Arcs (ARC_SUPPORT) are planned as their chord: the end point is exact,
            # the move time a slight underestimate.
            self.current = _Running(command, code, _Wait.PLANNER_SLOT)
        elif code in ("G28", "G29", "G4", "M400"):
            dwell = self._dwell_of(code, params)
            self.current = _Running(command, code, _Wait.IDLE_THEN_DWELL, dwell=dwell)
        elif code in ("M109", "M190"):
            heater = self.hotend if code == "M109" else self.bed
            target = params.get("S", params.get("R", heater.target))
            heater.set_target(now, target)
            self.current = _Running(command, code, _Wait.HOTEND if code == "M109" else _Wait.BED)
            self.next_keepalive = now + 1.0
        else:
            self._immediate(code, params, command, now)
            return
        self._try_finish(now)

    def _dwell_of(self, code: str, params: dict[str, float]) -> float:
        scale = self.settings.machine.time_scale
        if code == "G4":
            return (params.get("P", 0.0) / 1000.0 + params.get("S", 0.0)) / scale
        if code == "M400":
            return 0.0
        fixed = _LONG_DWELL_CODES[code]
        return (fixed if fixed is not None else self.settings.machine.homing_time) / scale

    def _try_finish(self, now: float) -> bool:
        run = self.current
        assert run is not None
        if run.wait is _Wait.PLANNER_SLOT:
            if self.planner.free(now) <= 0:
                return False
            self._plan_move(run.command, now)
        elif run.wait is _Wait.IDLE_THEN_DWELL:
            if self.planner.idle_at(now) > now:
                return False
            if run.dwell > 0:
                run.wait, run.deadline = _Wait.DWELL, now + run.dwell
                return False
            self._finish_long(run)
        elif run.wait is _Wait.DWELL:
            if now < run.deadline:
                return False
            self._finish_long(run)
        else:
            heater = self.hotend if run.wait is _Wait.HOTEND else self.bed
            heater.update(now)
            if not heater.reached():
                return False
        self.current = None
        self._ok()
        return True

    def _finish_long(self, run: _Running) -> None:
        if run.code == "G28":
            axes = [i for i, a in enumerate("XYZ") if a in run.command.upper()[3:]] or [0, 1, 2]
            for i in axes:
                self.position[i] = 0.0

    def _plan_move(self, command: str, now: float) -> None:
        params = words(command)
        target = list(self.position)
        for i, axis in enumerate("XYZE"):
            if axis in params:
                relative = self.relative_xyz or (axis == "E" and self.relative_e)
                target[i] = self.position[i] + params[axis] if relative else params[axis]
        if "F" in params:
            self.feedrate = params["F"]
        delta = (target[0] - self.position[0], target[1] - self.position[1],
                 target[2] - self.position[2], target[3] - self.position[3])  # fmt: skip
        self.planner.add(now, delta, self.feedrate * self.feed_factor)
        self.position = target

    def _temperatures(self) -> str:
        return f"{self.hotend.report('T')} {self.bed.report('B')} @:0 B@:0"

    def _immediate(self, code: str, params: dict[str, float], command: str, now: float) -> None:
        match code:
            case "M105":
                self._ok(self._temperatures())
                return
            case "M104" | "M140":
                (self.hotend if code == "M104" else self.bed).set_target(now, params.get("S", 0))
            case "M110":
                self.last_n = int(params.get("N", 0))
            case "M112":
                self._kill()
                return
            case "M114":
                x, y, z, e = self.position
                self.outbox.append(f"X:{x:.2f} Y:{y:.2f} Z:{z:.2f} E:{e:.2f} Count X:0 Y:0 Z:0")
            case "M115":
                self._report_firmware()
            case "M155" if self.settings.autoreport_temp:
                self.autoreport = params.get("S", 0.0)
                self.next_report = now + self.autoreport
            case "M220":
                self.feed_factor = params.get("S", 100.0) / 100.0
            case "G90" | "G91":
                self.relative_xyz = code == "G91"
            case "M82" | "M83":
                self.relative_e = code == "M83"
            case "G92":
                for i, axis in enumerate("XYZE"):
                    if axis in params or not params:
                        self.position[i] = params.get(axis, 0.0)
            case _ if code in _SILENT_CODES:
                pass
            case _:
                self.outbox.append(f'echo:Unknown command: "{command}"')
        self._ok()

    def _report_firmware(self) -> None:
        auto = int(self.settings.autoreport_temp)
        self.outbox.extend(
            ["FIRMWARE_NAME:Marlin 2.1.2 (frepslice simulator) SOURCE_CODE_URL:"
             "github.com/MarlinFirmware/Marlin PROTOCOL_VERSION:1.0 MACHINE_TYPE:Simulated "
             "EXTRUDER_COUNT:1 UUID:00000000-0000-0000-0000-000000000000",
             "Cap:SERIAL_XON_XOFF:0", "Cap:BINARY_FILE_TRANSFER:0", "Cap:EEPROM:0",
             "Cap:VOLUMETRIC:1", f"Cap:AUTOREPORT_TEMP:{auto}", "Cap:PROGRESS:0",
             "Cap:AUTOLEVEL:0", "Cap:Z_PROBE:0", "Cap:LEVELING_DATA:0",
             "Cap:EMERGENCY_PARSER:0", "Cap:HOST_ACTION_COMMANDS:0",
             "Cap:EXTENDED_M20:0"]
        )  # fmt: skip
