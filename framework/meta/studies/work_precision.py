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

from ...core.errors import InputError
from ...services.plotting import save_figure
from ..problem import Refinable, runs_in_time
from ..semidiscrete import solve_with_scipy
from ..sweep import SerialExecutor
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


def work_precision(problem, out_dir, log=print, scipy_tolerances=(1e-4, 1e-6, 1e-8, 1e-10), executor=None) -> dict:
    """Run the sweep, write ``work_precision.csv`` and ``work_precision.png``; returns a summary.

    Its runs are timed, and runs sharing the cores would time each other: so it takes no
    ``executor`` but the serial one (``InputError`` otherwise)."""

    if executor is not None and not isinstance(executor, SerialExecutor):
        raise InputError("--workers", "several", "1 for the work-precision study: its runs are timed, and runs "
                         "that share the machine time each other")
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
            runs.append({"method": label, "integrator": p.params().get("integrator", label),
                         "knob": p.params().get(problem.knob) if problem.knob else None, **ref,
                         "wall_time_s": wall, **{k: err[k] for k in keys}})
            log(f"  {label:<34s} " + " ".join(f"{k}={v:g}" for k, v in ref.items())
                + f"  {wall:8.4f} s  " + " ".join(f"{k} {err[k]:.2e}" for k in keys))
    if runs_in_time(problem) and isinstance(problem, Refinable) and problem.knob is not None:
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
                        runs.append({"method": label, "integrator": f"solve_ivp-{method}", "knob": knob,
                                     "n_points": n, "rtol": tol, "wall_time_s": wall, **{k: err[k] for k in keys}})
                        log(f"  {label:<34s} n_points={n} rtol={tol:g}  {wall:8.4f} s  "
                            + " ".join(f"{k} {err[k]:.2e}" for k in keys))
    columns = ["method", "n_points", "dt", "rtol", "wall_time_s", *keys]
    with open(out_dir / "work_precision.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in runs:
            w.writerow({c: r.get(c, "") for c in columns})
    methods = list(dict.fromkeys(r["method"] for r in runs))
    path = _plot(out_dir / "work_precision.png", runs, keys, methods, problem.name, problem.knob or "knob")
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


MARKERS = "osD^vPX*<>"


def _plot(path, runs, keys, methods, title, knob):
    """One colour per integrator, one marker per value of the accuracy knob: every run a faint
    marker, each method's Pareto front a line, and only points of the overall Pareto front
    labelled (N and dt, or rtol; one per halving of the error), so that labels do not pile up."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    integrators = list(dict.fromkeys(r["integrator"] for r in runs))
    knobs = sorted({r["knob"] for r in runs if r["knob"] is not None})
    colour = {name: plt.cm.tab10(i % 10) for i, name in enumerate(integrators)}
    marker = {k: MARKERS[i % len(MARKERS)] for i, k in enumerate(knobs)}
    fig, axes = plt.subplots(1, len(keys), figsize=(7.5 * len(keys), 6.0), squeeze=False)
    for ax, key in zip(axes[0], keys):
        everything = [r for r in runs if r[key] > 0]
        for m in methods:
            rs = [r for r in everything if r["method"] == m]
            if not rs:
                continue
            pts = [(r["wall_time_s"], r[key]) for r in rs]
            style = dict(color=colour[rs[0]["integrator"]], marker=marker.get(rs[0]["knob"], "o"))
            ax.plot(*zip(*pts), linestyle="none", ms=3, alpha=0.35, **style)
            front = _pareto(pts)
            ax.plot([pts[j][0] for j in front], [pts[j][1] for j in front], "-", ms=4, lw=1.2, **style)
        overall = [(r["wall_time_s"], r[key]) for r in everything]
        labelled = []
        for j in _pareto(overall):  # by time; a label only where the error has halved since the last
            if not labelled or overall[j][1] <= 0.5 * overall[labelled[-1]][1]:
                labelled.append(j)
        for n, j in enumerate(labelled):
            r = everything[j]
            tag = f"N{r['n_points']}" + (f", dt {r['dt']:.2g}" if r.get("dt") else "") + \
                  (f", tol {r['rtol']:g}" if r.get("rtol") else "")
            ax.annotate(tag, overall[j], fontsize=6.5, color="0.15", xytext=(5, 7 if n % 2 else -11),
                        textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(plt.matplotlib.ticker.LogLocator(base=10, numticks=7))
            axis.set_minor_formatter(plt.matplotlib.ticker.NullFormatter())
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(f"relative error: {key}")
        ax.set_title(f"{title}: {key} (lines: each method's Pareto front; labels: the overall front)", fontsize=9)
        ax.grid(True, which="major", alpha=0.3)
        handles = [Line2D([], [], color=colour[i], lw=2, label=i) for i in integrators]
        handles += [Line2D([], [], color="0.3", marker=marker[k], linestyle="none", label=f"{knob} = {k:g}")
                    for k in knobs]
        ax.legend(handles=handles, fontsize=7, loc="best", framealpha=0.85)
    fig.tight_layout()
    return save_figure(fig, path, dpi=120)
