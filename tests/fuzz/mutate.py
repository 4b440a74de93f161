"""What the fuzz generators share: a small model, cheap commands, nasty text and mutation."""

from __future__ import annotations

import random

__all__ = ["COARSE", "NASTY_NUMBERS", "NASTY_TEXT", "RENDER", "SMALL_MODEL", "mutate", "number"]

#: A small solid and a coarse machine: slicing it takes well under a second.
SMALL_MODEL = b"import frep\nmodel = frep.sphere(3) | frep.box((4, 4, 2), (0, 0, -2))\n"
COARSE = ("--set", "nozzle_diameter=1.0", "--set", "layer_height=0.8",
          "--set", "first_layer_height=0.8", "--set", "extrusion_width=1.2",
          "--set", "resolution=0.5", "--set", "skirt_loops=0", "--set", "perimeters=1",
          "--set", "top_layers=1", "--set", "bottom_layers=1", "--set", "thumbnails=")
RENDER = ("--size", "24", "--supersample", "1", "--no-shadows")

#: Text that has broken readers: numbers past every limit, non-numbers, odd characters.
NASTY_NUMBERS = ["nan", "inf", "-inf", "1e-300", "1e300", "-1e300", "9" * 400, "9" * 5000,
                 "-" + "9" * 400, "0", "-0", "-1", "1e", ".", "0x10", "1_000", "+", "1e-30",
                 "4294967296", "18446744073709551617", "3.4e38", "2.5e-308", "\u0663",
                 "\u00b2", "\uff13", ""]
NASTY_TEXT = ["", "\n", "\r\n", "\x00", "\xff", "\u2028", "\t", "'", '"', "\\", "{", "}", "[",
              "]", "=", "#", ";", "(", ")", "--", "/*", "\ufeff", "\U0001f600", "a" * 5000]


def number(rng: random.Random, typical: float, nasty: float = 0.3) -> str:
    """A number as text: from :data:`NASTY_NUMBERS` with probability ``nasty``, else
    near ``typical`` (and now and then far from it)."""
    if rng.random() < nasty:
        return rng.choice(NASTY_NUMBERS)
    factors = [0.5, 0.8, 1, 1, 1.25, 2] if rng.random() < 0.8 else [0, 1e-9, 0.01, 100, 1e6, -1]
    value = typical * rng.choice(factors)
    return repr(value) if rng.random() < 0.7 or value != int(value) else str(int(value))


def mutate(rng: random.Random, text: str, alphabet: list[str]) -> str:
    """``text`` with a few edits: characters dropped, doubled, swapped or replaced, numbers
    swapped for nasty ones, lines repeated."""
    out = text
    for _ in range(rng.randint(1, 4)):
        if not out:
            out = rng.choice(alphabet)
            continue
        i = rng.randrange(len(out))
        op = rng.randrange(6)
        if op == 0:
            out = out[:i] + out[i + rng.randint(1, 5):]
        elif op == 1:
            out = out[:i] + rng.choice(alphabet) + out[i:]
        elif op == 2:
            j = rng.randrange(len(out))
            out = out[:i] + out[j:j + rng.randint(1, 20)] + out[i:]
        elif op == 3:
            digits = [k for k, c in enumerate(out) if c.isdigit()]
            if digits:
                k = rng.choice(digits)
                out = out[:k] + rng.choice(NASTY_NUMBERS) + out[k + 1:]
        elif op == 4:
            lines = out.splitlines(keepends=True)
            k = rng.randrange(len(lines))
            out = "".join(lines[:k] + [lines[k]] * rng.choice([2, 3, 50]) + lines[k:])
        else:
            out = out[:i] + rng.choice(NASTY_TEXT) + out[i:]
    return out
