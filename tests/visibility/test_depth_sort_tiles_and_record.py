"""Depth sorting: screen-space binning changes nothing (against the unbinned walk of the
sorted list), and the ``record`` hook replays to the method's own ids."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab.visibility.depth_sort import depth_sort
from renderlab.visibility.depth_sort.kernel import paint as _paint, run as _depth_sort
from tests.helpers import CONFIGS, config_view, examples_in_suite, look_at, mesh

#: the counters that depend on how many pairs were looked at (binning looks at fewer)
_WORK = {"comparisons", "passed_depth", "passed_x", "passed_y", "passed_behind",
         "passed_front", "passed_projection", "tile"}


def _random_scene(seed, n, size, spread):
    """``n`` random triangles of about ``size`` across, centres within ``spread``: small ones
    give small tiles; they cross and overlap cyclically (splits and reorders)."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-spread, spread, (n, 1, 3))
    v = (c + rng.uniform(-size, size, (n, 3, 3))).reshape(-1, 3)
    return mesh(v, np.arange(3 * n).reshape(-1, 3))


def _same(g, cam, samples=1, split=True, tile=0):
    ra, rb = {}, {}
    a = _depth_sort(g, cam, None, samples, split, ra, tile)
    b = _depth_sort(g, cam, None, samples, split, rb, -1)
    assert np.array_equal(a.prim, b.prim)
    assert np.array_equal(a.depth, b.depth, equal_nan=True)
    assert np.array_equal(a.bary, b.bary, equal_nan=True)
    assert {k: v for k, v in a.stats.items() if k not in _WORK} == \
        {k: v for k, v in b.stats.items() if k not in _WORK}
    assert np.array_equal(ra["order"], rb["order"])
    assert np.array_equal(ra["pieces"], rb["pieces"])
    assert ra["events"] == rb["events"]
    return a


@settings(max_examples=examples_in_suite(40), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 40),
       size=st.sampled_from([0.05, 0.2, 0.6, 1.5]), samples=st.sampled_from([1, 4]),
       split=st.booleans(), tile=st.sampled_from([0, 1, 3, 16]))
def test_binning_changes_nothing_on_random_scenes(seed, n, size, samples, split, tile):
    # tile 0: the size the method picks; the others force tiny / odd / large tiles
    g = _random_scene(seed, n, size, 1.0)
    cam = look_at((0.3, 0.4, 5.0), (0, 0, 0), fov=50, width=80, height=56)
    _same(g, cam, samples, split, tile)


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_binning_changes_nothing_on_configs(path):
    _, g, cam = config_view(path, 96, 72, "render.visibility=zbuffer")
    _same(g, cam)


def test_binning_compares_fewer_pairs():
    # 400 small scattered triangles: most pairs share no tile
    g = _random_scene(3, 400, 0.04, 1.0)
    cam = look_at((0.0, 0.0, 4.0), (0, 0, 0), fov=60, width=128, height=128)
    a = _same(g, cam)
    b = _depth_sort(g, cam, None, 1, True, None, -1)
    assert a.stats["tile"] >= 8
    assert a.stats["comparisons"] < b.stats["comparisons"] / 2


def _replay(rec, shape, j=None):
    order = rec["order"] if j is None else rec["order"][:j]
    ids = np.full(shape, -1, np.int32)
    if len(order):
        _paint(np.ascontiguousarray(rec["pieces"][order]), rec["offsets"], rec["band_h"], ids)
    return ids


@pytest.mark.parametrize("samples", [1, 4])
def test_record_replays_to_the_methods_ids(samples):
    g = _random_scene(7, 30, 0.6, 1.0)
    cam = look_at((0.3, 0.4, 5.0), (0, 0, 0), fov=50, width=64, height=48)
    rec = {}
    a = depth_sort(g, cam, None, samples, record=rec)
    b = depth_sort(g, cam, None, samples)
    # recording changes nothing
    assert np.array_equal(a.prim, b.prim) and np.array_equal(a.depth, b.depth, equal_nan=True)
    assert a.stats == b.stats
    ids = _replay(rec, a.prim.shape)
    face_of_painted = rec["piece_face"][rec["order"]]
    prim = np.where(ids >= 0, face_of_painted[np.maximum(ids, 0)], -1)
    assert np.array_equal(prim, a.prim)
    # the scene needs both event kinds, and they are consistent with the pieces
    kinds = {e["kind"] for e in rec["events"]}
    assert kinds == {"reorder", "split"}
    assert sum(e["kind"] == "split" for e in rec["events"]) == a.stats["splits"]
    assert sum(e["kind"] == "reorder" for e in rec["events"]) == a.stats["reorders"]
    n = len(rec["pieces"])
    assert rec["piece_face"].shape == (n,) and rec["piece_split"].shape == (n,)
    for e in rec["events"]:
        assert 0 <= e["step"] <= len(rec["order"]) and 0 <= e["p"] < n and 0 <= e["q"] < n
        if e["kind"] == "split":
            assert e["test"] == "cycle" and e["cut"] in ("plane", "edge")
            assert e["target"] in (e["p"], e["q"])
            assert all(rec["piece_split"][e["new"]])
            assert all(rec["piece_face"][e["new"]] == rec["piece_face"][e["target"]])
            assert e["target"] not in set(rec["order"].tolist())
        else:
            assert e["test"] == "none"
    # painting a prefix equals painting it in the same way: each step only adds
    steps = [_replay(rec, a.prim.shape, j) for j in (0, len(rec["order"]) // 2)]
    assert (steps[0] == -1).all()
    half = len(rec["order"]) // 2
    assert steps[1].max() < half


def test_no_record_no_events():
    g = _random_scene(7, 30, 0.6, 1.0)
    cam = look_at((0.3, 0.4, 5.0), (0, 0, 0), fov=50, width=64, height=48)
    rec = {}
    depth_sort(g, cam, None, 1, split=False, record=rec)
    assert all(e["kind"] == "reorder" for e in rec["events"])
    assert not rec["piece_split"].any()
