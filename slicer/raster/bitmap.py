"""One layer's bitmap: the field at pixel centres, tiles proven full or empty skipped."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from frep.eval_array import evaluate_xyz
from frep.eval_interval import IntervalProgram, interval_sign, prepare
from frep.gradient import gradient
from frep.shape import Shape
from frep.tape import Tape, compile_expr
from frep.values import finite_field

__all__ = ["Grid", "Rasterizer", "RasterStats", "coverage"]

#: Largest tile (pixels on a side) the quadtree starts from.
TOP_TILE = 256

#: Pixels evaluated per batch, bounding the memory of coordinate arrays.
BATCH = 1 << 20


@dataclass(frozen=True)
class Grid:
    """A pixel grid: pixel ``(j, i)`` is the square of side ``pitch`` whose lower-left corner
    is ``(x0 + i * pitch, y0 + j * pitch)``; its value is decided at the square's centre."""

    x0: float
    y0: float
    pitch: float
    nx: int
    ny: int

    def xs(self) -> np.ndarray:
        """Pixel-centre x coordinates, (nx,)."""
        return self.x0 + (np.arange(self.nx) + 0.5) * self.pitch

    def ys(self) -> np.ndarray:
        """Pixel-centre y coordinates, (ny,)."""
        return self.y0 + (np.arange(self.ny) + 0.5) * self.pitch


@dataclass
class RasterStats:
    """Counts over the layers rasterised so far."""

    pixels: int = 0
    evaluated: int = 0
    tiles_full: int = 0
    tiles_empty: int = 0


