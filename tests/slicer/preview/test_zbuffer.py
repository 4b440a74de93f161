"""Mesh renders by z-buffer: the silhouette and shading of the ray-marched function renders."""

from __future__ import annotations

import io

import numpy as np
import pytest
import trimesh
from PIL import Image

import frep
from frep.mesh import from_trimesh
from slicer.preview.render import render_shape
from slicer.preview.thumbnails import read_thumbnails, thumbnail_block
from slicer.preview.zbuffer import render_mesh

R = 10.0


def _disc_coverage(centre: np.ndarray, radius: float, width: int, height: int,
                   n: int = 8) -> np.ndarray:
    """Fraction of each pixel inside a disc, from n x n samples a pixel; (height, width)."""
    cols = (np.arange(width * n) + 0.5) / n
    rows = (np.arange(height * n) + 0.5) / n
    u, v = np.meshgrid(cols, rows)
    ins = (u - centre[0]) ** 2 + (v - centre[1]) ** 2 <= radius ** 2
    return ins.reshape(height, n, width, n).mean(axis=(1, 3))


@pytest.mark.parametrize(("width", "height", "ss"), [(220, 124, 2), (16, 16, 4), (96, 96, 1)])
def test_sphere_silhouette_is_the_projected_disc(width, height, ss):
    mesh = trimesh.creation.icosphere(5, radius=R)
    r = render_mesh(mesh.vertices, mesh.faces, width, height, "iso", supersample=ss,
                    margin=0.04, closed=True)
    cam = r.camera
    disc = _disc_coverage(cam.project(np.zeros((1, 3)))[0], R / cam.pixel, width, height)
    # The facets lie inside the sphere by at most r (1 - cos(half a facet's angle)).
    assert abs(r.coverage.sum() - disc.sum()) < 0.005 * disc.sum() + 0.5
    assert np.abs(r.coverage - disc).mean() < 0.006
    alpha = np.asarray(r.image)[..., 3] / 255
    assert np.allclose(alpha, r.coverage, atol=1 / 255 + 1e-9)


def test_mesh_sphere_agrees_with_its_ray_marched_render():
    mesh = trimesh.creation.icosphere(4, radius=R)
    shape = from_trimesh(mesh, "ball")
    kw = {"supersample": 2, "margin": 0.04}
    z = render_mesh(mesh.vertices, mesh.faces, 64, 48, "iso", closed=True, **kw)
    ray = render_shape(shape, 64, 48, "iso", bed=None, plate=False, shadows=False, **kw)
    # The ray-marched frame is the interval box, no smaller than the mesh's bounds.
    assert abs(z.camera.pixel - ray.camera.pixel) < 0.02 * ray.camera.pixel
    assert abs(z.coverage.sum() - ray.coverage.sum()) < 0.02 * ray.coverage.sum()
    a = np.asarray(z.image).astype(float)
    b = np.asarray(ray.image).astype(float)
    both = (a[..., 3] == 255) & (b[..., 3] == 255)
    assert both.sum() > 0.95 * (a[..., 3] == 255).sum()
    assert np.abs(a[both, :3] - b[both, :3]).mean() < 2  # of 255: the same light and colour


def test_a_cube_keeps_flat_faces_as_the_function_box_does():
    mesh = trimesh.creation.box((20.0, 20.0, 20.0))
    z = render_mesh(mesh.vertices, mesh.faces, 96, 96, "iso", supersample=2, closed=True)
    f = render_shape(frep.box((20.0, 20.0, 20.0)), 96, 96, "iso", bed=None, plate=False,
                     shadows=False, supersample=2)
    a = np.asarray(z.image).astype(float)
    b = np.asarray(f.image).astype(float)
    both = (a[..., 3] == 255) & (b[..., 3] == 255)
    assert np.abs(a[both, :3] - b[both, :3]).mean() < 2
    # Three faces, three colours (no gradient from corner normals across the edges).
    assert len(np.unique(a[both, :3].round(), axis=0)) <= 12


def test_either_winding_is_drawn_when_not_known_closed():
    mesh = trimesh.creation.icosphere(3, radius=R)
    out = render_mesh(mesh.vertices, mesh.faces, 48, 48, supersample=1)
    inverted = render_mesh(mesh.vertices, mesh.faces[:, ::-1], 48, 48, supersample=1)
    assert np.array_equal(out.coverage, inverted.coverage)
    assert np.abs(np.asarray(out.image).astype(int) - np.asarray(inverted.image)).max() <= 1


def test_mesh_thumbnails_draw_the_triangles_without_the_distance_field():
    shape = from_trimesh(trimesh.creation.icosphere(4, radius=R), "ball")
    thumbs = read_thumbnails(thumbnail_block(shape, [(16, 16), (220, 124)]))
    assert [(w, h) for w, h, _ in thumbs] == [(16, 16), (220, 124)]
    with Image.open(io.BytesIO(thumbs[1][2])) as img:
        assert np.asarray(img.convert("RGBA"))[..., 3].max() == 255
    assert "distance_grid" not in shape.__dict__  # the sparse field was never built


def test_a_mesh_without_triangles_is_refused():
    with pytest.raises(ValueError, match="no triangles"):
        render_mesh(np.zeros((3, 3)), np.zeros((0, 3), dtype=int), 16)


def test_passes_of_any_size_draw_the_same(monkeypatch):
    from slicer.preview import zbuffer

    mesh = trimesh.creation.icosphere(3, radius=R)
    whole = render_mesh(mesh.vertices, mesh.faces, 64, 48, supersample=2, closed=True)
    monkeypatch.setattr(zbuffer, "_BATCH", 50)  # smaller than one large triangle's samples
    pieces = render_mesh(mesh.vertices, mesh.faces, 64, 48, supersample=2, closed=True)
    assert np.array_equal(np.asarray(whole.image), np.asarray(pieces.image))
