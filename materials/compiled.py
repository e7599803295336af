"""The closed-form laws, compiled (numba), for compiled element kernels.

``law(code, slack, a) -> (g*(a), dg*/da)`` and ``energy(code, slack, a) -> integral_1^a g*``;
each law's :meth:`Material.compiled` returns its ``(code, slack)``. The numpy
:meth:`Material.response` and :meth:`Material.energy` of each law are the reference the
tests hold these against.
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


@jit.jit(inline=True)
def energy(code, slack, a):
    if slack and a < 1.0:
        return 0.0
    if code == LINEAR:
        return 0.5 * (a - 1.0) ** 2
    if code == QUADRATIC:
        return (a**3 - 3.0 * a + 2.0) / 6.0
    return a * np.log(a) - a + 1.0