def coverage(dist: np.ndarray, nx: np.ndarray, ny: np.ndarray) -> np.ndarray:
    """Area of a unit pixel on the inner side of a straight edge.

    Parameters
    ----------
    dist : (n,) float
        Signed distance from the pixel centre to the edge in pixels, positive inside.
    nx, ny : (n,) float
        The edge's unit normal.

    Returns
    -------
    (n,) float in [0, 1]
        Exact for a straight edge: a linear ramp while the edge crosses two opposite
        sides, quadratic while it cuts a corner.
    """
    a = np.maximum(np.abs(nx), np.abs(ny))
    b = np.minimum(np.abs(nx), np.abs(ny))
    t = np.abs(dist)
    lin = (a - b) / 2
    out = np.ones_like(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        ramp = 0.5 + t / np.where(a > 0, a, 1.0)
        corner = 1.0 - ((a + b) / 2 - t) ** 2 / np.where(b > 0, 2 * a * b, 1.0)
    out = np.where(t <= lin, ramp, np.where(t < (a + b) / 2, corner, out))
    out = np.clip(out, 0.5, 1.0)
    return np.where(dist >= 0, out, 1.0 - out)


class Rasterizer:
    """Rasterises sections of one shape, reusing its compiled programs across layers.

    Parameters
    ----------
    shape : Shape
        The model, in model coordinates.
    antialias : bool
        8-bit pixels: the coverage of each pixel estimated from f / |grad f| in the layer
        plane. Otherwise a pixel is 255 where f >= 0 at its centre, else 0.
    tile : int
        Smallest tile the interval evaluator tries; 0 evaluates every pixel.
    """

    def __init__(self, shape: Shape, *, antialias: bool = False, tile: int = 16) -> None:
        self.shape = shape
        self.antialias = antialias
        self.tile = tile
        self.stats = RasterStats()

    @cached_property
    def _program(self) -> IntervalProgram:
        return prepare(self.shape.tape)

    @cached_property
    def _grad_tapes(self) -> tuple[Tape, Tape] | None:
        try:
            gx, gy, _ = gradient(self.shape.field)
        except TypeError:
            return None  # a node without a derivative (Python code): finite differences
        return compile_expr(gx), compile_expr(gy)

    def layer(self, grid: Grid, z: float) -> np.ndarray:
        """The bitmap of the plane ``z`` over ``grid`` (model coordinates).

        Returns
        -------
        (ny, nx) uint8
            Row ``j`` is pixel-centre ``y = y0 + (j + 1/2) pitch`` (rows go up in y);
            0 outside, 255 inside, greys on edges when antialiased.
        """
        out = np.zeros((grid.ny, grid.nx), dtype=np.uint8)
        self.stats.pixels += grid.nx * grid.ny
        if self.tile <= 0:
            # Every pixel, in tiles that bound the size of the coordinate arrays.
            ii, jj = np.meshgrid(np.arange(0, grid.nx, TOP_TILE), np.arange(0, grid.ny, TOP_TILE))
            tiles = np.column_stack((ii.ravel(), jj.ravel(), np.full(ii.size, TOP_TILE)))
        else:
            tiles = self._prune(grid, z, out)
        if len(tiles):
            self._dense(grid, z, tiles, out)
        return out

    def _prune(self, grid: Grid, z: float, out: np.ndarray) -> np.ndarray:
        """Fill tiles proven full (empty tiles stay 0); return the unknown leaves (i, j, size)."""
        size = TOP_TILE
        while size // 2 >= self.tile and size > max(grid.nx, grid.ny):
            size //= 2
        ii, jj = np.meshgrid(np.arange(0, grid.nx, size), np.arange(0, grid.ny, size))
        tiles = np.column_stack((ii.ravel(), jj.ravel(), np.full(ii.size, size)))
        # Pixel centres decide binary pixels; antialiased ones see their whole square.
        pad = 0.5 if self.antialias else 0.0
        leaves = []
        while len(tiles):
            i, j, s = tiles[:, 0], tiles[:, 1], tiles[:, 2]
            i1 = np.minimum(i + s, grid.nx)
            j1 = np.minimum(j + s, grid.ny)
            p = grid.pitch
            xlo = grid.x0 + (i + 0.5 - pad) * p
            xhi = grid.x0 + (i1 - 0.5 + pad) * p
            ylo = grid.y0 + (j + 0.5 - pad) * p
            yhi = grid.y0 + (j1 - 0.5 + pad) * p
            sign = interval_sign(self._program, xlo, xhi, ylo, yhi, z, z)
            for k in np.flatnonzero(sign == 1):
                out[j[k]:j1[k], i[k]:i1[k]] = 255
            self.stats.tiles_full += int(np.sum(sign == 1))
            self.stats.tiles_empty += int(np.sum(sign == -1))
            unknown = tiles[sign == 0]
            half = unknown[:, 2] // 2
            small = half < max(self.tile, 1)
            leaves.append(unknown[small])
            big = unknown[~small]
            h = big[:, 2:3] // 2
            kids = [np.column_stack((big[:, 0:1] + di * h, big[:, 1:2] + dj * h, h))
                    for di in (0, 1) for dj in (0, 1)]
            tiles = np.concatenate(kids) if len(big) else big
            keep = (tiles[:, 0] < grid.nx) & (tiles[:, 1] < grid.ny)
            tiles = tiles[keep]
        return np.concatenate(leaves) if leaves else np.zeros((0, 3), dtype=np.int64)

    def _dense(self, grid: Grid, z: float, tiles: np.ndarray, out: np.ndarray) -> None:
        """Evaluate every pixel of ``tiles`` (i, j, size) and write it into ``out``."""
        for s in np.unique(tiles[:, 2]):
            same = tiles[tiles[:, 2] == s]
            per = max(1, BATCH // int(s * s))
            for k in range(0, len(same), per):
                self._dense_batch(grid, z, same[k:k + per], int(s), out)

    def _dense_batch(self, grid: Grid, z: float, group: np.ndarray, s: int,
                     out: np.ndarray) -> None:
        """Evaluate the pixels of tiles of one size ``s``."""
        offs = np.arange(s)
        ci = (group[:, 0:1, None] + offs[None, None, :]).repeat(s, axis=1)  # (t, s, s)
        cj = (group[:, 1:2, None] + offs[None, :, None]).repeat(s, axis=2)
        ok = (ci < grid.nx) & (cj < grid.ny)
        ci, cj = ci[ok], cj[ok]
        x = grid.x0 + (ci + 0.5) * grid.pitch
        y = grid.y0 + (cj + 0.5) * grid.pitch
        out[cj, ci] = self._values(x, y, z, grid.pitch)
        self.stats.evaluated += int(ci.size)

    def _values(self, x: np.ndarray, y: np.ndarray, z: float, pitch: float) -> np.ndarray:
        zz = np.full(x.shape, z)
        f = evaluate_xyz(self.shape.tape, x, y, zz)
        f = finite_field(f)  # NaN and infinities count as outside
        if not self.antialias:
            return np.where(f >= 0, 255, 0).astype(np.uint8)
        gx, gy = self._gradient(x, y, zz, pitch)
        norm = np.hypot(gx, gy)
        with np.errstate(divide="ignore", invalid="ignore"):
            dist = np.where(norm > 0, f / norm / pitch, np.sign(f) * np.inf)
            nx = np.where(norm > 0, gx / norm, 1.0)
            ny = np.where(norm > 0, gy / norm, 0.0)
        dist = np.where(np.isfinite(dist) | np.isinf(dist), dist, -np.inf)
        cov = coverage(np.clip(dist, -2, 2), nx, ny)
        grey = np.rint(cov * 255)
        # The centre's sign decides at least the binary threshold, so antialiasing never
        # loses or adds a pixel the binary raster has.
        grey = np.where(f >= 0, np.maximum(grey, 128), np.minimum(grey, 127))
        return grey.astype(np.uint8)

    def _gradient(self, x: np.ndarray, y: np.ndarray, z: np.ndarray,
                  pitch: float) -> tuple[np.ndarray, np.ndarray]:
        tapes = self._grad_tapes
        if tapes is not None:
            gx = evaluate_xyz(tapes[0], x, y, z)
            gy = evaluate_xyz(tapes[1], x, y, z)
        else:
            h = pitch / 8
            t = self.shape.tape
            gx = (evaluate_xyz(t, x + h, y, z) - evaluate_xyz(t, x - h, y, z)) / (2 * h)
            gy = (evaluate_xyz(t, x, y + h, z) - evaluate_xyz(t, x, y - h, z)) / (2 * h)
        bad = ~(np.isfinite(gx) & np.isfinite(gy))
        return np.where(bad, 0.0, gx), np.where(bad, 0.0, gy)
