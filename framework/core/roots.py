"""A root of a scalar function inside a bracket, by Brent's method.

The problems' starts (a catenary's parameter, a buoy's height) solve one equation in one
unknown. Brent's method (R. P. Brent, *Algorithms for Minimization without Derivatives*,
1973, chapter 4) keeps a sign change bracketed and takes inverse quadratic or secant steps
where they stay well inside it, bisection where they do not: it converges wherever bisection
does, and superlinearly on a smooth root. It is written here so that a first run need not
import ``scipy.optimize`` (0.2-0.4 s, most of it ``scipy.special``) for one scalar root.
"""
from __future__ import annotations

import math

from .errors import ConvergenceError

EPS = 2.220446049250313e-16


def bracketed_root(f, lo: float, hi: float, *, xtol: float = 2e-12, rtol: float = 4 * EPS,
                   maxiter: int = 200) -> float:
    """A root of ``f`` between ``lo`` and ``hi``, where ``f`` changes sign, to within
    ``xtol + 2 rtol |x|`` (the interval that holds the sign change is at most that wide).

    Raises :class:`ConvergenceError` where ``f(lo)`` and ``f(hi)`` have the same sign, where
    ``f`` is not finite at an end, or after ``maxiter`` evaluations without convergence."""
    a, b = float(lo), float(hi)
    fa, fb = float(f(a)), float(f(b))
    if not (math.isfinite(fa) and math.isfinite(fb)):
        raise ConvergenceError(f"the root's bracket [{a:.6g}, {b:.6g}] has a non-finite end: f = {fa:.6g}, {fb:.6g}")
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0.0) == (fb > 0.0):
        raise ConvergenceError(f"no sign change over [{a:.6g}, {b:.6g}]: f = {fa:.6g}, {fb:.6g}")
    c, fc = a, fa
    d = e = b - a
    for _ in range(maxiter):
        if (fb > 0.0) == (fc > 0.0):  # keep the bracket [b, c]
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):  # b the best estimate
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * rtol * abs(b) + 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b
        if abs(e) >= tol and abs(fa) > abs(fb):  # interpolate
            s = fb / fa
            if a == c:  # secant
                p, q = 2.0 * m * s, 1.0 - s
            else:  # inverse quadratic
                q, r = fa / fc, fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):  # accept it
                e, d = d, p / q
            else:
                d = e = m
        else:
            d = e = m
        a, fa = b, fb
        b += d if abs(d) > tol else math.copysign(tol, m)
        fb = float(f(b))
        if not math.isfinite(fb):
            raise ConvergenceError(f"the root's function is not finite at {b:.6g} inside [{lo:.6g}, {hi:.6g}]")
    raise ConvergenceError(f"no root to {xtol:.3g} in {maxiter} evaluations over [{lo:.6g}, {hi:.6g}]")
