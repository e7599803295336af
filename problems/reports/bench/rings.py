"""Bench cases of the rotating ring: against scipy's solvers, the work-precision search against the peer, the reduced ring, ``tol=``."""
from __future__ import annotations

import math
import statistics

import attrs
import numpy as np

from ....framework.meta.semidiscrete import solve_with_scipy
from ....framework.meta.studies.stability_map import exact_critical_step
from ....framework.solvers import integrator_class
from ...rotating_circle import RotatingCircle
from .. import peers

from .timing import median_time, timed


def ring_cases(repeats, log, t_end=5.0):
    cases = []
    p = RotatingCircle(n_points=8, t_end=t_end, dt=1e-3, record_every=50)

    def error(problem, traj):
        s = problem.summary(traj)
        ref = np.asarray(problem.reduced(t=traj.t)["stretch"])
        return float(np.max(np.abs(np.asarray(s["stretch"]) - ref) / ref))

    runs = {}
    traj = p.solve()
    runs["newmark-average-acceleration"] = (median_time(p.solve, repeats), error(p, traj), p)
    for method, tol in (("RK45", 1e-8), ("DOP853", 1e-10), ("Radau", 1e-8)):
        model = p.build()
        holder = {}

        def run(method=method, tol=tol, model=model):
            holder["traj"] = solve_with_scipy(model, t_end, method, rtol=tol, atol=tol * 1e-2, t_eval=p.record_times())

        wall = median_time(run, max(1, repeats if method != "Radau" else 1))
        runs[f"solve_ivp-{method}"] = (wall, error(p, holder["traj"]), p)
    lumped = attrs.evolve(p, alpha=3.0)
    dt = 0.9 * exact_critical_step(lumped.build())
    lumped = attrs.evolve(lumped, integrator="central-difference", dt=dt, record_every=max(1, round(0.05 / dt)))
    traj = lumped.solve()
    runs[f"lumped-central-difference(dt={dt:.2e})"] = (median_time(lumped.solve, repeats),
                                                     error(lumped, traj), lumped)
    base = runs["solve_ivp-RK45"][0]
    for name, (wall, err, prob) in runs.items():
        cases.append(dict(name=f"ring-N8-T{t_end:g}-{name}", n_points=8, wall_time_s=wall,
                          us_per_point_per_iteration=None, baseline="ring-N8-T5-solve_ivp-RK45",
                          ratio_to_baseline=wall / base, max_rel_error_vs_semi_discrete=err))
        log(f"  ring {name:<44s} {wall:8.3f} s   error vs (35a) {err:.2e}")
    return cases


def peer_error(n, exact, t_end):
    t, a = peers.verlet_ring(n, t_end)
    return float(np.max(np.abs(a / exact(t) - 1.0)))


