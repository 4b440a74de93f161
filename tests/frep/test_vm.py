"""The .vm reader: shared models against dense evaluation, Prospero against the reference,
malformed files as one-line errors (the CLI too)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from frep import jit, vm
from frep.box import Box
from frep.eval_array import evaluate_xyz
from frep.values import finite_field
from slicer.sample.plane import lattice
from slicer.sample.signs import sign_image

MODELS = Path("/work/shared/models/fidget")
ROOT = Path(__file__).resolve().parents[2]
needs_models = pytest.mark.skipif(not MODELS.is_dir(), reason="shared models not present")


def _reference():
    spec = importlib.util.spec_from_file_location("prospero_bench", ROOT / "bench" / "prospero.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


@needs_models
def test_prospero_256_equals_reference_at_every_pixel() -> None:
    bench = _reference()
    size = 256
    centres = -1.0 + (np.arange(size) + 0.5) * (2.0 / size)
    ref = bench.reference((MODELS / "prospero.vm").read_text(), centres, centres)
    shape = bench.prospero_shape(MODELS / "prospero.vm", size)
    img = bench.frepslice_image(shape, size, "exact")
    assert ref.any() and not ref.all()
    assert np.array_equal(img, ref)


@needs_models
@pytest.mark.parametrize("name", ["bear", "colonnade", "tanglecube"])
@pytest.mark.parametrize("mode", [None, "exact", "sign"])
def test_sections_equal_dense_evaluation(name: str, mode) -> None:
    shape = vm.load(MODELS / f"{name}.vm", bbox=Box.of((-1.5,) * 3, (1.5,) * 3)).scale(10.0)
    grid = lattice(shape.bbox, 0.37, 0.1)
    img = sign_image(shape.tape, grid, mode)
    gi, gj = np.meshgrid(np.arange(grid.nx), np.arange(grid.ny))
    dense = finite_field(evaluate_xyz(shape.tape, grid.x(gi).ravel(), grid.y(gj).ravel(),
                                      np.full(gi.size, grid.z))).reshape(gi.shape) >= 0
    assert dense.any()
    assert np.array_equal(img, dense)


def test_field_is_minus_the_last_clause() -> None:
    s = vm.loads("# (x + y)^2 - x\nx var-x\ny var-y\nr add x y\nq mul r r\nd sub q x\n")
    v = s.evaluate([[0.5, 0.0, 3.0], [2.0, 0.0, 0.0]])
    assert np.array_equal(v, [0.25, -2.0])  # minus (0.25 - 0.5), minus (4 - 2)


@pytest.mark.parametrize(("text", "message"), [
    ("a var-x\nb frob a\n", "<string>:2: unknown op 'frob'"),
    ("a var-x\nb add a c\n", "<string>:2: unknown name 'c'"),
    ("a var-x\nb add a\n", "<string>:2: add takes 2 arguments, got 1"),
    ("a const\n", "<string>:1: const takes 1 argument, got 0"),
    ("# only a comment\n\n", "<string>:1: no clauses (an empty model)"),
    ("a const one\n", "<string>:1: const: expected a number, got 'one'"),
])
def test_malformed_text_is_a_located_error(text: str, message: str) -> None:
    with pytest.raises(vm.VmError) as info:
        vm.loads(text)
    assert str(info.value) == message


@pytest.mark.parametrize(("text", "message"), [
    ("a var-x\nb frob a\n", "bad.vm:2: unknown op 'frob'"),
    ("", "bad.vm:1: no clauses (an empty model)"),
])
def test_cli_reports_one_line(tmp_path: Path, text: str, message: str) -> None:
    (tmp_path / "bad.vm").write_text(text)
    run = subprocess.run([sys.executable, "-m", "slicer", "slice", "bad.vm", "-o", "out.gcode"],
                         cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode != 0
    assert run.stderr.strip().splitlines() == [f"frepslice: error: {message}"]
    assert not (tmp_path / "out.gcode").exists()


def test_ops_match_their_definitions() -> None:
    text = ("x var-x\ny var-y\nm mod x y\nc compare x y\nr round x\nn not y\n"
            "a and x y\no or y x\ns add m c\nt add s r\nu add t n\nv add u a\nw add v o\n")
    s = vm.loads(text)
    pts = np.array([[-2.5, 1.5, 0.0], [3.5, -2.0, 0.0], [1.0, 0.0, 0.0]])
    x, y = pts[:, 0], pts[:, 1]
    with np.errstate(all="ignore"):
        mod = np.where(y != 0, x - np.abs(y) * np.floor(x / np.abs(y)), np.nan)
    want = (mod + np.sign(x - y) + np.sign(x) * np.floor(np.abs(x) + 0.5) + (y == 0)
            + np.where((x != 0) & (y != 0), y, 0) + np.where(y != 0, y, x))
    got = -s.evaluate(pts)
    assert np.allclose(got[:2], want[:2])



@needs_models
@pytest.mark.parametrize(("name", "z"), [("prospero", 0.5), ("colonnade", 5.0)])
def test_shortened_sampling_gives_the_same_contours(name: str, z: float) -> None:
    from slicer.sample.adaptive import sample_adaptive
    from slicer.sample.section import _canonical

    box = Box.of((-1, -1, 0), (1, 1, 0.1)) if name == "prospero" else Box.of((-2,) * 3, (2,) * 3)
    shape = vm.load(MODELS / f"{name}.vm", bbox=box).scale(10.0)
    grid = lattice(shape.bbox, z, 0.1)
    whole = sample_adaptive(shape.tape, grid, shorten=False)
    short = sample_adaptive(shape.tape, grid, shorten=True)
    assert len(whole.rings) > 3
    key = sorted(map(lambda r: _canonical(r).tobytes(), whole.rings))
    assert key == sorted(map(lambda r: _canonical(r).tobytes(), short.rings))
    assert whole.evaluated == short.evaluated


@needs_models
@pytest.mark.parametrize(("z", "occupied"), [(0.05, True), (1.5, False)])
def test_plane_occupied_by_the_compiled_tile_tree(z: float, occupied: bool) -> None:
    from slicer.sample.adaptive import plane_occupied

    shape = vm.load(MODELS / "prospero.vm", bbox=Box.of((-1, -1, 0), (1, 1, 0.1))).scale(10.0)
    grid = lattice(shape.bbox, z, 0.1)
    assert plane_occupied(shape.tape, grid) is occupied
    with jit.use(False):  # the level-by-level quadtree in numpy
        assert plane_occupied(shape.tape, grid) is occupied
