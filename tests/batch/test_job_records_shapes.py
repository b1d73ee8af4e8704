"""A job is done only when its job.json lists every file with the size and hash it has:
any other record (empty, a list, a string, garbage, a changed or missing file) is redone,
never a traceback. A job's key follows its mesh file's content. Two batches into one
--out: the second is refused in one line naming the folder and the holder; the lock of a
killed batch is taken over."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from renderlab.batch import expand_jobs, job_state, run_batch
from renderlab.io.folder_lock import LOCK_NAME, FolderInUse, hold_folder
from tests.helpers import ROOT

TINY = ["image.width=32", "image.height=24"]


def _scene(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "configs" / "spheres-shading.yaml", folder / "a.yaml")
    return folder / "a.yaml"


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """One finished job (rendered once), copied by each test."""
    base = tmp_path_factory.mktemp("done")
    scene = _scene(base / "s")
    summary = run_batch([scene], TINY, base / "out", compare=False)
    assert summary["done"] == 1
    return base


@pytest.fixture
def job(done, tmp_path):
    shutil.copytree(done, tmp_path / "b", symlinks=True)
    scene = tmp_path / "b" / "s" / "a.yaml"
    (j,) = expand_jobs([scene], TINY, tmp_path / "b" / "out")
    assert job_state(j, compare=False)[0] == "skip"     # as found: done
    return j


def _record(j):
    return json.loads((Path(j.out) / "job.json").read_text())


def _write(j, record):
    text = record if isinstance(record, (str, bytes)) else json.dumps(record)
    path = Path(j.out) / "job.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())


def _with(**changes):
    def damage(j):
        _write(j, {**_record(j), **changes})
    return damage


def _flip_image_byte(j):
    path = Path(j.out) / "image.png"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01                  # same size, other bytes
    path.write_bytes(bytes(data))


def _delete_image(j):
    (Path(j.out) / "image.png").unlink()


def _drop_run_json_entry(j):
    r = _record(j)
    r["files"] = [f for f in r["files"] if f["path"] != "run.json"]
    _write(j, r)


def _names_only(j):                               # a record without sizes and hashes
    r = _record(j)
    r["files"] = [f["path"] for f in r["files"]]
    _write(j, r)


def _outside(j):
    r = _record(j)
    r["files"][0] = dict(r["files"][0], path="../../s/a.yaml")
    _write(j, r)


SHAPES = {
    "files empty": _with(files=[]),
    "files a string": _with(files="image.png"),
    "files a mapping": _with(files={"image.png": 1}),
    "files null": _with(files=None),
    "record a list": lambda j: _write(j, [1, 2]),
    "record a string": lambda j: _write(j, '"done"'),
    "record a number": lambda j: _write(j, "7"),
    "record unparseable": lambda j: _write(j, b"{\x00\xff"),
    "record empty": lambda j: _write(j, b""),
    "key a list": _with(key=["x"]),
    "names without hashes": _names_only,
    "run.json not listed": _drop_run_json_entry,
    "a path outside the job": _outside,
    "image bytes changed": _flip_image_byte,
    "image deleted": _delete_image,
}


@pytest.mark.parametrize("shape", list(SHAPES))
def test_a_record_of_any_other_shape_is_not_done(job, shape):
    SHAPES[shape](job)
    assert job_state(job, compare=False)[0] == "run"


def test_an_empty_file_list_with_the_image_deleted_is_redone(job):
    _delete_image(job)
    _with(files=[])(job)
    summary = run_batch([job.scene], TINY, Path(job.out).parent, compare=False)
    assert summary["done"] == 1 and not summary["failed"]
    assert job_state(job, compare=False)[0] == "skip"
    files = _record(job)["files"]
    assert {f["path"] for f in files} >= {"run.json", "image.png"}
    assert (Path(job.out) / "image.png").is_file()


def test_a_record_without_the_comparison_is_not_done_for_a_comparing_batch(job):
    assert job_state(job, compare=True)[0] == "run"


def test_editing_a_vertex_of_the_mesh_reruns_its_scene(tmp_path):
    (tmp_path / "meshes").mkdir()
    shutil.copy(ROOT / "configs" / "mesh-file.yaml", tmp_path / "mesh-file.yaml")
    mesh = tmp_path / "meshes" / "house.obj"
    shutil.copy(ROOT / "configs" / "meshes" / "house.obj", mesh)
    out = tmp_path / "out"
    first = run_batch([tmp_path / "mesh-file.yaml"], TINY, out, compare=False)
    assert first["done"] == 1
    assert run_batch([tmp_path / "mesh-file.yaml"], TINY, out, compare=False)["skipped"] == 1
    lines = mesh.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("v "))
    x, y, z = map(float, lines[i].split()[1:4])
    lines[i] = f"v {x} {y + 0.25} {z}"
    mesh.write_text("\n".join(lines) + "\n")
    again = run_batch([tmp_path / "mesh-file.yaml"], TINY, out, compare=False)
    assert again["done"] == 1 and again["skipped"] == 0


# --------------------------------------------------------------------------- processes
def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), RENDERLAB_CACHE_DIR="off")


def _cli_batch(scene, out):
    return [sys.executable, "-m", "renderlab", "batch", str(scene), *TINY, "reference.spp=4",
            "render.shading=flat,gouraud,phong", "--out", str(out), "--root",
            str(out.parent / "refs")]


def test_a_second_batch_into_a_held_folder_is_refused_in_one_line(tmp_path):
    scene = _scene(tmp_path / "s")
    out = tmp_path / "out"
    first = subprocess.Popen(_cli_batch(scene, out), cwd=ROOT, env=_env(),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while not (out / LOCK_NAME).exists() and time.time() < deadline:
            assert first.poll() is None, first.communicate()
            time.sleep(0.05)
        os.kill(first.pid, signal.SIGSTOP)        # stopped, it still holds the folder
        try:
            second = subprocess.run(_cli_batch(scene, out), cwd=ROOT, env=_env(),
                                    capture_output=True, text=True, timeout=300)
        finally:
            os.kill(first.pid, signal.SIGCONT)
        assert second.returncode == 1
        assert "Traceback" not in second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1, second.stderr
        assert lines[0].startswith(f"renderlab: error: {out}/: in use by renderlab pid "
                                   f"{first.pid}")
        assert "renderlab batch" in lines[0]
        stdout, stderr = first.communicate(timeout=600)
        assert first.returncode == 0, stderr
    finally:
        if first.poll() is None:
            first.kill()
    assert not (out / LOCK_NAME).exists()          # released when done
    assert "3 rendered" in stdout


_HOLD = """
import sys, time
from renderlab.io.folder_lock import hold_folder
with hold_folder(sys.argv[1]):
    print("held", flush=True)
    time.sleep(600)
