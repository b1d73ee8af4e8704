"""Visibility metrics on constructed object-id maps."""

import numpy as np
import pytest

from renderlab.metrics.visibility import silhouette_mask, terminator_mask, visibility_metrics
from renderlab.scene.camera import CameraModel


def _ids():
    ids = np.full((10, 12), -1, int)
    ids[2:8, 3:9] = 0
    return ids


def test_identical_maps_have_no_mismatch():
    m = visibility_metrics(_ids(), _ids())
    assert m["mismatch_fraction"] == 0 and m["mismatch_pixels"] == 0


def test_silhouette_mask_is_one_pixel_either_side():
    sil = silhouette_mask(_ids())
    assert sil[2, 3] and sil[1, 2] and sil[4, 2] and sil[4, 3]  # both sides of the edge
    assert not sil[4, 5] and not sil[0, 0] and not sil[5, 10]
    assert sil.sum() == 8 * 8 - 4 * 4  # the ring 2 pixels wide around the 6x6 square


def test_silhouette_mask_between_objects_not_at_the_image_border():
    ids = np.full((6, 8), -1, int)
    ids[:, :3], ids[:, 3:5] = 0, 1  # columns: 0 0 0 1 1 -1 -1 -1, every row
    assert silhouette_mask(ids)[0].tolist() == [0, 0, 1, 1, 1, 1, 0, 0]
    assert silhouette_mask(ids, radius=2)[0].tolist() == [0, 1, 1, 1, 1, 1, 1, 0]
    for radius in (1, 2):  # rows are alike: the top and bottom border are no edge either
        sil = silhouette_mask(ids, radius)
        assert (sil == sil[0]).all()


def test_edge_shift_counts_only_near_silhouettes():
    a, b = _ids(), _ids()
    a[2:8, 9] = 0  # the square grew by one column: an edge error
    m = visibility_metrics(a, b)
    assert m["mismatch_pixels"] == 6
    assert m["mismatch_fraction"] == pytest.approx(6 / 120)
    assert m["mismatch_fraction_interior"] == 0.0


def test_wrong_object_inside_is_an_interior_mismatch():
    a, b = _ids(), _ids()
    a[4:6, 5:7] = 1  # a hidden-surface error in the middle of the object
    m = visibility_metrics(a, b, return_masks=True)
    assert m["mismatch_pixels"] == 4 and m["mismatch_fraction_interior"] > 0
    assert m["masks"]["mismatch"].sum() == 4
    # only the reference's silhouettes are excused: the patch is well inside the square
    assert m["silhouette_pixels"] == 48
    assert m["mismatch_fraction_interior"] == pytest.approx(4 / (120 - 48))


def test_depth_error_where_objects_agree():
    a, b = _ids(), _ids()
    a[2, 3] = 1
    db = np.where(b >= 0, 4.0, np.inf)
    da = db.copy()
    da[5, 5] = 4.4
    da[2, 3] = 100.0  # different object: ignored
    m = visibility_metrics(a, b, da, db)
    assert m["depth_rel_error_max"] == pytest.approx(0.1)
    assert m["depth_rel_error_mean"] == pytest.approx(0.1 / 35)
    assert m["depth_pixels"] == 35


def test_terminator_mask():
    cam = CameraModel(kind="perspective", eye=np.array([0.0, 0, 5]),
                      forward=np.array([0.0, 0, -1]), right=np.array([1.0, 0, 0]),
                      up=np.array([0.0, 1, 0]), width=2, height=1, half_width=1,
                      half_height=0.5, near=0.1, far=100)
    pos = np.zeros((1, 2, 3))
    gn = np.array([[[0, 0, 1.0], [0, 0, 1.0]]])
    sn = np.array([[[0, 0, 1.0], [-0.8, 0, 0.6]]])  # second: shading normal tilted to the light
    from types import SimpleNamespace
    light = SimpleNamespace(type="directional", direction=(1.0, 0.0, 0.1))  # grazing, below
    m = terminator_mask(pos, sn, gn, cam, [light])
    assert m.tolist() == [[False, True]]
    amb = SimpleNamespace(type="ambient")
    assert not terminator_mask(pos, sn, gn, cam, [amb]).any()