def peer_cheapest(target, exact, t_end):
    """The smallest N at which the peer's error is <= target: doubling, then bisection."""
    n = 16
    while peer_error(n, exact, t_end) > target:
        n *= 2
        if n > 2**15:
            raise RuntimeError(f"the peer does not reach {target:g}")
    lo, hi = n // 2, n
    while hi - lo > max(1, lo // 64):
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if peer_error(mid, exact, t_end) <= target else (mid, hi)
    return hi


WP_RING = dict(stretch0=1.2, spin0=1.0, length=2.0 * math.pi, P=1.0, rho0=1.0, material="linear", alpha=2.0)


WP_INTEGRATORS = ("yoshida-4", "suzuki-4", "blanes-moan-4", "yoshida-6")


def ours_error(p, exact):
    traj = p.solve()
    a = np.asarray(p.summary(traj)["stretch"])
    return float(np.max(np.abs(a / exact(traj.t) - 1.0)))


def ring_work_precision(target, repeats, log, t_end=20.0):
    """The fastest full 3-D configuration at ``target`` against the numpy Verlet peer."""
    exact = peers.breathing_exact(t_end)
    n_peer = peer_cheapest(target, exact, t_end)
    peer_err = peer_error(n_peer, exact, t_end)
    found = []  # (work, error, problem): work = force evaluations x points, a noise-free cost
    n0 = {1e-4: 18, 1e-6: 56}.get(target, 16)
    for integrator in WP_INTEGRATORS:
        stages = integrator_class(integrator)[0].stages
        best, worse = None, 0
        for n in range(n0, 4 * n0, 2 if n0 < 40 else 4):
            base = RotatingCircle(n_points=n, t_end=t_end, integrator=integrator, **WP_RING)
            stable = base.time_step(base.build()) / 0.9  # the integrator's own stable step
            for frac in (0.95, 0.8, 0.66, 0.55, 0.45, 0.37, 0.3, 0.25, 0.2):
                p = base.with_settings(dt=frac * stable)
                err = ours_error(p, exact)
                if err <= target:
                    work = n * stages * math.ceil(t_end / p.dt)
                    found.append((work, err, p))
                    break
            else:
                continue
            if best is not None and work >= best:
                worse += 1
                if worse >= 2:
                    break
            best = work if best is None else min(best, work)
    if not found:
        raise RuntimeError(f"no configuration met {target:g}")
    # the cheapest few by work, timed against the peer in alternation (the machine is noisy)
    candidates = [r[1:] for r in sorted(found, key=lambda r: r[0])[:3]]
    ours_times, peer_times = [[] for _ in candidates], []
    for _ in range(max(repeats, 5)):  # batches of three consecutive runs, each side alike
        for k, (_, p) in enumerate(candidates):
            ours_times[k].append(timed(p.solve, 3)[0])
        peer_times.append(timed(lambda: peers.verlet_ring(n_peer, t_end), 3)[0])
    k = min(range(len(candidates)), key=lambda i: statistics.median(ours_times[i]))
    (err, p), wall, peer_time = candidates[k], statistics.median(ours_times[k]), statistics.median(peer_times)
    name = f"ring-work-precision-{target:.0e}".replace("e-0", "e-")
    log(f"  {name}: {p.integrator}, N={p.n_points}, dt={p.dt:.4g}: {wall * 1e3:.2f} ms (error {err:.2e}); "
        f"numpy Verlet peer N={n_peer}: {peer_time * 1e3:.2f} ms (error {peer_err:.2e}); ratio {wall / peer_time:.3f}")
    return [dict(name=name, n_points=p.n_points, alpha=p.alpha, dt=p.dt, integrator=p.integrator,
                 representation=p.representation, error=err, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="numpy-verlet-peer", baseline_n_points=n_peer, baseline_wall_time_s=peer_time,
                 baseline_error=peer_err, ratio_to_baseline=wall / peer_time, target=target)]


def reduced_ring_case(repeats, log, n_points=2048):
    """The symmetry-reduced ring at N = 2048 (1001 records), against the three-variable ODE
    (35a, b) alone, integrated as tightly: what the representation adds to the ODE."""
    p = RotatingCircle(n_points=n_points, representation="reduced")
    wall, traj = timed(p.solve, repeats)
    base, _ = timed(lambda: p.reduced(t=traj.t), repeats)
    log(f"  ring-reduced-N{n_points}: {wall * 1e3:.1f} ms for {len(traj.t)} records, the ODE alone "
        f"{base * 1e3:.1f} ms; ratio {wall / base:.2f}")
    return [dict(name=f"ring-reduced-N{n_points}", n_points=n_points, wall_time_s=wall, records=len(traj.t),
                 us_per_point_per_iteration=None, baseline="reduced-ode-alone", baseline_wall_time_s=base,
                 ratio_to_baseline=wall / base)]


def tolerance_case(repeats, log, tol=1e-4):
    """``tol=`` on the default ring (alpha chosen, N doubled and dt halved together) against
    the level it chooses, solved alone."""
    from ....framework.meta.tolerance import solve_to_tolerance

    p = RotatingCircle()
    solve_to_tolerance(p, tol)  # warm-up
    wall, out = timed(lambda: solve_to_tolerance(p, tol), repeats)
    base, _ = timed(out.problem.solve, repeats)
    log(f"  ring-tol-{tol:.0e}: {wall * 1e3:.1f} ms to N={out.n_points_used}, dt={out.dt_used:.3g}; that level "
        f"alone {base * 1e3:.1f} ms; ratio {wall / base:.2f}".replace("e-0", "e-"))
    return [dict(name=f"ring-tol-{tol:.0e}".replace("e-0", "e-"), n_points=out.n_points_used, dt=out.dt_used,
                 alpha=out.alpha_used, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="the-chosen-level-alone", baseline_wall_time_s=base, ratio_to_baseline=wall / base)]
