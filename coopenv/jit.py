"""The one place coopenv configures numba.

Every compiled kernel in the package is decorated with :func:`kernel`: ``numba.njit`` with an on-disk
cache (a new process loads the machine code instead of compiling it again) and no GIL held.
Kernels take and fill preallocated numpy arrays, so the control loop allocates nothing per step.
"""

from __future__ import annotations

import numba

__all__ = ["kernel"]


def kernel(fn):
    """Compile ``fn`` with numba (nopython mode, cached on disk, GIL released)."""
    return numba.njit(cache=True, nogil=True)(fn)
