"""``cosserat bench``: performance targets as ratios against baselines measured in the same run.

Cases (medians over repeats; the machine is shared and noisy):

- ``newton-chain-N``: one Newton iteration (residual + tangent + linear solve) on a 3-D
  open chain of N Cosserat points, tensioned by an end force, for N = 10^2 .. 10^6;
  ``baseline-coo-splu-N``: the same step written the straightforward way (indices built
  per call, COO -> CSC, constrained rows sliced out, ``splu``). Ratio = ours / baseline.
- ``ring-N8-T5-<method>``: the rotating ring, N = 8, to t = 5: Newmark average
  acceleration (dt = 1e-3), scipy ``solve_ivp`` (RK45, DOP853, Radau) on the same
  semi-discrete equations, and the lumped-mass (alpha = 3) chain with explicit central
  difference at 0.9 of its stable step. Each reports its error against the exact
  solution of the same semi-discrete equations (35a), so the cost compares like with like.
"""
from __future__ import annotations

import gc
import math
import statistics
import time
import tracemalloc

import attrs
import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ...elements import CosseratString
from ...framework import Fixed, Model, NodalForce, chain_connectivity
from ...framework.core.linalg import factorize
from ...framework.meta.semidiscrete import solve_with_scipy
from ...materials import Quadratic
from ..rotating_circle import RotatingCircle


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        gc.collect()
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def tensioned_chain(n_points: int):
    """A 3-D open chain of ``n_points`` Cosserat points, root fixed, pulled at its tip."""
    X = np.zeros((n_points + 1, 3))
    X[:, 0] = np.linspace(0.0, 1.0, n_points + 1)
    group = CosseratString(chain_connectivity(n_points + 1), P=1.0, rho0=1.0, alpha=1.0, material=Quadratic())
    model = Model(X, [group], constraints=[Fixed([0])], loads=[NodalForce([-1], [0.5, 0.05, 0.02])])
    s = np.arange(n_points + 1) / n_points
    x = X * 1.05
    x[:, 1] += 1e-3 * np.sin(7 * np.pi * s)
    x[:, 2] += 1e-3 * np.sin(5 * np.pi * s)
    return model, x


def newton_iteration(model, x, asm):
    """One Newton iteration with the framework: residual, tangent, factorise, solve."""
    f, K, _ = asm.internal_force_and_stiffness(x)
    r = model.free_part(f - asm.external_force(x, 0.0))
    return factorize(asm.as_matrix(K)).solve(r)


def baseline_iteration(model, x):
    """The same iteration written the straightforward way with scipy.sparse."""
    g = model.groups[0]
    f_e, K_e = g.force_and_stiffness(x)
    dofs = (g.conn[:, :, None] * 3 + np.arange(3)).reshape(g.n_elems, -1)
    rows = np.repeat(dofs, 6, axis=1).ravel()
    cols = np.tile(dofs, (1, 6)).ravel()
    n = model.n_dofs
    A = scipy.sparse.coo_matrix((K_e.ravel(), (rows, cols)), shape=(n, n)).tocsc()
    free = model.free
    A = A[free][:, free]
    f = np.zeros(n)
    np.add.at(f, dofs.ravel(), f_e.ravel())
    f[-3:] -= np.array([0.5, 0.05, 0.02])
    return scipy.sparse.linalg.splu(A).solve(f[free])


