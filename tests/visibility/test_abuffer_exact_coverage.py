"""``render.coverage: exact``: each fragment's coverage is its triangle clipped to the pixel
square (Sutherland-Hodgman, shoelace area), composited front to back by exact visible
area, against independent truths: the closed-form area of a half-plane in a pixel, the
triangle's own area, a fine-grid estimate with its error bound, and the sample coverage
where the samples are exact (interior pixels)."""

from __future__ import annotations

import numpy as np
import pytest

from renderlab.raster import pixel_area as K
from renderlab.raster.pixel_area_reference import pixel_coverage
from renderlab.scene.lights import light_table, material_table
from renderlab.shading.composite import composite
from renderlab.visibility.abuffer import abuffer
from tests.helpers import make_scene, mesh, pixel_ortho, raster_square, raster_to_world, stack

W, H = 16, 12


def _kernel_area(tri, i, j):
    xy = np.ascontiguousarray(np.asarray(tri, np.float64).reshape(1, 3, 2))
    s = [np.empty(K.MAX_VERTICES) for _ in range(4)]
    return K.pixel_area(xy, 0, i, j, *s)[0]


def _shoelace_triangle(tri):
    (x0, y0), (x1, y1), (x2, y2) = tri
    return abs((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)) / 2


def _flat(geometry, colours, opacity=None):
    """Materials with ka = colour under an ambient light of 1: the shaded colour of a
    face is its material's colour, so the image is the coverage-weighted mix."""
    mats = {f"m{k}": {"ka": list(c), "kd": [0.0, 0.0, 0.0], "ks": [0.0, 0.0, 0.0],
                      "opacity": 1.0 if opacity is None else opacity[k]}
            for k, c in enumerate(colours)}
    scene = make_scene([{"shape": {"type": "polygons", "vertices": [[0, 0, 0], [1, 0, 0],
                                                                     [0, 1, 0]],
                                   "faces": [[0, 1, 2]]}}], materials=mats,
                       lights=[{"type": "ambient", "intensity": 1.0}])
    return material_table(scene.materials, geometry.material_names), light_table(scene.lights)


def _render(geometry, samples, coverage, pattern="grid", colours=((1.0, 1.0, 1.0),),
            opacity=None):
    op = None if opacity is None else np.asarray(opacity, np.float64)[geometry.face_material]
    fb = abuffer(geometry, pixel_ortho(W, H), None, samples, op, pattern=pattern,
                 coverage=coverage)
    mats, lights = _flat(geometry, colours, opacity)
    stats = {}
    rgb, alpha = composite(fb, geometry, pixel_ortho(W, H), mats, lights, "phong", "flat",
                           stats=stats)
    return fb, rgb, alpha, stats


# --------------------------------------------------------------------------- clipping
def test_half_plane_edge_at_07_covers_03():
    # the pixel (i, j) = (3, 5): the triangle covers x >= 5.7 across the whole pixel
    tri = [(5.7, -50.0), (5.7, 60.0), (90.0, 5.0)]
    assert abs(_kernel_area(tri, 3, 5) - 0.3) < 1e-9
    assert abs(pixel_coverage(tri, 3, 5) - 0.3) < 1e-9
    assert _kernel_area(tri, 3, 6) == 1.0          # wholly inside: exactly 1
    assert _kernel_area(tri, 3, 4) == 0.0


@pytest.mark.parametrize("seed", range(6))
def test_triangle_total_coverage_is_its_area(seed):
    rng = np.random.default_rng(seed)
    tri = rng.uniform(-2.0, 14.0, (3, 2))
    lo, hi = np.floor(tri.min(0)).astype(int), np.ceil(tri.max(0)).astype(int)
    total = sum(_kernel_area(tri, i, j) for i in range(lo[1], hi[1]) for j in range(lo[0], hi[0]))
    ref = sum(pixel_coverage(tri, i, j) for i in range(lo[1], hi[1])
              for j in range(lo[0], hi[0]))
    area = _shoelace_triangle(tri)
    assert abs(total - area) < 1e-9 * max(1.0, area)
    assert abs(ref - area) < 1e-9 * max(1.0, area)


