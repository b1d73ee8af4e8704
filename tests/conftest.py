from pathlib import Path

import pytest

from tests.helpers import ROOT


@pytest.fixture
def root() -> Path:
    return ROOT
