"""Fixed-point text of whole arrays of numbers, the bytes Python's ``%.Nf`` writes."""

from __future__ import annotations

import numpy as np

__all__ = ["MAX_DECIMALS", "fill", "fixed_strings", "mark"]

#: The most decimals a field may ask for; field markers are the bytes 1..MAX_DECIMALS + 1.
MAX_DECIMALS = 6

#: Past this, a scaled number's digits are not found exactly in floats: Python writes it.
_EXACT = 2.0 ** 48

_POW10F = 10.0 ** np.arange(19)
_POINT, _MINUS = ord("."), ord("-")
#: "0000" to "9999" as four bytes each.
_QUADS = np.frombuffer("".join(f"{i:04d}" for i in range(10000)).encode(), np.uint32)


def mark(decimals: int) -> str:
    """The one-character field that :func:`fill` replaces with a number of ``decimals``."""
    if not 0 <= decimals <= MAX_DECIMALS:
        raise ValueError(f"decimals must be 0..{MAX_DECIMALS} (got {decimals})")
    return chr(1 + decimals)


def _scaled(values: np.ndarray, decimals: int) -> np.ndarray:
    """``|value| * 10**decimals`` rounded as Python rounds the value's exact binary
    fraction (halves to even), as whole floats (n,).

    The float product is within half an ulp of the true one, so its nearest
    integer is right unless it lies within a few ulps of a half; those few (exact
    halves such as 0.0625, and near misses) are formatted by Python and read back.
    """
    a = np.abs(values) * _POW10F[decimals]
    k = np.rint(a)
    near = np.flatnonzero(np.abs(a - np.floor(a) - 0.5) <= 4 * np.spacing(a))
    for i in near.tolist():
        k[i] = float(("%.*f" % (decimals, abs(float(values[i])))).replace(".", ""))
    return k


def _digits(k: np.ndarray, width: int) -> np.ndarray:
    """The last ``width`` (a multiple of 4) decimal digits of each of ``k`` (n,) (whole
    floats below 2**48), leading zeros kept, as characters (n, width) uint8.

    Four digits at a time from a table: a float floor of a quotient by 10**4 is
    exact below 2**48, and float division runs on whole vectors where int64 does not.
    """
    groups = width // 4
    out = np.empty((len(k), groups), np.uint32)
    q = k
    for g in range(groups - 1, -1, -1):
        hi = np.floor(q / 1e4)
        out[:, g] = _QUADS[(q - hi * 1e4).astype(np.intp)]
        q = hi
    return out.view(np.uint8).reshape(len(k), width)


def _rows(values: np.ndarray, decimals: int) -> tuple[np.ndarray, np.ndarray]:
    """Each of ``values`` (n,) written with ``decimals``, right-aligned in rows (n, w)
    uint8 padded on the left with 0 bytes, and each one's size in characters (n,)."""
    k = _scaled(values, decimals)
    neg = np.signbit(values)  # "-0.000", as Python writes -0.0 and -0.0001
    count = np.searchsorted(_POW10F, k, side="right").clip(decimals + 1)
    width = -(-int(count.max()) // 4) * 4
    digits = _digits(k, width)
    point = decimals > 0
    w = width + point + 1
    rows = np.empty((len(k), w), np.uint8)
    rows[:, 0] = 0
    rows[:, 1:w - decimals - point] = digits[:, :width - decimals]
    if point:
        rows[:, w - decimals - 1] = _POINT
        rows[:, w - decimals:] = digits[:, width - decimals:]
    size = count + point + neg
    first = w - size  # the first column written
    rows[np.arange(w)[None, :] < first[:, None]] = 0
    rows[neg.nonzero()[0], first[neg]] = _MINUS
    return rows, size


def fill(text: str, values: np.ndarray) -> str:
    """``text`` with its fields (:func:`mark`) replaced by ``values`` (n,) in order, each
    written as ``"%.Nf" % value`` would write it (N the field's decimals).

    Only finite values below 2**48 / 10**N are written here; a text with others
    goes through Python's formatting whole, which writes the same bytes.
    """
    buf = np.frombuffer(text.encode(), np.uint8)
    at = np.flatnonzero(buf - np.uint8(1) <= MAX_DECIMALS)  # bytes 1..7; 0 wraps round
    values = np.asarray(values, float)
    if len(at) != len(values):
        raise ValueError(f"{len(at)} fields but {len(values)} values")
    if not len(at):
        return text
    decimals = buf[at] - 1
    if not np.all(np.abs(values) * _POW10F[decimals] < _EXACT):  # NaN fails too
        return _python_fill(text, values)
    kinds = np.flatnonzero(np.bincount(decimals, minlength=MAX_DECIMALS + 1))
    parts = []
    for d in kinds.tolist():
        which = np.flatnonzero(decimals == d) if len(kinds) > 1 else slice(None)
        parts.append((which, *_rows(values[which], d)))
    w = max(rows.shape[1] for _, rows, _ in parts)
    # Each field becomes w bytes, the number right-aligned after 0 bytes, then every
    # 0 byte goes.
    reps = np.ones(len(buf), np.intp)
    reps[at] = w
    wide = np.repeat(buf, reps)
    slot = at + (w - 1) * np.arange(len(at))
    for which, rows, _ in parts:
        cols = np.arange(w - rows.shape[1], w)
        wide[slot[which][:, None] + cols] = rows
        if rows.shape[1] < w:
            wide[slot[which][:, None] + np.arange(w - rows.shape[1])] = 0
    return wide[wide != 0].tobytes().decode()


def _python_fill(text: str, values: np.ndarray) -> str:
    fields = {mark(d): "%%.%df" % d for d in range(MAX_DECIMALS + 1)}
    template = text.replace("%", "%%")
    for m, f in fields.items():
        template = template.replace(m, f)
    return template % tuple(values.tolist())


def fixed_strings(values: np.ndarray, decimals: int) -> list[str]:
    """``["%.Nf" % v for v in values]`` (N = ``decimals``), written from the arrays."""
    values = np.asarray(values, float).ravel()
    return fill("\n".join([mark(decimals)] * len(values)), values).split("\n") \
        if len(values) else []
