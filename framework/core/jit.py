"""Compiled kernels, where a measurement shows they pay: numba, if it is installed.

``jit`` compiles a function with numba (``nopython``, ``fastmath`` off, cached on disk so
that later processes skip the compile); without numba it returns None and callers keep
their numpy route, which stays the reference the tests hold the compiled one against.
Set ``COSSERAT_NO_JIT=1`` to take the numpy route everywhere.
"""
from __future__ import annotations

import os

try:  # pragma: no cover - depends on the platform
    import numba
except ImportError:  # pragma: no cover
    numba = None


def available() -> bool:
    return numba is not None and not os.environ.get("COSSERAT_NO_JIT")


def jit(fn):
    """``numba.njit(cache=True)`` of ``fn``, or ``fn`` itself when numba is missing (callers check
    :func:`available` before they choose the compiled route)."""
    if numba is None:
        return fn
    return numba.njit(cache=True, nogil=True)(fn)