def chain_cases(sizes, repeats, log):
    cases, timings = [], []
    for n_points in sizes:
        model, x = tensioned_chain(n_points)
        asm = model.assembler()
        newton_iteration(model, x, asm)  # warm-up: buffers and page faults
        reps = repeats if n_points < 10**6 else max(3, repeats // 2)
        ours = _median_time(lambda: newton_iteration(model, x, asm), reps)
        base = _median_time(lambda: baseline_iteration(model, x), max(1, reps // 2 if n_points >= 10**5 else reps))
        timings.append((n_points, ours))
        us = ours / n_points * 1e6
        cases.append(dict(name=f"newton-chain-{n_points}", n_points=n_points, wall_time_s=ours,
                          us_per_point_per_iteration=us, baseline=f"baseline-coo-splu-{n_points}",
                          ratio_to_baseline=ours / base, storage=asm.storage))
        cases.append(dict(name=f"baseline-coo-splu-{n_points}", n_points=n_points, wall_time_s=base,
                          us_per_point_per_iteration=base / n_points * 1e6, baseline=None,
                          ratio_to_baseline=None))
        log(f"  chain N={n_points:>8d}: {us:7.3f} us/point/iteration ({asm.storage}), "
            f"baseline {base / n_points * 1e6:7.3f}, ratio {ours / base:.3f}")
        gc.collect()
    big = [(n, t) for n, t in timings if n >= min(10**4, max(sizes))]
    exponent = float(np.polyfit(np.log([n for n, _ in big]), np.log([t for _, t in big]), 1)[0]) if len(big) > 1 else None
    return cases, exponent


def peak_memory_newton(n_points):
    """Peak traced memory (bytes) of model set-up plus one Newton iteration."""
    gc.collect()
    tracemalloc.start()
    model, x = tensioned_chain(n_points)
    newton_iteration(model, x, model.assembler())
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def _critical_step(model):
    """2 / omega_max of the linearised system at the initial state (dense, small models only)."""
    asm = model.assembler()
    K = asm.csr(asm.internal_force_and_stiffness(model.x0).stiffness).toarray()
    M = asm.csr(asm.mass()).toarray()
    omega2 = scipy.linalg.eigh(K, M, eigvals_only=True)
    return 2.0 / math.sqrt(max(omega2.max(), 1e-300))


def ring_cases(repeats, log, t_end=5.0):
    cases = []
    p = RotatingCircle(n_points=8, t_end=t_end, dt=1e-3, record_every=50)

    def error(problem, traj):
        s = problem.summary(traj)
        ref = np.asarray(problem.reduced(t=traj.t)["stretch"])
        return float(np.max(np.abs(np.asarray(s["stretch"]) - ref) / ref))

    runs = {}
    traj = p.solve()
    runs["newmark-average-acceleration"] = (_median_time(p.solve, repeats), error(p, traj), p)
    for method, tol in (("RK45", 1e-8), ("DOP853", 1e-10), ("Radau", 1e-8)):
        model = p.build()
        holder = {}

        def run(method=method, tol=tol, model=model):
            holder["traj"] = solve_with_scipy(model, t_end, method, rtol=tol, atol=tol * 1e-2, t_eval=p.record_times())

        wall = _median_time(run, max(1, repeats if method != "Radau" else 1))
        runs[f"solve_ivp-{method}"] = (wall, error(p, holder["traj"]), p)
    lumped = attrs.evolve(p, alpha=3.0)
    dt = 0.9 * _critical_step(lumped.build())
    lumped = attrs.evolve(lumped, integrator="central-difference", dt=dt, record_every=max(1, round(0.05 / dt)))
    traj = lumped.solve()
    runs[f"lumped-central-difference(dt={dt:.2e})"] = (_median_time(lumped.solve, repeats),
                                                     error(lumped, traj), lumped)
    base = runs["solve_ivp-RK45"][0]
    for name, (wall, err, prob) in runs.items():
        cases.append(dict(name=f"ring-N8-T{t_end:g}-{name}", n_points=8, wall_time_s=wall,
                          us_per_point_per_iteration=None, baseline="ring-N8-T5-solve_ivp-RK45",
                          ratio_to_baseline=wall / base, max_rel_error_vs_semi_discrete=err))
        log(f"  ring {name:<44s} {wall:8.3f} s   error vs (35a) {err:.2e}")
    return cases


def run_bench(sizes=(10**2, 10**3, 10**4, 10**5, 10**6), repeats=5, log=print, memory=True) -> dict:
    """Run every case; returns ``{"cases": [...], "scaling_exponent": float, ...}``."""
    log("cosserat bench (medians; ratio = ours / baseline, lower is better)")
    cases, exponent = chain_cases(sizes, repeats, log)
    if exponent is not None:
        log(f"  time per Newton iteration grows as N^{exponent:.3f} (N >= 1e4)")
    out = {"cases": cases, "scaling_exponent": exponent}
    if memory:
        peak = peak_memory_newton(max(sizes))
        out["peak_memory_bytes"] = {f"newton-chain-{max(sizes)}": peak}
        log(f"  peak traced memory, set-up + one iteration at N={max(sizes)}: {peak / 2**30:.2f} GiB")
    out["cases"] += ring_cases(repeats, log)
    return out
