"""Newton's method with a backtracking line search: one pure function for every solver."""
from __future__ import annotations

import math
from typing import Callable

import attrs
import numpy as np

from ..core.errors import DomainError
from ..core.linalg import SingularMatrixError, add_to_diagonal, diagonal, factorize, factorize_solve
from ..core.validation import attrs_validator, integer, positive, real


@attrs.frozen
class NewtonOptions:
    """Options of :func:`newton`.

    Converged when ``max|r| <= atol + rtol * scale`` (``scale`` is the caller's
    force scale), or when the step stalls below ``xtol (1 + max|x|)`` with the
    residual within ``1e3`` of that tolerance (round-off floor).
    """

    rtol: float = attrs.field(default=1e-10, validator=attrs_validator(positive))
    atol: float = attrs.field(default=0.0, validator=attrs_validator(real, low=0.0))
    xtol: float = attrs.field(default=1e-13, validator=attrs_validator(real, low=0.0))
    max_iter: int = attrs.field(default=30, validator=attrs_validator(integer, low=1))
    line_search: bool = True
    max_backtracks: int = attrs.field(default=10, validator=attrs_validator(integer, low=0))
    armijo: float = attrs.field(default=1e-4, validator=attrs_validator(real, low=0.0, high=0.5))
    regularization: float = attrs.field(default=1e-10, validator=attrs_validator(positive))
    #: Keep a factorised tangent while it still contracts the residual by ``contraction``
    #: per iteration (modified Newton); a fresh tangent is formed when it stops doing so.
    reuse_jacobian: bool = False
    contraction: float = attrs.field(default=0.1, validator=attrs_validator(real, low=0.0, high=1.0))


@attrs.frozen
class NewtonResult:
    """What :func:`newton` did: solution, status and counters."""

    x: np.ndarray | None  # None in the histories that solvers keep
    converged: bool
    iterations: int
    residual_norms: tuple
    n_fev: int
    n_jev: int
    n_factor: int
    n_solve: int
    n_backtracks: int
    n_regularized: int
    message: str
    factorization: object = attrs.field(default=None, repr=False, eq=False)

    @property
    def rate(self) -> float | None:
        """Observed order of convergence ``log(r_k+1/r_k) / log(r_k/r_k-1)`` from the last three norms."""
        r = [v for v in self.residual_norms if v > 0]
        if len(r) < 3 or not (r[-3] > r[-2] > r[-1]):
            return None
        return math.log(r[-1] / r[-2]) / math.log(r[-2] / r[-3])


