"""Model no more than a scene needs: choose N (and dt) to meet a tolerance, with evidence.

The error of each quantity of interest is *estimated*, never taken from an exact solution:
Richardson extrapolation between successive refinements, with the order observed from
the last three levels; an answer is accepted only once the differences shrink steadily at
a plausible order, so a chance agreement of two coarse levels cannot pass for convergence. Static problems double N;
dynamic problems first halve dt until the time error is below a quarter of the
tolerance, then double N. Where the problem leaves
``alpha`` open, the candidates it lists are compared on the first levels and the one with
the smallest estimated error is kept (director inertia is an accuracy knob).
"""
from __future__ import annotations

import math
import time

import attrs
import numpy as np

from .errors import ConvergenceError, InputError
from .validation import positive


@attrs.frozen
class ToleranceResult:
    problem: object
    result: object = attrs.field(repr=False)
    summary: dict = attrs.field(repr=False)
    n_points_used: int
    dt_used: float | None
    estimate: dict
    observed_order: dict
    levels: list = attrs.field(repr=False)
    alpha_used: float
    wall_time_s: float


def _values(summary, keys):
    return {k: np.atleast_1d(np.asarray(summary[k], dtype=float)) for k in keys}


def _relative(a, b):
    """max |a - b| / max |b| (scalar or history)."""
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def _estimates(values, nominal_order, ratio=2.0):
    """Richardson estimate of the last level's error per key, the order used, and whether the
    sequence looks asymptotic: the last (up to three) differences shrink steadily and the
    observed order is plausible (between 0.5 and the nominal order + 2)."""
    est, orders, asymptotic = {}, {}, True
    for k in values[-1]:
        diffs = [_relative(values[i][k], values[i - 1][k]) for i in range(max(1, len(values) - 3), len(values))]
        d1 = diffs[-1]
        p = nominal_order
        if len(diffs) >= 2 and diffs[-2] > 0 and d1 > 0:
            p = math.log(diffs[-2] / d1) / math.log(ratio)
            asymptotic &= 0.5 <= p <= nominal_order + 2.0 and all(a > b for a, b in zip(diffs, diffs[1:]))
            p = float(np.clip(p, 0.5, 8.0))
        else:
            asymptotic &= d1 == 0.0
        est[k] = d1 / (ratio**p - 1.0)
        orders[k] = p
    return est, orders, asymptotic


def _nominal(problem):
    """The order in N the problem's theory predicts (``nominal_order()``; 2 by default)."""
    return float(problem.nominal_order()) if hasattr(problem, "nominal_order") else 2.0


def grading_from_indicator(problem, n_probe=16) -> float:
    """The grading of a problem's mesh family from its refinement indicator.

    One probe solve on ``n_probe`` uniform elements gives the indicator per element; the
    exponential family ``(1 - exp(-g s)) / (1 - exp(-g))`` makes the end elements' sizes
    differ by ``exp(g)``, so ``g`` is taken as the log of the indicator's ratio between the
    last and the first interior elements (0 for a flat indicator; at most 8). Doubling N on
    that family nests the meshes, so Richardson applies unchanged.
    """
    probe = problem.with_settings(n_points=n_probe, mesh=None, grading=0.0)
    ind = probe.indicator(probe.solve())
    return float(np.clip(math.log(max(ind[-2], 1e-300) / max(ind[1], 1e-300)), 0.0, 8.0))


def _static_levels(problem, keys, tol, n0, max_points, log, graded=False):
    """Double N until the Richardson estimate <= tol (on graded meshes, if asked)."""
    levels, values = [], []
    if graded:
        problem = problem.with_settings(grading=grading_from_indicator(problem))
        log(f"  grading from the indicator: {problem.grading:.3g}")

    def at(n):
        return problem.with_settings(n_points=n)

    p = at(n0)
    while True:
        start = time.perf_counter()
        result = p.solve()
        summary = p.summary(result)
        values.append(_values(summary, keys))
        levels.append({"n_points": p.n_points, "wall_time_s": time.perf_counter() - start})
        if len(values) >= 2:
            est, orders, asymptotic = _estimates(values, _nominal(problem))
            levels[-1]["estimate"] = max(est.values())
            log(f"  N={p.n_points:<6d} estimated error {max(est.values()):.2e}")
            if len(values) >= 3 and asymptotic and max(est.values()) <= tol:
                return p, result, summary, est, orders, levels
        if p.n_points * 2 > max_points:
            raise ConvergenceError(f"tolerance {tol:g} not met with up to {max_points} points")
        p = at(p.n_points * 2)


