"""A command imports only what it uses: ``--help`` and ``validate`` none of colour-science,
Mitsuba, matplotlib, Starlette or Dask, and a plain RGB render none of them either; a CMYK
render does import colour-science (the check sees it where it is used, and colour-science's
package import brings matplotlib with it).

Each command runs as ``python -m renderlab ...`` would, in a fresh process, and the process
prints the heavy libraries in its ``sys.modules`` when the command has returned.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.helpers import ROOT

#: Libraries no command loads unless it needs them, by their top-level module.
HEAVY = ("colour", "mitsuba", "drjit", "matplotlib", "starlette", "uvicorn", "dask",
         "distributed", "scipy", "numba", "pydantic", "numpy", "PIL", "OpenEXR", "jinja2")
#: What a command needs neither for its help nor for checking a scene.
NEVER = {"colour", "mitsuba", "drjit", "matplotlib", "starlette", "uvicorn", "dask",
         "distributed", "jinja2"}

_CHILD = r"""
import contextlib, io, json, runpy, sys
heavy, code = json.loads(sys.argv[2]), None
sys.argv = ["renderlab", *json.loads(sys.argv[1])]
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    try:
        runpy.run_module("renderlab", run_name="__main__", alter_sys=True)
    except SystemExit as exc:
        code = exc.code
print(json.dumps({"code": code, "loaded": sorted(m for m in heavy if m in sys.modules),
                  "renderlab": sorted(m for m in sys.modules if m.startswith("renderlab."))}))
"""


def _loaded(*args) -> dict:
    """The exit code, the ``HEAVY`` modules and the renderlab modules a fresh
    ``python -m renderlab ARGS`` process holds when the command has returned."""
    done = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(list(args)),
                           json.dumps(HEAVY)], cwd=ROOT, env=dict(os.environ),
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


_SUBCOMMANDS = ("validate", "reference", "compare", "sweep", "batch", "report", "lab",
                "color")


@pytest.mark.parametrize("args", [("--help",), *((c, "--help") for c in _SUBCOMMANDS)],
                         ids=lambda a: " ".join(a))
def test_help_imports_no_library(args):
    """The parser and its help text need argparse: not numpy, numba, the schema or any
    method's module."""
    got = _loaded(*args)
    assert got["code"] == 0
    assert got["loaded"] == []
    assert not any(m.startswith(("renderlab.registry", "renderlab.raster",
                                 "renderlab.shading", "renderlab.config"))
                   for m in got["renderlab"]), got["renderlab"]


@pytest.mark.parametrize("command", ["render", "explain"])
def test_help_that_lists_methods_still_skips_the_heavy_libraries(command):
    """``render --help`` and ``explain --help`` read the method registries (their lists of
    methods and figures), and nothing of colour, Mitsuba, matplotlib or the web stack."""
    got = _loaded(command, "--help")
    assert got["code"] == 0
    assert "renderlab.registry" in got["renderlab"]
    assert not NEVER & set(got["loaded"]), got["loaded"]


def test_validate_imports_neither_colour_mitsuba_matplotlib_nor_starlette():
    got = _loaded("validate", "configs/depth-buffer-s1-s2.yaml", "configs/cmyk-print.yaml",
                  "configs/experiments/shading-methods.yaml")
    assert got["code"] == 0
    assert not NEVER & set(got["loaded"]), got["loaded"]
    # nor the image writers: checking a scene writes nothing
    assert not {"PIL", "OpenEXR"} & set(got["loaded"]), got["loaded"]
    assert "renderlab.io.images" not in got["renderlab"]


def test_rgb_render_imports_no_colour_and_a_cmyk_render_does(tmp_path):
    tiny = ("image.width=32", "image.height=24")
    rgb = _loaded("render", "configs/depth-buffer-s1-s2.yaml", *tiny, "--out",
                  str(tmp_path / "rgb"))
    assert rgb["code"] == 0 and (tmp_path / "rgb" / "image.png").is_file()
    assert not NEVER & set(rgb["loaded"]), rgb["loaded"]

    cmyk = _loaded("render", "configs/cmyk-print.yaml", *tiny, "--out",
                   str(tmp_path / "cmyk"))
    assert cmyk["code"] == 0 and (tmp_path / "cmyk" / "image.tif").is_file()
    assert "colour" in cmyk["loaded"]
    # colour-science's own package import brings matplotlib; nothing brings the rest
    assert not (NEVER - {"colour", "matplotlib"}) & set(cmyk["loaded"]), cmyk["loaded"]
