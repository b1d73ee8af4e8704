"""The folders the report may read images from: its own output folder, the folders of
results it was given, and the reference root.

A path a report reads an image from comes from a file (``metrics.json``'s
``reference.path``) or is a file in a results folder that may be a symbolic link; either
may point anywhere. :class:`ImageRoots` says whether a path, after symbolic links and
``..`` are resolved, is inside one of the folders; the page withholds any image that is
not (:data:`WITHHELD`), and nothing of it is read or copied.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["ImageRoots", "WITHHELD"]

#: What the page says in place of an image from outside the folders.
WITHHELD = "image withheld: outside the report and reference folders"


class ImageRoots:
    """The folders images may come from.

    Parameters
    ----------
    folders : iterable of str or Path
        Each resolved now (a folder that does not exist yet counts by its resolved name).
    """

    def __init__(self, folders):
        self.folders = tuple(dict.fromkeys(Path(os.path.abspath(f)).resolve()
                                           for f in folders))

    def inside(self, path) -> bool:
        """True when ``path``, resolved, is one of the folders or below one."""
        try:
            real = Path(os.path.abspath(path)).resolve()
        except (OSError, RuntimeError, ValueError):   # a symlink loop, a NUL in the name
            return False
        return any(real.is_relative_to(f) for f in self.folders)

    def folder_inside(self, path) -> bool:
        """True when the folder ``path`` and every entry in it (a link in it may point
        out) are inside: what a reference folder must be before any of it is read."""
        if not self.inside(path):
            return False
        try:
            entries = list(Path(path).iterdir()) if Path(path).is_dir() else []
        except OSError:
            return True             # unreadable: loading it fails on its own terms
        return all(self.inside(e) for e in entries)
