"""Stability study: the largest stable step of each integrator, and energy drift against dt.

For a :class:`Dynamic`, :class:`Studyable` problem:

1. for each registered integrator and each of the problem's ``stability_variants()``
   (director inertia values for strings), the largest ``dt`` that stays stable over the run,
   found by bisection in ``log dt`` (stable: the run finishes and the total energy never
   exceeds its initial value by 10 %), against ``dt_crit = 2 / omega_max`` from the dense
   eigenproblem of the initial state and from the element bound;
2. for the problem's ``large_amplitude(level)`` variants, the maximum relative energy
   drift against ``dt`` per implicit integrator, failures marked.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import scipy.linalg

from .. import registry
from ...core.errors import SolverError
from ...services.plotting import Curve, Panel, save_panels
from ..sweep import map_cases, problem_case, rebuild
from .work_precision import MARKERS


def plt_colour(i):
    """One colour per integrator (tab10), the same in every panel."""
    import matplotlib.pyplot as plt

    return plt.cm.tab10(i % 10)
from ...solvers import critical_time_step
from ..problem import Dynamic, require
from .convergence import study_keys


def integrator_specs() -> list:
    """Every registered integrator, those with an argument at each of their ``study_arguments``."""
    specs = []
    for name, cls in registry.integrators.items():
        args = cls.study_arguments if cls.argument else ()
        specs += [f"{name}:{a:g}" for a in args] if args else [name]
    return specs


def exact_critical_step(model) -> float:
    """2 / omega_max from the dense generalised eigenproblem at the initial state."""
    asm = model.assembler()
    K = asm.csr(asm.internal_force_and_stiffness(model.x0).stiffness).toarray()
    M = asm.csr(asm.mass()).toarray()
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


def stable_step_of_case(args) -> tuple:
    """``largest_stable_step`` of one (problem or problem case, lo, hi): what a worker runs."""
    case, lo, hi = args
    return largest_stable_step(rebuild(case) if isinstance(case, dict) else case, lo, hi)


def stability(problem, out_dir, log=print, t_end=10.0, amplitudes=(2.0, 3.0), executor=None) -> dict:
    """The largest stable step of every integrator on each variant (independent bisections,
    through ``executor``: serial when None), and the energy drift at large amplitude."""
    out_dir = Path(out_dir)
    require(problem, Dynamic, "the stability study")
    study_keys(problem)
    base = problem.with_settings(t_end=t_end, record_every=10**6, force=True)
    variants = base.stability_variants()
    specs = integrator_specs()
    rows, jobs = [], []
    for label, settings in variants.items():
        p_var = base.with_settings(**settings)
        model = p_var.build()
        crit, bound = exact_critical_step(model), critical_time_step(model)
        for integ in specs:
            p = p_var.with_settings(integrator=integ)
            jobs.append((label, integ, crit, bound, (p if executor is None else problem_case(p), 0.25 * crit,
                                                     min(t_end / 4.0, 200.0 * crit))))
    for (label, integ, crit, bound, _), (dt_max, capped) in zip(jobs, map_cases(stable_step_of_case,
                                                                                [j[-1] for j in jobs], executor)):
        rows.append({"integrator": integ, "variant": label, "dt_crit": crit, "dt_crit_bound": bound,
                     "dt_max": dt_max, "ratio": dt_max / crit, "capped": capped})
        log(f"  {label:<10s} {integ:<22s} dt_max/dt_crit = {dt_max / crit:8.3f}"
            + ("  (stable up to the largest step tried)" if capped else ""))
    with open(out_dir / "stability_map.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    positions = list(range(len(variants)))
    curves = [Curve(positions, [r["ratio"] for r in rows if r["integrator"] == integ], integ, "-",
                    {"marker": MARKERS[i % len(MARKERS)], "color": plt_colour(i)}) for i, integ in enumerate(specs)]
    curves.append(Curve(positions, [1.0] * len(positions), "dt_crit = 2/omega_max", "k--"))
    curves.append(Curve(positions, [math.sqrt(3.0)] * len(positions),
                        "linear acceleration theory: sqrt(12)/omega_max", "k:"))
    drift_rows = []
    dts = np.geomspace(3e-3, 0.2, 8)
    panels_drift = []
    implicit = [s for s in specs if not registry.integrators.get(s.split(":")[0]).explicit]
    for amp in amplitudes:
        p_amp = base.large_amplitude(amp)
        if p_amp is None:
            continue
        dcurves = []
        for integ in implicit:
            xs, ys, fails = [], [], []
            for dt in dts:
                ok, drift, reason = run_is_stable(p_amp.with_settings(integrator=integ, dt=float(dt)), growth=1e9)
                drift_rows.append({"level": amp, "integrator": integ, "dt": float(dt),
                                   "max_rel_energy_drift": drift if ok else None, "failed": "" if ok else reason})
                (xs if ok else fails).append(float(dt))
                if ok:
                    ys.append(max(drift, 1e-16))
            k = specs.index(integ)
            dcurves.append(Curve(xs, ys, integ, "-", {"marker": MARKERS[k % len(MARKERS)], "color": plt_colour(k)}))
            if fails:
                dcurves.append(Curve(fails, [1.0] * len(fails), None, "x", {"color": "k"}))
            first = drift_rows[-len(dts)]["max_rel_energy_drift"]
            log(f"  level={amp:g} {integ:<22s} drift at dt={dts[0]:.0e}: "
                + (f"{first:.2e}" if first is not None else "failed")
                + (f"; fails for dt >= {min(fails):.3g}" if fails else "")
                + (f"; largest drift {max(ys):.2e} at dt {xs[int(np.argmax(ys))]:.3g}" if ys else ""))
        panels_drift.append(Panel(dcurves, "dt", "max_t |E - E0| / E0 (x: failed run)",
                                  f"energy drift, large amplitude {amp:g}", "log", "log"))
    csvs, figures = [str(out_dir / "stability_map.csv")], [str(out_dir / "stability_map.png")]
    if drift_rows:
        with open(out_dir / "energy_drift.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(drift_rows[0]))
            w.writeheader()
            w.writerows(drift_rows)
        save_panels(out_dir / "energy_drift.png", panels_drift)
        csvs.append(str(out_dir / "energy_drift.csv"))
        figures.append(str(out_dir / "energy_drift.png"))
    save_panels(out_dir / "stability_map.png", [Panel(curves, "variant: " + ", ".join(
        f"{i} = {lab}" for i, lab in enumerate(variants)), "dt_max / dt_crit",
        f"{problem.name}: largest stable step", "linear", "log")], width=7.5, height=5.5)
    return {"stability_map": rows, "energy_drift": drift_rows, "csv": csvs, "figure": figures}
