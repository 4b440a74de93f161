"""G-code moves of one layer: the nozzle's state, flavour commands, the move writer."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slicer.gcode.arcs import Arc, fit_arcs
from slicer.gcode.estimate import MotionLog
from slicer.plan.toolpaths import Path
from slicer.settings.fdm import Profile


def extrusion_per_mm(width: float, height: float, filament_diameter: float) -> float:
    """Filament length per mm of an extruded line of ``width`` x ``height`` (mm).

    The line's cross-section is a rectangle with semicircular sides
    (``(w - h) h + pi h^2 / 4``), over the filament's cross-section.
    """
    area = (width - height) * height + math.pi * height * height / 4
    return area / (math.pi * filament_diameter * filament_diameter / 4)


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
    """Accumulates the moves of one layer, tracking nozzle state, E and motion."""

    def __init__(self, profile: Profile, state: Nozzle, scale: float = 1.0) -> None:
        self.p = profile
        self.s = state
        self.scale = scale  # extrusion speeds times this (slowing down short layers)
        self.out: list[str] = []
        self.log = MotionLog(profile.machine.max_jerk)
        self.filament = 0.0
        self.retractions = 0
        m = profile.machine
        self.accel = m.max_acceleration
        self.travel_accel = m.travel_acceleration or m.max_acceleration
        self.flavor = m.flavor

    def _f(self, mm_s: float) -> str:
        f = round(mm_s * 60.0)
        if f == self.s.f:
            return ""
        self.s.f = f
        return f" F{f}"

    def _e(self, delta: float) -> str:
        if self.p.gcode.absolute_extrusion:
            self.s.e += delta
            return f" E{self.s.e:.5f}"
        return f" E{delta:.5f}"

    def fan(self, speed: float) -> None:
        if self.s.fan is None or abs(self.s.fan - speed) > 1e-9:
            self.out.append(fan_command(self.flavor, speed))
            self.s.fan = speed

    def _z(self, z: float) -> None:
        dz = max(abs(z - self.s.z), 0.01)
        self.out.append(f"G1 Z{z:.3f}{self._f(self.p.machine.max_z_speed)}")
        self.log.pause(dz / self.p.machine.max_z_speed, "Layer change")

    def retract(self) -> None:
        r = self.p.retraction
        if self.s.retracted or (r.length <= 0 and not r.firmware):
            return
        if r.firmware:
            self.out.append("G10")
        else:
            self.out.append(f"G1{self._e(-r.length)}{self._f(r.speed)}")
        self.log.pause(r.length / r.speed, "Retract")
        self.retractions += 1
        self.s.retracted = True
        if r.z_hop > 0:
            self.out.append(f"G1 Z{self.s.z + r.z_hop:.3f}{self._f(self.p.machine.max_z_speed)}")
            self.log.pause(r.z_hop / self.p.machine.max_z_speed, "Retract")

    def unretract(self) -> None:
        r = self.p.retraction
        if not self.s.retracted:
            return
        if r.z_hop > 0:
            self.out.append(f"G1 Z{self.s.z:.3f}{self._f(self.p.machine.max_z_speed)}")
            self.log.pause(r.z_hop / self.p.machine.max_z_speed, "Retract")
        if r.firmware:
            self.out.append("G11")
        else:
            self.out.append(f"G1{self._e(r.length)}{self._f(r.speed)}")
        self.log.pause(r.length / r.speed, "Retract")
        self.s.retracted = False

    def lift_to(self, z: float) -> None:
        hop = self.p.retraction.z_hop if self.s.retracted else 0.0
        self._z(z + hop)
        self.s.z = z

    def travel(self, route: np.ndarray, retract: bool) -> None:
        """Travel through the points of ``route`` (n, 2), its first being the nozzle."""
        end = route[-1]
        d = math.hypot(end[0] - self.s.x, end[1] - self.s.y)
        if d < 1e-4 and len(route) <= 2:
            return
        if retract:
            self.retract()
        v = self.p.speed.travel
        for x, y in route[1:]:
            seg = math.hypot(x - self.s.x, y - self.s.y)
            if seg < 1e-4:
                continue
            u = _unit(x - self.s.x, y - self.s.y)
            self.out.append(f"G0 X{x:.3f} Y{y:.3f}{self._f(v)}")
            self.log.move(seg, u, u, v, self.travel_accel, "Travel")
            self.s.x, self.s.y = float(x), float(y)

    def extrude(self, path: Path, height: float, speed: float) -> None:
        pts = path.points
        if path.closed:
            pts = np.vstack((pts, pts[:1]))
        self.unretract()
        fil_area = math.pi * self.p.filament.diameter ** 2 / 4
        k = path.area / fil_area if path.area > 0 else \
            extrusion_per_mm(path.width, height, self.p.filament.diameter)
        label = path.feature.value
        f = self._f(speed)
        g = self.p.gcode
        moves = fit_arcs(pts, g.arc_tolerance) if g.arc_fitting and len(pts) > 3 else \
            [(float(x), float(y)) for x, y in pts[1:]]
        for mv in moves:
            x0, y0 = self.s.x, self.s.y
            if isinstance(mv, Arc):
                x1, y1 = mv.end
                d = mv.length
                i, j = mv.centre[0] - x0, mv.centre[1] - y0
                sign = 1.0 if mv.ccw else -1.0
                u_in = (-sign * j / mv.radius, sign * i / mv.radius)
                ex, ey = x1 - mv.centre[0], y1 - mv.centre[1]
                u_out = (-sign * ey / mv.radius, sign * ex / mv.radius)
                code = "G3" if mv.ccw else "G2"
                self.out.append(f"{code} X{x1:.3f} Y{y1:.3f} I{i:.3f} J{j:.3f}"
                                f"{self._e(d * k)}{f}")
            else:
                x1, y1 = mv
                d = math.hypot(x1 - x0, y1 - y0)
                if d < 1e-5:
                    continue
                u_in = u_out = _unit(x1 - x0, y1 - y0)
                self.out.append(f"G1 X{x1:.3f} Y{y1:.3f}{self._e(d * k)}{f}")
            f = ""
            self.filament += d * k
            self.log.move(d, u_in, u_out, speed, self.accel, label)
            self.s.x, self.s.y = x1, y1
