"""Workers die with their batch: after ``kill -9`` of a running ``renderlab batch`` none of
the processes it started (pool workers, multiprocessing's resource tracker, a Dask
LocalCluster's workers) lives on, and nothing more is written. Real processes."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import psutil
import pytest

from tests.helpers import ROOT

TINY = ["image.width=32", "image.height=24", "reference.spp=4"]


def _listing(out):
    return sorted((str(p), p.stat().st_size, p.stat().st_mtime_ns)
                  for p in out.rglob("*") if p.is_file())


@pytest.mark.parametrize("executor", ["local", "dask"])
def test_nothing_the_batch_started_outlives_kill_9(tmp_path, executor):
    shutil.copy(ROOT / "configs" / "spheres-shading.yaml", tmp_path / "a.yaml")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "renderlab", "batch", str(tmp_path / "a.yaml"), *TINY,
           "render.shading=flat,gouraud,phong", "render.samples=1,4,8", "--repeat", "60",
           "--jobs", "2", "--executor", executor, "--out", str(out), "--root",
           str(tmp_path / "refs")]
    batch = subprocess.Popen(cmd, cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                             start_new_session=True, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 600
        while not list(out.rglob("job.json")):          # workers busy with jobs
            assert batch.poll() is None
            assert time.time() < deadline
            time.sleep(0.05)
        children = psutil.Process(batch.pid).children(recursive=True)
        commands = [" ".join(c.cmdline()) for c in children]
    finally:
        os.kill(batch.pid, signal.SIGKILL)
        batch.wait(10)
    assert sum("spawn_main" in c for c in commands) >= 2, commands       # the workers
    assert any("resource_tracker" in c for c in commands), commands
    time.sleep(1)                 # the kernel's death signal and the watchdog: within 0.5 s
    listing = _listing(out)
    gone, alive = psutil.wait_procs(children, timeout=10)
    assert not alive, [" ".join(p.cmdline()) for p in alive]
    time.sleep(2)
    assert _listing(out) == listing                     # nothing writes after it is gone
