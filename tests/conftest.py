import os
import shutil
import tempfile
from pathlib import Path

import pytest

from tests.helpers import ROOT

_GEOMETRY_CACHE: list = []


def pytest_configure(config):
    """The suite's geometry disk cache is a temporary folder, never ``~/.cache``: set
    before any test (and the CLI subprocesses the tests start inherit it); removed at
    the end. The in-process memory cache stays on (it is part of what is tested)."""
    if "RENDERLAB_GEOMETRY_CACHE_DIR" not in os.environ:
        folder = tempfile.mkdtemp(prefix="renderlab-test-geometry-")
        _GEOMETRY_CACHE.append(folder)
        os.environ["RENDERLAB_GEOMETRY_CACHE_DIR"] = folder


def pytest_unconfigure(config):
    for folder in _GEOMETRY_CACHE:
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop("RENDERLAB_GEOMETRY_CACHE_DIR", None)


@pytest.fixture
def root() -> Path:
    return ROOT
