"""Physical model of the simulated printer: a 16-block motion planner and heaters."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

__all__ = ["Heater", "MachineSettings", "Planner"]


@dataclass(frozen=True)
class MachineSettings:
    """Physical parameters of the simulated machine.

    Attributes
    ----------
    time_scale : float
        Physical processes (moves, heating, homing, dwells) run this many times faster than
        real time; byte pacing on the serial link is not affected.
    instant_moves : bool
        Moves take no time at all, so the planner never holds back the serial stream.
    planner_blocks : int
        Planner ring size (Marlin ``BLOCK_BUFFER_SIZE``).
    acceleration : float
        mm/s^2, for every axis.
    max_feedrate : float
        mm/s cap on any move.
    min_segment_time : float
        Seconds; Marlin ``DEFAULT_MINSEGMENTTIME``, applied when the planner drains (SLOWDOWN).
    hotend_rate, bed_rate, cool_rate : float
        Degrees per second of heating (hot end, bed) and of cooling.
    homing_time : float
        Seconds one G28 takes.
    hotend_max, bed_max : float
        Highest target, degrees C: higher ones are held there, as Marlin limits a
        target to its MAXTEMP less the overshoot margin.
    """

    time_scale: float = 1.0
    instant_moves: bool = False
    planner_blocks: int = 16
    acceleration: float = 1000.0
    max_feedrate: float = 300.0
    min_segment_time: float = 0.020
    hotend_rate: float = 3.0
    bed_rate: float = 1.0
    cool_rate: float = 1.5
    homing_time: float = 3.0
    ambient: float = 21.0
    hotend_max: float = 285.0
    bed_max: float = 120.0


def _trapezoid_time(distance: float, v_in: float, v_max: float, v_out: float, accel: float) -> float:
    """Seconds to travel ``distance`` entering at ``v_in``, cruising at most at ``v_max``."""
    d_acc = (v_max * v_max - v_in * v_in) / (2 * accel)
    d_dec = (v_max * v_max - v_out * v_out) / (2 * accel)
    if d_acc + d_dec <= distance:
        return (v_max - v_in) / accel + (v_max - v_out) / accel + (distance - d_acc - d_dec) / v_max
    peak = math.sqrt(max((2 * accel * distance + v_in * v_in + v_out * v_out) / 2, 0.0))
    return max(peak - v_in, 0.0) / accel + max(peak - v_out, 0.0) / accel


class Planner:
    """A ring of planned moves, each finishing at a known time.

    Move time comes from distance, feed rate and acceleration, entering at the junction
    speed with the previous move (from the angle between them). The exit speed assumes the
    path goes on, since the planner cannot look ahead of what it has been given.
    """

    def __init__(self, settings: MachineSettings) -> None:
        self.settings = settings
        self._ends: deque[float] = deque()
        self._last_dir: tuple[float, float, float] | None = None
        self._last_speed = 0.0

    def retire(self, now: float) -> None:
        """Drop the blocks that have finished by ``now``."""
        while self._ends and self._ends[0] <= now:
            self._ends.popleft()
        if not self._ends:
            self._last_speed = 0.0

    def free(self, now: float) -> int:
        """Return the number of free blocks at ``now``."""
        self.retire(now)
        return self.settings.planner_blocks - len(self._ends)

    def next_end(self) -> float | None:
        """Return when the oldest block finishes, or None if idle."""
        return self._ends[0] if self._ends else None

    def idle_at(self, now: float) -> float:
        """Return when the last planned block finishes (``now`` if idle)."""
        return self._ends[-1] if self._ends else now

    def add(self, now: float, delta: tuple[float, float, float, float], feedrate: float) -> None:
        """Plan a move of ``delta`` = (dx, dy, dz, de) mm at ``feedrate`` mm/min."""
        s = self.settings
        dx, dy, dz, de = delta
        distance = math.sqrt(dx * dx + dy * dy + dz * dz) or abs(de)
        if distance == 0.0:
            return
        if s.instant_moves:
            self._ends.append(now)
            return
        speed = min(max(feedrate, 1.0) / 60.0, s.max_feedrate)
        direction = (dx / distance, dy / distance, dz / distance)
        v_in = 0.0
        if self._last_dir is not None and self._ends:
            cosine = sum(a * b for a, b in zip(direction, self._last_dir, strict=True))
            v_in = min(speed, self._last_speed) * max(cosine, 0.0)
        v_out = min(speed, math.sqrt(v_in * v_in + 2 * s.acceleration * distance))
        duration = _trapezoid_time(distance, v_in, speed, v_out, s.acceleration)
        queued = len(self._ends)
        # Marlin's SLOWDOWN: stretch short segments while the buffer is draining.
        if 2 <= queued < s.planner_blocks // 2 and duration < s.min_segment_time:
            duration += 2 * (s.min_segment_time - duration) / queued
        start = self._ends[-1] if self._ends else now
        self._ends.append(start + duration / s.time_scale)
        self._last_dir, self._last_speed = direction, v_out

    def clear(self) -> None:
        """Forget every block (board reset)."""
        self._ends.clear()
        self._last_dir, self._last_speed = None, 0.0


class Heater:
    """A heater that moves linearly towards its target."""

    def __init__(self, rate: float, settings: MachineSettings, maximum: float) -> None:
        self._rate = rate * settings.time_scale
        self._max = maximum
        self._cool = settings.cool_rate * settings.time_scale
        self._ambient = settings.ambient
        self.current = settings.ambient
        self.target = 0.0
        self._at = 0.0

    def update(self, now: float) -> None:
        """Advance the temperature to ``now``."""
        dt = max(now - self._at, 0.0)
        self._at = now
        goal = max(self.target, self._ambient)
        if self.current < goal:
            self.current = min(goal, self.current + self._rate * dt)
        else:
            self.current = max(goal, self.current - self._cool * dt)

    def set_target(self, now: float, target: float) -> None:
        """Set a new target (0 = off) at ``now``, held to the heater's maximum (a target
        that is not a number turns the heater off)."""
        self.update(now)
        self.target = min(max(target, 0.0), self._max) if math.isfinite(target) else 0.0

    def reached(self) -> bool:
        """Return True once within a degree of the target (heating) or below it (cooling)."""
        return self.target <= 0 or abs(self.current - self.target) < 1.0

    def time_to_target(self) -> float:
        """Return seconds until :meth:`reached` holds (0 if already)."""
        if self.reached():
            return 0.0
        gap = abs(self.current - self.target) - 0.99
        return gap / (self._rate if self.current < self.target else self._cool)

    def report(self, name: str) -> str:
        """Return Marlin's ``T:cur /target`` fragment."""
        return f"{name}:{self.current:.2f} /{self.target:.2f}"
