"""Model no more than a scene needs: choose N (and dt) to meet a tolerance, with evidence.

The error of each quantity of interest is *estimated*, never taken from an exact solution:
Richardson extrapolation between successive refinements, with the order observed from
the last levels; an answer is accepted only once three successive differences shrink
steadily at one plausible order, so neither a chance agreement of two coarse levels nor a
sign change of the error between them can pass for convergence.
Static problems double N; dynamic problems double N and halve dt together. Where the problem leaves its accuracy knob
open (director inertia ``alpha`` for strings), the values it lists are compared on the
first levels and the one with the smallest estimated error is kept.

A problem takes part by declaring the :class:`~cosserat_strings.framework.meta.problem.Refinable`
capability (and :class:`~cosserat_strings.framework.meta.problem.Dynamic` to refine dt,
:class:`~cosserat_strings.framework.meta.problem.Graded` for graded meshes).
"""
from __future__ import annotations

import math
import time

import attrs
import numpy as np

from ..core.errors import ConvergenceError, InputError
from ..core.validation import positive
from ..solvers import integrator_class
from .problem import Dynamic, Graded, Refinable, relative_difference, require, runs_in_time
from .sweep import map_cases, problem_case, rebuild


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
    alpha_used: float | None
    wall_time_s: float


def _values(summary, keys):
    return {k: np.atleast_1d(np.asarray(summary[k], dtype=float)) for k in keys}


def _estimates(values, nominal_order, ratio=2.0, measure=relative_difference, mixed=False):
    """Richardson estimate of the last level's error per key, the order used, and whether the
    sequence looks asymptotic.

    Asymptotic means: the last three differences between levels shrink steadily, the two
    orders they show agree (within a quarter of their mean), and that order is plausible
    (at least 1, at most the nominal order + 2.5). Two orders are needed because one can
    mislead: a sign change of the error between coarse levels shows a chance "order" of 4
    for a second-order method from three levels, and is then refuted by the fourth. The
    estimate is the last difference over ``ratio^p - 1`` with ``p`` the last observed order
    (for ``mixed`` sequences at most the nominal one), the differences in the problem's own
    error measure ``measure(a, b)``."""
    est, orders, asymptotic = {}, {}, True
    for k in values[-1]:
        shapes = {np.shape(v[k]) for v in values}
        if len(shapes) > 1:
            raise InputError("quantities", k, f"a quantity of the same shape at every refinement (got shapes "
                             f"{sorted(shapes)}): a list whose length follows N cannot be compared level to level")
        diffs = [measure(values[i][k], values[i - 1][k]) for i in range(max(1, len(values) - 3), len(values))]
        d1 = diffs[-1]
        p = nominal_order
        if all(d > 0 for d in diffs) and len(diffs) >= 2:
            ps = [math.log(a / b) / math.log(ratio) for a, b in zip(diffs, diffs[1:])]
            p = ps[-1]
            steady = len(ps) >= 2 and abs(ps[-1] - ps[-2]) <= 0.25 * abs(ps[-1] + ps[-2]) / 2
            asymptotic &= steady and all(1.0 <= q <= nominal_order + 2.5 for q in ps[-2:])
            p = float(np.clip(p, 0.5, 8.0))
        else:
            asymptotic &= d1 == 0.0
        # Richardson at the observed order; for ``mixed`` sequences (space and time refined
        # together, two error terms of different orders) never above the nominal one, since
        # the faster term makes the observed order overstate how fast the rest will go
        est[k] = d1 / (ratio ** (min(p, nominal_order) if mixed else p) - 1.0)
        orders[k] = p
    return est, orders, asymptotic


def grading_from_indicator(problem, n_probe=16) -> float:
    """The grading of a problem's mesh family from its refinement indicator.

    One probe solve on ``n_probe`` uniform elements gives the indicator per element; the
    exponential family ``(1 - exp(-g s)) / (1 - exp(-g))`` makes the end elements' sizes
    differ by ``exp(g)``, so ``g`` is taken as the log of the indicator's ratio between the
    last and the first interior elements (0 for a flat indicator; at most 8). Doubling N on
    that family nests the meshes, so Richardson applies unchanged.
    """
    probe = problem.with_grading(0.0).refined(n_probe)
    ind = probe.indicator(probe.solve())
    return float(np.clip(math.log(max(ind[-2], 1e-300) / max(ind[1], 1e-300)), 0.0, 8.0))


