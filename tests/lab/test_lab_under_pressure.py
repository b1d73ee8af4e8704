"""The real lab under pressure: half-open sockets, oversized and slow bodies
(renderlab/lab/connections.py, body_limit.py), a superseded job (runner.py, worker.py).

The lab runs as its own process (``python -m renderlab lab``) with the common default
limit of 1024 open files, soft and hard (so the lab cannot raise it): 1100 sockets that
connect and send nothing, or half a request line, are more than it has descriptors for,
and a fresh request must still be answered, with no EMFILE traceback in its log. A post
announcing 100 MB is refused 413 after a few KB were sent, so the lab did not wait for
(or read) the rest. A small job submitted while a large one renders gets its result within
10 s (in-thread, the large job's four renders would hold it for longer), and the large
one is superseded, its process killed.
"""

from __future__ import annotations

import json
import os
import resource
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

#: The lab's descriptor limit in these tests, and how many half-open sockets it gets.
LAB_FILES = 1024
HALF_OPEN = 1100


def _limit_files():
    resource.setrlimit(resource.RLIMIT_NOFILE, (LAB_FILES, LAB_FILES))


@pytest.fixture
def lab(lab_dir):
    """(host, port, stderr file) of a real lab serving ``scenes/`` with 1024 descriptors."""
    log = open(lab_dir / "lab.log", "w+")
    proc = subprocess.Popen([sys.executable, "-m", "renderlab", "lab", "--port", "0",
                             "image.width=24", "image.height=18", "scenes", "--out", "out"],
                            stdout=subprocess.PIPE, stderr=log, text=True,
                            preexec_fn=_limit_files, env=os.environ.copy())
    try:
        line = proc.stdout.readline()
        assert "open http://127.0.0.1:" in line, (line, proc.poll())
        url = line.split("open ", 1)[1].split()[0]
        host, port = url.split("//")[1].rstrip("/").split(":")
        for _ in range(200):                    # the event loop starts after the print
            try:
                with urllib.request.urlopen(url + "api/scenes", timeout=5):
                    break
            except OSError:
                time.sleep(0.05)
        yield host, int(port), log
    finally:
        proc.kill()
        proc.wait(30)
        log.close()


def _raise_own_file_limit(need: int) -> int:
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    want = hard if hard != resource.RLIM_INFINITY else max(soft, need + 200)
    if soft < want:
        resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))
    return want


def _get(host, port, path="/", timeout=30.0) -> tuple[int, float]:
    start = time.monotonic()
    with urllib.request.urlopen(f"http://{host}:{port}{path}", timeout=timeout) as r:
        r.read()
        return r.status, time.monotonic() - start


def _log_text(log) -> str:
    log.flush()
    log.seek(0)
    return log.read()


def test_half_open_sockets_do_not_starve_a_fresh_request(lab):
    host, port, log = lab
    limit = _raise_own_file_limit(HALF_OPEN + 100)
    count = min(HALF_OPEN, limit - 100)     # the machine's hard limit, when it is lower
    if count <= LAB_FILES:
        pytest.skip(f"this process may open only {limit} files: too few to fill the lab's")
    sockets = []
    try:
        for k in range(count):
            s = socket.create_connection((host, port), timeout=10)
            if k % 2:                          # half a request line, never finished
                s.sendall(b"GET /api/scen")
            sockets.append(s)
        status, seconds = _get(host, port, "/", timeout=60)
        assert status == 200
        assert seconds < 10, f"a fresh request waited {seconds:.1f} s behind half-open sockets"
        status, _ = _get(host, port, "/api/scenes")
        assert status == 200
    finally:
        for s in sockets:
            s.close()
    status, _ = _get(host, port, "/api/scenes")
    assert status == 200
    text = _log_text(log)
    assert "EMFILE" not in text and "Too many open files" not in text, text[-3000:]
    assert "Traceback" not in text, text[-3000:]


