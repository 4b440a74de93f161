"""CLI files, read back by an independent reader: header, contours, hatches, both encodings."""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass, field

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

import frep
from slicer.raster import apply_raster_overrides, load_raster_profile, slice_raster

R, HOLE = 5.0, 1.5
BEAM = 0.45


@dataclass
class CliLayer:
    z: float
    polylines: list[tuple[int, int, np.ndarray]] = field(default_factory=list)  # id, dir, (n, 2)
    hatches: list[np.ndarray] = field(default_factory=list)  # (n, 4)


@dataclass
class CliFile:
    header: dict[str, str]
    units: float
    layers: list[CliLayer]


def _strip_comment(line: str) -> str:
    return re.sub(r"//.*?//", "", line).strip()


def read_cli(data: bytes) -> CliFile:
    """Parse a CLI 2.0 file (ASCII or binary long forms), checking every count strictly."""
    end = data.index(b"$$HEADEREND")
    header: dict[str, str] = {}
    for raw in data[:end].decode("ascii").splitlines():
        line = _strip_comment(raw)
        if line.startswith("$$"):
            key, _, value = line[2:].partition("/")
            header[key] = value
    assert "HEADERSTART" in header
    units = float(header["UNITS"])
    body = data[end + len(b"$$HEADEREND"):]
    layers = _binary(body, units) if "BINARY" in header else _ascii(body.decode("ascii"), units)
    return CliFile(header, units, layers)


def _ascii(text: str, units: float) -> list[CliLayer]:
    lines = [_strip_comment(s) for s in text.splitlines()]
    lines = [s for s in lines if s]
    assert lines[0] == "$$GEOMETRYSTART" and lines[-1] == "$$GEOMETRYEND"
    layers: list[CliLayer] = []
    for line in lines[1:-1]:
        cmd, _, args = line[2:].partition("/")
        nums = [float(v) for v in args.split(",")]
        if cmd == "LAYER":
            layers.append(CliLayer(nums[0] * units))
        elif cmd == "POLYLINE":
            pid, direction, n = int(nums[0]), int(nums[1]), int(nums[2])
            assert len(nums) == 3 + 2 * n, "polyline point count"
            layers[-1].polylines.append((pid, direction,
                                         np.array(nums[3:]).reshape(n, 2) * units))
        elif cmd == "HATCHES":
            n = int(nums[1])
            assert len(nums) == 2 + 4 * n, "hatch count"
            layers[-1].hatches.append(np.array(nums[2:]).reshape(n, 4) * units)
        else:
            raise AssertionError(f"unexpected command {cmd}")
    return layers


def _binary(buf: bytes, units: float) -> list[CliLayer]:
    layers: list[CliLayer] = []
    pos = 0
    while pos < len(buf):
        (ci,) = struct.unpack_from("<H", buf, pos)
        pos += 2
        if ci == 127:
            (z,) = struct.unpack_from("<f", buf, pos)
            pos += 4
            layers.append(CliLayer(z * units))
        elif ci == 130:
            pid, direction, n = struct.unpack_from("<iii", buf, pos)
            pos += 12
            pts = np.frombuffer(buf, "<f4", 2 * n, pos).reshape(n, 2).astype(float)
            pos += 8 * n
            layers[-1].polylines.append((pid, direction, pts * units))
        elif ci in (131, 132):
            pid, n = struct.unpack_from("<ii", buf, pos)
            pos += 8
            segs = np.frombuffer(buf, "<f4", 4 * n, pos).reshape(n, 4).astype(float)
            pos += 16 * n
            layers[-1].hatches.append(segs * units)
        else:
            raise AssertionError(f"unknown command index {ci} at byte {pos - 2}")
    assert pos == len(buf), "trailing bytes"
    return layers


