"""A pool of large work arrays, handed out again once nothing refers to them."""
from __future__ import annotations

import sys

import numpy as np


class Recycled:
    """Large work arrays handed out again once nothing refers to them any more.

    A Newton iteration on a long chain factorises a tangent the size of the band; a fresh
    array of that size costs the kernel a page-zeroing pass (a quarter of the factorisation
    at 10^6 points). An array goes back out only when this pool holds its sole reference, so
    a factor still held anywhere (a solver reusing its tangent, a view of it) is never
    overwritten. At most ``keep`` arrays are kept; smaller ones are not pooled (the
    allocator recycles those itself).
    """

    def __init__(self, keep: int = 4, min_bytes: int = 32 << 20):
        self.keep, self.min_bytes, self._arrays = keep, min_bytes, []

    def empty(self, shape) -> np.ndarray:
        size = int(np.prod(shape))
        if 8 * size < self.min_bytes:
            return np.empty(shape)
        idle = [i for i in range(len(self._arrays)) if self._idle(i)]
        for i in idle:
            if self._arrays[i].size == size:
                return self._arrays[i].reshape(shape)  # a view: it keeps the array referenced while in use
        a = np.empty(size)
        if len(self._arrays) >= self.keep and idle:
            del self._arrays[idle[0]]
        if len(self._arrays) < self.keep:
            self._arrays.append(a)
        return a.reshape(shape)

    def _idle(self, i) -> bool:
        return sys.getrefcount(self._arrays[i]) <= 2  # the list's and getrefcount's own
#: The pool the factorisations draw their large work arrays from.
recycled = Recycled()
