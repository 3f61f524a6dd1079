"""The one place coopenv configures numba.

Every compiled kernel in the package is decorated with :func:`kernel`: ``numba.njit`` with an on-disk
cache (a new process loads the machine code instead of compiling it again) and no GIL held.
Kernels take and fill preallocated numpy arrays, so the control loop allocates nothing per step.

numba's cache checks only the file of the cached function itself: a kernel that calls a kernel of
another module (the team step calls the follower law, the PPC law and the torques) would keep the
old machine code of its callees after they change. :func:`purge_stale_caches` runs once at import:
it fingerprints every source file of the package and, when the fingerprint differs from the one
the caches were built with, deletes the package's cache files, so they are rebuilt consistently.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ["kernel", "entry_point", "purge_stale_caches"]

_PACKAGE = Path(__file__).resolve().parent
_STAMP = _PACKAGE / "__pycache__" / "kernels.fingerprint"


def purge_stale_caches(package: Path = _PACKAGE, stamp: Path = _STAMP) -> bool:
    """Delete the numba cache files under ``package`` if its sources changed since they were
    built (the fingerprint in ``stamp``). Returns True when it deleted them. A read-only
    installation is left as it is (numba then keeps its caches elsewhere or compiles)."""
    digest = hashlib.sha1()
    for path in sorted(package.rglob("*.py")):
        digest.update(str(path.relative_to(package)).encode())
        digest.update(path.read_bytes())
    fingerprint = digest.hexdigest()
    try:
        if stamp.is_file() and stamp.read_text() == fingerprint:
            return False
        for cache in (*package.rglob("*.nbi"), *package.rglob("*.nbc")):
            cache.unlink(missing_ok=True)
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(fingerprint)
    except OSError:
        return False
    return True


if not os.environ.get("NUMBA_DISABLE_JIT"):
    purge_stale_caches()


def kernel(fn):
    """Compile ``fn`` with numba (nopython mode, cached on disk, GIL released)."""
    return numba.njit(cache=True, nogil=True)(fn)


def entry_point(dispatcher, *args):
    """The compiled function for these arguments' types, called without numba's type dispatch.

    A hot loop that calls a kernel with the same argument types every time can call this instead
    of the dispatcher (which resolves the types of every argument at every call, ~0.1 us each).
    The caller must keep passing arguments of exactly these types.
    """
    dispatcher(*args)  # compiles, or loads from the cache, for these types
    signature = tuple(numba.typeof(a) for a in args)
    return dispatcher.overloads[signature].entry_point