@pytest.mark.parametrize("seed", range(8))
def test_random_clipped_area_against_a_fine_grid(seed):
    """The clipped area against a count of an n x n grid of points in the pixel: a line
    crosses at most 2n of the n^2 cells, each misjudged by at most its area, so the three
    edges bound the count's error by 6 / n."""
    rng = np.random.default_rng(100 + seed)
    n = 400
    u = (np.arange(n) + 0.5) / n
    gx, gy = np.meshgrid(u, u)
    for _ in range(20):
        tri = rng.uniform(-1.0, 2.0, (3, 2))     # around pixel (0, 0)
        (x0, y0), (x1, y1), (x2, y2) = tri
        s = np.sign((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0))
        e = [s * ((b[0] - a[0]) * (gy - a[1]) - (b[1] - a[1]) * (gx - a[0]))
             for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0]))]
        count = np.mean((e[0] >= 0) & (e[1] >= 0) & (e[2] >= 0))
        a = _kernel_area(tri, 0, 0)
        assert abs(a - count) <= 6.0 / n
        assert abs(a - pixel_coverage(tri, 0, 0)) < 1e-12


def test_clip_by_triangle_is_the_intersection():
    """The overlap of two triangles in a pixel against a fine grid (the same bound)."""
    rng = np.random.default_rng(5)
    n = 400
    u = (np.arange(n) + 0.5) / n
    gx, gy = np.meshgrid(u, u)

    def inside(tri):
        (x0, y0), (x1, y1), (x2, y2) = tri
        s = np.sign((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0))
        return np.logical_and.reduce([
            s * ((b[0] - a[0]) * (gy - a[1]) - (b[1] - a[1]) * (gx - a[0])) >= 0
            for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0]))])

    for _ in range(20):
        xy = rng.uniform(-1.0, 2.0, (2, 3, 2))
        px, py, qx, qy = (np.empty(K.MAX_VERTICES) for _ in range(4))
        _, m = K.pixel_area(xy, 0, 0, 0, px, py, qx, qy)
        m = K.clip_by_triangle(px, py, m, xy, 1, 0, 0, qx, qy)
        count = np.mean(inside(xy[0]) & inside(xy[1]))
        assert abs(K.polygon_area(px, py, m) - count) <= 12.0 / n


# --------------------------------------------------------------------------- compositing
def _big_triangle_right_of(x):
    """A triangle covering x >= ``x`` over the whole image (raster coordinates)."""
    return raster_to_world([(x, -40.0), (x, 60.0), (90.0, 6.0)], W, H)


