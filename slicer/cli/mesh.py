"""Export a model as a triangle mesh (STL) by marching cubes, with a report of its defects."""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from slicer.cli.options import add_hyperfun_options
from slicer.errors import SlicingError
from slicer.files import write_atomic

if TYPE_CHECKING:  # numpy and the modeller are imported by the functions that mesh
    import numpy as np

    from frep.box import Box
    from frep.shape import Shape

__all__ = ["MeshReport", "add_commands", "export_mesh", "mesh_of"]

#: Samples kept outside the bounding box on each side, so the surface closes.
MARGIN = 2

#: How far (a fraction) the mesh's volume may stray from the solid's before it is a defect.
VOLUME_TOLERANCE = 0.1

#: Random points (seeded) that estimate the solid's volume from its function.
VOLUME_SAMPLES = 400_000

#: Mesh formats written, by the output's suffix.
WRITES = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".off": "off"}

#: Largest grid, in samples, before the resolution is refused as too fine.
MAX_SAMPLES = 400_000_000


@dataclass(frozen=True)
class MeshReport:
    """What the exported mesh is, and what it got wrong.

    ``volume`` is in mm^3 (meaningful only when ``watertight``); ``degenerate``
    counts faces of zero area left in the file, ``dropped`` those removed
    before writing (marching cubes makes them where samples lie on the
    surface); ``components`` the connected pieces.
    """

    path: str
    resolution: float
    triangles: int
    vertices: int
    watertight: bool
    winding_consistent: bool
    degenerate: int
    dropped: int
    components: int
    volume: float
    bounds: tuple[tuple[float, float, float], tuple[float, float, float]]
    #: The solid's own volume (mm^3), estimated from the function, and that estimate's
    #: standard error; NaN when not estimated.
    solid_volume: float = float("nan")
    solid_volume_error: float = float("nan")

    def problems(self) -> list[str]:
        """Human-readable defects; empty when the mesh is a clean closed solid."""
        out = []
        if self.triangles == 0:
            out.append("the mesh is empty")
        if not self.watertight:
            out.append("not watertight (open edges)")
        if not self.winding_consistent:
            out.append("inconsistent face winding")
        if self.degenerate:
            out.append(f"{self.degenerate} degenerate faces")
        if self.watertight and self.solid_volume > 0:
            kept = self.volume / self.solid_volume
            if abs(kept - 1) > max(VOLUME_TOLERANCE, 4 * self.solid_volume_error
                                   / self.solid_volume):
                out.append(f"holds {100 * kept:.0f}% of the solid's volume (features thinner "
                           "than the resolution are lost or merged): use a finer --resolution")
        return out

    def summary(self) -> str:
        """One line for the command line."""
        state = "; ".join(self.problems()) or "watertight"
        return (f"{self.path}: {self.triangles} triangles, {self.components} component(s), "
                f"volume {self.volume:.1f} mm^3, {state}")


def _sample(shape: Shape, bbox: Box, step: float) -> tuple[np.ndarray, np.ndarray]:
    import numpy as np

    from frep.eval_array import evaluate_xyz
    from frep.values import finite_field

    # Half a step off the multiples of the step: flat faces at round coordinates
    # then never fall on a sample plane, where they would leave slivers.
    axes = [(np.arange(np.floor(lo / step) - MARGIN, np.ceil(hi / step) + MARGIN + 1) + 0.5)
            * step for lo, hi in zip(bbox.lo, bbox.hi, strict=True)]
    n = [a.size for a in axes]
    if n[0] * n[1] * n[2] > MAX_SAMPLES:
        raise SlicingError(f"resolution {step:g} mm needs {n[0]}x{n[1]}x{n[2]} samples; "
                           "use a coarser --resolution")
    vol = np.zeros(n)
    gx, gy = np.meshgrid(axes[0], axes[1], indexing="ij")
    for k, z in enumerate(axes[2]):  # plane by plane keeps memory at one grid
        vals = evaluate_xyz(shape.tape, gx.ravel(), gy.ravel(), np.full(gx.size, z))
        vol[:, :, k] = vals.reshape(gx.shape)
    vol = finite_field(vol)  # NaN and infinities count as outside
    # Samples exactly on the surface (f == 0, common on symmetric models) make
    # marching cubes emit coincident vertices, zero-area and non-manifold faces.
    # f >= 0 is inside: nudging them inside moves the surface by a negligible
    # amount and keeps the mesh manifold.
    scale = float(np.max(np.abs(vol))) or 1.0
    vol[vol == 0.0] = 1e-9 * scale
    origin = np.array([a[0] for a in axes])
    return vol, origin


