"""NUMBA_NUM_THREADS and NUMBA_THREADING_LAYER set to values numba cannot run with are one
line each at start-up (the variable, the value, what is valid), exit 2; never a
traceback, a segfault or a silent fallback. Good values still run."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from renderlab._environment import THREADING_LAYERS, environment_problems, max_threads
from tests.helpers import ROOT


def _run(env_extra, *args):
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_NUM_THREADS", "NUMBA_THREADING_LAYER")}
    env.update(env_extra, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "renderlab", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("value,says", [
    ("0", "expected a whole number from 1 to"),
    ("-3", "expected a whole number from 1 to"),
    ("100000", "expected a whole number from 1 to"),
    ("abc", "not a whole number"),
    ("", "not a whole number"),
    ("2.5", "not a whole number"),
])
def test_a_bad_thread_count_is_one_line_and_exit_2(value, says):
    run = _run({"NUMBA_NUM_THREADS": value}, "render", "configs/spheres-shading.yaml",
               "--print-scene")
    assert run.returncode == 2, (run.returncode, run.stderr[-500:])
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith(f"renderlab: error: NUMBA_NUM_THREADS={value!r}: ")
    assert says in lines[0] and f"to {max_threads()}" in lines[0]
    assert run.stdout == ""


def test_an_unknown_threading_layer_is_one_line_naming_the_valid_ones():
    run = _run({"NUMBA_THREADING_LAYER": "nonexistent"}, "validate",
               "configs/spheres-shading.yaml")
    assert run.returncode == 2
    (line,) = run.stderr.strip().splitlines()
    assert line.startswith("renderlab: error: NUMBA_THREADING_LAYER='nonexistent': ")
    assert all(name in line for name in THREADING_LAYERS)


def test_both_bad_are_two_lines():
    run = _run({"NUMBA_NUM_THREADS": "0", "NUMBA_THREADING_LAYER": "nope"}, "validate",
               "configs/spheres-shading.yaml")
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 2 and "NUMBA_NUM_THREADS='0'" in lines[0]
    assert "NUMBA_THREADING_LAYER='nope'" in lines[1]


def test_good_values_render():
    run = _run({"NUMBA_NUM_THREADS": "1", "NUMBA_THREADING_LAYER": "workqueue"}, "validate",
               "configs/spheres-shading.yaml")
    assert run.returncode == 0, run.stderr


def test_the_checks_as_a_function():
    assert environment_problems({}) == []
    assert environment_problems({"NUMBA_NUM_THREADS": str(max_threads())}) == []
    assert environment_problems({"NUMBA_NUM_THREADS": str(max_threads() + 1)})
    assert environment_problems({"NUMBA_THREADING_LAYER": "Default"}) == []
