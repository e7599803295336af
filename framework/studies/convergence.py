"""Convergence study: error against the exact solution as N doubles, with observed orders.

Generic over problems with ``n_points``, ``exact()`` and ``errors()``; the error keys are the
problem's ``study_errors`` (all of ``errors()`` otherwise) and the methods its
``study_methods()`` (alpha values by default). Dynamic problems run at a fixed small step.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..plotting import Curve, Panel, save_panels


def convergence(problem, out_dir, log=print, sizes=(4, 8, 16, 32, 64)) -> dict:
    out_dir = Path(out_dir)
    methods = problem.study_methods() if hasattr(problem, "study_methods") else {
        f"alpha={a:g}": {"alpha": a} for a in (0.0, 1.0, 2.0, 3.0)}
    keys = list(getattr(problem, "study_errors", ()))
    rows, orders = [], {}
    for label, settings in methods.items():
        settings = {k: v for k, v in settings.items() if k in problem.fields()}
        for n in sizes:
            p = problem.with_settings(**settings, n_points=n)
            if "integrator" in p.fields() and p.integrator == "central-difference":
                continue  # its step is tied to N; the spatial study uses implicit steps
            result = p.solve()
            exact, reduced = p.references(result)
            err = p.errors(p.summary(result), exact, reduced)
            keys = keys or [k for k in err if "drift" not in k and "reduced" not in k]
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