def mesh_of(shape: Shape, resolution: float):  # type: ignore[no-untyped-def]
    """The solid's surface as a :class:`trimesh.Trimesh`, sampled every ``resolution`` mm.

    Marching cubes (scikit-image) on the zero level of the field over the
    bounding box plus a margin; normals point outward (f >= 0 is inside).
    """
    import numpy as np
    import trimesh
    from skimage import measure

    if not resolution > 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    if shape.bbox is None:
        raise SlicingError("the model is unbounded: give it a bounding box (Shape.bounded)")
    vol, origin = _sample(shape, shape.bbox, resolution)
    if vol.max() < 0:
        raise SlicingError("the model is empty at this resolution")
    if vol.min() >= 0:
        raise SlicingError("the model fills its whole sampled box: give it a larger box")
    # "descent": the field falls from inside to outside (f >= 0 inside), so the
    # faces wind with outward normals; the volume check below catches the rest.
    verts, faces, _, _ = measure.marching_cubes(vol, level=0.0, spacing=(resolution,) * 3,
                                                gradient_direction="descent")
    mesh = trimesh.Trimesh(vertices=verts + origin, faces=faces, process=True)
    # Any zero-area faces left (coincident vertices after the merge) are dropped.
    keep = mesh.nondegenerate_faces()
    dropped = int(len(keep) - np.count_nonzero(keep))
    if dropped:
        mesh.update_faces(keep)
        mesh.remove_unreferenced_vertices()
    if mesh.is_watertight and mesh.volume < 0:
        mesh.invert()
    mesh.metadata["degenerate_dropped"] = dropped
    return mesh


def export_mesh(shape: Shape, path: str | os.PathLike[str], resolution: float) -> MeshReport:
    """Mesh ``shape`` at ``resolution`` mm and write a binary STL to ``path`` atomically.

    Returns
    -------
    MeshReport
        Triangle count, watertightness, winding, degenerate faces, components
        and volume of what was written.
    """
    out = Path(path)
    kind = WRITES.get(out.suffix.lower())
    if kind is None:
        raise SlicingError(f"{out}: unknown mesh format {out.suffix!r} (write "
                           f"{', '.join(WRITES)})")
    if not out.parent.exists():
        raise SlicingError(f"{out}: the output folder does not exist")
    import numpy as np

    mesh = mesh_of(shape, resolution)
    write_atomic(out, mesh.export(file_type=kind))
    solid, error = solid_volume(shape)
    degenerate = int(np.count_nonzero(~mesh.nondegenerate_faces())) if len(mesh.faces) else 0
    components = int(len(mesh.split(only_watertight=False))) if len(mesh.faces) else 0
    b = mesh.bounds
    return MeshReport(
        path=str(out), resolution=float(resolution), triangles=int(len(mesh.faces)),
        vertices=int(len(mesh.vertices)), watertight=bool(mesh.is_watertight),
        winding_consistent=bool(mesh.is_winding_consistent), degenerate=degenerate,
        dropped=int(mesh.metadata.get("degenerate_dropped", 0)), components=components,
        volume=float(abs(mesh.volume)) if len(mesh.faces) else 0.0,
        bounds=(tuple(map(float, b[0])), tuple(map(float, b[1]))),  # type: ignore[arg-type]
        solid_volume=solid, solid_volume_error=error,
    )


def solid_volume(shape: Shape, samples: int = VOLUME_SAMPLES) -> tuple[float, float]:
    """The solid's volume (mm^3) and its standard error, from the function at random points.

    Seeded, so the same model gives the same figure; independent of any grid,
    so a mesh that lost thin features is measured against the solid itself.
    """
    import numpy as np

    from frep.eval_array import evaluate_xyz

    box = shape.bbox
    if box is None:
        return float("nan"), float("nan")
    rng = np.random.default_rng(0)
    lo, hi = np.asarray(box.lo), np.asarray(box.hi)
    pts = lo + rng.random((samples, 3)) * (hi - lo)
    with np.errstate(all="ignore"):
        vals = evaluate_xyz(shape.tape, pts[:, 0], pts[:, 1], pts[:, 2])
    inside = float(np.count_nonzero(vals >= 0)) / samples
    whole = float(np.prod(hi - lo))
    return inside * whole, whole * float(np.sqrt(inside * (1 - inside) / samples))


def cmd_mesh(args: argparse.Namespace) -> int:
    """``frepslice mesh MODEL -o model.stl [--resolution R]``."""
    from slicer.cli.models import hyperfun_options, load_model

    shape, _ = load_model(args.model, hyperfun_options(args))
    report = export_mesh(shape, args.output, args.resolution)
    print(report.summary())  # noqa: T201 - command output
    return 0 if not report.problems() else 1


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``mesh`` subcommand to the ``frepslice`` parser."""
    p = subparsers.add_parser("mesh", help="export a model as a triangle mesh (STL, ...)",
                              description="Mesh MODEL by marching cubes and write it in the "
                                          "format the output's suffix names (.stl, .obj, .ply, "
                                          ".off); reports whether the mesh is watertight and "
                                          "how much of the solid's volume it holds. Exit "
                                          "status 1 when the mesh has defects.")
    p.add_argument("model", help="gallery:NAME, model.py or model.hf")
    p.add_argument("-o", "--output", required=True, help="mesh file to write (.stl, .obj, "
                                                         ".ply or .off)")
    p.add_argument("--resolution", type=float, default=0.5,
                   help="grid step in mm (default 0.5)")
    add_hyperfun_options(p)
    p.set_defaults(func=cmd_mesh)