def _static_levels(problem, keys, tol, n0, max_points, log, graded=False):
    """Double N until the Richardson estimate <= tol (on graded meshes, if asked)."""
    levels, values = [], []
    if graded:
        grading = grading_from_indicator(problem)
        problem = problem.with_grading(grading)
        log(f"  grading from the indicator: {grading:.3g}")
    p = problem.refined(n0)
    while True:
        start = time.perf_counter()
        result = p.solve()
        summary = p.summary(result)
        values.append(_values(summary, keys))
        levels.append({"n_points": p.size(), "wall_time_s": time.perf_counter() - start})
        if len(values) >= 2:
            est, orders, asymptotic = _estimates(values, problem.nominal_order(), measure=problem.difference)
            levels[-1]["estimate"] = max(est.values())
            log(f"  N={p.size():<6d} estimated error {max(est.values()):.2e}")
            if len(values) >= 4 and asymptotic and max(est.values()) <= tol:
                return p, result, summary, est, orders, levels
        if p.size() * 2 > max_points:
            raise ConvergenceError(f"tolerance {tol:g} not met with up to {max_points} points")
        p = problem.refined(p.size() * 2)


def _first_step(problem, n0) -> float:
    """The coarsest level's step: ``t_end / 100``, or the problem's own step if finer, and
    never above an explicit integrator's stable step at ``n0`` points."""
    dt = problem.t_end / 100.0
    if problem.dt:
        dt = min(dt, problem.dt)
    first = problem.refined(n0)
    if integrator_class(first.integrator)[0].explicit:
        dt = min(dt, first.with_settings(dt=None).time_step())
    return dt


def _dynamic_levels(problem, keys, tol, n0, max_points, log):
    """Double N and halve dt together until the estimate <= tol.

    Space and time are refined at once, so that each level costs a few times the one
    before (a level at half the step and twice the points) and the whole sequence about
    twice the last. The error ``C_s N^-p + C_t dt^q`` then shrinks at the lower of the two
    orders, which the acceptance rule asks to see steadily; the nominal order is
    ``min(p, q)``."""
    levels, values = [], []
    n, dt = n0, _first_step(problem, n0)
    nominal = min(problem.nominal_order(), float(integrator_class(problem.integrator)[0].order))
    while True:
        start = time.perf_counter()
        p = problem.refined(n).with_step(dt, records=50)
        result = p.solve()
        summary = p.summary(result)
        values.append(_values(summary, keys))
        levels.append({"n_points": n, "dt": dt, "wall_time_s": time.perf_counter() - start})
        if len(values) >= 2:
            est, orders, asymptotic = _estimates(values, nominal, measure=problem.difference, mixed=True)
            levels[-1]["estimate"] = max(est.values())
            log(f"  N={n:<5d} dt={dt:.3g}  estimated error {max(est.values()):.2e}")
            if len(values) >= 4 and asymptotic and max(est.values()) <= tol:
                return p, result, summary, est, orders, levels
            history = [lv["estimate"] for lv in levels[1:]]
            if len(history) >= 4 and not history[-1] < 0.5 * history[-4]:
                shown = ", ".join(f"{e:.2g}" for e in history[-4:])
                raise ConvergenceError(f"the error does not shrink as N doubles and dt halves (estimates {shown} "
                                       f"up to N = {n}, dt = {dt:g}): the motion is not smooth at this resolution "
                                       "(an instability, e.g. compressed elements buckling?)")
        if n * 2 > max_points:
            raise ConvergenceError(f"tolerance {tol:g} not met with up to {max_points} points")
        n, dt = 2 * n, 0.5 * dt


