"""Convergence study: error against the exact solution as N doubles, with observed orders.

Generic over :class:`Studyable` and :class:`Refinable` problems: the error keys are the
problem's ``study_errors`` and the methods its ``study_methods()``. Methods whose step
is tied to N (explicit integrators) are left out: the spatial study runs implicit steps.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ...core.errors import InputError
from ...services.plotting import Curve, Panel, save_panels
from ...solvers import integrator_class
from ..problem import Refinable, Studyable, require, runs_in_time
from ..sweep import map_cases, problem_case, rebuild


def study_keys(problem) -> list:
    """The error keys a study charts; refused (status 2) when the problem names none."""
    require(problem, Studyable, "a study")
    if not problem.study_errors:
        raise InputError("problem", problem.name, "study_errors naming the keys of errors() to chart")
    return list(problem.study_errors)


def _explicit(problem) -> bool:
    return runs_in_time(problem) and integrator_class(problem.integrator)[0].explicit


def errors_of_case(case) -> dict:
    """Solve one case (:func:`~cosserat_strings.framework.meta.sweep.problem_case`, or the problem
    itself in this process) and return its errors against the references."""
    p = rebuild(case) if isinstance(case, dict) else case
    result = p.solve()
    exact, reduced = p.references(result)
    return p.errors(p.summary(result), exact, reduced)


def convergence(problem, out_dir, log=print, sizes=(4, 8, 16, 32, 64), executor=None) -> dict:
    """Errors against N for each method; the runs are independent and go through ``executor``
    (serial when None: see :func:`~cosserat_strings.framework.meta.sweep.executor_for`)."""
    out_dir = Path(out_dir)
    require(problem, Refinable, "the convergence study")
    keys = study_keys(problem)
    methods = problem.study_methods()
    rows, orders = [], {}
    runs = []
    for label, settings in methods.items():
        for n in sizes:
            p = problem.with_settings(**settings).refined(n)
            if not _explicit(p):  # an explicit step is tied to N; the spatial study uses implicit steps
                runs.append((label, n, p))
    cases = [p if executor is None else problem_case(p) for _, _, p in runs]
    errors = map_cases(errors_of_case, cases, executor)
    for (label, n, _), err in zip(runs, errors):
        rows.append({"method": label, "n_points": n, **{k: err[k] for k in keys}})
        log(f"  {label:<30s} N={n:<5d} " + " ".join(f"{k} {err[k]:.3e}" for k in keys))
    for label in methods:
        rs = [r for r in rows if r["method"] == label]
        for k in keys:
            ns = np.array([r["n_points"] for r in rs[-3:]], float)
            es = np.array([r[k] for r in rs[-3:]], float)
            if len(ns) >= 2 and np.all(es > 0):
                orders[f"{label}: {k}"] = float(-np.polyfit(np.log(ns), np.log(es), 1)[0])
    with open(out_dir / "convergence.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["method", "n_points", *keys])
        w.writeheader()
        w.writerows(rows)
    panels = []
    for k in keys:
        curves = [Curve([r["n_points"] for r in rows if r["method"] == m],
                        [r[k] for r in rows if r["method"] == m],
                        f"{m} (order {orders.get(f'{m}: {k}', float('nan')):.2f})", "o-") for m in methods
                  if any(r["method"] == m for r in rows)]
        panels.append(Panel(curves, "N (Cosserat points)", f"relative error: {k}", f"{problem.name}: {k}",
                            "log", "log"))
    figure = save_panels(out_dir / "convergence.png", panels)
    for name, p in orders.items():
        log(f"  observed order {name}: {p:.2f}")
    return {"runs": rows, "observed_orders": orders, "csv": str(out_dir / "convergence.csv"),
            "figure": str(figure)}
