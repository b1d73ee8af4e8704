"""Atomic file writes: an output file is either complete or absent, and so is a render.

Every file is written to a temporary beside its target (same folder, so the final rename
is atomic), given the permissions a plain ``open`` would give (``0o666 & ~umask``:
``mkstemp`` alone makes them 0600), and only then renamed onto its name. :class:`FileSet`
does this for several files at once: a render's files are all written, then all renamed;
on any error every temporary is removed and the files of the earlier run stay as they
were. Every byte a FileSet writes goes through :func:`_fdopen` (tests patch it to
simulate a full disk).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import tempfile
from pathlib import Path

__all__ = ["atomic_path", "atomic_file", "write_text_atomic", "FileSet", "current_umask",
           "TMP_MARK"]

#: Every temporary's name holds this, ``.<target name>.rl-tmp-XXXXXXXX<suffix>``: the only
#: hidden files renderlab removes on its own (those of an interrupted run).
TMP_MARK = ".rl-tmp-"
_TMP_NAME = re.compile(r"^\.(?P<target>.+)" + re.escape(TMP_MARK) + r"[A-Za-z0-9_]+(\.\w+)?$")


def current_umask() -> int:
    """The process's umask, read without changing it (Linux), else by setting it back."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fdopen(fd: int):
    """The binary file object every byte of a FileSet is written through."""
    return os.fdopen(fd, "wb")


def _temp(path: Path, suffix: str | None = None) -> tuple[int, Path]:
    """A new temporary beside ``path`` (mode 0600 until published), and its open fd."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}{TMP_MARK}", suffix=suffix or path.suffix,
                               dir=path.parent)
    return fd, Path(tmp)


def _unlink_quietly(path) -> None:
    with contextlib.suppress(OSError):
        os.unlink(path)


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    The temporary keeps ``path``'s suffix (or ``suffix``) so writers that pick a format from
    the file name still work. The file gets ``0o666 & ~umask``, as ``open`` would give it.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _temp(path, suffix)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    except BaseException:
        _unlink_quietly(tmp)
        raise


@contextlib.contextmanager
def atomic_file(path):
    """Yield a binary file object; what is written replaces ``path`` only when complete."""
    path = Path(path)
    with FileSet(path.parent) as files:
        with files.open(path.name) as fh:
            yield fh
        files.commit()


def write_text_atomic(path, text: str) -> None:
    with atomic_file(path) as fh:
        fh.write(text.encode("utf-8"))


class FileSet:
    """Several files of one folder written as one: all of them, or none.

    ::

        with FileSet(folder) as files:
            with files.open("image.png") as fh:
                ...                     # write into fh: a temporary beside the target
            files.commit(remove=["image.exr"])   # rename all; drop what is not made now

    Leaving the block without :meth:`commit` (on an exception) removes every temporary, and
    the folders the set created if they are left empty: the files already in the folder
    stay as they were. ``commit`` publishes the temporaries (mode ``0o666 & ~umask``),
    renames them onto their names in the order opened (open a manifest last), then removes
    the files named in ``remove`` that this set did not make (regular files and symlinks
    only, never folders) and stale temporaries of those names from interrupted runs.

    Attributes
    ----------
    folder : Path
    bytes_written : int
        What the closed temporaries hold (for a message about a full disk).
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self.bytes_written = 0
        self._temps: list[tuple[str, Path]] = []
        self._created: list[Path] = []
        self._done = False

    def __enter__(self):
        p = self.folder
        while not os.path.lexists(p) and p != p.parent:
            self._created.append(p)       # innermost first
            p = p.parent
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except BaseException:
            self.abort()                  # the parents it did make
            raise
        return self

    def __exit__(self, exc_type, exc, tb):
        if not self._done:
            self.abort()
        return False

    def _new(self, name: str) -> tuple[int, Path]:
        if name in ("", ".", "..") or Path(name).name != name:
            raise ValueError(f"not a plain file name: {name!r}")
        fd, tmp = _temp(self.folder / name)
        self._temps.append((name, tmp))
        return fd, tmp

    @contextlib.contextmanager
    def open(self, name: str):
        """A binary file object writing the temporary of ``folder/name``."""
        fd, tmp = self._new(name)
        fh = _fdopen(fd)
        try:
            yield fh
        finally:
            try:
                fh.close()                # flushes: a full disk may only show here
            finally:
                with contextlib.suppress(OSError):
                    self.bytes_written += tmp.stat().st_size

    def path(self, name: str) -> Path:
        """The temporary of ``folder/name`` as a path, for writers that need one."""
        fd, tmp = self._new(name)
        os.close(fd)
        return tmp

    def commit(self, remove=()) -> None:
        """Rename every temporary onto its name, then remove the ``remove`` names."""
        for name, _ in self._temps:      # a folder in the way: fail before renaming any
            target = self.folder / name
            if target.is_dir() and not target.is_symlink():
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(target))
        mode = 0o666 & ~current_umask()
        for _, tmp in self._temps:
            os.chmod(tmp, mode)
        for name, tmp in self._temps:
            os.replace(tmp, self.folder / name)
        self._done = True
        made = {name for name, _ in self._temps}
        for name in set(remove) - made:
            target = self.folder / name
            if target.is_symlink() or target.is_file():
                _unlink_quietly(target)
        self._remove_stale_temporaries(made | set(remove))

    def abort(self) -> None:
        """Remove every temporary, and the folders this set created if left empty."""
        for _, tmp in self._temps:
            _unlink_quietly(tmp)
        self._temps.clear()
        self._done = True
        for folder in self._created:
            try:
                folder.rmdir()
            except OSError:
                break

    def _remove_stale_temporaries(self, names) -> None:
        try:
            entries = list(os.scandir(self.folder))
        except OSError:
            return
        for entry in entries:
            m = _TMP_NAME.match(entry.name)
            if m and m.group("target") in names and entry.is_file(follow_symlinks=False):
                _unlink_quietly(entry.path)
