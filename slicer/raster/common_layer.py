"""Common Layer Interface (CLI 2.0) output: contours and hatches per layer, ASCII or binary."""

from __future__ import annotations

import datetime as dt
import shutil
import struct
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np

from frep.shape import Shape
from slicer.files import atomic_file
from slicer.parallel import Job, Workers, as_executor
from slicer.raster.hatch import LayerScan
from slicer.raster.jobs import CliJob, cli_layer
from slicer.raster.placement import LayerPlan
from slicer.sample import prisms
from slicer.sample.section import section
from slicer.settings.raster import CliSettings, Scan

__all__ = ["CliResult", "UNITS", "write_cli"]

Progress = Callable[[int, int], None]

#: Size of one coordinate unit in mm: integer micrometres in ASCII files.
UNITS = 0.001

#: Binary command indices (long forms; see CliSettings.hatch_code for hatches).
START_LAYER_LONG = 127
POLYLINE_LONG = 130

PART_ID = 1


@dataclass(frozen=True)
class CliResult:
    """Counts of what a CLI file holds, and the scan length (mm)."""

    layers: int
    polylines: int
    hatches: int
    contour_mm: float
    hatch_mm: float


class _Geometry:
    """Writes geometry commands to a spool, tracking the bounding box for the header."""

    def __init__(self, spool: IO[bytes], binary: bool, hatch_code: int) -> None:
        self.f = spool
        self.binary = binary
        self.hatch_code = hatch_code
        self.lo = np.full(2, np.inf)
        self.hi = np.full(2, -np.inf)
        self.polylines = self.hatches = 0
        self.contour_mm = self.hatch_mm = 0.0

    def layer(self, z: float) -> None:
        if self.binary:
            self.f.write(struct.pack("<Hf", START_LAYER_LONG, z / UNITS))
        else:
            self.f.write(f"$$LAYER/{_num(z / UNITS)}\n".encode())

    def polyline(self, pts: np.ndarray, direction: int) -> None:
        self.polylines += 1
        self.contour_mm += float(np.hypot(*np.diff(pts, axis=0).T).sum())
        if self.binary:
            self.f.write(struct.pack("<Hiii", POLYLINE_LONG, PART_ID, direction, len(pts)))
            self.f.write((pts / UNITS).astype("<f4").tobytes())
        else:
            units = np.rint(pts / UNITS).astype(np.int64).ravel()
            body = ",".join(map(str, units.tolist()))
            self.f.write(f"$$POLYLINE/{PART_ID},{direction},{len(pts)},{body}\n".encode())

    def hatch(self, segs: np.ndarray) -> None:
        if not len(segs):
            return
        self.hatches += len(segs)
        self.hatch_mm += float(np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]).sum())
        if self.binary:
            self.f.write(struct.pack("<Hii", self.hatch_code, PART_ID, len(segs)))
            self.f.write((segs / UNITS).astype("<f4").tobytes())
        else:
            units = np.rint(segs / UNITS).astype(np.int64).ravel()
            body = ",".join(map(str, units.tolist()))
            self.f.write(f"$$HATCHES/{PART_ID},{len(segs)},{body}\n".encode())


def _num(v: float) -> str:
    """A real number without trailing zeros (at most 6 decimals)."""
    text = f"{v:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _header(binary: bool, label: str, date: dt.date, dims: tuple[float, ...],
            layers: int) -> bytes:
    lines = [
        "$$HEADERSTART",
        "$$BINARY" if binary else "$$ASCII",
        f"$$UNITS/{_num(UNITS)}",
        "$$VERSION/200",
        f"$$LABEL/{PART_ID},{label}",
        f"$$DATE/{date:%d%m%y}",
        "$$DIMENSION/" + ",".join(f"{v:.6f}" for v in dims),
        f"$$LAYERS/{layers}",
    ]
    # In binary files the geometry follows $$HEADEREND at once, with no newline.
    text = "\n".join(lines) + "\n$$HEADEREND" + ("" if binary else "\n")
    return text.encode("ascii")


def write_cli(shape: Shape, plan: LayerPlan, out: Path, *, scan: Scan, cli: CliSettings,
              pitch: float, binary: bool = False, date: dt.date | None = None,
              progress: Progress | None = None, workers: Workers = None) -> CliResult:
    """Write the model's layers to ``out`` as a CLI file.

    Each layer holds its contours (sections at mid-layer, sampled at ``pitch``, offset
    inward by the beam radius plus ``scan.contour_offset``; outer ones counter-clockwise
    with dir 1, holes clockwise with dir 0) and hatches inside them, the hatch angle
    turning by ``scan.hatch_angle_step`` per layer. ``$$LAYER`` gives each layer's top;
    ``$$DIMENSION`` the contours' bounding box in mm. ``workers`` (an executor or a
    number of local processes) make the layers a bounded number ahead; the bytes do
    not depend on them.
    """
    assert shape.bbox is not None
    date = date or dt.date.today()
    _ = shape.tape  # compile once, before forking
    zs = [float(z) for z in plan.z_model]
    flat = prisms.profile_layers(shape, zs)
    # A prism's section is cut once, here, and sent with the job; each layer is scanned.
    profile = tuple(section(prisms.profile_shape(shape), shape.bbox, zs[flat.index(True)],
                            pitch)) if any(flat) else ()
    job = Job(cli_layer, CliJob(shape, pitch, plan.offset, scan, profile))
    layers = as_executor(workers).map(job, [(i, z, f) for i, (z, f)
                                            in enumerate(zip(zs, flat, strict=True))])
    with tempfile.SpooledTemporaryFile(max_size=64 << 20) as spool:
        geo = _Geometry(spool, binary, cli.hatch_code)
        if not binary:
            spool.write(b"$$GEOMETRYSTART\n")
        for i, layer in enumerate(layers):
            geo.layer(plan.z_top[i])
            _emit(geo, layer, scan)
            if progress is not None:
                progress(i + 1, plan.count)
        if not binary:
            spool.write(b"$$GEOMETRYEND\n")
        if np.isfinite(geo.lo).all():
            dims = (*geo.lo, 0.0, *geo.hi, plan.z_top[-1])
        else:
            dims = (0.0, 0.0, 0.0, 0.0, 0.0, plan.z_top[-1])
        spool.seek(0)
        with atomic_file(out) as f:
            f.write(_header(binary, cli.label, date, dims, plan.count))
            shutil.copyfileobj(spool, f)
    return CliResult(plan.count, geo.polylines, geo.hatches, geo.contour_mm, geo.hatch_mm)


def _emit(geo: _Geometry, layer: LayerScan, scan: Scan) -> None:
    for region in layer.regions:
        b = region.bounds
        geo.lo = np.minimum(geo.lo, b[:2])
        geo.hi = np.maximum(geo.hi, b[2:])
    if scan.hatch_first:
        geo.hatch(layer.hatches)
    if scan.contour:
        for ring, direction in layer.contours:
            geo.polyline(ring, direction)
    if not scan.hatch_first:
        geo.hatch(layer.hatches)