def _signed_area(pts: np.ndarray) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def _slice(tmp_path, *sets, binary=False, name="part.cli"):
    model = frep.sphere(R) - frep.cylinder(HOLE, 4 * R)
    prof = apply_raster_overrides(load_raster_profile("sls-generic"),
                                  ["layer_height=0.25", *sets])
    out = tmp_path / name
    slice_raster(model, prof, out, binary=binary)
    return read_cli(out.read_bytes()), prof


@pytest.mark.parametrize("binary", [False, True])
def test_header_and_contours_match_the_offset_section(tmp_path, binary):
    cli, prof = _slice(tmp_path, binary=binary)
    h = cli.header
    assert ("BINARY" in h) == binary and ("ASCII" in h) != binary
    assert h["VERSION"] == "200" and h["LABEL"] == "1,part" and re.fullmatch(r"\d{6}", h["DATE"])
    # The hole runs through the poles: the part spans |z| <= sqrt(R^2 - HOLE^2).
    zlow = -math.sqrt(R * R - HOLE * HOLE)
    count = math.ceil(-2 * zlow / 0.25)
    assert int(h["LAYERS"]) == len(cli.layers) == count
    zs = [layer.z for layer in cli.layers]
    assert zs == pytest.approx([0.25 * (i + 1) for i in range(count)], abs=1e-4)
    centre = None
    tol = prof.layers.pixel_pitch / 2
    inset = BEAM / 2
    all_pts = []
    for i, layer in enumerate(cli.layers):
        zc = zlow + 0.25 * (i + 0.5)  # mid-layer, relative to the sphere's centre
        rz = math.sqrt(R * R - zc * zc)
        outer = [p for _, d, p in layer.polylines if d == 1]
        holes = [p for _, d, p in layer.polylines if d == 0]
        for _, d, pts in layer.polylines:
            assert np.array_equal(pts[0], pts[-1]), "closed polylines repeat the first point"
            assert (_signed_area(pts) > 0) == (d == 1), "CCW outer, CW holes"
            all_pts.append(pts)
        width = rz - HOLE - 2 * inset  # the annulus left after the beam offset
        if width < -tol:
            assert not layer.polylines, i
            continue
        if width < tol:
            continue
        assert len(outer) == 1 and len(holes) == 1, i
        if centre is None:
            centre = outer[0][:-1].mean(axis=0)
        r_out = np.hypot(*(outer[0] - centre).T)
        assert np.all(np.abs(r_out - (rz - inset)) <= tol), i
        r_in = np.hypot(*(holes[0] - centre).T)
        assert np.all(np.abs(r_in - (HOLE + inset)) <= tol), i
    assert centre == pytest.approx([170.0, 170.0], abs=0.01)
    dims = [float(v) for v in h["DIMENSION"].split(",")]
    pts = np.concatenate(all_pts)
    assert dims[:2] == pytest.approx(pts.min(axis=0), abs=1e-3)
    assert dims[3:5] == pytest.approx(pts.max(axis=0), abs=1e-3)
    assert dims[2] == 0 and dims[5] == pytest.approx(zs[-1], abs=1e-6)


@pytest.mark.parametrize("stripe", [0.0, 2.0])
def test_hatches_lie_inside_the_contours_and_turn_per_layer(tmp_path, stripe):
    cli, prof = _slice(tmp_path, f"stripe_width={stripe}")
    spacing = prof.scan.hatch_spacing
    hatched = 0
    for i, layer in enumerate(cli.layers):
        outer = [p for _, d, p in layer.polylines if d == 1]
        holes = [p for _, d, p in layer.polylines if d == 0]
        if not layer.hatches:
            continue
        segs = np.concatenate(layer.hatches)
        hatched += 1
        region = Polygon(outer[0], holes).buffer(2e-3)  # rounding to integer micrometres
        for t in (0.0, 0.25, 0.5, 0.75, 1.0):
            xy = segs[:, :2] * (1 - t) + segs[:, 2:] * t
            assert all(region.contains(Point(p)) for p in xy), i
        d = segs[:, 2:] - segs[:, :2]
        want = (67.0 * i) % 180
        u = np.array([math.cos(math.radians(want)), math.sin(math.radians(want))])
        # Parallel to the layer's direction, up to rounding to integer micrometres.
        assert np.all(np.abs(d[:, 0] * u[1] - d[:, 1] * u[0]) < 2e-3), i
        # Lines sit on a lattice `spacing` apart across the hatch direction.
        nrm = np.array([-math.sin(math.radians(want)), math.cos(math.radians(want))])
        k = (segs[:, :2] @ nrm) / spacing - 0.5
        assert np.all(np.abs(k - np.rint(k)) < 0.02), i
        if stripe:
            assert np.all(np.hypot(d[:, 0], d[:, 1]) <= stripe + 3e-3)  # + rounding
    assert hatched >= 30