def newton(fun: Callable, jac: Callable, x0: np.ndarray, options: NewtonOptions = NewtonOptions(),
           scale: float = 1.0, factorization=None) -> NewtonResult:
    """Solve ``fun(x) = 0`` by Newton's method with backtracking.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> r``, shape (n,) -> (n,). May raise :class:`DomainError` for a
        state outside its domain; the line search then backtracks.
    jac : callable
        ``jac(x) -> J`` (dense, banded or sparse, (n, n)), called with the accepted
        iterate. A singular ``J`` is retried once with ``J + mu I``, ``mu =
        regularization * max|diag J|`` (this handles, e.g., the zero transverse
        stiffness of a slack string).
    x0 : ndarray, shape (n,)
    options : NewtonOptions
    scale : float or callable
        Force scale of the residual for the relative tolerance; a callable
        ``scale(x)`` is re-evaluated at each accepted iterate, right after ``fun(x)``
        (so it may read quantities ``fun`` cached).
    factorization : Factorization, optional
        With ``options.reuse_jacobian``, a factorised tangent to start from (e.g. the
        previous time step's); it is replaced as soon as it contracts too slowly.

    Returns
    -------
    NewtonResult
        Never raises on non-convergence: the caller decides (``converged`` is False).
        ``factorization`` holds the last tangent used, for reuse.
    """
    opts = options
    scale_of = scale if callable(scale) else None  # evaluated after fun at the same point
    tol = opts.atol + opts.rtol * (0.0 if scale_of else scale)
    x = np.array(x0, dtype=float)
    x_size = float(np.abs(x).max(initial=0.0))  # the scale of x for the step test
    n_fev = n_jev = n_factor = n_solve = n_back = n_reg = 0
    fac = factorization if opts.reuse_jacobian else None
    fresh = False

    def result(ok, it, message):
        return NewtonResult(x, ok, it, tuple(norms), n_fev, n_jev, n_factor, n_solve, n_back, n_reg, message, fac)

    norms = []
    try:
        r = fun(x)
    except DomainError as exc:
        n_fev = 1
        return result(False, 0, f"initial state outside the domain: {exc}")
    n_fev += 1
    if scale_of is not None:
        tol = opts.atol + opts.rtol * scale_of(x)
    norm = float(np.abs(r).max()) if r.size else 0.0
    norms.append(norm)
    if not math.isfinite(norm):
        return result(False, 0, "non-finite residual")
    it = 0
    while it < opts.max_iter:
        if norm <= tol:
            return result(True, it, "converged")
        it += 1
        if fac is None or not opts.reuse_jacobian:
            J = jac(x)
            n_jev += 1
            try:
                fac, dx = factorize_solve(J, r)
                dx = -dx
            except SingularMatrixError:
                n_reg += 1
                mu = opts.regularization * max(float(np.abs(diagonal(J)).max()), 1e-300)
                try:
                    fac = factorize(add_to_diagonal(J, mu))
                except SingularMatrixError:
                    n_factor += 1
                    fac = None
                    return result(False, it, "singular tangent (even regularised)")
                dx = -fac.solve(r)
            n_factor += 1
            fresh = True
        else:
            dx = -fac.solve(r)
        n_solve += 1
        if not np.isfinite(dx.sum()):
            if not fresh:
                fac = None
                continue
            return result(False, it, "non-finite Newton step")
        small_step = float(np.abs(dx).max()) <= opts.xtol * (1.0 + x_size)
        step = 1.0
        accepted = False
        l2 = math.sqrt(float(r @ r))
        # Near the round-off floor no decrease can be demanded: take the step once, unchecked.
        backtracks = 0 if (small_step or norm <= 1e3 * tol) else opts.max_backtracks
        for _ in range(backtracks + 1):
            trial = x + step * dx
            try:
                r_trial = fun(trial)
                n_fev += 1
                l2_trial = math.sqrt(float(r_trial @ r_trial))
            except DomainError:
                n_fev += 1
                l2_trial = math.inf
            sufficient = l2_trial <= (1.0 - opts.armijo * step) * l2 or backtracks == 0
            if math.isfinite(l2_trial) and (not opts.line_search or sufficient):
                accepted = True
                break
            if not fresh:  # a stale tangent: refresh it before backtracking
                break
            step *= 0.5
            n_back += 1
        if not accepted and not fresh:
            fac = None
            continue
        if accepted and backtracks == 0 and norm <= 1e3 * tol and not l2_trial < l2:
            return result(True, it, "converged (round-off floor)")
        if not accepted:
            if small_step and norm <= 1e3 * tol:
                return result(True, it, "converged (round-off floor)")
            return result(False, it, "line search failed")
        x, r = trial, r_trial
        if scale_of is not None:
            tol = opts.atol + opts.rtol * scale_of(x)
        new_norm = float(np.abs(r).max())
        if opts.reuse_jacobian and new_norm > opts.contraction * norm and new_norm > tol:
            fac, fresh = None, False  # contracting too slowly: form a fresh tangent next
        else:
            fresh = False
        norm = new_norm
        norms.append(norm)
        if small_step and norm <= 1e3 * tol:
            return result(True, it, "converged (step below xtol)")
    if norm <= tol:
        return result(True, it, "converged")
    return result(False, it, f"no convergence in {opts.max_iter} iterations (max|r| = {norm:.3e}, tol {tol:.3e})")
