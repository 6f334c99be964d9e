"""Atomic writes: a file appears whole under its final name, or not at all.

Every output goes to a temporary file in the destination folder, is flushed and
fsync'ed, then renamed over the final name (``os.replace`` is atomic on POSIX).
An interrupted run (SIGINT, SIGKILL) leaves at most a ``.tmp-*`` file that no stage
and no DVC output path matches. Only a regular file (or a symbolic link, which the rename
replaces without writing through it) is ever replaced: a directory, device, FIFO or socket at
the target is refused with :class:`OutputError`. A stage holds its output folder
(:func:`folder_lock`) while it reads and writes it, so two processes never interleave their
files in one folder.
"""
import contextlib
import fcntl
import json
import os
import stat
import tempfile
import threading
from pathlib import Path

import numpy as np

class OutputError(OSError):
    """An output that cannot be written where it was asked for; one line with the fix."""


def _kind(mode):
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def check_target(path):
    """Raise :class:`OutputError` unless ``path`` is absent, a regular file or a symbolic link."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OutputError(f"{path}: cannot be written ({exc.strerror or exc}); choose another output path") from None
    if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
        raise OutputError(f"{path}: is {_kind(mode)}, not a file; give the path of a file to write")


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success, rename it to ``path``.

    Raises
    ------
    OutputError
        When ``path`` is a directory, device, FIFO or socket (:func:`check_target`).
    """
    path = Path(path)
    check_target(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".tmp-{path.name}-")
    except OSError as exc:
        raise OutputError(f"{path}: cannot be written ({exc.strerror or exc}); choose a folder you can write "
                          "to") from None
    os.close(fd)
    umask = os.umask(0o022)  # read the process's umask (set back at once)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # as an ordinary open() would create it, not mkstemp's 0600
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):  # a full disk, a quota, a lost mount
            raise OutputError(f"{path}: cannot be written ({exc.strerror or exc}); the previous file is kept; "
                              "free space or choose another output folder") from None
        raise


#: The lock file a writer holds in its folder (a ``.tmp-`` name: no output, no DVC path, and
#: removed on release, so a folder that a later stage reads as a whole does not change).
LOCK_NAME = ".tmp-lock"

_held = threading.local()


@contextlib.contextmanager
def folder_lock(folder):
    """Hold ``folder`` for this thread's writes; refuse it while another process holds it.

    An exclusive ``flock`` on ``folder/.tmp-lock`` (the holder's pid inside), released by the
    kernel when the holder dies, however. Re-entrant within a thread (a caller holding the folder
    may run a stage that takes it again). A folder that does not exist yet is not locked: the
    stage that creates it takes the lock once it has.

    Raises
    ------
    OutputError
        When another process holds the folder: one line naming it, its pid and the fix.
    """
    key = os.path.realpath(folder)
    held = getattr(_held, "folders", None)
    if held is None:
        held = _held.folders = set()
    if key in held or not os.path.isdir(key):
        yield
        return
    path = os.path.join(key, LOCK_NAME)
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(f"{folder}: cannot be locked for writing ({exc.strerror or exc}); choose a folder "
                              "you can write to") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode(errors="replace").strip()
            os.close(fd)
            raise OutputError(f"{folder}: another euler-disk process (pid {holder or '?'}) is writing this folder; "
                              "wait for it to finish, or use another output folder") from None
        try:
            if os.stat(path).st_ino == os.fstat(fd).st_ino:
                break
        except FileNotFoundError:
            pass
        os.close(fd)  # the previous holder removed the file as we locked it: lock the new one
    try:
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())  # for the message of a process refused; best effort
    except OSError:
        pass
    held.add(key)
    try:
        yield
    finally:
        held.discard(key)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)  # while still held: a waiter that opened it sees it is gone and retries
        os.close(fd)


def read_json(path):
    """Parsed JSON at ``path``, or None when it is missing or unreadable."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def read_npz(path):
    """The arrays of the ``.npz`` at ``path`` as a dict, or None when it is missing or unreadable."""
    try:
        with np.load(path) as npz:
            return {name: npz[name] for name in npz.files}
    except (OSError, ValueError):
        return None


def write_json(path, data):
    """Write ``data`` as indented JSON (NaN and inf become null), atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(_plain(data), indent=2, allow_nan=False) + "\n")


def write_npz(path, arrays):
    """Write a dict of arrays as an uncompressed ``.npz``, atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)


def write_csv(path, columns):
    """Write equal-length 1-D arrays as CSV columns (header = their names; NaN as empty), atomically."""
    names = list(columns)
    table = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with atomic_path(path) as tmp:
        with open(tmp, "w") as fh:
            fh.write(",".join(names) + "\n")
            for row in table:
                fh.write(",".join("" if not np.isfinite(v) else repr(float(v)) for v in row) + "\n")


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.floating, float)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_png(fig, path, *, dpi):
    """A matplotlib ``Figure`` as a PNG at ``dpi`` (dots per inch), written atomically.

    zlib at level 1: a scene's figures save in ~15 % less time than at Pillow's default 6, for
    ~15 % larger files."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, pil_kwargs={"compress_level": 1})
