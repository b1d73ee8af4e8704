"""One owner per output folder: a batch or a sweep holds its ``--out`` while it writes.

The owner holds an exclusive ``flock`` on ``<folder>/.renderlab.lock``, a file naming its
pid and command line. A second batch or sweep into the same folder, or into a folder
below one that is held, is refused at once with one line naming the folder and the
holder (refusal rather than waiting: two runs meaning to write one folder is a mistake to
fix, not a queue). The kernel drops a ``flock`` when its process dies, so the lock of a
killed run is simply taken over; the holder removes the file when it is done (after
checking, when taking it, that the file it locked is still the one at the path, so a
removal racing a new owner never leaves two). A folder where no lock file can be made
(read-only) is not locked: writing there fails anyway, with its own message.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import sys
import time
from pathlib import Path

from renderlab.errors import RenderlabError

__all__ = ["hold_folder", "LOCK_NAME", "FolderInUse"]

LOCK_NAME = ".renderlab.lock"
_HELD: set = set()          # real paths this process holds (re-entrant within it)


class FolderInUse(RenderlabError):
    """Another live process holds the folder (or one above it)."""


def _holder(path: Path) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        text = ""
    pid, _, rest = text.partition(" ")
    if not pid.isdigit():
        return "another renderlab process"
    return f"renderlab pid {pid}" + (f" ({rest})" if rest else "")


def _refuse(folder: Path, held: Path, lock: Path) -> FolderInUse:
    where = "" if held == folder else f" (inside {held}/, which is held)"
    return FolderInUse(f"{folder}/: in use by {_holder(lock)}{where}; wait until it "
                       f"finishes, or write into another --out folder")


def _check_parents(folder: Path) -> None:
    """Refuse when a folder above ``folder`` is held by another process."""
    for parent in folder.parents:
        lock = parent / LOCK_NAME
        if str(parent) in _HELD or not lock.is_file():
            continue
        try:
            fd = os.open(lock, os.O_RDONLY)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            raise _refuse(folder, parent, lock) from None
        finally:
            os.close(fd)


def _acquire(folder: Path, lock: Path):
    """The open, locked descriptor of ``lock``; None when it cannot be made."""
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError:
            return None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise _refuse(folder, folder, lock) from None
        except OSError:                 # a file system without flock: not locked
            os.close(fd)
            return None
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)                    # removed by its last owner meanwhile: again


@contextlib.contextmanager
def hold_folder(folder):
    """Hold ``folder`` (made if missing) for the enclosed writes.

    Folders it made that are empty when the writes are done (nothing was written: a
    refusal, a full disk) are removed again, so a failed run leaves nothing behind.

    Parameters
    ----------
    folder : str or Path

    Raises
    ------
    FolderInUse
        Another live process holds ``folder`` or a folder above it.
    """
    folder = Path(folder)
    made = [p for p in (folder, *folder.parents) if not p.exists()]   # deepest first
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        yield                            # the writes will say why they cannot
        return
    try:
        with _held(folder):
            yield
    finally:
        for p in made:
            try:
                p.rmdir()                # only an empty folder goes
            except OSError:
                break


@contextlib.contextmanager
def _held(folder: Path):
    """The lock of an existing ``folder`` for the enclosed block (see :func:`hold_folder`)."""
    real = Path(os.path.realpath(folder))
    if str(real) in _HELD:
        yield
        return
    _check_parents(real)
    lock = real / LOCK_NAME
    fd = _acquire(folder, lock)
    if fd is None:
        yield
        return
    command = " ".join(["renderlab", *sys.argv[1:]]) if sys.argv else "renderlab"
    try:                                 # the holder's name is a courtesy: on a full disk
        os.ftruncate(fd, 0)              # the lock holds without it
        os.write(fd, f"{os.getpid()} {command[:200]} since "
                     f"{time.strftime('%H:%M:%S')}\n".encode("utf-8", "replace"))
    except OSError:
        pass
    _HELD.add(str(real))
    try:
        yield
    finally:
        _HELD.discard(str(real))
        try:
            os.unlink(lock)              # still holding it: no one else has this file
        except OSError:
            pass
        os.close(fd)
