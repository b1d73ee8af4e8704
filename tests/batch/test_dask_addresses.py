"""A bad Dask scheduler address is one line saying what is wrong and what is expected,
before anything runs; a server that is not a Dask scheduler (a real HTTP server) is
refused within the connect timeout, not waited on."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time

import pytest

from renderlab.batch.dask import CONNECT_TIMEOUT, GREETING_TIMEOUT, check_address
from renderlab.errors import RenderlabError
from tests.helpers import ROOT

pytest.importorskip("distributed")


def _batch(tmp_path, address):
    scene = tmp_path / "a.yaml"
    if not scene.exists():
        shutil.copy(ROOT / "configs" / "spheres-shading.yaml", scene)
    t0 = time.monotonic()
    run = subprocess.run([sys.executable, "-m", "renderlab", "batch", str(scene),
                          "image.width=32", "image.height=24", "--executor", "dask",
                          "--scheduler", address, "--out", str(tmp_path / "out")],
                         cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                         capture_output=True, text=True, timeout=CONNECT_TIMEOUT + 60)
    return run, time.monotonic() - t0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("address,says", [
    ("notanaddress", "not an address"),
    ("inproc://nothing", "inproc:// address lives inside one process"),
    ("tls://127.0.0.1:1", "TLS needs certificates"),
    ("tcp://127.0.0.1:99999", "port '99999' is not a number from 1 to 65535"),
    ("tcp://127.0.0.1:", "not an address"),
    ("gopher://127.0.0.1:70", "unknown protocol gopher://"),
    ("tcp://127.0.0.1:1", "cannot reach the Dask scheduler"),
])
def test_a_bad_address_is_one_located_line(tmp_path, address, says):
    run, _ = _batch(tmp_path, address)
    assert run.returncode == 1 and "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith(f"renderlab: error: --scheduler {address}: ")
    assert says in lines[0]
    assert "tcp://" in lines[0]
    assert not (tmp_path / "out" / "a").exists()


def test_the_address_forms_renderlab_accepts():
    assert check_address("tcp://10.0.0.2:8786") == ("10.0.0.2", 8786)
    assert check_address("scheduler.lan:8786") == ("scheduler.lan", 8786)
    assert check_address("tcp://[::1]:8786") == ("::1", 8786)
    with pytest.raises(RenderlabError, match="expected tcp://host:port"):
        check_address("tcp://host:port")


def test_a_plain_http_server_is_refused_within_the_timeout(tmp_path):
    port = _free_port()
    server = subprocess.Popen([sys.executable, "-m", "http.server", str(port), "--bind",
                               "127.0.0.1"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.1)
        run, seconds = _batch(tmp_path, f"tcp://127.0.0.1:{port}")
    finally:
        server.kill()
        server.wait(10)
    assert run.returncode == 1 and "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert "not a Dask scheduler" in lines[0] and f"tcp://127.0.0.1:{port}" in lines[0]
    # the greeting's wait, the start-up and the scene's loading; never Dask's own wait
    assert GREETING_TIMEOUT <= seconds < CONNECT_TIMEOUT + 15
