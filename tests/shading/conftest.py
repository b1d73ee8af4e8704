"""The shading tests' ``kit``: the shared helpers they use (:mod:`tests.helpers`), as one
namespace. Everything there is plain numpy, written without the shading package: tiny
meshes, cameras built with ``camera_from_config``, fragment buffers from brute-force ray
casting of the sample rays, and the course's illumination model evaluated directly with
explicit reflection / halfway vectors.
"""

from __future__ import annotations

import types

import pytest

from tests import helpers


@pytest.fixture(scope="session")
def kit():
    """The shared helpers the shading tests use, as one namespace."""
    h = helpers
    return types.SimpleNamespace(
        geometry=h.mesh, quad=h.quad_mesh, ortho_down=h.ortho_down, ortho_up=h.ortho_up,
        perspective=h.perspective_view, materials=h.make_materials, lights=h.make_lights,
        fragments=h.fragments, plane_hits=h.ground_hits, to_eye=h.to_eye,
        closed_form=h.closed_form, rel_err=h.rel_err)
