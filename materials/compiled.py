"""The closed-form laws, compiled (numba), for compiled element kernels.

``law(code, slack, a) -> (g*(a), dg*/da)``; each law's :meth:`Material.compiled` returns its
``(code, slack)``. The numpy :meth:`Material.response` of each law is the reference the
tests hold this one against.
"""
from __future__ import annotations

import numpy as np

from ..framework.core import jit

LINEAR, QUADRATIC, LOGARITHMIC = 0, 1, 2


@jit.jit(inline=True)
def law(code, slack, a):
    if slack and a < 1.0:
        return 0.0, 0.0
    if code == LINEAR:
        return a - 1.0, 1.0
    if code == QUADRATIC:
        return 0.5 * (a * a - 1.0), a
    return np.log(a), 1.0 / a