@pytest.mark.parametrize("samples", [1, 4, 16, 64])
@pytest.mark.parametrize("pattern", ["grid", "stratified", "halton"])
def test_silhouette_pixel_alpha_is_its_area(samples, pattern):
    g = mesh(_big_triangle_right_of(5.7), [[0, 1, 2]])
    fb, rgb, alpha, stats = _render(g, samples, "exact", pattern)
    # column 5's fragments: covering a sample, or between the samples (exact coverage)
    assert (fb.lists.list_lengths()[:, 5] == 1).all()
    np.testing.assert_allclose(alpha[:, 5], 0.3, rtol=0, atol=1e-6)   # float32 alpha
    np.testing.assert_allclose(fb.lists.frag_area[fb.lists.pixel_start[5::W][:H]], 0.3,
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(rgb[:, 5, 0], 0.3, rtol=0, atol=1e-6)
    assert (alpha[:, 6:] == 1.0).all() and (alpha[:, :5] == 0.0).all()
    assert stats["exact_pixels"] == H          # only column 5 is scaled


def test_interior_pixels_unchanged_bit_for_bit():
    """Pixels wholly inside one fragment keep the sample result exactly; two triangles
    sharing an edge add up to full coverage."""
    sq = raster_square(2.0, 1.0, 13.0, 10.0, -1.0, W, H)    # two triangles, a diagonal
    g = mesh(*stack(sq))
    for samples in (1, 4, 16):
        _, rgb_s, alpha_s, _ = _render(g, samples, "samples")
        fb, rgb_e, alpha_e, _ = _render(g, samples, "exact")
        whole = np.zeros((H, W), bool)
        lengths = fb.lists.list_lengths()
        for p in np.flatnonzero(lengths.ravel() == 1):
            k = fb.lists.pixel_start[p]
            whole.ravel()[p] = fb.lists.frag_area[k] == 1.0
        assert whole.sum() > 40
        np.testing.assert_array_equal(rgb_e[whole], rgb_s[whole])
        np.testing.assert_array_equal(alpha_e[whole], alpha_s[whole])
        inside = np.zeros((H, W), bool)
        inside[1:10, 2:13] = True                    # the square's pixels, the diagonal too
        np.testing.assert_allclose(alpha_e[inside], 1.0, rtol=0, atol=1e-6)
        assert (alpha_e[~inside] == 0).all()


@pytest.mark.parametrize("samples", [4, 16])
def test_nearer_edge_over_a_farther_surface_splits_by_area(samples):
    """A red square's edge at x = 5.7 in front of a green plane: the pixels of column 5
    are 0.7 green and 0.3 red, exactly (the red part hides what it covers)."""
    front = raster_square(5.7, -2.0, 20.0, 14.0, -1.0, W, H)
    back = raster_square(-2.0, -2.0, 20.0, 14.0, -3.0, W, H)
    v, f = stack(front, back)
    g = mesh(v, f, materials=[0, 0, 1, 1])
    fb, rgb, alpha, _ = _render(g, samples, "exact", colours=((1, 0, 0), (0, 1, 0)))
    np.testing.assert_allclose(rgb[:, 5, 0], 0.3, rtol=0, atol=1e-6)
    np.testing.assert_allclose(rgb[:, 5, 1], 0.7, rtol=0, atol=1e-6)
    np.testing.assert_allclose(alpha, 1.0, rtol=0, atol=1e-6)
    _, rgb_s, _, _ = _render(g, samples, "samples", colours=((1, 0, 0), (0, 1, 0)))
    assert np.abs(rgb_s[:, 5, 0] - 0.3).max() > 1e-3        # the samples' count is not


def test_transparent_edge_over_opaque():
    """A half-transparent blue square's edge at x = 5.7 over an opaque green plane: in
    column 5 the plane shows whole on 0.7 of the pixel and through the square on 0.3."""
    front = raster_square(5.7, -2.0, 20.0, 14.0, -1.0, W, H)
    back = raster_square(-2.0, -2.0, 20.0, 14.0, -3.0, W, H)
    v, f = stack(front, back)
    g = mesh(v, f, materials=[0, 0, 1, 1])
    _, rgb, alpha, _ = _render(g, 16, "exact", colours=((0, 0, 1), (0, 1, 0)),
                               opacity=(0.5, 1.0))
    np.testing.assert_allclose(rgb[:, 5, 2], 0.3 * 0.5, rtol=0, atol=1e-6)
    np.testing.assert_allclose(rgb[:, 5, 1], 0.7 + 0.3 * 0.5, rtol=0, atol=1e-6)
    np.testing.assert_allclose(alpha[:, 5], 1.0, rtol=0, atol=1e-6)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("samples", [1, 4])
def test_reference_lists_equal_the_kernel(seed, samples):
    """The readable A-buffer and clipping give the kernel's lists, the fragments between
    the samples included, and the same areas."""
    rng = np.random.default_rng(seed)
    v = raster_to_world(rng.uniform(-2.0, 18.0, (18, 2)), W, H)
    v[:, 2] = rng.uniform(-3.0, -1.0, 18)
    g = mesh(v, np.arange(18).reshape(6, 3), materials=[0, 1, 0, 1, 0, 1])
    op = np.array([1.0, 0.5])[g.face_material]
    a = abuffer(g, pixel_ortho(W, H), None, samples, op, coverage="exact")
    b = abuffer(g, pixel_ortho(W, H), None, samples, op, coverage="exact",
                implementation="reference")
    np.testing.assert_array_equal(a.lists.pixel_start, b.lists.pixel_start)
    np.testing.assert_array_equal(a.lists.frag_tri, b.lists.frag_tri)
    np.testing.assert_array_equal(a.lists.frag_mask, b.lists.frag_mask)
    assert (a.lists.frag_mask == 0).any()            # some fragments lie between samples
    np.testing.assert_allclose(a.lists.frag_area, b.lists.frag_area, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.prim, b.prim)


@pytest.mark.parametrize("samples", [1, 4])
def test_fragments_between_samples_are_shaded_inside_their_triangle(samples):
    """Slivers near a sphere's silhouette touch pixels between the samples; shaded at a
    sample outside the sliver, Gouraud's extrapolated vertex colours went negative. Shaded
    inside their clipped polygon, every pixel stays within the colours of the surfaces
    (background composited: within [background, brightest sample colour], with 2 % room
    above: a polygon centre in a highlight may be brighter than every sample)."""
    import renderlab
    from tests.helpers import ROOT

    over = ["image.width=160", "image.height=120", "render.visibility=abuffer",
            f"render.samples={samples}"]
    path = ROOT / "configs/spheres-shading.yaml"
    exact = renderlab.render(renderlab.load_scene(path, over + ["render.coverage=exact"]))
    plain = renderlab.render(renderlab.load_scene(path, over))
    assert exact.stats["shading"]["exact_pixels"] > 100
    lo = np.minimum(plain.image.min(axis=(0, 1)), 0.02)
    hi = plain.image.max(axis=(0, 1))
    assert (exact.image >= lo - 1e-6).all() and (exact.image <= 1.02 * hi).all()
