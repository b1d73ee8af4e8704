"""Writing a render's files: image.png, image.exr, image.tif and its ink separations,
run.json; and the folder they go to.

A render is written all or nothing (:class:`renderlab.io.atomic.FileSet`): every file to a
temporary in the target folder, then all renamed, run.json last. A failed write (a full
disk, a folder that cannot be written, a read-only file system) removes every temporary,
leaves the earlier run's files as they were and raises :class:`OutputError`, one line.
After the renames, the files an earlier run listed in its run.json that this run does not
make are removed, so the folder holds what run.json lists. Only :data:`OWN_OUTPUTS` names
are ever removed, and only when the earlier run.json (renderlab's) lists them: a user's own
``image.png`` in a folder renderlab has not written is never touched.
"""

from __future__ import annotations

import errno
import json
import re
import shutil
import time
from pathlib import Path

from renderlab.color.cmyk import INKS, image_inks, inks_uint8
from renderlab.errors import RenderlabError
from renderlab.io.atomic import FileSet
from renderlab.io.images import write_exr, write_gray_png, write_png, write_tiff_cmyk
from renderlab.io.record import run_record

__all__ = ["write_outputs", "output_folder_name", "OutputError", "OWN_OUTPUTS",
           "write_error_message"]

#: The file names a render writes: the only ones renderlab removes from a render folder.
OWN_OUTPUTS = ("image.png", "image.exr", "image.tif",
               *(f"ink_{ink}.png" for ink in INKS), "run.json")

#: Upper bounds of each format's size in bytes per pixel (uncompressed), for messages.
_FILE_BYTES = {"png": 3, "exr": 16, "tiff_cmyk": 4 + len(INKS)}
#: Pixels converted to inks at a time (a band of whole rows; its float64 temporaries take
#: about 150 bytes a pixel, some 40 MB).
_INK_BAND_PIXELS = 1 << 18


class OutputError(RenderlabError):
    """The render's files could not be written (nothing of the render is left behind)."""


def output_folder_name(name: str, fallback: str = "scene") -> str:
    """A scene name made a single folder name, always inside ``--out``.

    Path separators (``/`` and ``\\``) and the parts they separate that are only dots
    (``..``) are removed, the remaining parts joined with ``_``; control characters and
    ``:`` (a Windows drive) go too, and leading dots (hidden folders). ``../../x`` is ``x``,
    ``/etc/x`` is ``etc_x``; an empty result is ``fallback``. At most 120 bytes.
    """
    name = re.sub(r"[\x00-\x1f\x7f:]", "", str(name))
    parts = [p.strip() for p in re.split(r"[/\\]+", name)]
    parts = [p for p in parts if p and set(p) != {"."}]
    folder = "_".join(parts).lstrip(".").strip()
    raw = folder.encode("utf-8")[:120]
    folder = raw.decode("utf-8", errors="ignore").strip()
    return folder or fallback


def write_error_message(out_dir, exc: OSError, needed: int | None = None) -> str:
    """One line for an OSError writing into ``out_dir``: the folder, the reason, the fix."""
    where = f"{out_dir}/"
    reason = exc.strerror or str(exc)
    code = exc.errno
    if code in (errno.ENOSPC, errno.EDQUOT):
        free = _free_bytes(out_dir)
        sizes = []
        if needed:
            sizes.append(f"the files need up to {_mb(needed)}")
        if free is not None:
            sizes.append(f"{_mb(free)} free there")
        size = f" ({', '.join(sizes)})" if sizes else ""
        return (f"cannot write into {where}: {reason}{size}; free space or choose another "
                f"--out folder")
    if code in (errno.EACCES, errno.EPERM):
        return (f"cannot write into {where}: {reason}; choose a folder you may write with --out, "
                f"or fix its permissions")
    if code in (errno.EEXIST, errno.ENOTDIR):
        return (f"cannot write into {where}: {exc.filename or out_dir} is a file, not a folder; "
                f"choose another --out folder")
    return f"cannot write into {where}: {reason}; choose another --out folder"


