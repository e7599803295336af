"""Reproduce the paper: Table 1, Figs. 3-5 and the ring's dynamics, then go beyond it.

Every number comes from the generic 3-D machinery (static Newton in the rotating
frame, Newmark for the ring); the paper's reduced formulas (31b, 33, 35a, 45c, d)
appear only as checks beside them.
"""
from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import attrs
import numpy as np

from ...framework import AverageAcceleration
from ...framework.services.output import write_atomically
from ...framework.services.plotting import Curve, Panel, save_panels
from ..rotating_circle import RotatingCircle, f_factor, h_factor
from ..rotating_straight import RotatingStraight, exact_by_quadrature


def _rel(value, ref):
    return abs(value - ref) / abs(ref)


def _slope(n, err):
    n, err = np.asarray(n, float), np.asarray(err, float)
    return float(-np.polyfit(np.log(n), np.log(err), 1)[0])


def _closed_form_n1(gamma, alpha, P=1.0, L=1.0):
    """N = 1 closed forms (45c, d): root stretch and |n_11|."""
    c = (3.0 + alpha) * gamma**2 / 12.0
    a1 = c + math.sqrt(c * c + 1.0)
    return L * a1 - L, 0.5 * P * gamma**2 * a1


def _write_csv(path, header, rows):
    def write(tmp):
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)

    write_atomically(path, write)


