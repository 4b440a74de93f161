"""G-code moves of one layer: the nozzle's state, flavour commands, the move writer."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from slicer.gcode.arcs import Arc, fit_arcs
from slicer.gcode.estimate import MotionLog
from slicer.gcode.segments import MIN_MOVE, Segments, extrusion_per_mm, walk_moves
from slicer.settings.fdm import Profile

__all__ = ["Nozzle", "Writer", "bed_temp", "extrusion_per_mm", "fan_command", "nozzle_temp",
           "progress_command"]

#: Templates of the numbered lines; every number of a layer goes through one ``%``
#: (C formatting of a whole layer beats a pass of numpy fixed-point digits at layer sizes).
LINE = "G1 X%.3f Y%.3f E%.5f"
ARC = {True: "G3 X%.3f Y%.3f I%.3f J%.3f E%.5f", False: "G2 X%.3f Y%.3f I%.3f J%.3f E%.5f"}
_Z, _RETRACT, _TRAVEL = "G1 Z%.3f", "G1 E%.5f", "G0 X%.3f Y%.3f"


# -- flavours: the commands that differ between firmwares ---------------------------------

def progress_command(flavor: str, pct: int, minutes: int) -> str:
    """The M73 progress command in the flavour's form."""
    return f"M73 P{pct}" if flavor in ("marlin", "klipper") else f"M73 P{pct} R{minutes}"


def fan_command(flavor: str, speed: float) -> str:
    """The part-cooling fan at ``speed`` (0..1) in the flavour's form."""
    if flavor == "reprapfirmware":
        return f"M106 P0 S{speed:.2f}"
    return "M107" if speed <= 0 else f"M106 S{round(255 * speed)}"


def nozzle_temp(flavor: str, t: float) -> str:
    """Set the nozzle to ``t`` degrees C without waiting, in the flavour's form."""
    if flavor == "klipper":
        return f"SET_HEATER_TEMPERATURE HEATER=extruder TARGET={t:g}"
    if flavor == "reprapfirmware":
        return f"M568 P0 S{t:g} A2"
    return f"M104 S{t:g}"


def bed_temp(flavor: str, t: float) -> str:
    """Set the bed to ``t`` degrees C without waiting, in the flavour's form."""
    if flavor == "klipper":
        return f"SET_HEATER_TEMPERATURE HEATER=heater_bed TARGET={t:g}"
    return f"M140 S{t:g}"