"""


def _holder(folder):
    """A live process holding ``folder`` (it has said so when this returns)."""
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(folder)], cwd=ROOT,
                              env=_env(), stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    return holder


def _cli_render(scene, out):
    return subprocess.run([sys.executable, "-m", "renderlab", "render", str(scene), *TINY,
                           "--out", str(out)], cwd=ROOT, env=_env(), capture_output=True,
                          text=True, timeout=300)


def test_the_lock_of_a_killed_batch_is_taken_over(tmp_path):
    scene = _scene(tmp_path / "s")
    out = tmp_path / "out"
    holder = _holder(out)
    try:
        inner = subprocess.run(_cli_batch(scene, out / "inner"), cwd=ROOT, env=_env(),
                               capture_output=True, text=True, timeout=300)
        assert inner.returncode == 1                 # a folder below a held one
        assert f"inside {out}/, which is held" in inner.stderr
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait(10)
    finally:
        if holder.poll() is None:
            holder.kill()
    assert str(holder.pid) in (out / LOCK_NAME).read_text()   # left behind by the dead
    run = subprocess.run(_cli_batch(scene, out), cwd=ROOT, env=_env(), capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert not (out / LOCK_NAME).exists()


def test_a_render_into_a_held_folder_is_refused_and_writes_nothing(tmp_path):
    scene = _scene(tmp_path / "s")
    out = tmp_path / "out"
    holder = _holder(out)
    try:
        run = _cli_render(scene, out / "one")
    finally:
        holder.kill()
        holder.wait(10)
    assert run.returncode == 1, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and f"inside {out}/, which is held" in lines[0], run.stderr
    assert not (out / "one").exists()                  # not even the folder
    free = _cli_render(scene, out / "one")
    assert free.returncode == 0, free.stderr           # the holder gone, the render writes
    assert (out / "one" / "run.json").is_file() and not (out / "one" / LOCK_NAME).exists()


def test_a_folder_containing_a_held_one_is_refused_in_one_line(tmp_path):
    scene = _scene(tmp_path / "s")
    out = tmp_path / "out"
    holder = _holder(out / "a" / "inner")
    try:
        with pytest.raises(FolderInUse, match="contains .*inner/, in use by renderlab pid"):
            with hold_folder(out):
                pass
        assert not (out / LOCK_NAME).exists()      # its own lock let go again
        run = _cli_render(scene, out)
    finally:
        holder.kill()
        holder.wait(10)
    assert run.returncode == 1, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert (f"{out}/: contains {out / 'a' / 'inner'}/, in use by renderlab pid {holder.pid}"
            in lines[0]), lines[0]
    assert not (out / "run.json").exists()
    with hold_folder(out):                          # the holder gone, its leftover is free
        assert (out / LOCK_NAME).is_file()