def summary_of_case(case) -> dict:
    """Solve one case (a problem, or :func:`~cosserat_strings.framework.meta.sweep.problem_case`'s
    dict on a worker) and return its summary."""

    p = rebuild(case) if isinstance(case, dict) else case
    return p.summary(p.solve())


def solve_to_tolerance(problem, tol, *, keys=None, alpha="auto", n0=None, max_points=2048, graded=False,
                       log=lambda msg: None, executor=None) -> ToleranceResult:
    """The cheapest refinement (within the sequence tried) whose estimated error is <= ``tol``.

    Parameters
    ----------
    problem : Refinable problem
        Dynamic problems (:class:`Dynamic`) have their time step refined too.
    tol : float
        Target relative error of every quantity (``problem.quantities``, or ``keys``).
    alpha : "auto" or float or None
        The accuracy knob: "auto" chooses among ``problem.knob_values``; a number fixes it;
        None keeps the problem's own.
    graded : bool
        Refine on the problem's graded mesh family (:class:`Graded`), its grading taken
        from the indicator (see :func:`grading_from_indicator`).
    executor : concurrent.futures.Executor, optional
        Runs the independent solves (the two cheap levels of every candidate of the knob) at
        once. The refinement levels themselves run one after another: from the fourth on,
        each decides whether the next is needed, and the last one's result is returned.
    """
    tol = positive("tol", tol)
    require(problem, Refinable, "tol=")
    keys = tuple(keys or problem.quantities)
    if not keys:
        raise InputError("tol", tol, f"a problem with quantities of interest ({problem.name} lists none)")
    if graded:
        require(problem, Graded, "graded=True")
    start = time.perf_counter()
    dynamic = runs_in_time(problem)
    if dynamic:
        require(problem, Dynamic, "tol=")
    n0 = n0 or (4 if dynamic else 2)
    candidates = problem.knob_values if alpha == "auto" and problem.knob is not None else ()
    if alpha not in ("auto", None):
        problem = problem.with_knob(float(alpha))
    if len(candidates) > 1:

        runs = []
        for a in candidates:  # compare on two cheap levels (a time-converged pair for dynamics)
            q = problem.with_knob(a)
            if dynamic:
                q = q.with_step(q.t_end / 200.0, records=50)
            runs += [q.refined(n) for n in (2 * n0, 4 * n0)]
        cases = runs if executor is None else [problem_case(r) for r in runs]
        summaries = map_cases(summary_of_case, cases, executor)
        scores = {}
        for i, a in enumerate(candidates):
            vals = [_values(s, keys) for s in summaries[2 * i: 2 * i + 2]]
            scores[a] = max(problem.difference(vals[1][k], vals[0][k]) for k in keys)
        best = min(scores, key=scores.get)
        log(f"  {problem.knob} candidates {scores} -> {problem.knob} = {best:g}")
        problem = problem.with_knob(best)
    if dynamic:
        p, result, summary, est, orders, levels = _dynamic_levels(problem, keys, tol, n0, max_points, log)
    else:
        p, result, summary, est, orders, levels = _static_levels(problem, keys, tol, n0, max_points, log,
                                                                 graded=graded)
    return ToleranceResult(problem=p, result=result, summary=summary, n_points_used=p.size(),
                           dt_used=p.time_step() if dynamic else None, estimate=est, observed_order=orders,
                           levels=levels, alpha_used=p.knob_value(), wall_time_s=time.perf_counter() - start)


def per_quantity(problem, tol, *, graded=False) -> dict:
    """The knob chosen for each quantity of interest on its own (``tolerance.per_quantity``):
    for each, the knob value, N and dt used, the estimate and, where ``exact()`` exists, the true error."""
    out = {}
    for key in problem.quantities:
        one = solve_to_tolerance(problem, tol, keys=(key,), alpha="auto", graded=graded)
        ex, red = one.problem.references(one.result)
        true = one.problem.errors(one.summary, ex, red) if ex is not None else {}
        out[key] = {"alpha_used": one.alpha_used, "n_points_used": one.n_points_used, "dt_used": one.dt_used,
                    "error_estimate": one.estimate[key], "true_error": true.get(key)}
    return out
