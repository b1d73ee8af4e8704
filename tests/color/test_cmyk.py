"""CMY and CMYK through colour-science: the conversions, the CMYK TIFF and its separations,
run.json, the plan's checks, and the ``renderlab color`` command."""

import json
import warnings

import colour
import numpy as np
import pytest
import tifffile
from PIL import Image

import renderlab
from renderlab.cli import main
from renderlab.color.cmyk import (cmy_to_cmyk, cmyk_to_cmy, cmyk_to_rgb, image_inks,
                                  rgb_to_cmy, rgb_to_cmyk)
from renderlab.config.loader import scene_from_dict
from renderlab.errors import RenderlabError
from renderlab.io.outputs import write_outputs
from renderlab.plan import make_plan
from tests.helpers import ROOT, tol


# --------------------------------------------------------------------------- conversions
def _random_rgb(n=20_000, seed=3):
    rng = np.random.default_rng(seed)
    rgb = rng.random((n, 3))
    rgb[: n // 10, rng.integers(0, 3)] = 0.0           # a channel at 0: K = 1 - max
    rgb[n // 10: n // 5] = rng.random((n // 10, 1))    # greys: only K
    rgb[-4:] = [[0, 0, 0], [1, 1, 1], [0, 0, 1], [1e-9, 0, 0]]   # K = 1 and near it
    return rgb


def test_round_trip_rgb_cmyk_rgb():
    rgb = _random_rgb()
    cmyk = rgb_to_cmyk(rgb)
    assert cmyk.shape == (len(rgb), 4)
    assert (cmyk >= -tol.f64).all() and (cmyk <= 1 + tol.f64).all()
    assert np.abs(cmyk_to_rgb(cmyk) - rgb).max() <= tol.f64
    # K takes the grey component: one of C, M, Y is always 0
    assert np.abs(cmyk[:, :3].min(axis=1)).max() <= tol.f64


def test_conversions_are_colour_sciences():
    rgb = _random_rgb(2000, seed=5)
    with np.errstate(all="ignore"):
        expect = colour.CMY_to_CMYK(colour.RGB_to_CMY(rgb))
    assert np.array_equal(rgb_to_cmyk(rgb), expect)
    assert np.array_equal(rgb_to_cmy(rgb), 1 - rgb)
    assert np.array_equal(cmyk_to_cmy(expect), colour.CMYK_to_CMY(expect))


def test_black_gives_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cmy_to_cmyk([[1.0, 1.0, 1.0]]).tolist() == [[0.0, 0.0, 0.0, 1.0]]


@pytest.mark.parametrize("rgb255,inks", [
    ((0, 0, 255), (1, 1, 0, 0)),          # the chapter's pure blue: C = M = 100 %
    ((0, 0, 0), (0, 0, 0, 1)),            # black: K = 100 % only
    ((255, 255, 255), (0, 0, 0, 0)),      # white: the paper, no ink
    ((255, 0, 0), (0, 1, 1, 0)),
    ((128, 128, 128), (0, 0, 0, 127 / 255)),
])
def test_the_chapters_colours(rgb255, inks):
    assert np.abs(rgb_to_cmyk(np.array(rgb255) / 255) - inks).max() <= tol.ulp


# --------------------------------------------------------------------------- rendered files
def _quad(x):
    v = [[x - 0.8, -0.8, 0], [x + 0.8, -0.8, 0], [x + 0.8, 0.8, 0], [x - 0.8, 0.8, 0]]
    return {"type": "polygons", "vertices": v, "faces": [[0, 1, 2, 3]]}


#: name, kd (lit by ambient 1 only, so the linear colour is kd), quad centre x, inks (0-255)
SWATCHES = [("blue", [0, 0, 1], -3, (255, 255, 0, 0)),
            ("red", [1, 0, 0], -1, (0, 255, 255, 0)),
            ("black", [0, 0, 0], 1, (0, 0, 0, 255)),
            # linear 0.5 -> sRGB 0.73536 -> K = 0.26464 -> 67.48
            ("grey", [0.5, 0.5, 0.5], 3, (0, 0, 0, 67))]

SCENE = {
    "name": "swatches",
    "image": {"width": 40, "height": 20, "background": [1, 1, 1]},
    "camera": {"type": "orthographic", "origin": [0, 0, 10], "target": [0, 0, 0], "height": 4},
    "materials": {name: {"kd": kd} for name, kd, _, _ in SWATCHES},
    "objects": [{"name": name, "shape": _quad(x), "material": name}
                for name, _, x, _ in SWATCHES],
    "lights": [{"type": "ambient", "intensity": 1.0}],
    "render": {"shading": "flat"},
    "output": {"formats": ["png", "tiff_cmyk"], "color_model": "cmyk"},
}


@pytest.fixture(scope="module")
def swatches(tmp_path_factory):
    out = tmp_path_factory.mktemp("swatches")
    result = renderlab.render(scene_from_dict(SCENE))
    return result, write_outputs(result, out), out


def test_tiff_is_cmyk_with_the_inks_of_known_pixels(swatches):
    result, written, out = swatches
    assert written["tiff_cmyk"] == str(out / "image.tif")
    im = Image.open(out / "image.tif")
    assert im.mode == "CMYK" and im.size == (40, 20)
    inks = np.asarray(im)
    assert inks.dtype == np.uint8 and inks.shape == (20, 40, 4)
    for _, _, x, expect in SWATCHES:
        col = int((x + 4) / 8 * 40)
        assert inks[10, col].tolist() == list(expect), (x, inks[10, col])
    assert inks[1, 1].tolist() == [0, 0, 0, 0]          # white paper: no ink
    with tifffile.TiffFile(out / "image.tif") as tf:
        page = tf.pages[0]
        assert page.photometric == tifffile.PHOTOMETRIC.SEPARATED
        assert page.tags["InkSet"].value == 1             # CMYK
        assert page.bitspersample == 8
        assert np.array_equal(tf.asarray(), inks)


def test_every_pixel_is_colours_conversion_of_the_png_values(swatches):
    result, _, out = swatches
    inks = np.asarray(Image.open(out / "image.tif"))
    # the chain written out: clamp, colour's sRGB encoding (float32, as the PNG), CMY, CMYK
    srgb = colour.cctf_encoding(np.clip(result.image, 0, 1), function="sRGB").astype(np.float32)
    with np.errstate(all="ignore"):
        cmyk = colour.CMY_to_CMYK(colour.RGB_to_CMY(srgb.astype(np.float64)))
    assert np.array_equal(inks, np.rint(cmyk * 255).astype(np.uint8))
    assert np.array_equal(image_inks(result.image), cmyk)
    # the printer's RGB from the 8-bit inks is the PNG's, to the two quantizations
    png = np.asarray(Image.open(out / "image.png")).astype(np.float64)
    back = colour.CMY_to_RGB(colour.CMYK_to_CMY(inks / 255.0)) * 255
    assert np.abs(back - png).max() <= 1.5


def test_separations_are_ink_as_darkness_on_white(swatches):
    _, written, out = swatches
    inks = np.asarray(Image.open(out / "image.tif"))
    for k, ink in enumerate("cmyk"):
        sep = Image.open(out / f"ink_{ink}.png")
        assert written[f"ink_{ink}"] == str(out / f"ink_{ink}.png")
        assert sep.mode == "L"
        assert np.array_equal(np.asarray(sep), 255 - inks[..., k])
    # the blue swatch is full cyan and magenta, no yellow or black
    blue = [np.asarray(Image.open(out / f"ink_{i}.png"))[10, 5] for i in "cmyk"]
    assert blue == [0, 0, 255, 255]


def test_run_json_records_the_conversion_and_the_files(swatches):
    _, written, out = swatches
    rec = json.loads((out / "run.json").read_text())
    color = rec["color"]
    assert color["model"] == "cmyk"
    assert "colour.cctf_encoding" in color["encoding"]
    assert color["conversion"].startswith("colour.RGB_to_CMY -> colour.CMY_to_CMYK")
    assert "round" in color["quantization"]
    assert set(rec["outputs"]) == {"png", "tiff_cmyk", "ink_c", "ink_m", "ink_y", "ink_k"}
    steps = {s["stage"]: s for s in rec["plan"]["steps"]}
    assert steps["write_tiff_cmyk"]["ran"] and not steps["write_exr"]["ran"]
    # no temporaries left behind by the atomic writes
    assert {p.name for p in out.iterdir()} == {"image.png", "image.tif", "ink_c.png",
                                                "ink_m.png", "ink_y.png", "ink_k.png",
                                                "run.json"}


def test_rgb_scenes_record_the_png_encoding(tmp_path):
    data = dict(SCENE, output={"formats": ["png"]})
    result = renderlab.render(scene_from_dict(data))
    write_outputs(result, tmp_path)
    rec = json.loads((tmp_path / "run.json").read_text())
    assert rec["color"]["model"] == "rgb" and "cctf_encoding" in rec["color"]["encoding"]
    assert not (tmp_path / "image.tif").exists()
    steps = {s["stage"]: s for s in rec["plan"]["steps"]}
    assert steps["write_tiff_cmyk"]["ran"] is False


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("output,needle", [
    ({"formats": ["png", "tiff_cmyk"]},
     "output.formats: tiff_cmyk needs output.color_model: cmyk"),
    ({"formats": ["png"], "color_model": "cmyk"},
     "output.color_model: cmyk is written as output.formats: tiff_cmyk"),
])
def test_tiff_cmyk_and_color_model_cmyk_go_together(output, needle):
    with pytest.raises(RenderlabError) as exc:
        make_plan(scene_from_dict(dict(SCENE, output=output)))
    assert str(exc.value).startswith(needle) and "\n" not in str(exc.value)


def test_unknown_color_model_is_one_line_with_its_position(tmp_path, capsys):
    text = (ROOT / "configs/cmyk-print.yaml").read_text()
    assert "color_model: cmyk}" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("color_model: cmyk}", "color_model: cmky}"))
    line_no = next(i for i, line in enumerate(bad.read_text().splitlines(), 1)
                   if "cmky" in line)
    for argv in (["validate", str(bad)], ["render", str(bad), "--out", str(tmp_path / "o")]):
        assert main(argv) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1, err
        assert f"bad.yaml:{line_no}:" in err[0] and "output.color_model" in err[0]
        assert "'cmky'" in err[0] and "cmyk" in err[0]
    assert not (tmp_path / "o").exists()


def test_cmyk_print_config_writes_the_tiff(tmp_path):
    assert main(["render", str(ROOT / "configs/cmyk-print.yaml"), "image.width=48",
                 "image.height=32", "--out", str(tmp_path)]) == 0
    im = Image.open(tmp_path / "image.tif")
    assert im.mode == "CMYK" and im.size == (48, 32)
    inks = np.asarray(im)
    assert inks[0, 0].tolist() == [0, 0, 0, 0]           # the white paper background
    assert (inks[..., 0] > 128).any() and (inks[..., 1] > 128).any() and (inks[..., 2] > 128).any()


# --------------------------------------------------------------------------- renderlab color
def _color(capsys, *argv):
    code = main(["color", *argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("argv", [("rgb", "0", "0", "255"), ("rgb", "0", "0", "1"),
                                  ("rgb", "#0000ff"), ("rgb", "00f"),
                                  ("cmyk", "1", "1", "0", "0"), ("cmyk", "100%", "100%", "0", "0"),
                                  ("cmy", "255", "255", "0")])
def test_color_pure_blue_every_way(capsys, argv):
    code, out, err = _color(capsys, *argv)
    assert code == 0 and err == ""
    lines = {line.split()[0]: line for line in out.splitlines()[1:]}
    assert "0-255: 0 0 255" in lines["rgb"] and "#0000ff" in lines["rgb"]
    assert "C 100 %  M 100 %  Y 0 %  K 0 %" in lines["cmyk"]
    assert "C 100 %  M 100 %  Y 0 %" in lines["cmy"]


def test_color_cmyk_back_to_rgb(capsys):
    code, out, _ = _color(capsys, "cmyk", "0.2", "0", "1", "0")
    assert code == 0
    assert "read as 0-1" in out.splitlines()[0]
    rgb = next(line for line in out.splitlines() if line.startswith("rgb "))
    assert "0-255: 204 255 0" in rgb and "0-1: 0.8 1 0" in rgb and "#ccff00" in rgb


def test_color_black_and_white(capsys):
    _, out, _ = _color(capsys, "rgb", "0", "0", "0", "--to", "cmyk")
    assert out.split("0-1:")[0].split() == "cmyk C 0 % M 0 % Y 0 % K 100 %".split()
    _, out, _ = _color(capsys, "rgb", "255", "255", "255", "--to", "cmyk")
    assert "C 0 %  M 0 %  Y 0 %  K 0 %" in out


def test_color_hex_to_cmyk_only(capsys):
    code, out, _ = _color(capsys, "rgb", "#ff8000", "--to", "cmyk")
    assert code == 0
    assert out.splitlines() == ["cmyk   C 0 %  M 49.8 %  Y 100 %  K 0 %   0-1: 0 0.498 1 0"]


@pytest.mark.parametrize("argv,needle", [
    (("rgb", "0.5", "0", "255"), "mixed scales"),
    (("rgb", "300", "0", "0"), "above 255"),
    (("rgb", "-1", "0", "0"), "negative"),
    (("rgb", "0", "0"), "rgb needs 3 values"),
    (("rgb",), "quote it"),                       # what an unquoted #ff8000 leaves
    (("cmyk", "0.2", "0", "1"), "cmyk needs 4 values"),
    (("cmy", "a", "0", "0"), "expected a number"),
    (("cmyk", "120%", "0", "0", "0"), "outside 0%-100%"),
    (("cmy", "#ff8000"), "cmy needs 3 values"),
])
def test_color_bad_input_is_one_line(capsys, argv, needle):
    code, out, err = _color(capsys, *argv)
    assert code == 1 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err
    assert err.startswith("renderlab: error: ")


def test_color_unknown_model_and_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["color", "hsv", "0", "0", "0"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main(["color", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "0-255" in out and "renderlab color rgb 0 0 255" in out and "'#ff8000'" in out
