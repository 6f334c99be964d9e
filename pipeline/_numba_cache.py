"""Point numba's on-disk cache for this package's kernels at a folder keyed by its source.

Numba invalidates a cached function only when *its own* file changes, not when a
function it calls from another module does. Keying the folder by a hash of every
module of the package makes any change to the package start a fresh cache, so a stale
kernel can never be loaded. The folder applies only while the package's compiled
modules are imported (numba fixes a kernel's cache location when it is decorated), so
other libraries' kernels (librosa's) keep numba's own cache. ``NUMBA_CACHE_DIR``, when
set, wins.

Every edit or upgrade of the package so starts a new folder (about 1.5 MB); :func:`prune`
keeps the :data:`KEEP_FOLDERS` most recently used of them and removes the rest.
"""
import contextlib
import functools
import hashlib
import os
import shutil
from pathlib import Path

import numba


@functools.lru_cache(maxsize=1)
def source_digest():
    """SHA-1 (hex) of every module of the package, names and bytes: it changes with any edit."""
    package = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def folder():
    """``<cache home>/euler-disk/numba-<numba version>-<hash of the package source>``."""
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "euler-disk" / f"numba-{numba.__version__}-{source_digest()[:16]}"


#: Cache folders of other package versions kept beside the current one (most recently used first).
KEEP_FOLDERS = 8


def prune(current, *, keep=KEEP_FOLDERS):
    """Mark ``current`` as used and remove all but the ``keep`` most recently used other folders.

    Parameters
    ----------
    current : pathlib.Path
        The cache folder in use (:func:`folder`); it is never removed.
    keep : int, keyword-only
        Number of other ``numba-*`` folders beside it to keep, chosen by last use
        (modification time, which :func:`package_cache` refreshes on every import).

    Returns
    -------
    list of pathlib.Path
        The folders removed. A folder that cannot be read or removed (another process, a
        read-only cache) is left as it is.
    """
    with contextlib.suppress(OSError):
        os.utime(current)

    def last_use(path):
        try:
            return path.stat().st_mtime
        except OSError:
            return float("inf")  # vanished or unreadable: leave it alone

    try:
        others = [p for p in current.parent.glob("numba-*") if p.is_dir() and p != current]
    except OSError:
        return []
    others.sort(key=last_use, reverse=True)
    removed = []
    for path in others[keep:]:
        shutil.rmtree(path, ignore_errors=True)
        if not path.exists():
            removed.append(path)
    return removed


@contextlib.contextmanager
def package_cache():
    """Within the block, kernels decorated with ``cache=True`` are cached in :func:`folder`."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        yield Path(os.environ["NUMBA_CACHE_DIR"])
        return
    current = folder()
    prune(current)
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(current)
    try:
        yield Path(numba.config.CACHE_DIR)
    finally:
        numba.config.CACHE_DIR = previous
