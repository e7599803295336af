"""Newton's method with a backtracking line search: one pure function for every solver."""
from __future__ import annotations

import math
from typing import Callable

import attrs
import numpy as np
import scipy.sparse as sp

from ..errors import DomainError
from ..linalg import SingularMatrixError, factorize
from ..validation import attrs_validator, integer, positive, real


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


@attrs.frozen
class NewtonResult:
    """What :func:`newton` did: solution, status and counters."""

    x: np.ndarray
    converged: bool
    iterations: int
    residual_norms: tuple
    n_fev: int
    n_jev: int
    n_factor: int
    n_backtracks: int
    n_regularized: int
    message: str

    @property
    def rate(self) -> float | None:
        """Observed order of convergence ``log(r_k+1/r_k) / log(r_k/r_k-1)`` from the last three norms."""
        r = [v for v in self.residual_norms if v > 0]
        if len(r) < 3 or not (r[-3] > r[-2] > r[-1]):
            return None
        return math.log(r[-1] / r[-2]) / math.log(r[-2] / r[-3])


def newton(fun: Callable, jac: Callable, x0: np.ndarray, options: NewtonOptions = NewtonOptions(),
           scale: float = 1.0) -> NewtonResult:
    """Solve ``fun(x) = 0`` by Newton's method with backtracking.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> r``, shape (n,) -> (n,). May raise :class:`DomainError` for a
        state outside its domain; the line search then backtracks.
    jac : callable
        ``jac(x) -> J`` (dense or sparse, (n, n)), called with the accepted iterate.
        A singular ``J`` is retried once with ``J + mu I``, ``mu = regularization *
        max|diag J|`` (this handles, e.g., the zero transverse stiffness of a slack string).
    x0 : ndarray, shape (n,)
    options : NewtonOptions
    scale : float
        Force scale of the residual for the relative tolerance.

    Returns
    -------
    NewtonResult
        Never raises on non-convergence: the caller decides (``converged`` is False).
    """
    opts = options
    tol = opts.atol + opts.rtol * scale
    x = np.array(x0, dtype=float)
    n_fev = n_jev = n_factor = n_back = n_reg = 0
    try:
        r = fun(x)
    except DomainError as exc:
        return NewtonResult(x, False, 0, (), 1, 0, 0, 0, 0, f"initial state outside the domain: {exc}")
    n_fev += 1
    norm = float(np.max(np.abs(r))) if r.size else 0.0
    norms = [norm]
    if not math.isfinite(norm):
        return NewtonResult(x, False, 0, tuple(norms), n_fev, 0, 0, 0, 0, "non-finite residual")
    for it in range(1, opts.max_iter + 1):
        if norm <= tol:
            return NewtonResult(x, True, it - 1, tuple(norms), n_fev, n_jev, n_factor, n_back, n_reg, "converged")
        J = jac(x)
        n_jev += 1
        try:
            fac = factorize(J)
        except SingularMatrixError:
            n_reg += 1
            diag = J.diagonal() if hasattr(J, "diagonal") else np.diag(J)
            mu = opts.regularization * max(float(np.max(np.abs(diag))), 1e-300)
            try:
                fac = factorize(J + mu * (sp.identity(len(x)) if sp.issparse(J) else np.eye(len(x))))
            except SingularMatrixError:
                return NewtonResult(x, False, it, tuple(norms), n_fev, n_jev, n_factor + 1, n_back, n_reg,
                                    "singular tangent (even regularised)")
        n_factor += 1
        dx = -fac.solve(r)
        if not np.all(np.isfinite(dx)):
            return NewtonResult(x, False, it, tuple(norms), n_fev, n_jev, n_factor, n_back, n_reg,
                                "non-finite Newton step")
        small_step = float(np.max(np.abs(dx))) <= opts.xtol * (1.0 + float(np.max(np.abs(x))))
        step = 1.0
        accepted = False
        l2 = float(np.linalg.norm(r))
        # Near the round-off floor no decrease can be demanded: take the step once, unchecked.
        backtracks = 0 if (small_step or norm <= 1e3 * tol) else opts.max_backtracks
        for _ in range(backtracks + 1):
            trial = x + step * dx
            try:
                r_trial = fun(trial)
                n_fev += 1
                l2_trial = float(np.linalg.norm(r_trial))
            except DomainError:
                n_fev += 1
                l2_trial = math.inf
            sufficient = l2_trial <= (1.0 - opts.armijo * step) * l2 or backtracks == 0
            if math.isfinite(l2_trial) and (not opts.line_search or sufficient):
                accepted = True
                break
            step *= 0.5
            n_back += 1
        if accepted and backtracks == 0 and norm <= 1e3 * tol and not l2_trial < l2:
            return NewtonResult(x, True, it, tuple(norms), n_fev, n_jev, n_factor, n_back, n_reg,
                                "converged (round-off floor)")
        if not accepted:
            if small_step and norm <= 1e3 * tol:
                return NewtonResult(x, True, it, tuple(norms), n_fev, n_jev, n_factor, n_back, n_reg,
                                    "converged (round-off floor)")
            return NewtonResult(x, False, it, tuple(norms), n_fev, n_jev, n_factor, n_back, n_reg,
                                "line search failed")
        x, r = trial, r_trial
        norm = float(np.max(np.abs(r)))
        norms.append(norm)
        if small_step and norm <= 1e3 * tol:
            return NewtonResult(x, True, it, tuple(norms), n_fev, n_jev, n_factor, n_back, n_reg,
                                "converged (step below xtol)")
    if norm <= tol:
        return NewtonResult(x, True, opts.max_iter, tuple(norms), n_fev, n_jev, n_factor, n_back, n_reg, "converged")
    return NewtonResult(x, False, opts.max_iter, tuple(norms), n_fev, n_jev, n_factor, n_back, n_reg,
                        f"no convergence in {opts.max_iter} iterations (max|r| = {norm:.3e}, tol {tol:.3e})")
