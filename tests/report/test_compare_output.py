"""compare's outputs for people: the titled side-by-side figure with its colour bar, the
per-shading-method rows, and ``renderlab compare --help``.

The truths are independent of compare.py: the panels are the images themselves (sRGB,
8-bit, repeated by the zoom), the colour bar is matplotlib's ``magma`` from 0 at the
bottom to 1 at the top, a method's RMSE is numpy's over the pixels where both object id
maps show one of its objects.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.cli import main
from renderlab.color.srgb import linear_to_srgb, to_uint8
from renderlab.reference.cache import load_reference
from renderlab.report.compare import (ERROR_TITLE, LAYOUT_KEY, compare, panel_zoom,
                                      side_by_side_figure)
from tests.helpers import ROOT, plane_reference

SPHERES = ROOT / "configs/spheres-shading.yaml"
REFS = ROOT / "references"


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    return plane_reference(tmp_path_factory.mktemp("refs"))


def _png(path):
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB")), dict(im.text)


def _zoomed(rgb8, z):
    return np.repeat(np.repeat(rgb8, z, axis=0), z, axis=1)


# --------------------------------------------------------------------------- side_by_side
def test_side_by_side_titles_panels_and_colorbar(ref, tmp_path):
    from matplotlib import colormaps
    from matplotlib.image import imread

    img = ref.rgb.copy()
    img[5:9, 5:9] += 0.2
    label = "renderlab (zbuffer + phong, 4 samples)"
    compare(img, ref.object_id, ref.depth, ref, tmp_path, label=label)
    pix, text = _png(tmp_path / "side_by_side.png")
    layout = json.loads(text[LAYOUT_KEY])
    h, w = img.shape[:2]

    # the titles asked for, in panel order
    assert layout["titles"] == [label,
                                f"Mitsuba reference ({ref.meta['kind']}, {ref.meta['spp']} spp)",
                                "|renderlab - reference| (linear RGB, mean of R, G, B)"]
    assert ERROR_TITLE == layout["titles"][2]
    # a small image is zoomed by an integer; the figure is bigger than the three panels
    z = layout["zoom"]
    assert isinstance(z, int) and z > 1 and z == panel_zoom(h, w)
    assert list(pix.shape[1::-1]) == layout["size"]
    assert pix.shape[0] > h * z and pix.shape[1] > 3 * w * z
    for x0, y0, x1, y1 in layout["panels"]:
        assert (x1 - x0, y1 - y0) == (w * z, h * z)

    # panels: the images themselves, nearest-neighbour, no smoothing
    want = [to_uint8(linear_to_srgb(img)), to_uint8(linear_to_srgb(ref.rgb)),
            to_uint8(imread(tmp_path / "error.png")[..., :3])]
    for (x0, y0, x1, y1), truth in zip(layout["panels"], want):
        got = pix[y0:y1, x0:x1].astype(int)
        assert np.abs(got - _zoomed(truth, z).astype(int)).max() <= 1

    # a title band above every panel holds text (dark pixels on white)
    for x0, y0, x1, _ in layout["panels"]:
        band = pix[:y0, x0:x1]
        assert band.min() < 100 and np.median(band) == 255

    # the colour bar right of the error panel: magma from the top (1) down to 0
    cx0, cy0, cx1, cy1 = layout["colorbar"]
    assert cx0 >= layout["panels"][2][2] and cy0 == layout["panels"][2][1]
    lut = (colormaps["magma"](np.linspace(0, 1, 256))[:, :3] * 255).astype(float)
    column = pix[cy0 + 2:cy1 - 2, (cx0 + cx1) // 2].astype(float)
    dist = np.linalg.norm(column[:, None, :] - lut[None], axis=-1)
    index = dist.argmin(1)
    assert dist.min(1).max() < 6  # every pixel is a magma colour
    assert index[0] > 245 and index[-1] < 10  # top ~ vmax, bottom ~ 0
    assert np.all(np.diff(index) <= 0)  # monotone from top to bottom
    assert layout["vmax"] == pytest.approx(0.2, rel=1e-5)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_side_by_side_figure_texts_and_colorbar():
    """The figure's own objects: one title text centred over each panel, and a colour bar
    axes mapping [0, vmax] through magma with its ticks labelled from 0 to vmax."""
    from matplotlib.collections import QuadMesh

    rng = np.random.default_rng(3)
    h, w, vmax = 30, 40, 0.37
    a, b = rng.random((h, w, 3)), rng.random((h, w, 3))
    heat = np.zeros((h, w, 3))
    titles = ("renderlab (scanline + gouraud, 1 sample)", "Mitsuba reference (textbook, 16 spp)",
              ERROR_TITLE)
    fig, layout = side_by_side_figure(a, b, heat, vmax, titles)
    fig.canvas.draw()
    width, height = layout["size"]
    assert [t.get_text().replace("\n", " ") for t in fig.texts] == list(titles)
    for text, (x0, y0, x1, _) in zip(fig.texts, layout["panels"]):
        x, y = text.get_position()
        assert x * width == pytest.approx((x0 + x1) / 2) and (1 - y) * height < y0
    assert len(fig.images) == 3 and len(fig.axes) == 1
    cax = fig.axes[0]
    (bar,) = [c for c in cax.collections if isinstance(c, QuadMesh)]  # the colour ramp
    assert bar.get_cmap().name == "magma"
    assert (bar.norm.vmin, bar.norm.vmax) == (0.0, vmax)
    assert cax.get_ylim() == pytest.approx((0.0, vmax))
    labels = [t.get_text() for t in cax.get_yticklabels()]
    assert labels[0] == "0" and labels[-1] == "0.37"  # the scale: 0 .. vmax, evenly
    assert [float(t) for t in labels] == pytest.approx(np.linspace(0, vmax, 5), rel=2e-3)
    box = cax.get_window_extent()
    cx0, cy0, cx1, cy1 = layout["colorbar"]
    assert (box.x0, height - box.y1, box.x1, height - box.y0) == pytest.approx(
        (cx0, cy0, cx1, cy1), abs=0.5)


def test_native_size_for_ordinary_images():
    assert panel_zoom(180, 480) == 1 and panel_zoom(1080, 1920) == 1
    assert panel_zoom(18, 24) == 8 and panel_zoom(64, 64) == 2


# --------------------------------------------------------------------------- by_method
def test_by_method_synthetic_ids(ref, tmp_path):
    """Object 0 (the plane) is flat; object 1 is gouraud, seen only by renderlab; object 2
    is phong and seen by neither."""
    img = ref.rgb.copy()
    img[2:6, 3:9] += 0.3
    ids = ref.object_id.copy()
    ids[12:14, 2:6] = 1
    m = compare(img, ids, ref.depth, ref, tmp_path,
                object_shading=("flat", "gouraud", "phong"),
                object_names=("plane", "ghost", "away"))
    plain = compare(img, ids, ref.depth, ref, tmp_path / "plain")
    assert "by_method" not in plain
    assert {k: v for k, v in m.items() if k != "by_method"} == plain  # nothing else moved
    assert json.loads((tmp_path / "metrics.json").read_text()) == m

    by = m["by_method"]
    assert list(by) == ["flat", "gouraud", "phong"]
    mask = (ids == 0) & (ref.object_id == 0)
    assert by["flat"]["pixels"] == mask.sum() > 0
    d = img[mask].astype(np.float64) - ref.rgb[mask].astype(np.float64)
    assert by["flat"]["rmse"] == pytest.approx(np.sqrt(np.mean(d ** 2)), rel=1e-12)
    assert by["flat"]["max_abs_error"] == pytest.approx(np.abs(d).max(), rel=1e-12)
    assert by["flat"]["objects"] == ["plane"] and "why" not in by["flat"]

    assert by["gouraud"]["pixels"] == 0 and by["gouraud"]["rmse"] is None
    assert by["gouraud"]["pixels_renderlab"] == 8 and by["gouraud"]["pixels_reference"] == 0
    assert "reference shows none" in by["gouraud"]["why"]
    assert by["phong"]["pixels"] == 0 and by["phong"]["rmse"] is None
    assert "neither" in by["phong"]["why"]


def test_compare_spheres_one_row_per_method(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(SPHERES), "--out", str(out), "--root", str(REFS)]) == 0
    printed = capsys.readouterr().out
    m = json.loads((out / "metrics.json").read_text())
    assert {"image", "image_no_terminator", "visibility", "reference", "heatmap_vmax",
            "files", "by_method"} <= set(m)
    assert list(m["by_method"]) == ["flat", "gouraud", "phong"]

    # the truth: the same render, the committed reference, numpy on the masked pixels
    scene = renderlab.load_scene(SPHERES)
    result = renderlab.render(scene)
    reference = load_reference(REFS / "spheres-shading")
    img, rgb = np.asarray(result.image, np.float64), np.asarray(reference.rgb, np.float64)
    assert m["image"]["rmse"] == pytest.approx(np.sqrt(np.mean((img - rgb) ** 2)), rel=1e-9)
    for index, obj in enumerate(scene.objects):
        row = m["by_method"][obj.shading]
        mask = (result.object_id == index) & (reference.object_id == index)
        assert row["pixels"] == mask.sum() > 1000
        direct = np.sqrt(np.mean((img[mask] - rgb[mask]) ** 2))
        assert row["rmse"] == pytest.approx(direct, rel=1e-9)
    # the whole-image row is the image metrics, as without by_method
    plain = compare(result.image, result.object_id, result.depth, reference, tmp_path / "p")
    assert plain["image"] == m["image"] and plain["visibility"] == m["visibility"]

    lines = printed.splitlines()
    rows = [line for line in lines if line.lstrip("│| ").split(" ")[0] in
            ("whole", "flat", "gouraud", "phong")]
    assert len(rows) == 4
    assert "both see an object shaded by it" in " ".join(printed.split())  # the note
    # the heatmap's scale in metrics.json is the colour bar's
    _, text = _png(out / "side_by_side.png")
    layout = json.loads(text[LAYOUT_KEY])
    assert layout["vmax"] == pytest.approx(m["heatmap_vmax"]) and layout["zoom"] == 1
    assert layout["titles"][0] == "renderlab (zbuffer + flat/gouraud/phong, 1 sample)"
    assert layout["titles"][1] == "Mitsuba reference (textbook, 256 spp)"


def test_compare_method_out_of_view_says_why(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(SPHERES), "objects[2].transform.translate=[40,0,0]",
                 "image.width=96", "image.height=36", "reference.spp=4",
                 "--out", str(out), "--root", str(tmp_path / "refs")]) == 0
    printed = capsys.readouterr().out
    by = json.loads((out / "metrics.json").read_text())["by_method"]
    assert by["flat"]["pixels"] > 0 and by["flat"]["rmse"] is not None
    assert by["phong"]["pixels"] == 0 and by["phong"]["rmse"] is None
    assert by["phong"]["why"] == "no pixel: neither image shows its objects"
    row = [line for line in printed.splitlines() if line.lstrip("│| ").startswith("phong")]
    assert len(row) == 1 and row[0].count("n/a") == 5
    assert "* phong: no pixel: neither image shows its objects" in printed.splitlines()


# --------------------------------------------------------------------------- CLI help
def test_compare_help_explains_out(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["compare", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    flat = " ".join(out.split())
    assert "--out DIR report folder (default: out/<scene name>/compare)" in flat
    assert "side_by_side.png" in flat and "metrics.json" in flat
    tail = out.rstrip().rsplit("examples:", 1)
    assert len(tail) == 2 and tail[1].strip().startswith("renderlab compare ")
