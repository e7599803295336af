"""Work-precision study: error against the exact solution vs wall time, one curve per method.

Generic over :class:`Studyable` problems: ``study_errors`` (the error keys to chart),
``study_methods()`` (label -> settings) and ``study_refinements()`` (a list of settings
such as ``{"n_points": 8, "dt": 1e-3}``). :class:`Dynamic` and :class:`Refinable`
problems are also integrated by scipy's ``solve_ivp`` on the same semi-discrete
equations, refined by its tolerance.
"""
from __future__ import annotations

import csv
import time
from pathlib import Path

from ...services.plotting import save_figure
from ..problem import Dynamic, Refinable
from ..semidiscrete import solve_with_scipy
from .convergence import study_keys

SCIPY_METHODS = ("RK45", "DOP853", "Radau")


def _timed(fn, min_time=0.3, repeats=3):
    """Best of up to ``repeats`` runs for short runs (the machine is noisy), one for long ones."""
    best, out = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
        if best > min_time:
            break
    return best, out


def _pareto(points):
    """Indices of the runs no other run beats in both cost and error."""
    order = sorted(range(len(points)), key=lambda i: points[i][0])
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def work_precision(problem, out_dir, log=print, scipy_tolerances=(1e-4, 1e-6, 1e-8, 1e-10)) -> dict:
    """Run the sweep, write ``work_precision.csv`` and ``work_precision.png``; returns a summary."""
    out_dir = Path(out_dir)
    keys = study_keys(problem)
    runs = []

    def errors_of(p, result):
        return p.errors(p.summary(result), p.references(result)[0], None)

    methods = problem.study_methods()
    refinements = problem.study_refinements()
    for label, settings in methods.items():
        for ref in refinements:
            p = problem.with_settings(**{**settings, **ref})
            wall, result = _timed(p.solve)
            err = errors_of(p, result)
            runs.append({"method": label, **ref, "wall_time_s": wall, **{k: err[k] for k in keys}})
            log(f"  {label:<34s} " + " ".join(f"{k}={v:g}" for k, v in ref.items())
                + f"  {wall:8.4f} s  " + " ".join(f"{k} {err[k]:.2e}" for k in keys))
    if isinstance(problem, Dynamic) and isinstance(problem, Refinable) and problem.knob is not None:
        ns = sorted({r["n_points"] for r in refinements if "n_points" in r})
        knobs = sorted({s.get(problem.knob, problem.knob_value()) for s in methods.values()})
        for method in SCIPY_METHODS:
            for knob in knobs:
                for n in ns[-2:]:
                    for tol in scipy_tolerances[: (2 if method == "Radau" else None)]:
                        p = problem.with_knob(knob).refined(n)
                        wall, result = _timed(lambda p=p, tol=tol: solve_with_scipy(
                            p.build(), p.t_end, method, rtol=tol, atol=tol * 1e-2, t_eval=p.record_times()))
                        err = errors_of(p, result)
                        label = f"solve_ivp-{method}, {problem.knob}={knob:g}"
                        runs.append({"method": label, "n_points": n, "rtol": tol, "wall_time_s": wall,
                                     **{k: err[k] for k in keys}})
                        log(f"  {label:<34s} n_points={n} rtol={tol:g}  {wall:8.4f} s  "
                            + " ".join(f"{k} {err[k]:.2e}" for k in keys))
    columns = ["method", "n_points", "dt", "rtol", "wall_time_s", *keys]
    with open(out_dir / "work_precision.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in runs:
            w.writerow({c: r.get(c, "") for c in columns})
    methods = list(dict.fromkeys(r["method"] for r in runs))
    path = _plot(out_dir / "work_precision.png", runs, keys, methods, problem.name)
    summary = {"runs": runs, "csv": str(out_dir / "work_precision.csv"), "figure": str(path)}
    for key in keys:
        for target in (1e-2, 1e-3, 1e-4):
            ok = [r for r in runs if r[key] <= target]
            if ok:
                best = min(ok, key=lambda r: r["wall_time_s"])
                summary[f"cheapest_{key}_below_{target:g}"] = best
                log(f"  cheapest run with {key} <= {target:g}: {best['method']} "
                    + " ".join(f"{k}={best[k]}" for k in ("n_points", "dt", "rtol") if k in best)
                    + f" in {best['wall_time_s']:.4f} s")
    return summary


def _colour(i):
    import matplotlib.pyplot as plt

    return plt.cm.tab20(i % 20)


def _plot(path, runs, keys, methods, title):
    """Every run as a faint marker, each method's Pareto front as a line, the front's
    points labelled by N and dt (or rtol)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(keys), figsize=(7.5 * len(keys), 5.5), squeeze=False)
    for ax, key in zip(axes[0], keys):
        for i, m in enumerate(methods):
            rs = [r for r in runs if r["method"] == m and r[key] > 0]
            if not rs:
                continue
            pts = [(r["wall_time_s"], r[key]) for r in rs]
            color = _colour(i)
            marker = "s" if m.startswith("solve_ivp") else "o"
            ax.plot(*zip(*pts), marker, color=color, ms=3, alpha=0.4)
            front = _pareto(pts)
            ax.plot([pts[j][0] for j in front], [pts[j][1] for j in front], "-" + marker, color=color, ms=4,
                    label=m)
            for j in front:
                r = rs[j]
                tag = f"N{r['n_points']}" + (f",dt{r['dt']:g}" if "dt" in r else "") + \
                      (f",tol{r['rtol']:g}" if "rtol" in r else "")
                ax.annotate(tag, pts[j], fontsize=5, color=color, xytext=(2, 2), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(f"relative error: {key}")
        ax.set_title(f"{title} work-precision: {key} (lines: Pareto front of each method)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    return save_figure(fig, path, dpi=120)
