"""Every registered visible-surface method sees, at every sample, the surface the depth
buffer sees (same face, same depth, same barycentrics, bit for bit); a method with a
readable reference implementation (``render.<method>.implementation``) gives exactly the
kernel's answer.

The methods are read from the registry when the test runs, so a method registered later
(a toy one in a test, a new package) is checked by the same code.
"""

from typing import Literal, get_args

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab.registry import VISIBILITY, Method
from renderlab.visibility.backface import front_facing
from tests.helpers import (cyclic_bars, examples_in_suite, interpenetrating_pair, look_at, mesh,
                           pixel_ortho, random_cubes, random_triangles, raster_square, stack)

W, H = 24, 18


def solving_methods() -> list:
    """Every method meant to find the visible surface (``backface_only`` is culling alone,
    wrong by design on concave scenes; the depth buffer is the yardstick)."""
    return [n for n in VISIBILITY.names() if n != "zbuffer"
            and "culling" not in VISIBILITY[n].needs]


def implementations(method: Method) -> list:
    """The option sets to run: each ``implementation`` the method declares, or none."""
    field = (method.options.model_fields.get("implementation")
             if method.options is not None else None)
    if field is None:
        return [{}]
    return [{"implementation": v} for v in get_args(field.annotation)]


def _run(method, geometry, camera, mask, samples, options):
    kw = dict(options)
    if "face_opacity" in method.needs:
        kw["opacity"] = None
    return method(geometry, camera, mask, samples, **kw)


def check_every_method(geometry, camera, mask=None, samples=1) -> list:
    """Assert every solving method equals the depth buffer; return what was checked."""
    ref = VISIBILITY["zbuffer"](geometry, camera, mask, samples)
    hit = ref.prim >= 0
    checked = []
    for name in solving_methods():
        method = VISIBILITY[name]
        for options in implementations(method):
            fb = _run(method, geometry, camera, mask, samples, options)
            bad = fb.prim != ref.prim
            assert not bad.any(), (f"{name} {options}: {bad.sum()} samples differ from the "
                                   f"depth buffer, e.g. {np.argwhere(bad)[:4].tolist()}")
            np.testing.assert_array_equal(fb.depth, ref.depth, err_msg=f"{name} {options}")
            np.testing.assert_array_equal(fb.bary[hit], ref.bary[hit],
                                          err_msg=f"{name} {options}")
            checked.append((name, options.get("implementation")))
    return checked


# --------------------------------------------------------------------------- fixed scenes
def test_edges_on_sample_rows_and_columns_follow_the_fill_rule():
    """Squares whose edges lie exactly on sample rows and columns, sharing edges: the
    top-left rule gives each edge sample to exactly one square, and every method must
    give it to the same one (a method that ignores the rule for horizontal edges differs
    on the shared row)."""
    w = h = 16
    a = raster_square(2.5, 2.5, 10.5, 10.5, -1.0, w, h)          # 8 x 8, edges on samples
    b = raster_square(2.5, 10.5, 10.5, 14.5, -1.0, w, h)         # shares a's bottom edge
    c = raster_square(10.5, 2.5, 14.5, 10.5, -1.0, w, h)         # shares a's right edge
    floor = raster_square(0.0, 0.0, 16.0, 16.0, -3.0, w, h)
    g = mesh(*stack(a, b, c, floor))
    for samples in (1, 4):
        checked = check_every_method(g, pixel_ortho(w, h), None, samples)
        assert {n for n, _ in checked} == set(solving_methods())


def test_coplanar_overlap_keeps_the_first_listed():
    """Two coplanar squares overlapping: every sample of the overlap ties in depth, and
    the depth buffer keeps the first submitted."""
    w = h = 16
    g = mesh(*stack(raster_square(1.0, 1.0, 11.0, 11.0, -1.0, w, h),
                    raster_square(5.0, 5.0, 15.0, 15.0, -1.0, w, h)))
    for samples in (1, 4):
        check_every_method(g, pixel_ortho(w, h), None, samples)


def test_interpenetrating_triangles():
    g = mesh(*stack(*[(t, np.array([[0, 1, 2]])) for t in interpenetrating_pair()]))
    cam = look_at((0.3, 0.2, 5.0), (0, 0, 0), fov=50, width=W, height=H)
    for samples in (1, 4):
        check_every_method(g, cam, None, samples)


def test_cyclic_overlap_of_three_bars():
    """Three bars each over the next and under the one before: no depth order exists
    (the painter must split), yet the visible surface at each sample is plain."""
    cam = look_at((0.0, 0.0, 6.0), (0, 0, 0), fov=45, width=W, height=H)
    for samples in (1, 4):
        check_every_method(cyclic_bars(), cam, None, samples)


# --------------------------------------------------------------------------- generated
@settings(max_examples=examples_in_suite(12), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 20),
       kind=st.sampled_from(["perspective", "orthographic"]), samples=st.sampled_from([1, 4]))
def testrandom_triangles(seed, n, kind, samples):
    cam = look_at((0.2, 0.1, 4.0), (0, 0, -1), fov=60, width=W, height=H, near=0.5,
                  kind=kind, ortho_height=6.0)
    check_every_method(random_triangles(seed, n), cam, None, samples)


@settings(max_examples=examples_in_suite(12), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 5), cull=st.booleans(),
       samples=st.sampled_from([1, 4]))
def test_random_intersecting_cubes(seed, n, cull, samples):
    g = random_cubes(seed, n)
    cam = look_at((0.0, 0.5, 5.0), (0, 0, -2), fov=55, width=W, height=H, near=0.5)
    check_every_method(g, cam, front_facing(g, cam) if cull else None, samples)


# --------------------------------------------------------------------------- the registry
@pytest.fixture
def toy_method():
    """A method registered from here alone: the depth buffer under another name, with a
    readable reference (the same call) and one figure."""
    from renderlab.registry import MethodOptions

    calls = []

    class ToyOptions(MethodOptions):
        implementation: Literal["kernel", "reference"] = "kernel"

    def toy(geometry, camera, front_mask=None, samples=1, implementation="kernel"):
        calls.append(implementation)
        return VISIBILITY["zbuffer"](geometry, camera, front_mask, samples)

    method = Method("toy_visibility", "visibility", toy, "toy: the depth buffer renamed",
                    options=ToyOptions, figures=("toy_figure",),
                    explain="renderlab.visibility.zbuffer.explain")
    VISIBILITY.register(method)
    try:
        yield calls
    finally:
        VISIBILITY.unregister("toy_visibility")


def test_a_method_registered_from_a_test_is_checked_and_explained(toy_method):
    from renderlab.explain import figures_for
    from renderlab.explain.command import examples

    w = h = 16
    g = mesh(*stack(raster_square(2.5, 2.5, 10.5, 10.5, -1.0, w, h)))
    checked = check_every_method(g, pixel_ortho(w, h))
    assert ("toy_visibility", "kernel") in checked and ("toy_visibility", "reference") in checked
    assert toy_method == ["kernel", "reference"]
    assert "toy_figure" in figures_for("toy_visibility")
    assert "toy_visibility" in examples() and "toy_figure" in examples()
    assert "toy_visibility" in VISIBILITY.help_text()