def test_the_lab_raises_its_file_limit_to_the_hard_one():
    code = ("import resource; from renderlab.lab.connections import raise_file_limit; "
            "soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE); "
            "resource.setrlimit(resource.RLIMIT_NOFILE, (256, hard)); "
            "print(raise_file_limit(), *resource.getrlimit(resource.RLIMIT_NOFILE))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60, check=True)
    limit, soft, hard = map(int, r.stdout.split())
    assert soft == limit == (hard if hard != resource.RLIM_INFINITY else 1 << 16) > 256


def _post_head(length_header: str) -> bytes:
    return ("POST /api/render HTTP/1.1\r\nHost: 127.0.0.1\r\n"
            "Content-Type: application/json\r\n" + length_header + "\r\n").encode()


def _response(s: socket.socket, timeout: float) -> tuple[bytes, float]:
    """What the lab answers on ``s`` until it closes, and the seconds it took."""
    start = time.monotonic()
    s.settimeout(timeout)
    data = b""
    while True:
        try:
            chunk = s.recv(65536)
        except ConnectionResetError:
            break
        if not chunk:
            break
        data += chunk
    return data, time.monotonic() - start


def test_a_100_mb_post_is_refused_before_its_body_is_read(lab):
    host, port, log = lab
    with socket.create_connection((host, port), timeout=10) as s:
        s.sendall(_post_head(f"Content-Length: {100 << 20}\r\n") + b"{" + b" " * 4096)
        data, seconds = _response(s, timeout=30)
    assert data.startswith(b"HTTP/1.1 413 "), data[:200]
    assert seconds < 5, f"the refusal took {seconds:.1f} s"
    body = json.loads(data.split(b"\r\n\r\n", 1)[1])
    assert "more than the 1 MB the lab accepts" in body["error"]
    assert b"connection: close" in data.lower()


def test_a_chunked_body_is_read_up_to_the_limit_only(lab):
    host, port, log = lab
    chunk = b"x" * (64 << 10)
    with socket.create_connection((host, port), timeout=10) as s:
        s.sendall(_post_head("Transfer-Encoding: chunked\r\n"))
        for _ in range(17):                    # 1088 KB: just past 1 MB, never finished
            s.sendall(b"%x\r\n" % len(chunk) + chunk + b"\r\n")
        data, seconds = _response(s, timeout=30)
    assert data.startswith(b"HTTP/1.1 413 "), data[:200]
    assert seconds < 5
    assert "sent without a length" in json.loads(data.split(b"\r\n\r\n", 1)[1])["error"]
    status, _ = _get(host, port, "/api/scenes")        # and the lab serves on
    assert status == 200 and "Traceback" not in _log_text(log)


def test_a_slow_head_or_body_is_cut_off(lab):
    """Half a request line is closed after the head deadline; a body that stops coming is
    answered 408 after the body deadline (both 10 s)."""
    from renderlab.lab.body_limit import BODY_TIMEOUT
    from renderlab.lab.connections import HEADER_TIMEOUT

    host, port, log = lab
    start = time.monotonic()
    with socket.create_connection((host, port), timeout=10) as head, \
            socket.create_connection((host, port), timeout=10) as body:
        head.sendall(b"GET /api/scen")
        body.sendall(_post_head("Content-Length: 100\r\n") + b'{"scene": ')
        closed, _ = _response(head, timeout=HEADER_TIMEOUT + 20)
        head_seconds = time.monotonic() - start
        answer, _ = _response(body, timeout=BODY_TIMEOUT + 20)
        body_seconds = time.monotonic() - start
    assert closed == b"" and HEADER_TIMEOUT - 1 < head_seconds < HEADER_TIMEOUT + 10
    assert answer.startswith(b"HTTP/1.1 408 "), answer[:200]
    assert BODY_TIMEOUT - 1 < body_seconds < BODY_TIMEOUT + 10
    assert "not received within" in json.loads(answer.split(b"\r\n\r\n", 1)[1])["error"]


# --------------------------------------------------------------------------- superseded
def _api(host, port, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(f"http://{host}:{port}{path}", data=data,
                                     headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=30) as r:
        return json.loads(r.read())


def _until(what, check, timeout=120.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = check()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"still waiting for {what} after {timeout:.0f} s")


def test_a_superseded_job_is_stopped_and_the_next_starts_at_once(lab):
    host, port, log = lab
    _until("two warm job processes",
           lambda: _api(host, port, "/api/worker")["processes_ready"] == 2)
    big_side = "6144"                   # each of its 4 renders is a few seconds of kernels
    big = _api(host, port, "/api/render", {"scene": "scenes/overlap.yaml", "values": {
        "image.width": big_side, "image.height": big_side}})["job"]
    def rendering():
        state = _api(host, port, f"/api/job/{big}")
        if state["status"] == "failed":     # refused by the memory check on a small machine
            pytest.skip(f"the large job does not fit here: {state['error']}")
        return (state["stage"] or "").startswith("rendering")

    _until("the large job's render", rendering)
    asked = time.monotonic()
    small = _api(host, port, "/api/render", {"scene": "scenes/overlap.yaml", "values": {}})
    shown = _until("the small job's render", lambda: (lambda s: s if s["result"] or s[
        "status"] == "failed" else None)(_api(host, port, f"/api/job/{small['job']}")), 60)
    seconds = time.monotonic() - asked
    assert shown["error"] is None and shown["result"]["width"] == 24
    assert shown["started"] - shown["submitted"] < 10, "the small job waited to start"
    assert seconds < 30, f"the small job's render came {seconds:.1f} s after it was asked"
    state = _until("the small job", lambda: (lambda s: s if s["status"] in (
        "done", "failed") else None)(_api(host, port, f"/api/job/{small['job']}")), 120)
    assert state["status"] == "done" and state["result"]["explain"]["status"] == "done"
    old = _api(host, port, f"/api/job/{big}")
    assert old["status"] == "superseded" and old["result"] is None
    # the large job's process was killed, not left to finish: a new spare replaces it
    _until("a new spare", lambda: _api(host, port, "/api/worker")["processes_ready"] == 2)
    assert [p["job"] for p in _api(host, port, "/api/history")["points"]] == [small["job"]]
    assert "Traceback" not in _log_text(log)
