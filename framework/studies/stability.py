"""Stability study: the largest stable step of each integrator, and energy drift against dt.

For a dynamic problem (fields ``integrator``, ``alpha``, ``dt``, ``t_end``):

1. for each integrator and alpha, the largest ``dt`` that stays stable over the run,
   found by bisection in ``log dt`` (stable: the run finishes and the total energy never
   exceeds its initial value by 10 %), against ``dt_crit = 2 / omega_max`` from the dense
   eigenproblem of the initial state and from the element bound;
2. for a large-amplitude version of the problem, the maximum relative energy drift
   against ``dt`` per integrator, failures marked.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import scipy.linalg

from ..assembly import Assembler
from ..errors import SolverError
from ..plotting import Curve, Panel, save_panels
from ..stability import critical_time_step

INTEGRATORS = ("central-difference", "linear-acceleration", "average-acceleration", "hht-alpha:-0.05",
               "hht-alpha:-0.1", "hht-alpha:-0.3", "energy-momentum")
ALPHAS = (0.5, 1.0, 2.0, 3.0)


def exact_critical_step(model) -> float:
    """2 / omega_max from the dense generalised eigenproblem at the initial state."""
    asm = Assembler(model, storage="dense")
    K = asm.as_matrix(asm.internal_force_and_stiffness(model.x0)[1]).copy()
    M = asm.as_matrix(asm.mass())
    return 2.0 / math.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True).max())


def run_is_stable(problem, growth=0.1):
    """``(stable, max relative energy drift, reason)`` of one run."""
    try:
        traj = problem.solve()
    except SolverError as exc:
        return False, math.inf, exc.reason
    E = traj.total_energy
    drift = float(np.max(np.abs(E - E[0])) / abs(E[0]))
    if np.max(E) > E[0] * (1 + growth):
        return False, drift, "energy grew"
    return True, drift, ""


def largest_stable_step(problem, lo, hi, iterations=10):
    """Bisection in log dt between a stable ``lo`` and ``hi``; returns (dt_max, capped)."""
    if not run_is_stable(problem.with_settings(dt=lo))[0]:
        return 0.0, False
    if run_is_stable(problem.with_settings(dt=hi))[0]:
        return hi, True
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        if run_is_stable(problem.with_settings(dt=mid))[0]:
            lo = mid
        else:
            hi = mid
    return lo, False


def stability(problem, out_dir, log=print, t_end=10.0, amplitudes=(2.0, 3.0)) -> dict:
    out_dir = Path(out_dir)
    base = problem.with_settings(t_end=t_end, record_every=10**6, force=True)
    rows = []
    for alpha in ALPHAS:
        p_alpha = base.with_settings(alpha=alpha)
        model = p_alpha.build()
        crit, bound = exact_critical_step(model), critical_time_step(model)
        for integ in INTEGRATORS:
            p = p_alpha.with_settings(integrator=integ)
            dt_max, capped = largest_stable_step(p, 0.25 * crit, min(t_end / 4.0, 200.0 * crit))
            rows.append({"integrator": integ, "alpha": alpha, "dt_crit": crit, "dt_crit_bound": bound,
                         "dt_max": dt_max, "ratio": dt_max / crit, "capped": capped})
            log(f"  alpha={alpha:<4g} {integ:<22s} dt_max/dt_crit = {dt_max / crit:8.3f}"
                + ("  (stable up to the largest step tried)" if capped else ""))
    with open(out_dir / "stability_map.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    curves = [Curve(list(ALPHAS), [r["ratio"] for r in rows if r["integrator"] == integ], integ, "o-")
              for integ in INTEGRATORS]
    curves.append(Curve(list(ALPHAS), [1.0] * len(ALPHAS), "dt_crit = 2/omega_max", "k--"))
    curves.append(Curve(list(ALPHAS), [math.sqrt(3.0)] * len(ALPHAS),
                        "linear acceleration theory: sqrt(12)/omega_max", "k:"))
    drift_rows = []
    dts = np.geomspace(3e-3, 0.2, 8)
    panels_drift = []
    for amp in amplitudes:
        p_amp = base.with_settings(stretch0=amp, spin0=2.0 * amp / 2.0, alpha=1.0)
        dcurves = []
        for integ in ("average-acceleration", "hht-alpha:-0.1", "hht-alpha:-0.3", "energy-momentum"):
            xs, ys, fails = [], [], []
            for dt in dts:
                ok, drift, reason = run_is_stable(p_amp.with_settings(integrator=integ, dt=float(dt)), growth=1e9)
                drift_rows.append({"stretch0": amp, "integrator": integ, "dt": float(dt),
                                   "max_rel_energy_drift": drift if ok else None, "failed": "" if ok else reason})
                (xs if ok else fails).append(float(dt))
                if ok:
                    ys.append(max(drift, 1e-16))
            dcurves.append(Curve(xs, ys, integ, "o-"))
            if fails:
                dcurves.append(Curve(fails, [1.0] * len(fails), None, "x", {"color": "k"}))
            first = drift_rows[-len(dts)]["max_rel_energy_drift"]
            log(f"  stretch0={amp:g} {integ:<22s} drift at dt={dts[0]:.0e}: "
                + (f"{first:.2e}" if first is not None else "failed")
                + (f"; fails for dt >= {min(fails):.3g}" if fails else "")
                + (f"; largest drift {max(ys):.2e} at dt {xs[int(np.argmax(ys))]:.3g}" if ys else ""))
        panels_drift.append(Panel(dcurves, "dt", "max_t |E - E0| / E0 (x: failed run)",
                                  f"energy drift, stretch0={amp:g}", "log", "log"))
    with open(out_dir / "energy_drift.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(drift_rows[0]))
        w.writeheader()
        w.writerows(drift_rows)
    save_panels(out_dir / "stability_map.png", [Panel(curves, "alpha (director inertia)", "dt_max / dt_crit",
                                                      f"{problem.name}: largest stable step", "linear", "log")],
                width=7.5, height=5.5)
    save_panels(out_dir / "energy_drift.png", panels_drift)
    return {"stability_map": rows, "energy_drift": drift_rows,
            "csv": [str(out_dir / "stability_map.csv"), str(out_dir / "energy_drift.csv")],
            "figure": [str(out_dir / "stability_map.png"), str(out_dir / "energy_drift.png")]}
