"""Outputs under hostile and unlucky conditions: nothing crashes, nothing escapes --out,
nothing is lost (renderlab/io/, renderlab/plan.py: memory, renderlab/cli.py: render).

Every case runs the command line and checks the exit code, that the error is one line
naming the place, that there is no traceback, and that no file of the failed render is
left behind (the earlier run's files, where there was one, are unchanged).

How the unlucky cases are made: a full disk by patching the one function every output
byte goes through (``renderlab.io.atomic._fdopen``) so that writes fail with ENOSPC after
a few kilobytes, and, where the tests may mount (root), a real 256 kB tmpfs; a folder that
may not be written by patching ``os.open`` to fail with EACCES inside it (the tests run as
root, which ignores permission bits; as another user a chmod 0o555 folder is used too),
and a read-only tmpfs for EROFS; too little memory with ``resource.setrlimit(RLIMIT_AS)``
in a subprocess.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from renderlab.cli import main
from renderlab.io import atomic
from renderlab.io.images import (EXR_COMPRESSIONS, EXR_DEFAULT_COMPRESSION, EXR_LOSSY,
                                 _srgb8_thresholds, read_exr, srgb8, write_exr)
from renderlab.io.outputs import OWN_OUTPUTS, output_folder_name

ROOT = Path(__file__).resolve().parents[2]
SCENE_TEXT = (ROOT / "configs/depth-buffer-s1-s2.yaml").read_text()
SMALL = ["image.width=40", "image.height=30"]


def scene_file(folder: Path, name: str | None = None, stem: str = "s", text: str = SCENE_TEXT):
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{stem}.yaml"
    path.write_text((f"name: {json.dumps(name)}\n" if name is not None else "") + text)
    return path


def all_files(folder: Path) -> set:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}


def snapshot(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in folder.rglob("*") if p.is_file()}


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.startswith("renderlab: error:")]
    assert len(lines) == 1, err
    return lines[0]


# --------------------------------------------------------------------------- names
@pytest.mark.parametrize("name", ["../../x", "/tmp/abs/x", "a/../../b", "..", "x\\..\\..\\y"])
def test_scene_name_never_writes_outside_out(tmp_path, capsys, name):
    evil = scene_file(tmp_path / "scenes" / "deep", name=name, stem="evil")
    other = scene_file(tmp_path / "scenes", stem="other")
    out = tmp_path / "work" / "out"
    before = all_files(tmp_path)
    assert main(["render", str(evil), str(other), *SMALL, "--out", str(out)]) == 0
    assert "Traceback" not in capsys.readouterr().err
    new = all_files(tmp_path) - before
    assert new and all(f.startswith("work/out/") for f in new), new
    folder = out / output_folder_name(name, fallback="evil")
    assert folder.parent == out and (folder / "run.json").exists()
    assert json.loads((folder / "run.json").read_text())["name"] == name  # recorded as given


def test_scene_name_without_out_stays_in_out(tmp_path, monkeypatch, capsys):
    evil = scene_file(tmp_path / "a" / "b", name="../../../escaped", stem="evil")
    monkeypatch.chdir(tmp_path / "a")
    assert main(["render", str(evil), *SMALL]) == 0
    assert all_files(tmp_path / "a" / "out") == {f"escaped/{n}" for n in
                                                  ("image.png", "image.exr", "run.json")}
    assert not (tmp_path / "escaped").exists()


def test_folder_names_are_one_component():
    for name in ["../../x", "/etc/passwd", "a/b", "..", ".", "", "C:\\x", "x\0y", "..\\..",
                 ".hidden", "a" * 400]:
        folder = output_folder_name(name)
        assert folder and "/" not in folder and "\\" not in folder and ":" not in folder
        assert set(folder) != {"."} and not folder.startswith(".")
        assert len(folder.encode()) <= 120
    assert output_folder_name("../../x") == "x"
    assert output_folder_name("spheres-shading") == "spheres-shading"


def test_same_stem_is_refused_naming_both(tmp_path, capsys):
    a = scene_file(tmp_path / "a", stem="s")
    b = scene_file(tmp_path / "b", stem="s",
                   text=SCENE_TEXT.replace("0.9, 0.2, 0.2", "0.1, 0.9, 0.1"))
    out = tmp_path / "out"
    assert main(["render", str(a), str(b), *SMALL, "--out", str(out)]) == 1
    line = one_error_line(capsys)
    assert str(a) in line and str(b) in line and f"{out / 's'}/" in line
    record = json.loads((out / "s" / "run.json").read_text())
    assert record["files_read"][0]["path"] == str(a.resolve())   # the first, not overwritten
    assert all_files(out) == {"s/image.png", "s/image.exr", "s/run.json"}


def test_same_scene_twice_is_refused(tmp_path, capsys):
    a = scene_file(tmp_path / "a", stem="s")
    assert main(["render", str(a), str(a), *SMALL, "--out", str(tmp_path / "out")]) == 1
    assert "given twice" in one_error_line(capsys)


# --------------------------------------------------------------------------- full disk
class _FullDisk:
    """A file on a disk with ``room[0]`` bytes left (shared by all its files), failing as
    a full disk does once they are used."""

    def __init__(self, fh, room):
        self._fh, self._room = fh, room

    def write(self, data):
        n = len(memoryview(data).cast("B"))
        if n > self._room[0]:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._room[0] -= n
        return self._fh.write(data)

    def __getattr__(self, name):
        return getattr(self._fh, name)


def _full_disk(monkeypatch, room=4096):
    real = atomic._fdopen
    left = [room]
    monkeypatch.setattr(atomic, "_fdopen", lambda fd: _FullDisk(real(fd), left))


@pytest.mark.parametrize("room", [0, 300, 2000, 8000])  # 2000: in image.exr; 8000: run.json
def test_full_disk_is_one_line_and_leaves_nothing(tmp_path, monkeypatch, capsys, room):
    scene = scene_file(tmp_path, stem="s")
    out = tmp_path / "out" / "new"
    _full_disk(monkeypatch, room)
    assert main(["render", str(scene), *SMALL, "--out", str(out)]) == 1
    line = one_error_line(capsys)
    assert f"cannot write into {out}/: No space left on device" in line
    assert "needs" in line or "need up to" in line
    assert not (tmp_path / "out").exists()           # not even the folders it made
    assert all_files(tmp_path) == {"s.yaml"}


def test_full_disk_keeps_the_earlier_run(tmp_path, monkeypatch, capsys):
    scene = scene_file(tmp_path, stem="s")
    out = tmp_path / "out"
    assert main(["render", str(scene), *SMALL, "--out", str(out)]) == 0
    before = snapshot(out)
    _full_disk(monkeypatch, 2000)
    assert main(["render", str(scene), "image.width=64", "image.height=48",
                 "--out", str(out)]) == 1
    assert "No space left on device" in one_error_line(capsys)
    assert snapshot(out) == before                   # no temporaries, old files intact


def _mount_tmpfs(folder: Path, options: str) -> bool:
    if os.geteuid() != 0 or not Path("/proc/mounts").exists():
        return False
    folder.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
                       capture_output=True, check=False)
    return r.returncode == 0


@pytest.fixture
def tmpfs(tmp_path):
    mounted = []

    def make(options):
        folder = tmp_path / f"mnt{len(mounted)}"
        if not _mount_tmpfs(folder, options):
            pytest.skip("cannot mount a tmpfs here (needs root and mount)")
        mounted.append(folder)
        return folder

    yield make
    for folder in mounted:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True, check=False)


def test_real_full_tmpfs(tmpfs, tmp_path, capsys):
    disk = tmpfs("size=256k")
    scene = ROOT / "configs/spheres-shading.yaml"
    assert main(["render", str(scene), "image.width=800", "image.height=800",
                 "--out", str(disk / "x")]) == 1
    line = one_error_line(capsys)
    assert f"cannot write into {disk / 'x'}/: No space left on device" in line
    assert all_files(disk) == set() and not (disk / "x").exists()


def test_read_only_tmpfs(tmpfs, tmp_path, capsys):
    disk = tmpfs("size=1m")
    scene = scene_file(tmp_path, stem="s")
    assert main(["render", str(scene), *SMALL, "--out", str(disk / "x")]) == 0
    before = snapshot(disk)
    subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
    assert main(["render", str(scene), *SMALL, "output.formats=[png]",
                 "--out", str(disk / "x")]) == 1
    assert f"cannot write into {disk / 'x'}/: Read-only file system" in one_error_line(capsys)
    assert snapshot(disk) == before


# --------------------------------------------------------------------------- permission
def test_permission_denied_is_one_line(tmp_path, monkeypatch, capsys):
    scene = scene_file(tmp_path, stem="s")
    out = tmp_path / "locked"
    out.mkdir()
    real_open = os.open

    def refuse(path, *args, **kwargs):   # root ignores mode bits: refuse as the kernel would
        if str(path).startswith(str(out)):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(os, "open", refuse)
    assert main(["render", str(scene), *SMALL, "--out", str(out)]) == 1
    line = one_error_line(capsys)
    assert f"cannot write into {out}/: Permission denied" in line and "--out" in line
    assert list(out.iterdir()) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores permission bits")
def test_read_only_folder_by_mode(tmp_path, capsys):
    scene = scene_file(tmp_path, stem="s")
    out = tmp_path / "locked"
    out.mkdir()
    out.chmod(0o555)
    try:
        assert main(["render", str(scene), *SMALL, "--out", str(out)]) == 1
        assert "Permission denied" in one_error_line(capsys)
        assert list(out.iterdir()) == []
    finally:
        out.chmod(0o755)


# --------------------------------------------------------------------------- memory
_LIMITED = textwrap.dedent("""
    import resource, sys
    import psutil
    from renderlab.cli import main
    import renderlab.pipeline, renderlab.io.outputs   # imported before the limit
    vms = psutil.Process().memory_info().vms
    resource.setrlimit(resource.RLIMIT_AS, (vms + (1 << 30), vms + (1 << 30)))
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.parametrize("overrides", [
    ["image.width=8192", "image.height=8192", "render.samples=16"],
    ["image.width=100000", "image.height=100000", "image.max_side=100000"],
    ["image.width=8192", "image.height=8192"],
])
def test_memory_is_estimated_and_refused(tmp_path, overrides):
    scene = scene_file(tmp_path, stem="s")
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-c", _LIMITED, "render", str(scene), *overrides,
                        "--out", str(out)], capture_output=True, text=True, cwd=ROOT,
                       timeout=300, check=False)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr and "Unable to allocate" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"renderlab: error: {scene}: image.width x image.height x "
                               f"render.samples: the render needs about ")
    assert "GB" in lines[0] and "address-space limit" in lines[0]
    assert "lower render.samples or the image size" in lines[0]
    assert not out.exists()


