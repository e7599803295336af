"""Shared machinery of implicit time steps, as plain functions and records.

Every implicit integrator solves one non-linear system per step with :func:`newton`.
What they share lives here, used by composition:

- :func:`step_force_scale`: Newton's force scale for a step;
- :func:`roundoff_options`: Newton options whose absolute tolerance is at least the
  residual's round-off floor from the inertia term;
- :class:`Tangent`: a factorised tangent kept across steps of the same ``dt``
  (modified Newton), with :func:`solve_step` to run Newton and keep it;
- :func:`matvec_mass`: the free-dof mass in the form the compiled steps multiply with;
  :func:`band_entries`: a band matrix's nonzero entries in that form.
"""
from __future__ import annotations

import attrs
import numpy as np

from ..core.errors import ConvergenceError
from ..core.linalg import CyclicBandedMatrix
from .newton import NewtonOptions, newton

_EPS = np.finfo(float).eps


def step_force_scale(f_int_scale: float, f_ext, mass_norm: float, v_free, dt: float) -> float:
    """The force scale of a step: internal force (its largest entry, ``f_int_scale``) and
    external force, and the force that would stop the current motion within one step
    (never zero while anything moves)."""
    return max(f_int_scale, float(np.abs(f_ext).max(initial=0.0)),
               mass_norm * float(np.abs(v_free).max(initial=0.0)) / dt, 1e-300)


def roundoff_options(options: NewtonOptions, c: float, mass_norm: float, q, factor: float = 4.0,
                     stiffness: float = 0.0) -> NewtonOptions:
    """``options`` with ``atol`` raised to the round-off floor ``factor eps (c |M| + k) |q|`` of a
    residual whose inertia term is ``c M q`` (``c = 1/(beta dt^2)`` for Newmark, ``2/dt^2``
    for the midpoint rule) and whose stiffest dof has stiffness ``k`` (the largest diagonal
    entry of the tangent: positions known to ``eps |q|`` give element forces known to
    ``k eps |q|``, which matters for a stiff line, EA / D large, far from the origin).
    ``factor`` 4 leaves room for the sums of the assembly; an integrator whose conservation
    rests on the last digits of the residual asks for less."""
    floor = factor * _EPS * (c * mass_norm + stiffness) * max(float(np.abs(q).max(initial=0.0)), 1e-300)
    return options if options.atol >= floor else attrs.evolve(options, atol=floor)


@attrs.frozen
class Tangent:
    """A factorised step tangent and the step size it was formed for (it depends on dt)."""

    factorization: object = attrs.field(repr=False)
    dt: float
    #: The free positions it was formed at, where known (a restart forms it there again).
    at: object = attrs.field(default=None, repr=False, eq=False)

    def reusable(self, dt: float):
        """The factorisation if it was formed for this ``dt``, else None."""
        return self.factorization if abs(self.dt - dt) <= 1e-9 * dt else None


def solve_step(fun, jac, q0, options, scale, tangent: Tangent | None, step: tuple, counters):
    """Newton on the step ``step = (t1, dt)``; returns the solution and the tangent to keep.

    Raises :class:`ConvergenceError` (with the step's end time and ``dt``) when Newton fails.
    """
    t1, dt = step
    reuse = tangent.reusable(dt) if tangent is not None else None
    res = newton(fun, jac, q0, options, scale=scale, factorization=reuse)
    counters.absorb(res)
    if not res.converged:
        raise ConvergenceError(f"Newton did not converge in the time step ({res.message})", time=t1, dt=dt)
    return res.x, Tangent(res.factorization, dt)


def matvec_mass(asm) -> tuple:
    """The free-dof mass of the assembler ``asm`` as :func:`~.compiled.matvec` takes it: ``(dense,
    ab, rows, cols, vals)``, a dense array, or else general band storage and corner entries."""
    M = asm.as_matrix(asm.mass())
    none = np.zeros(0, dtype=np.intp)
    if isinstance(M, np.ndarray):
        return np.ascontiguousarray(M), np.zeros((1, 0)), none, none, np.zeros(0)
    corners = ((M.corner_rows.astype(np.intp), M.corner_cols.astype(np.intp), np.asarray(M.corner_vals))
               if isinstance(M, CyclicBandedMatrix) else (none, none, np.zeros(0)))
    return np.zeros((0, 0)), np.ascontiguousarray(M.ab), *corners


def band_entries(ab) -> tuple:
    """A matrix in LAPACK general band storage ``ab`` (``ab[u + i - j, j] = A[i, j]``) in the form
    :func:`~.compiled.matvec` takes, by its nonzero entries: its diagonal as a band of width
    0 and the rest as entries ``(rows, cols, vals)``. A product then costs its nonzeros, not
    its band: an isotropic mass couples each dof to the same component of its neighbours
    alone, 3 of a network's 23 band rows (the spread mooring, numbered by levels)."""
    ab = np.asarray(ab, dtype=float)
    u = (ab.shape[0] - 1) // 2
    n = ab.shape[1]
    k, j = np.nonzero(ab)
    off = k != u
    k, j = k[off], j[off]
    i = j + k - u  # the row of ab[k, j]
    order = np.lexsort((j, i))
    return (np.zeros((0, 0)), np.ascontiguousarray(ab[u:u + 1]) if n else np.zeros((1, 0)),
            i[order].astype(np.intp), j[order].astype(np.intp), np.ascontiguousarray(ab[k, j][order]))
