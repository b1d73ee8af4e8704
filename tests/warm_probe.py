"""The project's own work, run in one fresh process for ``tests/test_warm_after_venv.py``.

    python -m tests.warm_probe render OUT       every scene of configs/ (make render), the teapot
    python -m tests.warm_probe sweeps OUT       every sweep of configs/experiments/, compared
    python -m tests.warm_probe explain OUT      explain of configs/coloured-lights.yaml with
                                                every visibility method
    python -m tests.warm_probe lab OUT          one lab job (render and figures) on a config
    python -m tests.warm_probe batch OUT        a batch of two scenes and a sweep, 2 workers

Each exits 0 when every command it ran exited 0. With ``RENDERLAB_COMPILE_LOG`` set, the
process and the processes it starts log what numba compiled and loaded.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from tests.helpers import ROOT


def _cli(*argv) -> int:
    from renderlab.cli import main

    rc = main([str(a) for a in argv])
    if rc:
        print(f"renderlab {' '.join(map(str, argv))}: exit {rc}", file=sys.stderr)
    return rc


def render(out: Path) -> int:
    return _cli("render", *sorted((ROOT / "configs").glob("*.yaml")),
                ROOT / "configs" / "meshes" / "teapot.ply", "--out", out)


def sweeps(out: Path) -> int:
    rc = 0
    for path in sorted((ROOT / "configs" / "experiments").glob("*.yaml")):
        rc |= _cli("sweep", path, "--compare", "--root", ROOT / "references",
                   "--out", out / path.stem)
    return rc


def explain(out: Path) -> int:
    from renderlab.registry import VISIBILITY

    rc = 0
    for vis in VISIBILITY.names():
        rc |= _cli("explain", ROOT / "configs" / "coloured-lights.yaml",
                   f"render.visibility={vis}", "--out", out / vis)
    return rc


def lab(out: Path) -> int:
    from renderlab.lab.paths import SceneRoots
    from renderlab.lab.session import LabSession

    import os

    os.chdir(ROOT)                      # scene ids are paths from the lab's folder
    session = LabSession(SceneRoots([Path("configs")]), out, [], worker="processes",
                         reference_roots=[ROOT / "references"])
    try:
        job = session.submit("configs/spheres-shading.yaml", ["render.shading=gouraud"])
        end = time.monotonic() + 600
        while time.monotonic() < end:
            state = session.worker.state(job)
            if state["status"] in ("done", "failed", "superseded"):
                break
            time.sleep(0.05)
        print(state["status"], state.get("error", ""))
        return 0 if state["status"] == "done" else 1
    finally:
        session.worker.stop()


def batch(out: Path) -> int:
    return _cli("batch", ROOT / "configs" / "coloured-lights.yaml",
                ROOT / "configs" / "concave-torus.yaml",
                ROOT / "configs" / "experiments" / "shading-methods.yaml",
                "--jobs", "2", "--root", ROOT / "references", "--out", out)


if __name__ == "__main__":
    sys.exit(globals()[sys.argv[1]](Path(sys.argv[2])))