def test_binary_holds_the_same_geometry_as_ascii(tmp_path):
    a, _ = _slice(tmp_path, name="a.cli")
    b, _ = _slice(tmp_path, binary=True, name="b.cli")
    assert len(a.layers) == len(b.layers)
    for la, lb in zip(a.layers, b.layers, strict=True):
        assert la.z == pytest.approx(lb.z, abs=1e-6)
        assert [(i, d, len(p)) for i, d, p in la.polylines] == \
            [(i, d, len(p)) for i, d, p in lb.polylines]
        for (_, _, pa), (_, _, pb) in zip(la.polylines, lb.polylines, strict=True):
            assert np.abs(pa - pb).max() <= 1e-3
        ha = np.concatenate(la.hatches) if la.hatches else np.zeros((0, 4))
        hb = np.concatenate(lb.hatches) if lb.hatches else np.zeros((0, 4))
        assert ha.shape == hb.shape and (not ha.size or np.abs(ha - hb).max() <= 1e-3)


def test_hatch_code_switch_and_hatches_first(tmp_path):
    out = tmp_path / "c.cli"
    prof = apply_raster_overrides(load_raster_profile("sls-generic"),
                                  ["layer_height=0.5", "hatch_code=131", "hatch_first=true"])
    slice_raster(frep.box((4, 4, 2)), prof, out, binary=True)
    data = out.read_bytes()
    body = data[data.index(b"$$HEADEREND") + 11:]
    assert struct.unpack_from("<H", body, 0)[0] == 127
    assert struct.unpack_from("<H", body, 6)[0] == 131  # hatches, before the contour
    cli = read_cli(data)
    assert len(cli.layers) == 4 and all(len(layer.polylines) == 1 for layer in cli.layers)


def test_a_drilled_plate_has_one_contour_set_and_turning_hatches(tmp_path):
    # A prism: its section is cut once, so every layer's contours are the same; the
    # hatches still turn layer by layer.
    plate = frep.cylinder(R, 2.0, (0.0, 0.0, 1.0)) - frep.cylinder(HOLE, 9.0)
    prof = apply_raster_overrides(load_raster_profile("sls-generic"), ["layer_height=0.25"])
    out = tmp_path / "plate.cli"
    slice_raster(plate, prof, out)
    cli = read_cli(out.read_bytes())
    assert len(cli.layers) == 8
    first = cli.layers[0].polylines
    assert sorted(d for _, d, _ in first) == [0, 1]  # the rim and the hole
    for layer in cli.layers[1:]:
        assert all(np.array_equal(p, q) for (_, _, p), (_, _, q)
                   in zip(layer.polylines, first, strict=True))
    outer = next(p for _, d, p in first if d == 1)
    radius = np.hypot(*(outer - outer.mean(axis=0)).T)
    assert np.abs(radius - (R - BEAM / 2)).max() < prof.layers.pixel_pitch
    angles = {round(math.degrees(math.atan2(h[0, 3] - h[0, 1], h[0, 2] - h[0, 0])) % 180, 3)
              for h in (layer.hatches[0] for layer in cli.layers)}
    assert len(angles) > 1