def test_memory_estimate_in_plan_and_run_json(tmp_path):
    scene = scene_file(tmp_path, stem="s")
    assert main(["render", str(scene), "image.width=64", "image.height=64",
                 "--out", str(tmp_path / "o")]) == 0
    record = json.loads((tmp_path / "o" / "run.json").read_text())
    steps = {s["stage"]: s for s in record["plan"]["steps"]}
    assert steps["memory"]["ran"] and "bytes/pixel" in steps["memory"]["why"]
    memory = record["plan"]["memory"]
    # zbuffer, one shading method, 1 sample, PNG: the peak is the writing, fragments 16 +
    # resolved 24 (the image written over the shaded colour) + PNG 7 (the composite holds
    # fragments 16 + resolved 24 + the finite check 5)
    assert memory["bytes_per_pixel"] == 16 + 24 + 7 and memory["bytes"] > 64 * 64 * 47


def test_memory_estimate_grows_with_samples():
    import renderlab
    from renderlab.plan import make_plan

    per = []
    for s in (1, 4, 16):
        scene = renderlab.load_scene(ROOT / "configs/depth-buffer-s1-s2.yaml",
                                     [f"render.samples={s}"])
        per.append(make_plan(scene).memory.per_pixel)
    assert per[1] - per[0] == 3 * 16 and per[2] - per[1] == 12 * 16


