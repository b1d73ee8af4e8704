"""After the warm-up (``make venv``), the project's own work compiles nothing.

Every scene of ``configs/``, every sweep of ``configs/experiments/`` (compared), explain with
every visibility method, a lab job and a batch run in fresh processes with
``RENDERLAB_COMPILE_LOG`` set (``renderlab/_compile_log.py``): numba's own compile events
are counted, not time. A kernel some other test compiled after the warm-up would load
from the cache without a compile event, so every kernel file the processes load must also
be older than the warm-up's record: each was written by the warm-up itself.

The warm-up's record names the sources it compiled; when they have changed since (a kernel
edited and the warm-up not rerun) the test is skipped, or fails where
``RENDERLAB_REQUIRE_WARMUP=1`` (CI, which runs ``make venv`` on a fresh clone first).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from renderlab._compile_log import ENV
from renderlab._warmup import record_path, sources_digest
from tests.helpers import ROOT

WORK = ("render", "sweeps", "explain", "lab", "batch")


@pytest.fixture(scope="module")
def record() -> dict:
    path = record_path()
    why = None
    if not path.exists():
        why = f"no warm-up record at {path}: run `python -m renderlab._warmup` (make venv)"
    else:
        rec = json.loads(path.read_text())
        if rec.get("sources") != sources_digest():
            why = "the package's sources changed since the last warm-up: rerun it"
    if why:
        if os.environ.get("RENDERLAB_REQUIRE_WARMUP"):
            pytest.fail(why)
        pytest.skip(why)
    return rec


def _events(log) -> list[dict]:
    return [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []


@pytest.mark.parametrize("work", WORK)
def test_the_projects_work_compiles_nothing_after_the_warm_up(work, record, tmp_path):
    log = tmp_path / "compile.log"
    env = dict(os.environ, **{ENV: str(log)})
    env.pop("NUMBA_NUM_THREADS", None)
    probe = subprocess.Popen([sys.executable, "-m", "tests.warm_probe", work,
                              str(tmp_path / "out")], cwd=ROOT, env=env, text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out, err = probe.communicate(timeout=900)
    assert probe.returncode == 0, out[-2000:] + err[-2000:]
    events = _events(log)
    compiled = sorted({f"{e['function']}{e['args']}" for e in events if e["event"] == "compile"})
    assert not compiled, f"{work} compiled {len(compiled)} kernels after the warm-up:\n" + \
        "\n".join(compiled[:20])
    loaded = {e["path"] for e in events if e["event"] == "load"}
    assert loaded, f"{work} loaded no kernel from numba's cache: the log did not work"
    newer = sorted(p for p in loaded
                   if "renderlab" in p and os.path.getmtime(p) > record["finished"])
    assert not newer, (f"{work} loaded {len(newer)} kernels cached after the warm-up "
                       f"(compiled by something else since):\n" + "\n".join(newer[:20]))
    if work in ("lab", "batch"):      # their jobs ran in processes of their own, logged too
        assert {e["pid"] for e in events} - {probe.pid}


def test_the_compile_log_sees_a_compile(tmp_path):
    """The check above could pass on a log that misses compiles: this one must see one."""
    log = tmp_path / "compile.log"
    code = ("import numba\n"
            "from renderlab import _compile_log\n"
            "assert _compile_log.install()\n"
            "numba.njit(lambda x: x + 1)(2)\n")
    env = dict(os.environ, **{ENV: str(log)})
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=120)
    kinds = [e["event"] for e in _events(log)]
    assert kinds == ["compile"]


def test_a_log_that_cannot_be_written_is_one_warning_and_the_render_goes_on(tmp_path):
    code = ("from renderlab import _compile_log\n"
            "print(_compile_log.install(), _compile_log.install())\n")
    env = dict(os.environ, **{ENV: str(tmp_path / "missing" / "log")})
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0 and run.stdout.split() == ["False", "False"]
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and ENV in lines[0] and "writable folder" in lines[0]
