"""Writing a render's files: image.png, image.exr, run.json."""

from __future__ import annotations

import json
import time
from pathlib import Path

from renderlab.io.atomic import write_text_atomic
from renderlab.io.images import write_exr, write_png
from renderlab.io.record import run_record

__all__ = ["write_outputs"]


def write_outputs(result, out_dir) -> dict:
    """Write the formats the scene asks for, then run.json; returns {format: path}."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    t0 = time.perf_counter()
    if "png" in result.plan.formats:
        write_png(out_dir / "image.png", result.image)
        written["png"] = str(out_dir / "image.png")
    if "exr" in result.plan.formats:
        write_exr(out_dir / "image.exr", result.image, result.depth)
        written["exr"] = str(out_dir / "image.exr")
    result.timings["write"] = time.perf_counter() - t0
    record = run_record(result, written)
    write_text_atomic(out_dir / "run.json", json.dumps(record, indent=2) + "\n")
    written["run"] = str(out_dir / "run.json")
    return written
