"""One owner per output folder: a batch or a sweep holds its ``--out`` while it writes.

The owner holds an exclusive ``flock`` on ``<folder>/.renderlab.lock``, a file naming its
pid and command line. A second batch, sweep or render into the same folder, into a folder
below one that is held, or into a folder that contains a held one, is refused at once with
one line naming the folder and the holder (refusal rather than waiting: two runs meaning
to write one folder is a mistake to fix, not a queue).

The rule for nested folders: a holder first takes its own lock, then looks for a held
``.renderlab.lock`` in every folder above its folder and in the folders below it (a walk
of at most :data:`MAX_WALK` folders, symbolic links not followed, so a huge tree costs a
bounded time and is checked only that far); finding one, it lets its own lock go and is
refused. Taking before looking means two runs starting at once into nested folders cannot
both miss each other: the later one to look sees the other (at worst both are refused).

The kernel drops a ``flock`` when its process dies, so the lock of a killed run is simply
taken over; the holder removes the file when it is done (after checking, when taking it,
that the file it locked is still the one at the path, so a removal racing a new owner
never leaves two). A folder where no lock file can be made (read-only) is not locked:
writing there fails anyway, with its own message.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import sys
import time
from pathlib import Path

from renderlab.errors import RenderlabError

__all__ = ["hold_folder", "LOCK_NAME", "FolderInUse", "MAX_WALK"]

LOCK_NAME = ".renderlab.lock"
#: Folders below a folder being taken that are looked at for a held lock, at most.
MAX_WALK = 10_000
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


def _is_held(lock: Path) -> bool:
    """Another open of ``lock`` holds its ``flock`` (a leftover of a dead run does not)."""
    try:
        fd = os.open(lock, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        os.close(fd)
    return False


def _check_parents(folder: Path, real: Path) -> None:
    """Refuse when a folder above ``real`` (``folder`` as given) is held by another
    process."""
    for parent in real.parents:
        lock = parent / LOCK_NAME
        if str(parent) not in _HELD and lock.is_file() and _is_held(lock):
            raise _refuse(folder, parent, lock)


def _check_children(folder: Path, real: Path) -> None:
    """Refuse when a folder below ``real`` is held by another process (the first
    :data:`MAX_WALK` folders, breadth first, links not followed)."""
    todo, seen = [real], 0
    while todo and seen < MAX_WALK:
        here = todo.pop(0)
        seen += 1
        try:
            entries = list(os.scandir(here))
        except OSError:
            continue
        for e in entries:
            try:
                if not e.is_dir(follow_symlinks=False):
                    continue
            except OSError:
                continue
            below = Path(e.path)
            lock = below / LOCK_NAME
            if str(below) not in _HELD and lock.is_file() and _is_held(lock):
                raise FolderInUse(f"{folder}/: contains {below}/, in use by "
                                  f"{_holder(lock)}; wait until it finishes, or write into "
                                  f"another --out folder")
            todo.append(below)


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
    lock = real / LOCK_NAME
    fd = _acquire(folder, lock)
    try:                                 # taken first, then looked around (module doc)
        _check_parents(folder, real)
        _check_children(folder, real)
    except FolderInUse:
        if fd is not None:
            _release(fd, lock)
        raise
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
        _release(fd, lock)


def _release(fd: int, lock: Path) -> None:
    try:
        os.unlink(lock)                  # still holding it: no one else has this file
    except OSError:
        pass
    os.close(fd)