def test_out_of_memory_past_the_estimate_is_one_line(tmp_path, monkeypatch, capsys):
    import renderlab

    def boom(scene):
        raise MemoryError("Unable to allocate 4.00 GiB for an array with shape (8192, 8192, 16) "
                          "and data type int32")

    monkeypatch.setattr(renderlab, "render", boom)
    scene = scene_file(tmp_path, stem="s")
    assert main(["render", str(scene), "--out", str(tmp_path / "o")]) == 1
    line = one_error_line(capsys)
    assert "out of memory" in line and "Unable to allocate 4.00 GiB;" in line
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- umask
@pytest.mark.parametrize("mask,mode", [(0o022, 0o644), (0o027, 0o640), (0o002, 0o664),
                                       (0o077, 0o600)])
def test_files_honour_the_umask(tmp_path, mask, mode):
    scene = scene_file(tmp_path, stem="s")
    old = os.umask(mask)
    try:
        assert main(["render", str(scene), *SMALL, "--out", str(tmp_path / "o")]) == 0
    finally:
        os.umask(old)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in (tmp_path / "o").iterdir()}
    assert modes == {"image.png": mode, "image.exr": mode, "run.json": mode}


def test_atomic_path_honours_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        with atomic.atomic_path(tmp_path / "m.json") as tmp:
            tmp.write_text("{}")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "m.json").stat().st_mode) == 0o640


