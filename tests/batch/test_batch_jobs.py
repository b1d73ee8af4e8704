"""renderlab batch: failing jobs, skipping, re-running what changed, Dask = local, and a
worker killed mid-job."""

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

from renderlab.batch import run_batch
from renderlab.cli import main
from tests.helpers import ROOT

TINY = ["image.width=32", "image.height=24", "reference.spp=4"]
OWN = {"image.png", "image.exr", "run.json", "job.json"}


@pytest.fixture(scope="module")
def refs(tmp_path_factory):
    return tmp_path_factory.mktemp("refs")


def _scenes(folder: Path, broken=True) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "configs" / "spheres-shading.yaml", folder / "a.yaml")
    text = (ROOT / "configs" / "spheres-shading.yaml").read_text()
    (folder / "b.yaml").write_text(text + "name: bee\n")
    if broken:
        (folder / "broken.yaml").write_text("image: {width: 32, height: 24}\n"
                                            "render: {visibility: zbufer}\n")
    return folder


def _files(folder: Path) -> set:
    return {p.name for p in folder.rglob("*") if p.is_file()} if folder.exists() else set()


def test_broken_scene_fails_alone_then_rerun_skips_everything(tmp_path, refs, capsys):
    scenes, out = _scenes(tmp_path / "s"), tmp_path / "out"
    code = main(["batch", str(scenes), *TINY, "--out", str(out), "--root", str(refs)])
    cap = capsys.readouterr()
    assert code == 1
    assert f"renderlab: error: {scenes / 'broken.yaml'}" in cap.err
    assert "zbufer" in cap.err                              # its error, one line
    assert f"job(s) failed: {scenes / 'broken.yaml'}" in cap.err
    assert not (out / "broken").exists()                    # nothing written for it
    for name in ("a", "bee"):
        assert OWN <= _files(out / name), name
        assert (out / name / "compare" / "metrics.json").exists()
    assert "2 rendered, 0 skipped, 1 failed" in cap.out

    before = {p: p.stat().st_mtime_ns for p in out.rglob("*.png")}
    code = main(["batch", str(scenes), *TINY, "--out", str(out), "--root", str(refs)])
    cap = capsys.readouterr()
    assert code == 1
    assert cap.out.count("skipped (inputs unchanged, outputs complete)") == 2
    assert f"{scenes / 'a.yaml'}: skipped" in cap.out
    assert f"{scenes / 'b.yaml'}: skipped" in cap.out
    assert "0 rendered, 2 skipped, 1 failed" in cap.out
    assert before == {p: p.stat().st_mtime_ns for p in out.rglob("*.png")}   # rendered nothing


def test_changing_one_override_reruns_exactly_the_affected_jobs(tmp_path, refs):
    scenes, out = _scenes(tmp_path / "s", broken=False), tmp_path / "out"
    a = scenes / "a.yaml"
    s1 = run_batch([a], [*TINY, "render.shading=flat,gouraud"], out, root=refs)
    assert (s1["done"], s1["skipped"], s1["failed"]) == (2, 0, [])
    assert {j["point_id"] for j in s1["jobs"]} == {"shading=flat", "shading=gouraud"}
    assert (out / "a" / "shading=flat" / "job.json").exists()     # sweep's layout
    s2 = run_batch([a], [*TINY, "render.shading=flat,phong"], out, root=refs)
    status = {j["point_id"]: j["status"] for j in s2["jobs"]}
    assert status == {"shading=flat": "skipped", "shading=phong": "ok"}
    s3 = run_batch([scenes], [*TINY, "render.samples=4"], out, root=refs)   # plain scenes
    assert s3["done"] == 2
    s4 = run_batch([scenes], [*TINY, "render.samples=4"], out, root=refs)
    assert s4["skipped"] == 2 and s4["done"] == 0
    (scenes / "b.yaml").write_text((scenes / "b.yaml").read_text() + "# edited\n")
    s5 = run_batch([scenes], [*TINY, "render.samples=4"], out, root=refs)
    assert {j["label"]: j["status"] for j in s5["jobs"]} == {
        str(scenes / "a.yaml"): "skipped", str(scenes / "b.yaml"): "ok"}


def test_dask_local_cluster_matches_local_executor(tmp_path, refs):
    pytest.importorskip("distributed")
    scenes = _scenes(tmp_path / "s", broken=False)
    local = run_batch([scenes], TINY, tmp_path / "local", jobs=2, root=refs)
    dask = run_batch([scenes], TINY, tmp_path / "dask", jobs=2, executor="dask", root=refs)
    assert local["done"] == dask["done"] == 2 and not dask["failed"]
    for name in ("a", "bee"):
        for f in ("image.png", "compare/metrics.json"):
            x, y = (tmp_path / "local" / name / f), (tmp_path / "dask" / name / f)
            if f.endswith(".json"):
                assert json.loads(x.read_text())["image"] == json.loads(y.read_text())["image"]
            else:
                assert x.read_bytes() == y.read_bytes(), (name, f)


_KILL = """
import sys, time
from pathlib import Path
import renderlab.io.outputs as o
from renderlab.batch.jobs import expand_jobs, run_job
real = o.write_exr
def slow(path, *a, **k):
    real(path, *a, **k)                  # the EXR temporary is written, not yet renamed
    Path(sys.argv[3]).write_text("now")
    time.sleep(60)
o.write_exr = slow
(job,) = expand_jobs([sys.argv[1]], sys.argv[4:-1], sys.argv[2])
run_job(job, root=sys.argv[-1])
"""


def test_killed_worker_leaves_no_partial_file_and_only_its_job_is_redone(tmp_path, refs):
    scenes, out = _scenes(tmp_path / "s", broken=False), tmp_path / "out"
    first = run_batch([scenes / "a.yaml"], TINY, out, root=refs)
    assert first["done"] == 1
    marker = tmp_path / "marker"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", _KILL, str(scenes / "b.yaml"), str(out),
                             str(marker), *TINY, str(refs)], env=env, cwd=ROOT)
    try:
        deadline = time.time() + 40
        while not marker.exists() and time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert marker.exists(), "the job never reached its write"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    left = _files(out / "bee")
    assert not (left & OWN), left                 # no image, run.json or job.json
    assert all(".rl-tmp-" in n for n in left)     # only temporaries, never a final name
    again = run_batch([scenes], TINY, out, root=refs)
    assert {j["label"]: j["status"] for j in again["jobs"]} == {
        str(scenes / "a.yaml"): "skipped", str(scenes / "b.yaml"): "ok"}
    names = _files(out / "bee")
    assert OWN <= names and not [n for n in names if ".rl-tmp-" in n]
