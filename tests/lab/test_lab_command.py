"""``renderlab lab`` as a command: it prints its loopback URL, serves, and Ctrl-C stops it
with exit code 0; bad arguments are one line."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
import urllib.request

from renderlab.cli import main


def test_lab_serves_on_loopback_and_stops_on_ctrl_c(lab_dir):
    proc = subprocess.Popen([sys.executable, "-m", "renderlab", "lab", "--port", "0",
                             "image.width=24", "scenes", "--out", "out"],    # any order
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert "open http://127.0.0.1:" in line, (line, proc.stderr.read() if proc.poll() else "")
        url = line.split("open ", 1)[1].split()[0]
        for _ in range(100):                   # the event loop starts after the print
            try:
                with urllib.request.urlopen(url + "api/scenes", timeout=5) as r:
                    scenes = json.loads(r.read())["scenes"]
                break
            except OSError:
                time.sleep(0.05)
        assert "scenes/overlap.yaml" in scenes
        with urllib.request.urlopen(url + "api/form?scene=scenes/overlap.yaml", timeout=30) as r:
            widths = [c["value"] for c in json.loads(r.read())["controls"]
                      if c["path"] == "image.width"]
        assert widths == ["24"]                # the command line's override
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "renderlab lab: stopped" in out and "Traceback" not in err


def test_bad_arguments_are_one_line(lab_dir, capsys):
    assert main(["lab", "missing-folder", "--port", "0"]) == 1
    assert capsys.readouterr().err.strip() == \
        "renderlab: error: missing-folder: no such scene file or folder"
    assert main(["lab", "scenes", "--port", "70000"]) == 1
    assert "--port 70000: expected 0 (any free port) to 65535" in capsys.readouterr().err