def _time_converged(problem, keys, tol, log):
    """Halve dt at fixed N until the time error estimate (order 2) is below tol."""
    values, dt = [], problem.t_end / 100.0
    while True:
        record = max(1, round((problem.t_end / 50.0) / dt))
        p = problem.with_settings(dt=dt, record_every=record)
        result = p.solve()
        summary = p.summary(result)
        values.append(_values(summary, keys))
        if len(values) >= 2:
            est = _estimates(values[-2:], 2.0)[0]
            if max(est.values()) <= tol:
                return p, result, summary, max(est.values())
        dt /= 2.0
        if dt < problem.t_end * 1e-6:
            raise ConvergenceError(f"time error above {tol:g} even at dt = {dt:g}")


def _dynamic_levels(problem, keys, tol, n0, max_points, log):
    levels, values = [], []
    n = n0
    while True:
        start = time.perf_counter()
        p, result, summary, time_est = _time_converged(problem.with_settings(n_points=n), keys, tol / 4.0, log)
        values.append(_values(summary, keys))
        levels.append({"n_points": n, "dt": p.dt, "time_estimate": time_est,
                       "wall_time_s": time.perf_counter() - start})
        if len(values) >= 2:
            est, orders, asymptotic = _estimates(values, _nominal(problem))
            total = {k: v + time_est for k, v in est.items()}
            levels[-1]["estimate"] = max(total.values())
            log(f"  N={n:<5d} dt={p.dt:.3g}  estimated error {max(total.values()):.2e}")
            if len(values) >= 3 and asymptotic and max(total.values()) <= tol:
                return p, result, summary, total, orders, levels
        if n * 2 > max_points:
            raise ConvergenceError(f"tolerance {tol:g} not met with up to {max_points} points")
        n *= 2


def solve_to_tolerance(problem, tol, *, keys=None, alpha="auto", n0=None, max_points=2048, graded=False,
                       log=lambda msg: None) -> ToleranceResult:
    """The cheapest refinement (within the sequence tried) whose estimated error is <= ``tol``.

    Parameters
    ----------
    problem : Problem
        Any problem with ``n_points`` (and, if dynamic, ``dt`` and ``t_end``).
    tol : float
        Target relative error of every quantity (``problem.tolerance_quantities``).
    alpha : "auto" or float or None
        "auto": choose among ``problem.tolerance_alphas``; a number fixes it; None keeps
        the problem's own.
    graded : bool
        Static problems with ``indicator`` and ``grading``: refine on a graded mesh family whose
        grading comes from the indicator (see :func:`grading_from_indicator`).
    """
    tol = positive("tol", tol)
    keys = tuple(keys or getattr(problem, "tolerance_quantities", ()))
    if not keys or "n_points" not in problem.fields():
        raise InputError("tol", tol, "a problem with n_points and tolerance_quantities")
    start = time.perf_counter()
    dynamic = "integrator" in problem.fields()
    n0 = n0 or (4 if dynamic else 2)
    candidates = getattr(problem, "tolerance_alphas", ()) if alpha == "auto" else ()
    if alpha not in ("auto", None):
        problem = problem.with_settings(alpha=float(alpha))
    if len(candidates) > 1:
        scores = {}
        for a in candidates:  # compare on two cheap levels (a time-converged pair for dynamics)
            q = problem.with_settings(alpha=a)
            if dynamic:
                q = q.with_settings(dt=q.t_end / 200.0, record_every=4)
            vals = [_values(q.with_settings(n_points=n).summary(q.with_settings(n_points=n).solve()), keys)
                    for n in (2 * n0, 4 * n0)]
            scores[a] = max(_relative(vals[1][k], vals[0][k]) for k in keys)
        best = min(scores, key=scores.get)
        log(f"  alpha candidates {scores} -> alpha = {best:g}")
        problem = problem.with_settings(alpha=best)
    if dynamic:
        p, result, summary, est, orders, levels = _dynamic_levels(problem, keys, tol, n0, max_points, log)
    else:
        if graded and not (hasattr(problem, "indicator") and "grading" in problem.fields()):
            raise InputError("graded", True, f"a problem with an indicator and a grading ({problem.name} has none)")
        p, result, summary, est, orders, levels = _static_levels(problem, keys, tol, n0, max_points, log,
                                                                 graded=graded)
    return ToleranceResult(problem=p, result=result, summary=summary, n_points_used=p.n_points,
                           dt_used=getattr(p, "dt", None), estimate=est, observed_order=orders, levels=levels,
                           alpha_used=float(p.alpha), wall_time_s=time.perf_counter() - start)