def table1(out: Path, log):
    """Exact and N = 1 tip displacement and root tension for gamma = 0.1, 1, 10."""
    header = ["gamma", "alpha", "u_tip_exact", "u_tip_N1", "u_tip_rel_error",
              "n11_exact", "n11_N1", "n11_rel_error", "closed_form_45cd_deviation"]
    rows = []
    for gamma in (0.1, 1.0, 10.0):
        a0, r, _ = exact_by_quadrature(gamma, [1.0])
        u_exact, n_exact = r[0] - 1.0, 0.5 * (a0**2 - 1.0)
        for alpha in (0.0, 1.0, 2.0, 3.0):
            p = RotatingStraight(n_points=1, gamma=gamma, alpha=alpha)
            s = p.summary(p.solve())
            u_cf, n_cf = _closed_form_n1(gamma, alpha)
            dev = max(_rel(s["tip_displacement"], u_cf), _rel(s["root_tension"], n_cf))
            rows.append([gamma, alpha, u_exact, s["tip_displacement"], _rel(s["tip_displacement"], u_exact),
                         n_exact, s["root_tension"], _rel(s["root_tension"], n_exact), dev])
    _write_csv(out / "table1.csv", header, rows)
    md = ["| gamma | alpha | u_tip exact | u_tip N=1 | rel. error | n11 exact | n11 N=1 | rel. error |",
          "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for g, a, ue, u1, eu, ne, n1, en, _ in rows:
        mark = "" if a in (0.0, 1.0) else " (beyond the paper)"
        md.append(f"| {g:g} | {a:g}{mark} | {ue:.6g} | {u1:.6g} | {eu:.2e} | {ne:.6g} | {n1:.6g} | {en:.2e} |")
    worst = max(r[-1] for r in rows)
    log(f"  Table 1: N = 1 generic solves match the closed forms (45c, d) to {worst:.1e}")
    return "\n".join(md), worst, rows


def _ring_initial_factors(N, alpha):
    """f and h measured from the generic 3-D ring at t = 0 (consistent acceleration, eqn 18)."""
    p = RotatingCircle(n_points=N, alpha=alpha, spin0=0.0, stretch0=1.5, stretch_rate0=0.0)
    model = p.build()
    solver = AverageAcceleration(model, dt=p.time_step(model), t_end=p.t_end)
    solver.start()
    x, acc = solver.x, solver.acc
    D, beta = p.length / N, 2 * math.pi / N
    radial = float(acc[0] @ x[0] / np.linalg.norm(x[0]))
    a_ddot = radial * 2 * math.sin(beta / 2) / D
    g = float(p.law()(np.array([p.stretch0]))[0])
    f_meas = -a_ddot / (p.omega0_sq * g)
    n11 = solver.asm.contact_forces(x, acc, 0.0)[0][0, 0]
    h_meas = float(np.linalg.norm(n11)) / (p.P * g)
    return f_meas, h_meas


def fig3(out: Path, log):
    Ns = np.arange(3, 21)
    measured = {}
    for alpha in (0.0, 1.0, 2.0):
        ns = [n for n in (3, 4, 5, 6, 7, 8, 9, 12, 15, 16, 20) if not (alpha == 0 and n % 2 == 0)]
        measured[alpha] = (ns, [_ring_initial_factors(n, alpha) for n in ns])
    dev = max(max(abs(fm - f_factor(n, a)), abs(hm - h_factor(n, a)))
              for a, (ns, vals) in measured.items() for n, (fm, hm) in zip(ns, vals))
    styles = {0.0: "C0", 1.0: "C1", 2.0: "C2", 1.5: "C3"}
    fc, hc = [], []
    for alpha in (0.0, 1.0, 2.0):
        ns, vals = measured[alpha]
        fc += [Curve(Ns, f_factor(Ns, alpha), f"(31b), alpha={alpha:g}", "-", {"color": styles[alpha]}),
               Curve(ns, [v[0] for v in vals], None, "o", {"color": styles[alpha], "mfc": "none"})]
        hc += [Curve(Ns, h_factor(Ns, alpha), f"(33), alpha={alpha:g}", "-", {"color": styles[alpha]}),
               Curve(ns, [v[1] for v in vals], None, "o", {"color": styles[alpha], "mfc": "none"})]
    hc.append(Curve(Ns, h_factor(Ns, 1.5), "(33), alpha=1.5", "--", {"color": styles[1.5]}))
    fc.append(Curve(Ns, np.ones_like(Ns, float), "exact", "k:"))
    hc.append(Curve(Ns, np.ones_like(Ns, float), "exact", "k:"))
    save_panels(out / "fig3_f_h.png", [
        Panel(fc, "N (Cosserat points)", "f(beta_N, alpha)", "(a) breathing factor f; o = generic 3-D run"),
        Panel(hc, "N (Cosserat points)", "h(beta_N, alpha)", "(b) contact-force factor h; o = generic 3-D run")])
    log(f"  Fig. 3: f and h measured from 3-D runs match (31b), (33) to {dev:.1e}")
    return dev


def fig4(out: Path, log, gamma=10.0):
    a0, r, _ = exact_by_quadrature(gamma, [1.0])
    u_exact, n_exact = r[0] - 1.0, 0.5 * (a0**2 - 1.0)
    Ns = np.arange(1, 11)
    data = {}
    for alpha in (0.0, 1.0, 2.0):
        sums = [RotatingStraight(n_points=int(n), gamma=gamma, alpha=alpha) for n in Ns]
        data[alpha] = [p.summary(p.solve()) for p in sums]
    uc = [Curve(Ns, [s["tip_displacement"] for s in data[a]], f"alpha={a:g}", "o-") for a in data]
    nc = [Curve(Ns, [s["root_tension"] for s in data[a]], f"alpha={a:g}", "o-") for a in data]
    uc.append(Curve(Ns, np.full(len(Ns), u_exact), "exact", "k--"))
    nc.append(Curve(Ns, np.full(len(Ns), n_exact), "exact", "k--"))
    save_panels(out / "fig4_gamma10.png", [
        Panel(uc, "N", "u_{N+1} / L (free end)", f"(a) tip displacement, gamma={gamma:g}"),
        Panel(nc, "N", "|n_11| / P (fixed end)", f"(b) root force, gamma={gamma:g}")])
    rows = [(a, n, _rel(s["tip_displacement"], u_exact), _rel(s["root_tension"], n_exact))
            for a in data for n, s in zip(Ns, data[a])]
    _write_csv(out / "fig4_gamma10.csv", ["alpha", "N", "u_tip_rel_error", "n11_rel_error"], rows)
    log(f"  Fig. 4: N = 10, alpha = 1: tip error {rows[19][2]:.2e}, root error {rows[19][3]:.2e}")
    return rows


def fig5(out: Path, log, gamma=10.0):
    s_fine = np.linspace(0.0, 1.0, 401)
    a0, r, a = exact_by_quadrature(gamma, s_fine)
    uc = [Curve(s_fine, r - s_fine, "exact", "k-")]
    nc = [Curve(s_fine, 0.5 * (a**2 - 1.0), "exact", "k-")]
    for N, style in ((1, "s--"), (2, "^--"), (10, "o--")):
        p = RotatingStraight(n_points=N, gamma=gamma, alpha=1.0)
        s = p.summary(p.solve())
        uc.append(Curve(s["xi"], s["displacement"], f"N={N}", style))
        nc.append(Curve(s["xi"], s["tension"], f"N={N}", style))
    save_panels(out / "fig5_along.png", [
        Panel(uc, "xi / L", "u / L", f"(a) displacement, gamma={gamma:g}, alpha=1"),
        Panel(nc, "xi / L", "n / P (contact force)", f"(b) tension, gamma={gamma:g}, alpha=1")])
    log("  Fig. 5: displacement and tension along the string for N = 1, 2, 10")


def ring_dynamics(out: Path, log, t_end=2.0):
    curves, rows = [], []
    base = RotatingCircle(t_end=t_end, dt=1e-3, record_every=5)
    exact = base.exact()
    curves.append(Curve(exact["t"], exact["stretch"], "exact (B2a)", "k-", {"lw": 2}))
    for N, alpha, style in ((3, 1.0, "--"), (4, 1.0, "--"), (8, 1.0, "--"), (4, 2.0, ":"), (8, 2.0, ":")):
        p = attrs.evolve(base, n_points=N, alpha=alpha)
        s = p.summary(p.solve())
        red = p.reduced()
        err = p.errors(s, exact, red)
        rows.append((N, alpha, err["stretch_vs_exact"], err["stretch_vs_reduced"], err["angular_momentum_drift"]))
        curves.append(Curve(s["t"], s["stretch"], f"3-D run N={N}, alpha={alpha:g}", style))
    save_panels(out / "ring_stretch.png", [Panel(curves, "t sqrt(P / (rho0 L^2))", "stretch a",
                                                 f"rotating circle: stretch0={base.stretch0:g}, "
                                                 f"spin0={base.spin0:g}")], width=8)
    _write_csv(out / "ring_errors.csv", ["N", "alpha", "max_rel_err_vs_B2a", "max_rel_err_vs_35a",
                                         "angular_momentum_drift"], rows)
    log(f"  ring: {len(rows)} generic 3-D Newmark runs to t = {t_end:g}")
    return rows


def ring_convergence(out: Path, log, t_end=0.5):
    """Error against (B2a) as N grows, time error removed by Richardson extrapolation in dt."""
    series = {}
    for alpha, Ns in ((0.0, (5, 7, 9, 13, 17)), (1.0, (6, 8, 12, 16)), (2.0, (6, 8, 12, 16)),
                      (3.0, (6, 8, 12, 16))):
        errs = []
        for N in Ns:
            runs = []
            for dt in (2e-3, 1e-3):
                p = RotatingCircle(n_points=N, alpha=alpha, t_end=t_end, dt=dt, record_every=round(0.01 / dt))
                runs.append(np.asarray(p.summary(p.solve())["stretch"]))
            extrapolated = (4.0 * runs[1] - runs[0]) / 3.0
            a_exact = np.asarray(p.exact()["stretch"])
            errs.append(float(np.max(np.abs(extrapolated - a_exact) / a_exact)))
        series[alpha] = (Ns, errs, _slope(Ns[-3:], errs[-3:]))
    curves = [Curve(ns, e, f"alpha={a:g}: order {k:.2f}", "o-") for a, (ns, e, k) in series.items()]
    save_panels(out / "ring_convergence.png", [Panel(curves, "N", "max_t |a - a_exact| / a_exact",
                                                     "ring breathing: error vs N (3-D runs)", "log", "log")])
    log("  ring convergence: orders " + ", ".join(f"alpha={a:g}: {k:.2f}" for a, (_, _, k) in series.items()))
    return series


def straight_convergence(out: Path, log):
    series = {}
    Ns = (2, 4, 8, 16, 32, 64)
    for gamma in (1.0, 10.0):
        a0, r, _ = exact_by_quadrature(gamma, [1.0])
        u_exact, n_exact = r[0] - 1.0, 0.5 * (a0**2 - 1.0)
        for alpha in (0.0, 1.0, 2.0, 3.0):
            eu, en = [], []
            for N in Ns:
                p = RotatingStraight(n_points=N, gamma=gamma, alpha=alpha)
                s = p.summary(p.solve())
                eu.append(_rel(s["tip_displacement"], u_exact))
                en.append(_rel(s["root_tension"], n_exact))
            series[(gamma, alpha)] = (eu, en)
    panels = []
    for gamma in (1.0, 10.0):
        curves = []
        for alpha in (0.0, 1.0, 2.0, 3.0):
            eu, en = series[(gamma, alpha)]
            curves.append(Curve(Ns, eu, f"tip, alpha={alpha:g} (order {_slope(Ns[-3:], eu[-3:]):.2f})", "o-"))
            curves.append(Curve(Ns, en, f"root, alpha={alpha:g} (order {_slope(Ns[-3:], en[-3:]):.2f})", "s--"))
        panels.append(Panel(curves, "N", "relative error", f"rotating straight string, gamma={gamma:g}",
                            "log", "log"))
    save_panels(out / "straight_convergence.png", panels)
    rows = [(g, a, n, eu, en) for (g, a), (eus, ens) in series.items() for n, eu, en in zip(Ns, eus, ens)]
    _write_csv(out / "straight_convergence.csv", ["gamma", "alpha", "N", "u_tip_rel_error", "n11_rel_error"], rows)
    log("  straight string convergence in N for alpha = 0, 1, 2, 3")
    return Ns, series


def reproduce(out, log=print, record=None) -> Path:
    """Write the figures, tables and ``report.md`` into ``out``; returns the report's path.
    A dict given as ``record`` receives the headline figures (for ``cosserat paper --json``)."""
    out = Path(out)
    start = time.perf_counter()
    log("reproducing the paper (generic 3-D machinery throughout)")
    md1, worst, rows1 = table1(out, log)
    dev3 = fig3(out, log)
    rows4 = fig4(out, log)
    fig5(out, log)
    ring_rows = ring_dynamics(out, log)
    ring_series = ring_convergence(out, log)
    Ns, straight = straight_convergence(out, log)
    wall = time.perf_counter() - start
    ring_md = ["| N | alpha | max rel. error vs (B2a) | vs reduced (35a) | angular-momentum drift |",
               "|---:|---:|---:|---:|---:|"]
    ring_md += [f"| {n} | {a:g} | {e1:.2e} | {e2:.2e} | {e3:.2e} |" for n, a, e1, e2, e3 in ring_rows]
    conv_md = ["| alpha | N | error vs (B2a) |", "|---:|---:|---:|"]
    for a, (ns, es, k) in ring_series.items():
        conv_md += [f"| {a:g} | {n} | {e:.2e} |" for n, e in zip(ns, es)]
    best = {g: min((0.0, 1.0, 2.0, 3.0), key=lambda a: straight[(g, a)][0][-1]) for g in (1.0, 10.0)}
    text = f"""# The paper reproduced: rotating strings with Cosserat points

All results below were computed by the generic 3-D machinery: the rotating straight
string by the static Newton solver in the co-rotating frame, the rotating circle by the
Newmark solver (average acceleration) on the full 3-D equations of motion. The paper's
reduced formulas appear only as checks. Wall time of this report: {wall:.1f} s.

## Table 1: rotating straight string, exact vs one Cosserat point

{md1}

The N = 1 generic solves agree with the closed forms (45c, d) to {worst:.1e} (relative).
Rows with alpha = 2, 3 go beyond the paper.

## Fig. 3: the factors f (31b) and h (33)

![f and h](fig3_f_h.png)

Markers are measured from the generic 3-D ring at t = 0 (consistent initial
acceleration; contact force from eqn 18); they match (31b) and (33) to {dev3:.1e}.
alpha = 2 makes f = 1 + O(beta^4), alpha = 1.5 does the same for h.

## Fig. 4: large deformation (gamma = 10) vs N

![tip and root vs N](fig4_gamma10.png)

At N = 10: alpha = 0 tip error {rows4[9][2]:.2e}, root error {rows4[9][3]:.2e};
alpha = 1 tip error {rows4[19][2]:.2e}, root error {rows4[19][3]:.2e}.

## Fig. 5: displacement and tension along the string (gamma = 10, alpha = 1)

![along the string](fig5_along.png)

## The rotating circle: stretch a(t) of the 3-D runs against (B2a)

![ring stretch](ring_stretch.png)

{chr(10).join(ring_md)}

## Beyond the paper: convergence in N

The ring's time error is removed by Richardson extrapolation between dt = 2e-3 and 1e-3,
so what remains is the error of the Cosserat discretisation alone.

![ring convergence](ring_convergence.png)

{chr(10).join(conv_md)}

Observed orders (last three N): {", ".join(f"alpha = {a:g}: {k:.2f}" for a, (_, _, k) in ring_series.items())}.
Director inertia is an accuracy knob: alpha = 2 gives fourth order.

![straight convergence](straight_convergence.png)

For the straight string the smallest tip error at N = {Ns[-1]} is given by alpha =
{best[1.0]:g} (gamma = 1) and alpha = {best[10.0]:g} (gamma = 10).
"""
    report = write_atomically(out / "report.md", lambda tmp: tmp.write_text(text))
    if record is not None:
        record.update({
            "report": str(report), "wall_time_s": wall,
            "table1_worst_relative_difference_vs_closed_forms": worst,
            "fig3_deviation": dev3,
            "ring": [dict(zip(("n_points", "alpha", "stretch_vs_exact", "stretch_vs_reduced",
                               "angular_momentum_drift"), row)) for row in ring_rows],
            "ring_observed_order": {f"{a:g}": k for a, (_, _, k) in ring_series.items()},
            "files": sorted(str(p) for p in out.iterdir() if p.is_file() and not p.name.startswith(".")),
        })
    log(f"done in {wall:.1f} s")
    return report
