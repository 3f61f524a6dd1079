"""The one place coopenv configures numba.

Every compiled kernel in the package is decorated with :func:`kernel`: ``numba.njit`` with an on-disk
cache (a new process loads the machine code instead of compiling it again) and no GIL held.
Kernels take and fill preallocated numpy arrays, so the control loop allocates nothing per step.

numba's cache checks only the file of the cached function itself: a kernel that calls a kernel of
another module (the team step calls the follower law, the PPC law and the torques) would keep the
old machine code of its callees after they change. :func:`purge_stale_caches` runs once at import:
it fingerprints every source file of the package and, when the fingerprint differs from the one
the caches were built with, deletes the package's cache files, so they are rebuilt consistently.

Where the caches live: beside the sources (numba's ``__pycache__``) when the package's folder is
writable, as in a checkout; otherwise (a wheel in a read-only ``site-packages``) in
:func:`coopenv.resources.cache_dir` ``/numba``, one sub-folder per package folder, with its own
fingerprint, by a numba cache locator that serves coopenv's kernels alone
(:func:`kernel_cache_dir`); also wherever ``COOPENV_CACHE_DIR`` points. ``NUMBA_CACHE_DIR``, when set,
is numba's and wins.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

import numba

from .resources import cache_dir

__all__ = ["kernel", "entry_point", "purge_stale_caches", "kernel_cache_dir"]

_PACKAGE = Path(__file__).resolve().parent
_STAMP_NAME = "kernels.fingerprint"


def _writable(folder: Path) -> bool:
    cache = folder / "__pycache__"
    return os.access(cache if cache.is_dir() else folder, os.W_OK)


def kernel_cache_dir(package: Path = _PACKAGE) -> Path | None:
    """Where the compiled kernels are cached: None while numba's own place serves (``NUMBA_CACHE_DIR``
    when the user set it, else beside the sources when the package's folder is writable),
    otherwise (or when ``COOPENV_CACHE_DIR`` is set) coopenv's cache folder ``numba/``."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    if os.environ.get("COOPENV_CACHE_DIR") or not _writable(package):
        return cache_dir("numba")
    return None


def _install_package_locator(folder: Path, package: Path = _PACKAGE) -> None:
    """Put a numba cache locator first that keeps the kernels of ``package``'s files under
    ``folder`` (the file's folder relative to the package below it) and serves no other code."""
    from numba.core import caching

    # the names numba gives them (with a leading underscore before numba 0.61)
    names = vars(caching)
    base: Any = names.get("UserProvidedCacheLocator") or names["_UserProvidedCacheLocator"]
    impl: Any = names.get("CacheImpl") or names["_CacheImpl"]

    class PackageCacheLocator(base):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            relative = Path(py_file).resolve().parent.relative_to(package)
            self._cache_path = str(folder.joinpath(relative.as_posix()))

        @classmethod
        def from_function(cls, py_func, py_file):
            if not Path(py_file).resolve().is_relative_to(package):
                return None
            locator = cls(py_func, py_file)
            try:
                locator.ensure_cache_path()
            except OSError:
                return None
            return locator

    if not any(c.__name__ == "PackageCacheLocator" for c in impl._locator_classes):
        impl._locator_classes.insert(0, PackageCacheLocator)


def purge_stale_caches(package: Path = _PACKAGE, stamp: Path | None = None, caches: Path | None = None) -> bool:
    """Delete the numba cache files under ``caches`` (default the package's own folder) if the
    sources of ``package`` changed since they were built (the fingerprint in ``stamp``, by default
    beside the caches). Returns True when it deleted them; a folder it cannot write is left as it is."""
    caches = package if caches is None else caches
    if stamp is None:
        stamp = (caches / "__pycache__" if caches == package else caches) / _STAMP_NAME
    digest = hashlib.sha1()
    for path in sorted(package.rglob("*.py")):
        digest.update(str(path.relative_to(package)).encode())
        digest.update(path.read_bytes())
    fingerprint = digest.hexdigest()
    try:
        if stamp.is_file() and stamp.read_text() == fingerprint:
            return False
        for cache in (*caches.rglob("*.nbi"), *caches.rglob("*.nbc")):
            cache.unlink(missing_ok=True)
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(fingerprint)
    except OSError:
        return False
    return True


if not os.environ.get("NUMBA_DISABLE_JIT"):
    _elsewhere = kernel_cache_dir()
    if _elsewhere is not None:
        _install_package_locator(_elsewhere)
    purge_stale_caches(caches=_elsewhere)


def kernel(fn):
    """Compile ``fn`` with numba (nopython mode, cached on disk, GIL released)."""
    return numba.njit(cache=True, nogil=True)(fn)


def entry_point(dispatcher, *args):
    """The compiled function for these arguments' types, called without numba's type dispatch.

    A hot loop that calls a kernel with the same argument types every time can call this instead
    of the dispatcher (which resolves the types of every argument at every call, ~0.1 us each).
    The caller must keep passing arguments of exactly these types. Nothing is run: the arguments
    give their types only (a kernel that writes its arguments leaves them as they were).
    """
    signature = tuple(numba.typeof(a) for a in args)
    if signature not in dispatcher.overloads:
        dispatcher.compile(signature)  # compiles, or loads from the cache, for these types
    return dispatcher.overloads[signature].entry_point
