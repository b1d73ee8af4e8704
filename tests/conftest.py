import os
import shutil
import tempfile
from pathlib import Path

import pytest

from tests.helpers import ROOT, STRESS

_GEOMETRY_CACHE: list = []


def pytest_configure(config):
    """The suite's geometry disk cache is a temporary folder, never ``~/.cache``: set
    before any test (and the CLI subprocesses the tests start inherit it); removed at
    the end. The in-process memory cache stays on (it is part of what is tested)."""
    if "RENDERLAB_GEOMETRY_CACHE_DIR" not in os.environ:
        folder = tempfile.mkdtemp(prefix="renderlab-test-geometry-")
        _GEOMETRY_CACHE.append(folder)
        os.environ["RENDERLAB_GEOMETRY_CACHE_DIR"] = folder


def pytest_collection_modifyitems(config, items):
    """``make test`` skips the large cases (``@pytest.mark.slow``); ``make stress`` runs them."""
    if STRESS:
        return
    skip = pytest.mark.skip(reason="a large case: make stress runs it")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


def pytest_unconfigure(config):
    for folder in _GEOMETRY_CACHE:
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop("RENDERLAB_GEOMETRY_CACHE_DIR", None)


@pytest.fixture
def root() -> Path:
    return ROOT
