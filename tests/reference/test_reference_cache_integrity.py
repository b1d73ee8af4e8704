"""A cached reference cannot lie: a flipped byte, a truncated or garbage file, a NaN or a
wrong size (with matching checksums), a meta.json of the wrong shape is refused in one
line by every reader, and rendered again (said once) by make_reference. A reference from
before checksums still loads. A current reference is read from a root nobody may write."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import renderlab.reference.render as render_mod
from renderlab.io.job import file_sha256
from renderlab.reference.cache import (ReferenceUnusable, _read_exr, _write_exr,
                                       load_reference, make_reference)
from tests.helpers import ROOT, make_geometry, make_scene, polygon_object, quad

LIGHT = {"type": "point", "position": [0.3, 2.0, 0.5], "intensity": [2, 2, 2]}
CAM = {"type": "perspective", "origin": [0.3, 3.0, 2.0], "target": [0, 0, 0], "fov": 60}


def _scene():
    v, f = quad(3.0)
    return make_scene([polygon_object(v, f, name="floor")], {"m": {"kd": 0.5}}, [LIGHT], CAM,
                      width=16, height=12, reference={"spp": 4})


def _geo():
    v, f = quad(3.0)
    return make_geometry([(v, f, False, None, "m")])


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """One reference rendered once; each test damages its own copy."""
    root = tmp_path_factory.mktemp("refs")
    res = make_reference(_scene(), _geo(), root)
    assert res.status == "rendered"
    return res.path


@pytest.fixture
def ref(rendered, tmp_path):
    path = tmp_path / "root" / rendered.name
    shutil.copytree(rendered, path)
    return path


def _meta(path):
    return json.loads((path / "meta.json").read_text())


def _set_meta(path, meta):
    (path / "meta.json").write_text(json.dumps(meta))


def _rewrite(path, name, change):
    """Rewrite one EXR with ``change(channels)`` applied and its checksum updated, as a
    careful forger would: only the array checks can find it."""
    channels = change(_read_exr(path / name))
    _write_exr(path / name, channels)
    meta = _meta(path)
    meta["checksums"][name] = file_sha256(path / name)
    _set_meta(path, meta)


def flip_byte(path):
    data = bytearray((path / "reference.exr").read_bytes())
    data[len(data) // 2] ^= 0x10
    (path / "reference.exr").write_bytes(bytes(data))


def truncate(path):
    data = (path / "aov.exr").read_bytes()
    (path / "aov.exr").write_bytes(data[:len(data) // 2])


def garbage(path):
    (path / "stderr.exr").write_bytes(os.urandom(3000))


def missing_file(path):
    (path / "aov.exr").unlink()


def nan_pixel(path):
    def change(ch):
        ch["RGBA"] = ch["RGBA"].copy()
        ch["RGBA"][3, 4, 1] = np.nan
        return ch
    _rewrite(path, "reference.exr", change)


def wrong_size(path):
    for name in ("reference.exr", "aov.exr", "stderr.exr"):
        _rewrite(path, name, lambda ch: {k: np.ascontiguousarray(v[:6, :8])
                                         for k, v in ch.items()})


def meta_a_list(path):
    (path / "meta.json").write_text("[1, 2, 3]")


def meta_garbage(path):
    (path / "meta.json").write_bytes(b"\x00\xff{not json")


DAMAGES = [(flip_byte, "reference.exr: its sha256 differs"),
           (truncate, "aov.exr: its sha256 differs"),
           (garbage, "stderr.exr: its sha256 differs"),
           (missing_file, "aov.exr is missing"),
           (nan_pixel, "reference.exr RGBA: 1 value(s) NaN"),
           (wrong_size, "not the 16x12 of meta.json"),
           (meta_a_list, "meta.json is not a JSON mapping"),
           (meta_garbage, "meta.json is not a JSON mapping")]


@pytest.mark.parametrize("damage,problem", DAMAGES, ids=[d.__name__ for d, _ in DAMAGES])
def test_every_reader_refuses_a_damaged_reference_in_one_line(ref, damage, problem):
    damage(ref)
    with pytest.raises(ReferenceUnusable) as info:
        load_reference(ref)
    text = str(info.value)
    assert "\n" not in text and problem in text and str(ref) in text
    assert "is corrupt" in text and "renderlab reference SCENE --force --root" in text


@pytest.mark.parametrize("damage,problem", DAMAGES, ids=[d.__name__ for d, _ in DAMAGES])
def test_make_reference_renders_a_damaged_one_again_and_says_it_once(ref, damage, problem,
                                                                     capsys):
    good = load_reference(ref)
    damage(ref)
    scene, geo = _scene(), _geo()
    res = make_reference(scene, geo, ref.parent)
    assert res.status == "rendered"
    err = capsys.readouterr().err
    said = [ln for ln in err.splitlines() if "renderlab: warning:" in ln]
    if damage in (meta_a_list, meta_garbage):     # no hash to match: simply not current
        assert said == []
    else:
        assert len(said) == 1 and problem in said[0] and "rendering it again" in said[0]
    again = load_reference(res.path)              # the same seeds: the same image
    np.testing.assert_array_equal(again.rgb, good.rgb)
    np.testing.assert_array_equal(again.object_id, good.object_id)
    cached = make_reference(scene, geo, ref.parent)
    assert cached.status == "cached" and "warning" not in capsys.readouterr().err
    np.testing.assert_array_equal(cached.images.rgb, good.rgb)


def test_a_reference_without_checksums_is_still_read_and_not_rewritten(ref, monkeypatch):
    meta = _meta(ref)
    del meta["checksums"]
    _set_meta(ref, meta)
    before = {p.name: p.read_bytes() for p in ref.iterdir()}
    monkeypatch.setattr(render_mod, "render_job", lambda *a, **k: pytest.fail("rendered"))
    res = make_reference(_scene(), _geo(), ref.parent)
    assert res.status == "cached" and res.images is not None
    assert {p.name: p.read_bytes() for p in ref.iterdir()} == before
    nan_pixel_without_checksum = _read_exr(ref / "stderr.exr")
    nan_pixel_without_checksum["RGB"][0, 0, 0] = np.nan
    _write_exr(ref / "stderr.exr", nan_pixel_without_checksum)
    with pytest.raises(ReferenceUnusable, match="stderr.exr RGB: 1 value"):
        load_reference(ref)


@pytest.mark.parametrize("name", ["mesh-file", "coloured-lights", "samples-4096spp"])
def test_the_committed_references_load(name):
    ref = load_reference(ROOT / "references" / name)
    meta = ref.meta
    assert ref.rgb.shape == (meta["height"], meta["width"], 3)
    assert np.isfinite(ref.rgb).all() and not np.isnan(ref.depth).any()


# --------------------------------------------------------------------------- processes
SCENE = {"name": "floor", "image": {"width": 16, "height": 12},
         "camera": CAM, "materials": {"m": {"kd": 0.5}},
         "objects": [{"name": "floor", "shape": {"type": "plane", "size": [3.0, 3.0]},
                      "material": "m"}],
         "lights": [LIGHT], "reference": {"spp": 4}}


#: Root ignores permission bits; without these capabilities it obeys them, as any user.
_UNPRIVILEGED = ["setpriv", "--bounding-set=-dac_override,-dac_read_search,-fowner"]


def _cli(args, cwd, env, unprivileged=False):
    prefix = _UNPRIVILEGED if unprivileged and os.geteuid() == 0 else []
    return subprocess.run([*prefix, sys.executable, "-m", "renderlab", *map(str, args)],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


@pytest.fixture
def shared(tmp_path):
    """A folder the test may make read-only; writable again afterwards, for the cleanup."""
    yield tmp_path
    for p in [tmp_path, *tmp_path.rglob("*")]:
        os.chmod(p, 0o755 if p.is_dir() else 0o644)


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), RENDERLAB_CACHE_DIR="off")


def test_compare_with_a_damaged_reference_warns_once_and_renders_it(shared):
    scene = shared / "floor.yaml"
    scene.write_text(yaml.safe_dump(SCENE))
    env = _env()
    first = _cli(["reference", scene, "--root", shared / "refs"], shared, env)
    assert first.returncode == 0, first.stderr
    flip_byte(shared / "refs" / "floor")
    run = _cli(["compare", scene, "--root", shared / "refs", "--out", shared / "cmp"],
               shared, env)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    said = [ln for ln in run.stderr.splitlines() if "warning" in ln]
    assert len(said) == 1 and "reference.exr: its sha256 differs" in said[0]
    metrics = json.loads((shared / "cmp" / "metrics.json").read_text())
    assert isinstance(metrics["image"]["rmse"], float)


def _read_only(folder: Path):
    for p in [folder, *folder.rglob("*")]:
        os.chmod(p, 0o555 if p.is_dir() else 0o444)


def test_a_current_reference_is_read_from_a_root_nobody_may_write(shared):
    scene = shared / "floor.yaml"
    scene.write_text(yaml.safe_dump(SCENE))
    refs = shared / "refs"
    env = _env()
    assert _cli(["reference", scene, "--root", refs], shared, env).returncode == 0
    for lock in refs.glob(".*.lock"):
        lock.unlink()
    _read_only(refs)
    out = shared / "out"
    if os.geteuid() == 0 and shutil.which("setpriv") is None:
        pytest.skip("root without setpriv: permission bits cannot be made to hold")
    ref = _cli(["reference", scene, "--root", refs], shared, env, unprivileged=True)
    assert ref.returncode == 0, ref.stderr
    assert "up to date" in ref.stdout and "nothing rendered" in ref.stdout
    cmp_ = _cli(["compare", scene, "--root", refs, "--out", out / "cmp"], shared, env, unprivileged=True)
    assert cmp_.returncode == 0, cmp_.stderr
    assert not list(refs.glob(".*.lock"))             # no lock taken to read
    # a damaged one in a root nobody may write: one line naming both problems
    os.chmod(refs / "floor", 0o755)
    os.chmod(refs / "floor" / "aov.exr", 0o644)
    truncate(refs / "floor")
    _read_only(refs)
    bad = _cli(["compare", scene, "--root", refs, "--out", out / "cmp2"], shared, env, unprivileged=True)
    assert bad.returncode == 1 and "Traceback" not in bad.stderr
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("renderlab: error: reference ")
    assert "is corrupt (aov.exr: its sha256 differs" in lines[0]
    assert "not writable" in lines[0]
