"""Fault specification for the simulated printer: parsing and seeded injection."""

from __future__ import annotations

import random
from dataclasses import dataclass, fields

__all__ = ["FaultSpec", "FaultInjector", "FAULT_GRAMMAR"]

FAULT_GRAMMAR = """\
SPEC    := ITEM ("," ITEM)*
ITEM    := KEY "=" VALUE
KEY     := corrupt | drop-ok | resend | disconnect-at | reset-at | thermal-at | seed
corrupt=P        flip one bit in a fraction P of received numbered lines (between the
                 line number and the '*'), so Marlin reports a checksum mismatch
drop-ok=P        a fraction P of 'ok' replies is never sent
resend=P         a fraction P of good numbered lines is refused with a spurious
                 'Error:checksum mismatch' and 'Resend:' for that same line
disconnect-at=N  the USB link drops when line N arrives (once); the port reappears
                 as a freshly booted printer
reset-at=N       the board reboots when line N arrives (once): queues lost, 'start'
thermal-at=N     thermal runaway when line N arrives (once): heaters off, kill()
seed=S           seed of the random faults (default 0)
Example: corrupt=0.02,drop-ok=0.01,resend=0.01,disconnect-at=500,seed=1
"""


@dataclass(frozen=True)
class FaultSpec:
    """Faults to inject; probabilities are per line, ``*_at`` fields are line numbers (N)."""

    corrupt: float = 0.0
    drop_ok: float = 0.0
    resend: float = 0.0
    disconnect_at: int | None = None
    reset_at: int | None = None
    thermal_at: int | None = None
    seed: int = 0

    @classmethod
    def parse(cls, spec: str | None) -> FaultSpec:
        """Parse a SPEC string (see ``FAULT_GRAMMAR``).

        Raises
        ------
        ValueError
            On an unknown key or a bad value; the message names the item.

        Examples
        --------
        >>> FaultSpec.parse("corrupt=0.02,reset-at=800,seed=1")
        FaultSpec(corrupt=0.02, drop_ok=0.0, resend=0.0, disconnect_at=None, reset_at=800, \
thermal_at=None, seed=1)
        """
        if not spec or not spec.strip():
            return cls()
        known = {f.name: f for f in fields(cls)}
        values: dict[str, float | int] = {}
        for item in spec.split(","):
            key, sep, raw = item.strip().partition("=")
            name = key.strip().replace("-", "_")
            if not sep or name not in known:
                raise ValueError(f"fault spec item {item.strip()!r}: expected KEY=VALUE with KEY "
                                 "one of corrupt, drop-ok, resend, disconnect-at, reset-at, "
                                 "thermal-at, seed")
            try:
                value: float | int = float(raw) if name in ("corrupt", "drop_ok", "resend") \
                    else int(raw)
            except ValueError:
                raise ValueError(f"fault spec item {item.strip()!r}: bad number") from None
            if isinstance(value, float) and not 0.0 <= value <= 1.0:
                raise ValueError(f"fault spec item {item.strip()!r}: must be within 0..1")
            values[name] = value
        return cls(**values)  # type: ignore[arg-type]


class FaultInjector:
    """Decides, with a seeded generator, which faults hit which line."""

    def __init__(self, spec: FaultSpec) -> None:
        self.spec = spec
        self._rng = random.Random(spec.seed)
        self._fired: set[str] = set()
        #: How many ``ok`` replies :meth:`drop_ok` has swallowed.
        self.dropped_oks = 0

    def once_at(self, kind: str, line: int) -> bool:
        """Return True the first time line ``line`` reaches the ``*_at`` fault ``kind``."""
        at = getattr(self.spec, f"{kind}_at")
        if at is None or line != at or kind in self._fired:
            return False
        self._fired.add(kind)
        return True

    def corrupt(self, line: bytes) -> bytes:
        """Return ``line``, with one bit flipped inside its command text now and then."""
        if self.spec.corrupt <= 0 or self._rng.random() >= self.spec.corrupt:
            return line
        start = line.find(b" ") + 1
        end = line.rfind(b"*")
        if not line.startswith(b"N") or start <= 0 or end <= start:
            return line
        pos = self._rng.randrange(start, end)
        flipped = line[pos] ^ (1 << self._rng.randrange(0, 5))
        # Keep the corruption inside the line, as a bit error would not create a line break.
        if flipped in (10, 13) or flipped == ord("*"):
            flipped = ord("#")
        return line[:pos] + bytes([flipped]) + line[pos + 1 :]

    def spurious_resend(self) -> bool:
        """Return True if this good line should be refused anyway."""
        return self.spec.resend > 0 and self._rng.random() < self.spec.resend

    def drop_ok(self) -> bool:
        """Return True if this ``ok`` should be lost."""
        drop = self.spec.drop_ok > 0 and self._rng.random() < self.spec.drop_ok
        self.dropped_oks += drop
        return drop
