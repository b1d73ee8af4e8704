"""The A-buffer figures zoom on the most informative pixel: one with several fragments and
partial coverage where the lists have any, a silhouette pixel where every list holds one
fully covering fragment (one sample, opaque), and then they say the lists are trivial."""

import numpy as np
import pytest

import renderlab
from renderlab.explain import explain
from renderlab.visibility.abuffer.explain import edge_pixel
from tests.helpers import ROOT

SCENE = ROOT / "configs/coloured-lights.yaml"
SMALL = ["image.width=48", "image.height=36", "render.visibility=abuffer"]


def _pixel_list(lists, i, j):
    p = i * lists.width + j
    sl = slice(int(lists.pixel_start[p]), int(lists.pixel_start[p + 1]))
    return lists.frag_face[sl], lists.frag_mask[sl]


@pytest.mark.parametrize("extra", [["render.samples=4"], ["materials.white.opacity=0.5"],
                                   ["render.samples=4", "materials.white.opacity=0.5"]],
                         ids=["4 samples", "transparent", "both"])
def test_zoom_is_never_a_lone_full_fragment_when_lists_hold_several(extra, tmp_path):
    scene = renderlab.load_scene(SCENE, SMALL + extra)
    doc = explain(scene, tmp_path, reference=False)["abuffer"]
    lists = renderlab.render(scene).fragments.lists
    assert np.diff(lists.pixel_start).max() > 1          # the scene has a multi-fragment pixel
    i, j = doc["zoom"]["pixel"]
    faces, masks = _pixel_list(lists, i, j)
    full = (1 << lists.samples) - 1
    assert len(faces) > 1 or any(int(m) != full for m in masks)
    assert doc["trivial"] is None


def test_one_sample_opaque_zooms_on_a_silhouette_and_says_so(tmp_path):
    scene = renderlab.load_scene(SCENE, SMALL)
    doc = explain(scene, tmp_path, reference=False)["abuffer"]
    assert doc["trivial"] and "1 sample" in doc["trivial"]
    assert doc["max_list_length"] == 1
    i, j = doc["zoom"]["pixel"]
    assert len(doc["zoom"]["fragments_front_to_back"]) == 1
    face = renderlab.render(scene).fragments.prim[..., 0]     # the visible face per pixel
    h, w = face.shape
    here = face[i, j]
    around = [face[a, b] for a, b in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1))
              if 0 <= a < h and 0 <= b < w]
    assert here >= 0 and any(f != here for f in around)   # not inside one surface


def test_edge_pixel_prefers_several_fragments_with_partial_cover():
    from renderlab.raster.fragment_lists import FragmentLists

    # 3 x 2 pixels, 4 samples: (0, 0) one full fragment, (0, 1) two full ones, (0, 2) one
    # partial, (1, 1) two with a partial mask: the one to show
    per_pixel = [[15], [15, 15], [3], [], [15, 12], []]
    start = np.r_[0, np.cumsum([len(m) for m in per_pixel])].astype(np.int64)
    masks = np.array([m for ms in per_pixel for m in ms], np.uint64)
    n = len(masks)
    lists = FragmentLists(pixel_start=start, frag_tri=np.arange(n, dtype=np.int32),
                          frag_face=np.arange(n, dtype=np.int32), frag_z=np.zeros(n),
                          frag_mask=masks, tris=None, coef=None, flags=None, opacity=None,
                          width=3, height=2, samples=4)
    assert edge_pixel(lists) == (1, 1)