@dataclass
class Nozzle:
    """Where the machine is, carried from layer to layer while the program is written."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    e: float = 0.0
    f: int | None = None
    retracted: bool = False
    extruded: bool = False
    fan: float | None = None


def _unit(dx: float, dy: float) -> tuple[float, float]:
    d = math.hypot(dx, dy)
    return (dx / d, dy / d) if d > 0 else (1.0, 0.0)


class Writer:
    """Accumulates the lines of one layer, tracking nozzle state, E and motion.

    Lines are kept as ``%`` templates (one per line) and their numbers in
    arrays, runs of extrusion moves added whole. Feed rates are
    settled at the end: each move asks for one, and F is written on the lines
    that ask for a new one (an extrusion that writes no line still sets it).
    :meth:`finish` settles F, the E axis and the filament, :meth:`text` formats
    the layer at once, and :meth:`slowed` gives the same moves at slower
    extrusion speeds without writing them again.
    """

    def __init__(self, profile: Profile, state: Nozzle, scale: float = 1.0) -> None:
        self.p = profile
        self.s = state
        self.scale = scale  # extrusion speeds times this (slowing down short layers)
        self.log = MotionLog(profile.machine.max_jerk)
        self.filament = 0.0
        self.retractions = 0
        m = profile.machine
        self.accel = m.max_acceleration
        self.travel_accel = m.travel_acceleration or m.max_acceleration
        self.flavor = m.flavor
        self.travel_speed = profile.speed.travel
        self.absolute = profile.gcode.absolute_extrusion
        self.min_speed = profile.cooling.min_print_speed
        self._tpl: list[str] = []
        self._vals: list[float] = []  # numbers since the last array in _chunks
        self._chunks: list[np.ndarray] = []  # the numbers in order, (n,) each
        self._count = 0  # numbers so far
        self._e_at: list[range] = []  # where E deltas sit among them (absolute E turns them)
        self._fil: list = []  # filament of every extrusion, in order
        #: Feed rates asked for, in order: (template index or -1, mm/s, an extrusion's).
        self._feeds: list[tuple[int, float, bool]] = []
        self._runs: list[tuple[int, float]] = []  # extrusion runs of the log, unscaled speed
        self._marks: list[tuple[int, int]] = []  # (template index, F) written
        self._e0, self._f0 = state.e, state.f
        self._text: str | None = None

    # -- the text -------------------------------------------------------------------------

    def line(self, text: str) -> None:
        """Add a line written as it is (a comment, a fan or temperature command)."""
        self._tpl.append(text.replace("%", "%%") if "%" in text else text)

    def _numbered(self, template: str, values: list[float], e_last: bool = False) -> None:
        if e_last and self.absolute:
            at = self._count + len(values) - 1
            self._e_at.append(range(at, at + 1))
        self._tpl.append(template)
        self._vals.extend(values)
        self._count += len(values)

    def _numbers(self) -> np.ndarray:
        """Every number of the layer in order, (n,)."""
        if self._vals or not self._chunks:
            self._chunks.append(np.array(self._vals, float))
            self._vals = []
        if len(self._chunks) > 1:
            self._chunks = [np.concatenate(self._chunks)]
        return self._chunks[0]

    def _speed(self, v: float, extrusion: bool) -> float:
        return max(v * self.scale, min(v, self.min_speed)) if extrusion else v

    def _settle_feeds(self) -> None:
        """F on the lines whose feed rate differs from the one before; the nozzle's F."""
        if not self._feeds:
            self._marks = []
            return
        at, v, extrusion = np.array(self._feeds, float).T
        speed = np.where(extrusion > 0, np.maximum(v * self.scale, np.minimum(v, self.min_speed)),
                         v)
        f = np.rint(speed * 60.0).astype(np.int64)  # round() of each, half to even as it
        before = np.concatenate(([-1 if self._f0 is None else self._f0], f[:-1]))
        new = np.flatnonzero((f != before) & (at >= 0))
        self._marks = list(zip(at[new].astype(int).tolist(), f[new].tolist(), strict=True))
        self.s.f = int(f[-1])

    def finish(self) -> None:
        """Settle F, the E axis (absolute E counts up through the layer) and the filament."""
        self._settle_feeds()
        if self._fil:
            self.filament = float(np.cumsum(np.concatenate(self._fil))[-1])
        vals = self._numbers()  # one array from here on: slowed copies share it
        if self.absolute and self._e_at:
            at = np.concatenate([np.arange(r.start, r.stop, r.step) for r in self._e_at])
            vals = vals.copy()  # it may be a view of the Segments' arrays
            e = np.cumsum(np.concatenate(([self._e0], vals[at])))
            vals[at] = e[1:]
            self.s.e = float(e[-1])
            self._chunks = [vals]
            self._e_at = []

    def slowed(self, scale: float) -> Writer:
        """The finished layer with its extrusion speeds times ``scale`` (never below the
        minimum print speed): other F values and times, the same moves; sets the nozzle's F."""
        wr = copy.copy(self)
        wr.scale = scale
        wr.log = self.log.with_speeds({i: wr._speed(v, True) for i, v in self._runs})
        wr._text = None
        wr._settle_feeds()
        return wr

    def text(self) -> str:
        """The layer's lines, newline-separated (no newline after the last)."""
        if self._text is None:
            tpl = self._tpl
            if self._marks:
                tpl = list(tpl)
                for at, f in self._marks:
                    tpl[at] += f" F{f}"
            self._text = "\n".join(tpl) % tuple(self._numbers().tolist())
        return self._text

    @property
    def lines(self) -> int:
        """How many lines the layer holds."""
        return len(self._tpl)

    # -- moves ----------------------------------------------------------------------------

    def _feed(self, v: float, extrusion: bool = False) -> None:
        """Ask for feed rate ``v`` mm/s on the line written last (-1: on none)."""
        self._feeds.append((len(self._tpl) - 1, v, extrusion))

    def fan(self, speed: float) -> None:
        if self.s.fan is None or abs(self.s.fan - speed) > 1e-9:
            self.line(fan_command(self.flavor, speed))
            self.s.fan = speed

    def _z(self, z: float) -> None:
        dz = max(abs(z - self.s.z), 0.01)
        self._numbered(_Z, [z])
        self._feed(self.p.machine.max_z_speed)
        self.log.pause(dz / self.p.machine.max_z_speed, "Layer change")

    def _retraction(self, length: float, speed: float) -> None:
        self._numbered(_RETRACT, [length], e_last=True)
        self._feed(speed)

    def _hop(self, z: float) -> None:
        self._numbered(_Z, [z])
        self._feed(self.p.machine.max_z_speed)
        self.log.pause(self.p.retraction.z_hop / self.p.machine.max_z_speed, "Retract")

    def retract(self) -> None:
        r = self.p.retraction
        if self.s.retracted or (r.length <= 0 and not r.firmware):
            return
        if r.firmware:
            self.line("G10")
        else:
            self._retraction(-r.length, r.speed)
        self.log.pause(r.length / r.speed, "Retract")
        self.retractions += 1
        self.s.retracted = True
        if r.z_hop > 0:
            self._hop(self.s.z + r.z_hop)

    def unretract(self) -> None:
        r = self.p.retraction
        if not self.s.retracted:
            return
        if r.z_hop > 0:
            self._hop(self.s.z)
        if r.firmware:
            self.line("G11")
        else:
            self._retraction(r.length, r.speed)
        self.log.pause(r.length / r.speed, "Retract")
        self.s.retracted = False

    def lift_to(self, z: float) -> None:
        hop = self.p.retraction.z_hop if self.s.retracted else 0.0
        self._z(z + hop)
        self.s.z = z

    def travel(self, route: np.ndarray, retract: bool) -> None:
        """Travel through the points of ``route`` (n, 2), its first being the nozzle."""
        if len(route) == 2:
            self.travel_to(*route[-1].tolist(), retract=retract)
            return
        if len(route) < 2:
            return
        if retract:
            self.retract()
        for x, y in route[1:].tolist():
            self._travel_move(x, y)

    def travel_to(self, x: float, y: float, retract: bool) -> None:
        """Travel straight to (``x``, ``y``); nothing when the nozzle is within 0.1 um."""
        if retract and math.hypot(x - self.s.x, y - self.s.y) >= 1e-4:
            self.retract()
        self._travel_move(x, y)

    def _travel_move(self, x: float, y: float) -> None:
        dx, dy = x - self.s.x, y - self.s.y
        seg = math.hypot(dx, dy)
        if seg < 1e-4:
            return
        v = self.travel_speed
        self._feeds.append((len(self._tpl), v, False))
        self._tpl.append(_TRAVEL)
        self._vals += (x, y)
        self._count += 2
        u = (dx / seg, dy / seg)
        self.log.move(seg, u, u, v, self.travel_accel, "Travel")
        self.s.x, self.s.y = x, y

    def extrude(self, segs: Segments, p: int, path_points: np.ndarray, closed: bool,
                label: str, speed: float) -> None:
        """Extrude path ``p`` of ``segs`` (its ``path_points`` (n, 2)) at ``speed`` mm/s,
        times the writer's scale (never below the minimum print speed)."""
        if self.s.retracted:
            self.unretract()
        g = self.p.gcode
        if g.arc_fitting and len(path_points) + closed > 3:
            pts = np.vstack((path_points, path_points[:1])) if closed else path_points
            self._arcs(fit_arcs(pts, g.arc_tolerance), segs.flow[p], label, speed)
            return
        a, b = segs.bounds[p], segs.bounds[p + 1]
        if segs.clean[p] and (self.s.x, self.s.y) == segs.start[p]:
            xyf, length, u = segs.xyf[a:b], segs.length[a:b], segs.u[a:b]
            end: tuple[float, float] | None = segs.end[p]  # the last move's, as floats
        else:
            xyf, length, u = walk_moves(segs, p, self.s.x, self.s.y)
            end = None
        m = len(length)
        self._feeds.append((len(self._tpl) if m else -1, speed, True))
        if m == 0:
            return
        if self.absolute:
            at = self._count + 2
            self._e_at.append(range(at, at + 3 * m, 3))
        self._tpl += [LINE] * m
        if self._vals:
            self._chunks.append(np.array(self._vals, float))
            self._vals = []
        self._chunks.append(xyf.reshape(-1))
        self._count += 3 * m
        self._fil.append(xyf[:, 2])
        self._runs.append((len(self.log.runs), speed))
        self.log.moves(length, u, u, max(speed * self.scale, min(speed, self.min_speed)),
                       self.accel, label)
        self.s.x, self.s.y = end if end is not None else xyf[-1, :2].tolist()

    def _arcs(self, moves: list[tuple[float, float] | Arc], k: float, label: str,
              speed: float) -> None:
        """Write arc-fitted moves: G2/G3 arcs and the G1 lines between them."""
        lengths, u_in, u_out, fil = [], [], [], []
        first = len(self._tpl)
        for mv in moves:
            x0, y0 = self.s.x, self.s.y
            if isinstance(mv, Arc):
                x1, y1 = mv.end
                d = mv.length
                i, j = mv.centre[0] - x0, mv.centre[1] - y0
                sign = 1.0 if mv.ccw else -1.0
                u_in.append((-sign * j / mv.radius, sign * i / mv.radius))
                ex, ey = x1 - mv.centre[0], y1 - mv.centre[1]
                u_out.append((-sign * ey / mv.radius, sign * ex / mv.radius))
                self._numbered(ARC[mv.ccw], [x1, y1, i, j, d * k], e_last=True)
            else:
                x1, y1 = mv
                d = math.hypot(x1 - x0, y1 - y0)
                if d < MIN_MOVE:
                    continue
                u = _unit(x1 - x0, y1 - y0)
                u_in.append(u)
                u_out.append(u)
                self._numbered(LINE, [x1, y1, d * k], e_last=True)
            lengths.append(d)
            fil.append(d * k)
            self.s.x, self.s.y = x1, y1
        self._feeds.append((first if lengths else -1, speed, True))
        if lengths:
            self._fil.append(np.array(fil))
            self._runs.append((len(self.log.runs), speed))
            self.log.moves(np.array(lengths), np.array(u_in), np.array(u_out),
                           self._speed(speed, True), self.accel, label)