# --------------------------------------------------------------------------- stale files
def _listed(folder: Path) -> set:
    record = json.loads((folder / "run.json").read_text())
    return {Path(p).name for p in record["outputs"].values()} | {"run.json"}


def test_folder_holds_exactly_what_run_json_lists(tmp_path):
    out = tmp_path / "o"
    scene = scene_file(tmp_path, stem="s")
    cmyk = ROOT / "configs/cmyk-print.yaml"
    runs = [[str(scene)], [str(scene), "output.formats=[png]"], [str(cmyk)],
            [str(scene), "output.formats=[exr]"], [str(scene)]]
    for args in runs:
        assert main(["render", *args, *SMALL, "--out", str(out)]) == 0
        assert {p.name for p in out.iterdir()} == _listed(out), args


def test_users_files_are_never_removed(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "image.exr").write_text("the user's own, not renderlab's")
    (out / "notes.txt").write_text("mine")
    (out / "compare").mkdir()
    scene = scene_file(tmp_path, stem="s")
    assert main(["render", str(scene), *SMALL, "output.formats=[png]", "--out", str(out)]) == 0
    assert (out / "image.exr").read_text() == "the user's own, not renderlab's"  # not listed
    assert main(["render", str(scene), *SMALL, "--out", str(out)]) == 0
    assert main(["render", str(scene), *SMALL, "output.formats=[png]", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"image.png", "run.json", "notes.txt", "compare"}


def test_interrupted_runs_temporaries_are_removed(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    stale = out / f".image.png{atomic.TMP_MARK}abc123.png"
    stale.write_bytes(b"half a png")
    other = out / ".mine.png"
    other.write_bytes(b"x")
    scene = scene_file(tmp_path, stem="s")
    assert main(["render", str(scene), *SMALL, "--out", str(out)]) == 0
    assert not stale.exists() and other.exists()


def test_own_outputs_are_the_documented_names():
    assert set(OWN_OUTPUTS) == {"image.png", "image.exr", "image.tif", "ink_c.png",
                                "ink_m.png", "ink_y.png", "ink_k.png", "run.json"}


# --------------------------------------------------------------------------- large images
def test_srgb8_is_colour_sciences_encoding_exactly():
    from renderlab.color.srgb import linear_to_srgb, to_uint8

    rng = np.random.default_rng(7)
    t = _srgb8_thresholds()
    near = (t.view(np.uint32)[:, None] + np.arange(-64, 65, dtype=np.int64)[None]).ravel()
    x = np.concatenate([rng.random(1 << 20, dtype=np.float32) * 1.2 - 0.1,
                        near.astype(np.uint32).view(np.float32),
                        np.array([0, -0.0, 1, 0.0031308, np.inf, -np.inf, 1e-45], np.float32)])
    assert np.array_equal(srgb8(x), to_uint8(linear_to_srgb(x)))
    img = rng.random((33, 17, 3)).astype(np.float32)
    assert np.array_equal(srgb8(img), to_uint8(linear_to_srgb(img)))
    img64 = rng.random((33, 17, 3)) * 1.1
    assert np.array_equal(srgb8(img64, band_pixels=40), to_uint8(linear_to_srgb(img64)))


def test_exr_is_lossless_by_default_and_lossy_only_when_asked(tmp_path):
    rng = np.random.default_rng(3)
    rgb = rng.random((31, 47, 3), dtype=np.float32)
    depth = rng.random((31, 47), dtype=np.float32)
    depth[0, 0] = np.inf
    assert EXR_DEFAULT_COMPRESSION not in EXR_LOSSY
    for name in sorted(set(EXR_COMPRESSIONS) - EXR_LOSSY):
        write_exr(tmp_path / f"{name}.exr", rgb, depth, compression=name)
        back = read_exr(tmp_path / f"{name}.exr")
        assert np.array_equal(back["RGB"], rgb) and np.array_equal(back["Z"], depth), name
    write_exr(tmp_path / "dwaa.exr", rgb, depth, compression="dwaa")
    assert read_exr(tmp_path / "dwaa.exr")["RGB"].shape == rgb.shape
    with pytest.raises(ValueError, match="compression"):
        write_exr(tmp_path / "x.exr", rgb, compression="jpeg")


# --------------------------------------------------------------------------- files read
def test_run_json_records_every_file_read(tmp_path):
    house = (ROOT / "configs/meshes/house.obj").read_bytes()
    outside = tmp_path / "shared" / "house.obj"       # ../ from the scene's folder
    inside = tmp_path / "scene" / "meshes" / "hut.obj"
    absolute = tmp_path / "abs" / "shed.obj"          # an absolute path
    for path, extra in ((outside, b""), (inside, b"# a copy\n"), (absolute, b"# another\n")):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(house + extra)
    scene = tmp_path / "scene" / "m.yaml"
    scene.write_text(textwrap.dedent(f"""\
        image: {{width: 40, height: 30}}
        camera: {{type: perspective, origin: [3.5, 2.5, 4.5], target: [0, 0.6, 0], fov: 40}}
        materials: {{walls: {{kd: 0.8}}}}
        objects:
          - {{shape: {{type: mesh, path: ../shared/house.obj}}, material: walls}}
          - {{shape: {{type: mesh, path: meshes/hut.obj}}, material: walls}}
          - {{shape: {{type: mesh, path: {absolute}}}, material: walls}}
        lights: [{{type: ambient, intensity: 1}}]
        """))
    assert main(["render", str(scene), "--out", str(tmp_path / "o")]) == 0
    reads = json.loads((tmp_path / "o" / "run.json").read_text())["files_read"]
    by_path = {r["path"]: r for r in reads}
    assert len(reads) == 4
    for path, out, field in ((scene, False, "scene"), (outside, True, "objects[0].shape.path"),
                             (inside, False, "objects[1].shape.path"),
                             (absolute, True, "objects[2].shape.path")):
        r = by_path[str(path.resolve())]
        assert r["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert r["bytes"] == path.stat().st_size
        assert r["outside_scene_folder"] is out and r["field"] == field


def test_confined_session_reads_only_below_its_folders(tmp_path):
    from renderlab.errors import RenderlabError
    from renderlab.scene.shapes.meshfile import confine_reads, load_mesh

    mesh = tmp_path / "elsewhere" / "house.obj"
    mesh.parent.mkdir()
    mesh.write_bytes((ROOT / "configs/meshes/house.obj").read_bytes())
    link = tmp_path / "allowed" / "link.obj"
    link.parent.mkdir()
    link.symlink_to(mesh)
    with confine_reads([tmp_path / "allowed"]):
        for path in (mesh, link, tmp_path / "allowed" / ".." / "elsewhere" / "house.obj"):
            with pytest.raises(RenderlabError, match="outside the folders this session may"):
                load_mesh(path)
    with confine_reads([tmp_path / "elsewhere"]):
        assert len(load_mesh(link)[1]) > 0
    assert len(load_mesh(mesh)[1]) > 0                # the command line reads anywhere


@pytest.mark.parametrize("suffix,content", [
    (".ply", (b"ply\nformat ascii 1.0\nelement vertex hunter2secret\nproperty float x\n"
              b"end_header\n")),
    (".ply", (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
              b"property float y\nproperty float z\nelement face 1\n"
              b"property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n"
              b"hunter2secret 1 0\n3 0 1 2\n")),
    (".obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 hunter2secret\n"),
    (".stl", (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
              b"vertex 1 0 hunter2secret\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n")),
    (".gltf", (b'{"asset": {"version": "hunter2secret"}, "meshes": [{"primitives": '
               b'[{"attributes": {"POSITION": "hunter2secret"}}]}]}')),
])
def test_errors_never_print_a_files_contents(tmp_path, capsys, suffix, content):
    secret = tmp_path / f"secret{suffix}"
    secret.write_bytes(content)
    text = (ROOT / "configs/mesh-file.yaml").read_text()
    scene = scene_file(tmp_path, stem="m", text=text.replace("meshes/house.obj", str(secret)))
    assert main(["render", str(scene), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "hunter2" not in err and "secret" in err  # the name only
    assert not (tmp_path / "o").exists()
