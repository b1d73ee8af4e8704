"""A batch stops when told: the first Ctrl-C (SIGINT to the process group, as a terminal
sends it; SIGINT to the batch alone; SIGTERM) starts no more jobs and lets the running ones
finish, the second kills them; the command names the jobs not run, exits 130 (143 after
SIGTERM), and nothing is written after it exits. Real batches, real signals."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import ROOT

#: 9 jobs of one tiny scene; 2 workers.
AXES = ["render.shading=flat,gouraud,phong", "render.samples=1,4,8"]
TINY = ["image.width=32", "image.height=24", "reference.spp=4"]
JOBS = 9
WORKERS = 2
#: The jobs a second signal catches running (each job's first render loads numba's
#: kernels in a fresh worker: seconds).
LARGER = ["image.width=160", "image.height=120", "reference.spp=4"]
SLOW = ["--repeat", "20"]
SLOW_AXES = ["render.shading=flat,gouraud,phong", "render.samples=8,16"]


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """The scene and its reference, made once (the batches below only compare)."""
    base = tmp_path_factory.mktemp("interrupt")
    shutil.copy(ROOT / "configs" / "spheres-shading.yaml", base / "a.yaml")
    made = subprocess.run(_command(base, base / "warm", "--repeat", "0"),
                          cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=900)
    assert made.returncode == 0, made.stderr
    return base


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT))


def _command(base, out, *extra, size=TINY, axes=AXES):
    return [sys.executable, "-m", "renderlab", "batch", str(base / "a.yaml"), *size, *axes,
            "--jobs", str(WORKERS), "--out", str(out), "--root", str(base / "refs"), *extra]


def _records(out: Path) -> set:
    return {p.parent for p in out.rglob("job.json")}


def _listing(out: Path) -> list:
    return sorted((str(p), p.stat().st_size, p.stat().st_mtime_ns)
                  for p in out.rglob("*") if p.is_file())


def _start(base, out, *extra, size=TINY, axes=AXES):
    batch = subprocess.Popen(_command(base, out, *extra, size=size, axes=axes), cwd=ROOT,
                             env=_env(), start_new_session=True, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while not _records(out):                       # the first job is done
        assert batch.poll() is None, batch.communicate()
        assert time.time() < deadline, "no job finished in 300 s"
        time.sleep(0.02)
    return batch


def _send(batch, how: str) -> None:
    if how == "group":
        os.killpg(batch.pid, signal.SIGINT)       # what Ctrl-C at a terminal does
    elif how == "parent":
        os.kill(batch.pid, signal.SIGINT)
    else:
        os.kill(batch.pid, signal.SIGTERM)


def _not_run(stderr: str) -> dict:
    """``{label: "cancelled" | "killed"}`` from the batch's stderr."""
    found = re.findall(r"^renderlab: (cancelled|killed): (.+?\]): ", stderr, re.M)
    return {label: what for what, label in found}


def _labels(base) -> set:
    return {f"{base / 'a.yaml'} [shading={s},samples={n}]" for s in ("flat", "gouraud", "phong")
            for n in (1, 4, 8)}


@pytest.mark.parametrize("how, executor, code", [
    ("group", "local", 130), ("parent", "local", 130), ("term", "local", 143),
    ("group", "dask", 130)])
def test_the_first_signal_stops_scheduling_and_names_the_jobs_not_run(scenes, tmp_path, how,
                                                                        executor, code):
    out = tmp_path / "out"
    # ten timed renders a job: the jobs left at the signal cannot all finish before it lands
    batch = _start(scenes, out, "--repeat", "10", "--executor", executor)
    done_at_signal = len(_records(out))
    _send(batch, how)
    stdout, stderr = batch.communicate(timeout=300)
    assert batch.returncode == code, stderr
    assert "Traceback" not in stderr
    notices = [ln for ln in stderr.splitlines() if "stopping" in ln]
    assert len(notices) == 1, stderr
    assert "running ones finish" in notices[0] and "kills them" in notices[0]
    done = _records(out)
    # no job starts after the signal: at most the ones running then finish (Dask's stop
    # event is set from the batch's poll, POLL_PERIOD after the signal: one job a worker
    # took in that gap may finish too)
    slack = 1 if executor == "dask" else 0
    assert len(done) <= done_at_signal + WORKERS + slack < JOBS, (done_at_signal, done)
    not_run = _not_run(stderr)
    assert set(not_run.values()) == {"cancelled"}, stderr
    assert len(not_run) == JOBS - len(done), stderr
    assert not_run.keys() | {f"{scenes / 'a.yaml'} [{p.name}]" for p in done} == _labels(scenes)
    assert f"batch: interrupted: {JOBS} job(s): {len(done)} rendered" in stdout, stdout
    for label in not_run:                          # no job.json for a job not started
        point = label.rsplit("[", 1)[1].rstrip("]")
        assert not (out / "a" / point / "job.json").exists()
    listing = _listing(out)
    time.sleep(2)
    assert _listing(out) == listing                # nothing written after the exit


def test_a_second_signal_kills_the_running_jobs_and_the_next_run_redoes_them(scenes,
                                                                            tmp_path):
    out = tmp_path / "out"
    points = [f"shading={s},samples={n}" for s in ("flat", "gouraud", "phong") for n in (8, 16)]
    for point in points:          # a job removes its old job.json as it starts: a marker
        (out / "a" / point).mkdir(parents=True)
        (out / "a" / point / "job.json").write_text("{}")
    batch = subprocess.Popen(_command(scenes, out, *SLOW, size=LARGER, axes=SLOW_AXES),
                             cwd=ROOT, env=_env(), start_new_session=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while all((out / "a" / p / "job.json").exists() for p in points):
        assert batch.poll() is None, batch.communicate()
        assert time.time() < deadline, "no job started in 300 s"
        time.sleep(0.02)
    os.killpg(batch.pid, signal.SIGINT)           # a job is running: its first render
    time.sleep(0.3)                               # loads numba's kernels, seconds
    os.killpg(batch.pid, signal.SIGINT)
    t0 = time.time()
    stdout, stderr = batch.communicate(timeout=300)
    assert time.time() - t0 < 30                   # killed, not waited for
    assert batch.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert len([ln for ln in stderr.splitlines() if "killing the running jobs" in ln]) == 1
    not_run = _not_run(stderr)
    killed = [label for label, what in not_run.items() if what == "killed"]
    assert killed, stderr
    done = {p for p in points if "key" in _text(out / "a" / p / "job.json")}
    assert len(done) + len(not_run) == len(points)
    for label in killed:                           # complete files or none; no job.json
        folder = out / "a" / label.rsplit("[", 1)[1].rstrip("]")
        assert not (folder / "job.json").exists()
        assert not [p for p in folder.rglob(".*") if p.is_file()], "temporaries left"
    listing = _listing(out)
    time.sleep(2)
    assert _listing(out) == listing
    again = subprocess.run(_command(scenes, out, *SLOW, size=LARGER, axes=SLOW_AXES),
                           cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert (f"{len(points) - len(done)} rendered, {len(done)} skipped, 0 failed"
            in again.stdout), again.stdout


def _text(path: Path) -> str:
    return path.read_text() if path.exists() else ""
