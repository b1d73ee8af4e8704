"""compare(): metrics.json, heatmap and side-by-side against a real (tiny) reference."""

import json

import numpy as np
import pytest

from renderlab.report.compare import compare
from tests.helpers import plane_reference


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    return plane_reference(tmp_path_factory.mktemp("refs"))


def test_reference_against_itself(ref, tmp_path):
    m = compare(ref.rgb, ref.object_id, ref.depth, ref, tmp_path)
    assert m["image"]["rmse"] == 0 and m["image"]["ssim"] == pytest.approx(1.0)
    assert m["image"]["flip"] == 0 and m["image"]["psnr"] is None  # inf -> null in JSON
    assert m["visibility"]["mismatch_fraction"] == 0
    assert m["visibility"]["depth_rel_error_max"] == 0
    assert m["reference"]["hash"] == ref.meta["hash"]
    for name in ("metrics.json", "error.png", "side_by_side.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert json.loads((tmp_path / "metrics.json").read_text()) == m
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp files left


def test_perturbed_result(ref, tmp_path):
    from matplotlib.image import imread

    img = ref.rgb.copy()
    img[5:9, 5:9] += 0.2
    ids = ref.object_id.copy()
    ids[10, 10] = 7
    m = compare(img, ids, ref.depth * 1.01, ref.path, tmp_path)
    assert m["image"]["rmse"] == pytest.approx(np.sqrt(16 * 3 * 0.04 / img.size))
    assert m["image"]["max_abs_error"] == pytest.approx(0.2, rel=1e-5)
    assert m["visibility"]["mismatch_pixels"] == 1
    assert m["visibility"]["depth_rel_error_mean"] == pytest.approx(0.01, rel=1e-4)
    assert m["heatmap_vmax"] == pytest.approx(0.2, rel=1e-5)
    side = imread(tmp_path / "side_by_side.png")  # titled, zoomed panels and a colour bar
    assert side.shape[0] > 18 * 8 and side.shape[1] > 3 * 24 * 8
    heat = imread(tmp_path / "error.png")
    assert heat.shape[:2] == (18, 24)
    assert np.abs(heat[6, 6, :3] - heat[0, 0, :3]).sum() > 0.5  # the error shows


def test_size_mismatch(ref, tmp_path):
    with pytest.raises(ValueError, match="differ in size"):
        compare(ref.rgb[:, :-1], ref.object_id, ref.depth, ref, tmp_path)
