"""Compiled kernels of the explicit integrators (numba, where installed).

Each is the compiled twin of a numpy route that stays the reference: the tests hold
the two to round-off. Element groups plug their compiled force in through the
:func:`element_force` stub (a numba overload per data type), so a new group needs no
edit here.
"""
from __future__ import annotations

import numpy as np

from ..core import jit
from ..core.compiled import element_force
from ..core.linalg import band_cholesky_solve


@jit.jit
def cyclic_solve(mass, b, z):
    """:class:`~cosserat_strings.framework.core.linalg.CyclicBanded` solve in place for every
    column of ``b (n, m)``: ``mass = (cb, inv, cols, Y, S)`` (``inv = 1 / cb[0]``); ``z (r, m)``
    is work space."""
    cb, inv, cols, Y, S = mass
    band_cholesky_solve(cb, inv, b, False)
    r = cols.size
    if r == 0:
        return
    m = b.shape[1]
    z[:] = 0.0
    for i in range(r):
        for j in range(r):
            for q in range(m):
                z[i, q] += S[i, j] * b[cols[j], q]
    for k in range(b.shape[0]):
        for i in range(r):
            c = Y[k, i]
            for q in range(m):
                b[k, q] -= c * z[i, q]


@jit.jit
def composition_run(state, free, weights, steps, kdata, f_ext, mass, rec):
    """Composed velocity-Verlet steps, compiled.

    Advances ``state = (x, v, acc)`` (arrays (n_nodes, dim), updated in place) over the
    free nodes ``free`` by ``steps = (dt, n_steps, every, offset)``: for each weight ``c``,
    with ``h = c dt``: ``v += h/2 acc``, ``x += h v``, ``acc = M^-1 (f_ext - f_int(x))``,
    ``v += h/2 acc``, with ``f_int`` from :func:`element_force`. The mass is isotropic,
    ``M = M_s (x) I_dim`` over whole free nodes, so ``mass`` is the factor of the scalar
    ``M_s`` and every coordinate is solved at once; ``f_ext`` has shape (n_free_nodes, dim).
    Constrained nodes stay fixed. After step ``s`` (counted from ``offset``), a multiple of
    ``every``, the state is copied into the next row of ``rec (n, 3, n_nodes, dim)``.
    Returns 0, or the step (from 1) at which a state left an element's domain.
    """
    x, v, acc = state
    dt, n_steps, every, offset = steps
    row = 0
    dim = x.shape[1]
    f = np.zeros_like(x)
    nf = free.size
    rhs = np.empty((nf, dim))
    z = np.empty((mass[2].size, dim))
    for s in range(1, n_steps + 1):
        for c in weights:
            h = c * dt
            for i in range(nf):
                k = free[i]
                for q in range(dim):
                    v[k, q] += 0.5 * h * acc[k, q]
                    x[k, q] += h * v[k, q]
            f[:] = 0.0
            if element_force(x, kdata, f) >= 0:
                return s  # a state outside an element's domain: the caller reports the step
            for i in range(nf):
                for q in range(dim):
                    rhs[i, q] = f_ext[i, q] - f[free[i], q]
            cyclic_solve(mass, rhs, z)
            for i in range(nf):
                k = free[i]
                for q in range(dim):
                    acc[k, q] = rhs[i, q]
                    v[k, q] += 0.5 * h * rhs[i, q]
        if (offset + s) % every == 0 and row < rec.shape[0]:
            rec[row, 0] = x
            rec[row, 1] = v
            rec[row, 2] = acc
            row += 1
    return 0
