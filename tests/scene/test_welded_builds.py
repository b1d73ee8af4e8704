"""The geometry stage's shortcuts give bit for bit what the general passes give.

* A builder's merged mesh (``ShapeMesh.weld``, the UV sphere): its vertices and faces are
  what ``merge_vertices`` leaves of the canonical form, its declared closedness is what
  ``is_closed`` says, its separation bound holds (brute force), over shape parameters; and
  over transforms, an object built through the shortcut equals one built from the canonical
  form by the general merge and closedness check, array for array, whether the shortcut's
  check passes or falls back.
* ``volume_surely_positive`` never contradicts ``signed_volume``.
* The polygon kernel for contiguous polygons equals the general one.
* The world transform's kernel equals ``transform.transform_points``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab import _threads
from renderlab.scene import build as B
from renderlab.scene import normals
from renderlab.scene.shapes import SHAPE_BUILDERS, ShapeMesh, cube, cylinder, uv_sphere
from renderlab.scene.shapes.uv_sphere import uv_sphere_separation, uv_sphere_welded
from renderlab.scene.transform import transform_matrix, transform_points
from tests.helpers import examples_in_suite, make_scene

stacks_st = st.integers(2, 40)
slices_st = st.integers(3, 60)


@settings(max_examples=examples_in_suite(60), deadline=None)
@given(stacks_st, slices_st)
def test_welded_uv_sphere_is_the_merged_canonical_one(stacks, slices):
    v, f, p = uv_sphere(stacks, slices)
    wv, wf, wp, seam, partner = uv_sphere_welded(stacks, slices)
    index, representative = normals.merge_vertices(v)
    assert wv.tobytes() == v[representative].tobytes()
    np.testing.assert_array_equal(wf, index[f])
    np.testing.assert_array_equal(wp, p)
    # the seam: each ring's last vertex, merged into the ring's first
    last = 2 + np.arange(stacks - 1) * (slices + 1) + slices
    assert seam.tobytes() == v[last].tobytes()
    np.testing.assert_array_equal(index[last], partner)
    assert normals.is_closed(wf)                    # declared closed (Weld.closed)
    assert len(B._used_vertices(wf, len(wv))) == 0  # ... and every vertex used
    # the separation bound, against every pair
    d = np.linalg.norm(wv[:, None, :] - wv[None, :, :], axis=-1)
    d[np.diag_indices(len(wv))] = np.inf
    assert 0 < uv_sphere_separation(stacks, slices) <= d.min()


@pytest.mark.parametrize("stacks, slices", [
    (4096, 3), (2, 4096), pytest.param(600, 1300, marks=pytest.mark.slow)])
def test_separation_bound_at_the_schema_limits(stacks, slices):
    wv = uv_sphere_welded(stacks, slices)[0]
    sep = uv_sphere_separation(stacks, slices)
    # nearest neighbours of a sphere's vertices: check against a k-d-free exact search on
    # the rings nearest the poles (the closest pairs) and between adjacent rings
    order = np.argsort(wv[:, 1], kind="stable")
    w = wv[order]
    best = np.inf
    for k in range(1, slices + 2):                   # within a ring and the next one
        best = min(best, np.linalg.norm(w[k:] - w[:-k], axis=1).min())
    assert 0 < sep <= best


def _build(obj, vertex_normals=True):
    warnings = []
    mesh = B.build_object(obj, 0, None, warnings, vertex_normals)
    return mesh, warnings


def _canonical_only(monkeypatch):
    """The UV sphere builder without its weld: the general path on the canonical form."""
    monkeypatch.setitem(SHAPE_BUILDERS, "uv_sphere",
                        lambda s, ctx: ShapeMesh(*uv_sphere(s.stacks, s.slices)))


def _assert_same(a, b):
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            assert x.tobytes() == y.tobytes(), f.name
        else:
            assert x == y, f.name


scale_st = st.tuples(*[st.sampled_from([1.0, -1.0, 2.5, 1e-3, -7e2, 1e-9, 1e6, 1e-12, -1e12])] * 3)
axis_st = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda a: sum(x * x for x in a) > 1e-3)


@settings(max_examples=examples_in_suite(40), deadline=None)
@given(st.integers(2, 24), st.integers(3, 30), scale_st, axis_st, st.floats(-360, 360),
       st.sampled_from([0.0, 1.0, -3e3, 1e9, 1e14]), st.booleans(),
       st.sampled_from(["angle", "area"]))
def test_the_shortcut_builds_what_the_general_path_builds(stacks, slices, scale, axis, angle,
                                                         shift, smooth, weighting):
    obj = make_scene([{"shape": {"type": "uv_sphere", "stacks": stacks, "slices": slices},
                       "smooth": smooth, "normal_weighting": weighting,
                       "transform": {"scale": list(scale),
                                     "rotate": {"axis": list(axis), "angle": angle},
                                     "translate": [shift, -shift / 3, 0.5]}}]).objects[0]
    with pytest.MonkeyPatch.context() as mp:
        fast = _build(obj)
        _canonical_only(mp)
        general = _build(obj)
    _assert_same(fast[0], general[0])
    assert fast[1] == general[1]


def test_the_shortcut_is_taken_and_falls_back(monkeypatch):
    """The check passes for ordinary transforms and fails (falls back to the canonical
    form) where the sphere is squashed below the merge distance."""
    taken = []
    real = B._weld_holds
    monkeypatch.setattr(B, "_weld_holds", lambda *a: taken.append(real(*a)) or taken[-1])
    for scale in ([1, 1, 1], [2, -1, 0.5], [1, 1e-12, 1]):
        obj = make_scene([{"shape": {"type": "uv_sphere", "stacks": 8, "slices": 12},
                           "smooth": True, "transform": {"scale": scale}}]).objects[0]
        fast = _build(obj)
        with pytest.MonkeyPatch.context() as mp:
            _canonical_only(mp)
            general = _build(obj)
        _assert_same(fast[0], general[0])
    assert taken == [True, True, False]


@settings(max_examples=examples_in_suite(40), deadline=None)
@given(st.integers(2, 12), st.integers(3, 16), scale_st, st.floats(-1, 1))
def test_volume_shortcut_agrees_with_signed_volume(stacks, slices, scale, jitter):
    v, f, _ = uv_sphere(stacks, slices)
    v = v * np.array(scale)
    if np.linalg.det(np.diag(scale)) < 0:
        f = f[:, [0, 2, 1]]
    if jitter > 0.5:
        f = f[:, [0, 2, 1]]                      # inside out: negative volume
    cross = normals.face_cross(v, f)
    if normals.volume_surely_positive(v, f, cross):
        assert normals.signed_volume(v, f, cross) > 0


def test_volume_shortcut_declines_near_zero():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    f = np.array([[0, 1, 2], [0, 2, 1]])        # a sheet both ways: volume 0
    assert not normals.volume_surely_positive(v, f, normals.face_cross(v, f))
    v, f = cube()[:2]
    assert normals.volume_surely_positive(v, f, normals.face_cross(v, f))
    assert not normals.volume_surely_positive(v, f[:, [0, 2, 1]],
                                              normals.face_cross(v, f[:, [0, 2, 1]]))


@pytest.mark.parametrize("parallel", [False, True])
@pytest.mark.parametrize("mesh", ["uv", "cylinder", "gaps", "degenerate"])
def test_polygon_runs_kernel_equals_the_general_one(monkeypatch, parallel, mesh):
    if parallel:
        monkeypatch.setattr(_threads, "PARALLEL_MIN", 1)
    if mesh == "uv":
        v, f, p = uv_sphere(9, 14)
    elif mesh == "cylinder":
        v, f, p = cylinder(11, True)
    else:
        v, f, p = uv_sphere(5, 6)
        if mesh == "gaps":
            p = p * 2                                # unused polygon ids between
        else:
            f = f.copy()
            f[3] = f[3, 0]                           # zero-area faces in a polygon
            f[10, 2] = f[10, 1]
    npoly = int(p.max()) + 2                         # one unused polygon at the end
    cross, area2, _ = normals.face_geometry(v, f)
    assert len(normals._run_starts(p, npoly))
    got = normals.polygon_normals_centroids(v, f, p, npoly, cross, area2)
    want = normals._polygon_kernel(v, f, p, cross, area2, npoly, normals.TOL.cancelling_normals)
    for g, w in zip(got, want):
        assert g.tobytes() == w.tobytes()
    assert len(normals._run_starts(p[::-1].copy(), npoly)) == 0     # not sorted: general


def test_world_kernel_equals_transform_points(monkeypatch):
    monkeypatch.setattr(_threads, "PARALLEL_MIN", 1)
    rng = np.random.default_rng(3)
    v = rng.standard_normal((5000, 3)) * 10.0 ** rng.integers(-8, 8, (5000, 1))
    obj = make_scene([{"shape": {"type": "cube"},
                       "transform": {"scale": [3, -1e-4, 2e5],
                                     "rotate": [{"axis": [1, 2, 3], "angle": 71}],
                                     "translate": [1e7, -2, 3e-3]}}]).objects[0]
    m = transform_matrix(obj.transform)
    world, faces = B._to_world(m, v, np.zeros((1, 3), np.int64) + [0, 1, 2])
    assert world.tobytes() == transform_points(m, v).tobytes()
    np.testing.assert_array_equal(faces, [[0, 2, 1]])        # a mirror swaps the winding
    own = v.copy()                                           # in place: the same numbers
    inplace, _ = B._to_world(m, own, np.zeros((1, 3), np.int64), in_place=True)
    assert np.shares_memory(inplace, own) and own.tobytes() == world.tobytes()


def test_used_vertices():
    f = np.array([[0, 1, 2], [2, 1, 3]])
    assert len(B._used_vertices(f, 4)) == 0
    np.testing.assert_array_equal(B._used_vertices(f, 6), [1, 1, 1, 1, 0, 0])