def _mb(n: int) -> str:
    return f"{n / 1e6:.1f} MB" if n < 1e9 else f"{n / 1e9:.2f} GB"


def _free_bytes(folder) -> int | None:
    p = Path(folder)
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return shutil.disk_usage(p).free
    except OSError:
        return None


def _earlier_outputs(out_dir: Path) -> set:
    """The :data:`OWN_OUTPUTS` names the run.json already in ``out_dir`` lists (if it is
    renderlab's: it has ``outputs`` and ``versions.renderlab``)."""
    try:
        record = json.loads((out_dir / "run.json").read_text(encoding="utf-8"))
        listed = record["outputs"].values() if "renderlab" in record["versions"] else ()
        names = {Path(str(p)).name for p in listed}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return set()
    return names & set(OWN_OUTPUTS)


def _needed_bytes(result) -> int:
    h, w = result.image.shape[:2]
    return h * w * sum(_FILE_BYTES.get(f, 0) for f in result.plan.formats) + (1 << 16)


def write_outputs(result, out_dir, timing=None) -> dict:
    """Write the formats the scene asks for, then run.json, all or nothing; returns
    {format: path} (``tiff_cmyk`` also adds ``ink_c`` ... ``ink_k``, its separations).

    ``timing`` (:class:`renderlab.timing.RenderTiming`), when the render was measured warm
    and repeated, goes into run.json's ``timing`` beside the time writing took.

    Raises
    ------
    OutputError
        A file could not be written (full disk, no permission, read-only): one line naming
        the folder; no file of this render is left, the earlier run's files are unchanged.
    """
    out_dir = Path(out_dir)
    earlier = _earlier_outputs(out_dir)
    formats = result.plan.formats
    written = {}
    files = FileSet(out_dir)
    try:
        with files:
            t0 = time.perf_counter()
            if "png" in formats:
                with files.open("image.png") as fh:
                    write_png(fh, result.image)
                written["png"] = str(out_dir / "image.png")
            if "exr" in formats:
                with files.open("image.exr") as fh:
                    write_exr(fh, result.image, result.depth)
                written["exr"] = str(out_dir / "image.exr")
            if "tiff_cmyk" in formats:
                inks = _image_inks_uint8(result.image)
                with files.open("image.tif") as fh:
                    write_tiff_cmyk(fh, inks)
                written["tiff_cmyk"] = str(out_dir / "image.tif")
                for k, ink in enumerate(INKS):  # ink as darkness on white paper
                    with files.open(f"ink_{ink}.png") as fh:
                        write_gray_png(fh, 255 - inks[..., k])
                    written[f"ink_{ink}"] = str(out_dir / f"ink_{ink}.png")
                del inks
            # the Result stays as render() returned it: the write time goes only into run.json
            record = run_record(result, written, write_s=time.perf_counter() - t0,
                                    timing=timing)
            with files.open("run.json") as fh:
                fh.write((json.dumps(record, indent=2) + "\n").encode("utf-8"))
            names = {Path(p).name for p in written.values()} | {"run.json"}
            files.commit(remove=earlier - names)
    except OSError as exc:
        raise OutputError(write_error_message(out_dir, exc, _needed_bytes(result))) from None
    written["run"] = str(out_dir / "run.json")
    return written


def _image_inks_uint8(image):
    """(H, W, 4) uint8 inks of the image, converted in bands of rows (identical values:
    the conversion is per pixel; its float64 temporaries stay a band's size)."""
    import numpy as np

    h, w = image.shape[:2]
    band = max(1, _INK_BAND_PIXELS // max(1, w))
    out = np.empty((h, w, len(INKS)), np.uint8)
    for r in range(0, h, band):
        out[r:r + band] = inks_uint8(image_inks(image[r:r + band]))
    return out
