"""The one place coopenv configures numba.

Every compiled kernel in the package is decorated with :func:`kernel`: ``numba.njit`` with an on-disk
cache (a new process loads the machine code instead of compiling it again) and no GIL held.
Kernels take and fill preallocated numpy arrays, so the control loop allocates nothing per step.
"""

from __future__ import annotations

import numba

__all__ = ["kernel", "entry_point"]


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
