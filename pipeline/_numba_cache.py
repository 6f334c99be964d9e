"""The package's compiled kernels, cached on disk in folders keyed by the sources they compile.

Numba invalidates a cached function only when *its own* file changes, not when a function
it calls from another module does. :func:`kernel` compiles as ``numba.njit`` does and caches
in ``<root>/numba-<numba version>-<digest>/<module>/``, the digest taken over the package
modules the kernel can reach through imports (:func:`kernel_sources`): an edit of any of them
starts a fresh folder, so a stale kernel is never loaded, and an edit of any other module (the
report's HTML) leaves the kernels as they are. Decorating changes nothing: numba's
configuration is left alone, and a folder is created when a kernel is first saved in it.

The root (:func:`cache_root`) is ``euler-disk`` under numba's cache folder when one is set
(``NUMBA_CACHE_DIR``), else under ``$XDG_CACHE_HOME`` (``~/.cache``). Every edit so starts new
folders; :func:`prune`, which the command line calls, keeps the :data:`KEEP_FOLDERS` most
recently used.
"""
import contextlib
import os
import shutil
from pathlib import Path

import numba
from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator
from numba.core.dispatcher import Dispatcher

from . import _sources

#: Cache folders kept by :func:`prune` (most recently used first). An edit starts a new folder
#: for each group of kernels that reaches the edited module, one to four of them.
KEEP_FOLDERS = 24


def cache_root():
    """``euler-disk`` under ``NUMBA_CACHE_DIR`` when set, else under ``$XDG_CACHE_HOME`` (``~/.cache``)."""
    base = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "euler-disk"


def folder(digest):
    """The cache folder of kernels whose sources have ``digest``: ``<root>/numba-<version>-<digest>``."""
    return cache_root() / f"numba-{numba.__version__}-{digest[:16]}"


def kernel_sources(py_func):
    """The package modules whose closures (:func:`pipeline._sources.package_closure`) key ``py_func``'s cache.

    Its own module and the modules of the functions it can call by global name (a sorted
    tuple). The latter add to the closure only when a function's globals were assembled from
    several modules (:func:`pipeline.integrate.rk.specialize`); an ordinary module's are its imports.
    """
    names = {py_func.__module__}
    for value in py_func.__globals__.values():
        names.add(getattr(getattr(value, "py_func", value), "__module__", None))
    return tuple(sorted(names & _sources.package_modules()))


class _Locator(_CacheLocator):
    """Numba's cache locator for a kernel: the folder of its sources' digest, that digest as its stamp."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._stamp = _sources.closure_digest(*kernel_sources(py_func))
        self._path = folder(self._stamp) / py_func.__module__

    def get_cache_path(self):
        return str(self._path)

    def get_source_stamp(self):
        return self._stamp

    def get_disambiguator(self):
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        # Numba's own locators create their folder here, at decoration; numba creates this one
        # before it saves the first kernel (ensure_cache_path).
        return cls(py_func, py_file)


class _Impl(CompileResultCacheImpl):
    _locator_classes = [_Locator]


class _Cache(FunctionCache):
    """Numba's function cache with :class:`_Locator`; loading and saving mark its folder used."""

    _impl_class = _Impl

    def _mark_used(self):
        with contextlib.suppress(OSError):
            os.utime(Path(self.cache_path).parent)  # :func:`prune` keeps the most recently used

    def load_overload(self, sig, target_context):
        loaded = super().load_overload(sig, target_context)
        if loaded is not None:
            self._mark_used()
        return loaded

    def save_overload(self, sig, data):
        # A cache that cannot be written (read-only, full) costs a compile per run, not the run.
        with contextlib.suppress(OSError):
            super().save_overload(sig, data)
            self._mark_used()


def kernel(func=None, /, **options):
    """``numba.njit(**options)``, cached on disk in the folder of the kernel's sources.

    Used as ``@kernel`` or with options, ``@kernel(error_model="numpy")``.

    Parameters
    ----------
    func : function
        A function of this package.
    **options
        Options of ``numba.njit`` (``cache`` excepted: the kernel is always cached). The
        default ``error_model`` is ``"numpy"``: a division by zero gives inf or nan, as in
        numpy, which the integrator's finiteness check ends as ``nonfinite_state``, instead of a
        Python exception raised from compiled code in the middle of a run.

    Returns
    -------
    numba.core.registry.CPUDispatcher
        Compiled on first call, or loaded from the cache (the function itself when numba's JIT
        is disabled).
    """
    if func is None:
        return lambda func: kernel(func, **options)
    dispatcher = numba.njit(**{"error_model": "numpy", **options})(func)
    if isinstance(dispatcher, Dispatcher):
        dispatcher._cache = _Cache(func)  # what ``cache=True`` does (enable_caching), with our locator
    return dispatcher


def prune(root, *, keep=KEEP_FOLDERS):
    """Remove all but the ``keep`` most recently used ``numba-*`` folders in ``root``.

    Parameters
    ----------
    root : pathlib.Path
        The cache root (:func:`cache_root`); anything in it not named ``numba-*`` is left alone.
    keep : int, keyword-only
        Number of folders to keep, chosen by last use: their modification time, which loading a
        kernel from a folder and saving one into it refresh.

    Returns
    -------
    list of pathlib.Path
        The folders removed. A folder that cannot be read or removed (another process, a
        read-only cache) is left as it is.
    """
    def last_use(path):
        try:
            return path.stat().st_mtime
        except OSError:
            return float("inf")  # vanished or unreadable: leave it alone

    try:
        folders = [path for path in Path(root).glob("numba-*") if path.is_dir()]
    except OSError:
        return []
    folders.sort(key=last_use, reverse=True)
    removed = []
    for path in folders[keep:]:
        shutil.rmtree(path, ignore_errors=True)
        if not path.exists():
            removed.append(path)
    return removed
