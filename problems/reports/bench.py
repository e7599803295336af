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
- ``ring-work-precision-1e-4``, ``-1e-6``: the paper's ring (linear law, stretch0 = 1.2,
  spin0 = 1, length 2 pi, T = 20), error = max over the recorded t of ``|a / a_exact - 1|``
  (a the mean chord stretch, a_exact from (B2a)); the project's fastest full 3-D
  configuration found by a search over integrator, N and dt (``problem.solve()`` timed
  end to end: model, checks, run and diagnostics), against the numpy Verlet peer at its own
  cheapest N (:mod:`.peers`). The configuration is in the case, to re-run through the API.
- ``step-N8-implicit``, ``step-N8-explicit``: wall time per step of the N = 8 ring
  (average acceleration; the compiled fourth-order composition) over the peer's step.
- ``ring-newton-N100000``: one Newton iteration on a closed 3-D ring against COO + splu.
- ``ring-reduced-N2048``: the symmetry-reduced ring (``representation="reduced"``) at
  N = 2048, 1001 records, against its three-variable ODE (35a, b) alone.
- ``ring-tol-1e-4``: ``tol=1e-4`` on the default ring against the level it chooses, alone.
- ``step-N8-<integrator>`` (asked for as ``step-N8-integrators``): every registered
  integrator's step on the N = 8 ring, against the peer's Verlet step
  (:func:`integrator_step_cases`).
- ``law-<expression|table|callable>-<explicit|implicit>``: the ring with the linear law given
  each way a user gives a law, against the built-in ``linear`` law it equals (:func:`law_cases`).
- ``catenary-N1000``: the catenary problem solved against a minimal banded Newton from a
  tensioned parabola (:func:`.peers.catenary_newton`).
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
from ...framework import Fixed, Model, NodalForce, chain_connectivity, create_integrator
from ...framework.core.errors import SolverError
from ...framework.core.linalg import factorize, factorize_solve
from ...framework.meta.semidiscrete import solve_with_scipy
from ...framework.meta.studies.stability_map import exact_critical_step
from ...materials import Quadratic
from ...framework.solvers import integrator_class
from ..catenary import Catenary
from ..rotating_circle import RotatingCircle
from . import peers


def _median_time(fn, repeats):
    return _timed(fn, repeats)[0]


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
    """One Newton iteration with the framework as the static solver takes it (a load without
    a tangent: the band's lower half alone is assembled): residual, tangent, factorise, solve."""
    f, K, _ = asm.internal_force_and_stiffness(x, lower=True)
    r = model.free_part(f - asm.external_force(x, 0.0))
    return factorize_solve(asm.as_matrix(K, lower=True), r)[1]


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
    dt = 0.9 * exact_critical_step(lumped.build())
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


def _timed(fn, repeats):
    """Median wall time of ``repeats`` consecutive calls and the last result. Garbage is
    collected once before them and the collector is paused during them: a collection walks
    every object of the process and leaves the caches cold, which a run of a millisecond
    or two then pays for in full (measured: 2.1 ms against 1.3 ms on the N = 22 ring)."""
    times, out = [], None
    gc.collect()
    gc.disable()
    try:
        for _ in range(max(1, repeats)):
            start = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - start)
    finally:
        gc.enable()
    return statistics.median(times), out


def _peer_error(n, exact, t_end):
    t, a = peers.verlet_ring(n, t_end)
    return float(np.max(np.abs(a / exact(t) - 1.0)))


def _peer_cheapest(target, exact, t_end):
    """The smallest N at which the peer's error is <= target: doubling, then bisection."""
    n = 16
    while _peer_error(n, exact, t_end) > target:
        n *= 2
        if n > 2**15:
            raise RuntimeError(f"the peer does not reach {target:g}")
    lo, hi = n // 2, n
    while hi - lo > max(1, lo // 64):
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if _peer_error(mid, exact, t_end) <= target else (mid, hi)
    return hi


WP_RING = dict(stretch0=1.2, spin0=1.0, length=2.0 * math.pi, P=1.0, rho0=1.0, material="linear", alpha=2.0)
WP_INTEGRATORS = ("yoshida-4", "suzuki-4", "blanes-moan-4", "yoshida-6")


def _ours_error(p, exact):
    traj = p.solve()
    a = np.asarray(p.summary(traj)["stretch"])
    return float(np.max(np.abs(a / exact(traj.t) - 1.0)))


def ring_work_precision(target, repeats, log, t_end=20.0):
    """The fastest full 3-D configuration at ``target`` against the numpy Verlet peer."""
    exact = peers.breathing_exact(t_end)
    n_peer = _peer_cheapest(target, exact, t_end)
    peer_err = _peer_error(n_peer, exact, t_end)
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
                err = _ours_error(p, exact)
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
            ours_times[k].append(_timed(p.solve, 3)[0])
        peer_times.append(_timed(lambda: peers.verlet_ring(n_peer, t_end), 3)[0])
    k = min(range(len(candidates)), key=lambda i: statistics.median(ours_times[i]))
    (err, p), wall, peer_time = candidates[k], statistics.median(ours_times[k]), statistics.median(peer_times)
    name = f"ring-work-precision-{target:.0e}".replace("e-0", "e-")
    log(f"  {name}: {p.integrator}, N={p.n_points}, dt={p.dt:.4g}: {wall * 1e3:.2f} ms (error {err:.2e}); "
        f"numpy Verlet peer N={n_peer}: {peer_time * 1e3:.2f} ms (error {peer_err:.2e}); ratio {wall / peer_time:.3f}")
    return [dict(name=name, n_points=p.n_points, alpha=p.alpha, dt=p.dt, integrator=p.integrator,
                 representation=p.representation, error=err, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="numpy-verlet-peer", baseline_n_points=n_peer, baseline_wall_time_s=peer_time,
                 baseline_error=peer_err, ratio_to_baseline=wall / peer_time, target=target)]


def _marginal_step(run, t_end, repeats):
    """Wall time per step, from runs to ``t_end`` and ``2 t_end``: set-up costs cancel.
    ``run(t_end)`` returns the number of steps it took."""
    (w1, n1), (w2, n2) = (_timed(lambda t=t: run(t), repeats) for t in (t_end, 2.0 * t_end))
    return (w2 - w1) / (n2 - n1)


def step_cases(repeats, log, t_end=5.0):
    """Wall time per step on the N = 8 ring (marginal: set-up excluded): implicit, explicit,
    and the peer's Verlet step."""
    peer_step = _marginal_step(lambda t: len(peers.verlet_ring(8, t)[0]) - 1, 4 * t_end, repeats)
    ring = RotatingCircle(n_points=8, t_end=t_end, record_every=10**6, **WP_RING)
    cases = []
    for name, integrator, dt, horizon in (("step-N8-implicit", "average-acceleration", 1e-3, t_end),
                                          ("step-N8-explicit", "yoshida-4", None, 400 * t_end)):
        p = ring.with_settings(integrator=integrator, dt=dt)
        p.solve()  # warm-up (compiled kernels)
        per_step = _marginal_step(lambda t, p=p: p.with_settings(t_end=t).solve().counters.n_steps, horizon,
                                  repeats)
        traj = p.solve()
        wall = traj.wall_time_s
        cases.append(dict(name=name, n_points=8, integrator=integrator, dt=traj.dt, wall_time_s=wall,
                          steps=traj.counters.n_steps, us_per_step=per_step * 1e6, us_per_point_per_iteration=None,
                          baseline="numpy-verlet-peer-step", baseline_us_per_step=peer_step * 1e6,
                          ratio_to_baseline=per_step / peer_step))
        log(f"  {name}: {integrator} {per_step * 1e6:.2f} us/step, the peer's Verlet step "
            f"{peer_step * 1e6:.2f} us; ratio {per_step / peer_step:.3f}")
    return cases


def integrator_step_cases(repeats, log, budget_s=0.15):
    """``step-N8-<integrator>``: wall time per step (marginal: set-up excluded) of every registered
    integrator on the N = 8 ring (alpha 2; dt 1e-3 for the implicit ones, a quarter of the default
    0.9 of the stable step for the explicit ones, so that enough steps fit in a horizon over which
    the ring stays stable), against the numpy velocity-Verlet peer's step. Each is timed over
    about ``budget_s`` of stepping, from a first short run."""
    from ...framework.core import registry

    peer_step = _marginal_step(lambda t: len(peers.verlet_ring(8, t)[0]) - 1, 20.0, repeats)
    ring = RotatingCircle(n_points=8, t_end=0.2, record_every=10**6, **WP_RING)
    cases = []
    for name in registry.integrators.names():
        cls = registry.integrators.get(name)
        p = ring.with_settings(integrator=name, dt=None if cls.explicit else 1e-3, t_end=20.0 if cls.explicit else 0.2)
        first = p.solve()  # warm-up (compiled kernels); its pace sets the horizon
        if cls.explicit:  # a step's cost does not depend on its length: a quarter of it, for a long enough
            p = p.with_settings(dt=0.25 * first.dt)  # count of steps within a horizon the ring stays stable over
        per = first.wall_time_s / max(1, first.counters.n_steps)
        horizon = max(50.0 * p.time_step(), min(200.0, budget_s / max(per, 1e-9) * p.time_step()))
        per_step = _marginal_step(lambda t, p=p: p.with_settings(t_end=t).solve().counters.n_steps, horizon,
                                  repeats)
        cases.append(dict(name=f"step-N8-{name}", n_points=8, integrator=name, dt=p.time_step(), wall_time_s=per_step,
                          us_per_step=per_step * 1e6, us_per_point_per_iteration=None,
                          baseline="numpy-verlet-peer-step", baseline_us_per_step=peer_step * 1e6,
                          ratio_to_baseline=per_step / peer_step))
        log(f"  step-N8-{name}: {per_step * 1e6:.2f} us/step (dt {p.time_step():.3g}), the peer's Verlet step "
            f"{peer_step * 1e6:.2f} us; ratio {per_step / peer_step:.3f}")
    return cases


def law_cases(repeats, log, n_points=22, t_end=20.0):
    """``law-<kind>-<explicit|implicit>``: the paper's ring (``WP_RING``, N = 22, T = 20) with the
    linear law given as an expression, a CSV table and a Python callable, each against the same
    run with the built-in ``linear`` law it equals (``problem.solve()`` end to end), by the
    compiled composition (yoshida-4) and by average acceleration (dt = 0.01)."""
    import tempfile

    from ...materials import from_callable

    cases = []
    with tempfile.TemporaryDirectory() as folder:
        table = f"{folder}/linear.csv"
        with open(table, "w", encoding="utf-8") as fh:
            fh.write("stretch,force\n" + "".join(f"{s!r},{s - 1.0!r}\n" for s in (0.5, 1.0, 1.5, 2.0, 3.0)))
        laws = {"expression": "expr:a - 1", "table": table, "callable": from_callable(lambda a: a - 1.0)}
        for kind, integrator, dt in (("explicit", "yoshida-4", None), ("implicit", "average-acceleration", 0.01)):
            ring = RotatingCircle(n_points=n_points, t_end=t_end, integrator=integrator, dt=dt,
                                  **WP_RING)
            ring.solve()  # warm-up (compiled kernels)
            base = _median_time(ring.solve, repeats)
            for name, law in laws.items():
                p = ring.with_settings(material=law)
                p.solve()  # warm-up: the law's own compiled functions
                wall = _median_time(p.solve, repeats)
                cases.append(dict(name=f"law-{name}-{kind}", n_points=n_points, integrator=integrator,
                                  wall_time_s=wall, us_per_point_per_iteration=None, baseline="builtin-linear-law",
                                  baseline_wall_time_s=base, ratio_to_baseline=wall / base))
                log(f"  law-{name}-{kind}: {integrator} {wall * 1e3:.1f} ms, the built-in linear law "
                    f"{base * 1e3:.1f} ms; ratio {wall / base:.2f}")
    return cases


def ring_newton_case(repeats, log, n_points=100_000):
    """One Newton iteration on a closed 3-D ring, against COO + splu of the same step."""
    model = RotatingCircle(n_points=n_points, alpha=1.0).build()
    rng = np.random.default_rng(1)
    x = model.x0 * 1.01 + 1e-3 / n_points * rng.normal(size=model.x0.shape)  # every chord stretched
    asm = model.assembler()
    c = 1.0 / (0.25 * 1e-3**2)  # an implicit step's tangent: c M + K (c M fixed while dt is)
    cM = c * asm.mass()
    g = model.groups[0]
    cM_e = c * g.mass().ravel()

    def ours():
        f, K, _ = asm.internal_force_and_stiffness(x)
        K += cM  # the assembler's buffer, overwritten by its next call
        return factorize_solve(asm.as_matrix(K), model.free_part(f))[1]

    def baseline():
        f_e, K_e = g.force_and_stiffness(x)
        dofs = (g.conn[:, :, None] * 3 + np.arange(3)).reshape(g.n_elems, -1)
        rows, cols = np.repeat(dofs, 6, axis=1).ravel(), np.tile(dofs, (1, 6)).ravel()
        n = model.n_dofs
        Mc = scipy.sparse.coo_matrix((cM_e + K_e.ravel(), (rows, cols)), shape=(n, n)).tocsc()
        f = np.zeros(n)
        np.add.at(f, dofs.ravel(), f_e.ravel())
        return scipy.sparse.linalg.splu(Mc).solve(f)

    np.testing.assert_allclose(ours(), baseline(), rtol=1e-8, atol=1e-12 * np.abs(baseline()).max())
    wall, _ = _timed(ours, repeats)
    base, _ = _timed(baseline, max(1, repeats // 2))
    us = wall / n_points * 1e6
    log(f"  ring-newton-N{n_points}: {us:.3f} us/point/iteration ({factorize(asm.as_matrix(asm.mass())).kind}), "
        f"COO + splu {base / n_points * 1e6:.3f}; ratio {wall / base:.3f}")
    return [dict(name=f"ring-newton-N{n_points}", n_points=n_points, wall_time_s=wall, us_per_point_per_iteration=us,
                 baseline=f"baseline-coo-splu-ring-{n_points}", baseline_wall_time_s=base,
                 ratio_to_baseline=wall / base)]


def reduced_ring_case(repeats, log, n_points=2048):
    """The symmetry-reduced ring at N = 2048 (1001 records), against the three-variable ODE
    (35a, b) alone, integrated as tightly: what the representation adds to the ODE."""
    p = RotatingCircle(n_points=n_points, representation="reduced")
    wall, traj = _timed(p.solve, repeats)
    base, _ = _timed(lambda: p.reduced(t=traj.t), repeats)
    log(f"  ring-reduced-N{n_points}: {wall * 1e3:.1f} ms for {len(traj.t)} records, the ODE alone "
        f"{base * 1e3:.1f} ms; ratio {wall / base:.2f}")
    return [dict(name=f"ring-reduced-N{n_points}", n_points=n_points, wall_time_s=wall, records=len(traj.t),
                 us_per_point_per_iteration=None, baseline="reduced-ode-alone", baseline_wall_time_s=base,
                 ratio_to_baseline=wall / base)]


def tolerance_case(repeats, log, tol=1e-4):
    """``tol=`` on the default ring (alpha chosen, N doubled and dt halved together) against
    the level it chooses, solved alone."""
    from ...framework.meta.tolerance import solve_to_tolerance

    p = RotatingCircle()
    solve_to_tolerance(p, tol)  # warm-up
    wall, out = _timed(lambda: solve_to_tolerance(p, tol), repeats)
    base, _ = _timed(out.problem.solve, repeats)
    log(f"  ring-tol-{tol:.0e}: {wall * 1e3:.1f} ms to N={out.n_points_used}, dt={out.dt_used:.3g}; that level "
        f"alone {base * 1e3:.1f} ms; ratio {wall / base:.2f}".replace("e-0", "e-"))
    return [dict(name=f"ring-tol-{tol:.0e}".replace("e-0", "e-"), n_points=out.n_points_used, dt=out.dt_used,
                 alpha=out.alpha_used, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="the-chosen-level-alone", baseline_wall_time_s=base, ratio_to_baseline=wall / base)]


def catenary_case(repeats, log, n_points=1000):
    """The catenary problem at N = 1000 against a minimal banded Newton from a tensioned parabola."""
    p = Catenary(n_points=n_points, dim=2)
    wall, result = _timed(p.solve, repeats)
    peer, x = _timed(lambda: peers.catenary_newton(p.span, p.length, p.P, p.weight, n_points), repeats)
    sag, sag_peer = p.summary(result)["sag"], float(-x[:, 1].min())
    log(f"  catenary-N{n_points}: {wall * 1e3:.2f} ms ({result.counters.newton_iterations} Newton iterations, "
        f"{result.counters.n_fev} residuals), minimal banded Newton {peer * 1e3:.2f} ms; ratio {wall / peer:.3f} "
        f"(sag {sag:.10g} vs {sag_peer:.10g})")
    return [dict(name=f"catenary-N{n_points}", n_points=n_points, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="minimal-banded-newton", baseline_wall_time_s=peer, ratio_to_baseline=wall / peer,
                 newton_iterations=result.counters.newton_iterations, residual_evaluations=result.counters.n_fev)]


def _as_accurate_and_fastest(start, problem, steps, error_md, error_of):
    """Of the steps whose run from ``start`` has an error (``error_of(result)``) at most the
    peer's ``error_md`` (the smallest step if none has), the fastest (one timed run each):
    ``(dt, {dt: error})``."""
    errors, walls = {}, {}
    for dt in steps:
        try:
            walls[dt], run = _timed(create_integrator(start, problem.integrator, dt=dt, t_end=problem.t_end).solve, 1)
        except SolverError:
            continue
        errors[dt] = error_of(run)
    accurate = [d for d, e in errors.items() if e <= error_md] or [min(errors)]
    return min(accurate, key=walls.get), errors


def _against_peer(start, problem, dt, peer_wall, repeats):
    """Our run from ``start`` at ``dt`` and the peer's (``peer_wall()``, its wall time), timed in
    turns: ``(median ours, median peer, our last result)``."""
    ours, theirs = [], []
    for _ in range(max(repeats, 3)):
        wall, result = _timed(create_integrator(start, problem.integrator, dt=dt, t_end=problem.t_end).solve, 1)
        ours.append(wall)
        theirs.append(peer_wall())
    return statistics.median(ours), statistics.median(theirs), result


def _peer_case(name, n_points, problem, dt, errors, error_md, wall, base, result, log, measure):
    """The line and the record of a case timed against MoorDyn at matched accuracy."""
    log(f"  {name}: {wall * 1e3:.1f} ms ({problem.integrator}, dt = {dt:g} s), MoorDyn {base * 1e3:.1f} ms (RK2, "
        f"dt = 5e-4 s); ratio {wall / base:.3f}; {measure} {errors[dt]:.2e}, MoorDyn's {error_md:.2e}")
    return [dict(name=name, n_points=n_points, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="moordyn-rk2-dt5e-4", baseline_wall_time_s=base, ratio_to_baseline=wall / base, dt=dt,
                 integrator=problem.integrator, error=errors[dt], baseline_error=error_md,
                 errors_by_dt={str(k): v for k, v in errors.items()}, newton_iterations=result.counters.newton_iterations)]


def mooring_case(repeats, log, n_points=40, steps=(0.25, 0.2, 0.1)):
    """The dynamic mooring line (N = 40 segments, 30 s of surge) against MoorDyn on the same
    line, N and motion, at MoorDyn's step 5e-4 s (RK2; its default scheme): time stepping
    alone on both sides, the static starts left out. Skipped, with a note, without MoorDyn.

    Accuracy is matched, then time compared. The error of each code is measured against a
    converged run of this project (8 N segments, a step of 0.0125 s): the RMS error of the
    end segments' tension histories over the steady cycles, relative to their amplitude
    (the larger of the two ends). MoorDyn's is taken at a fine coupling
    (:data:`~.moordyn_peer.FINE_COUPLING`), where the coupling adds none; ours at each of
    ``steps``. Of the steps whose error is at most MoorDyn's (the smallest step if none is),
    the fastest is the one timed against MoorDyn (a larger step needs more Newton iterations
    a step: the largest is not always the fastest). MoorDyn is timed at its cheapest coupling
    (every 0.1 s)."""
    try:
        import moordyn  # noqa: F401
    except ImportError:
        log("  mooring-dynamic-N40: skipped (moordyn is not installed: pip install '.[peers]')")
        return []
    from ..mooring_line import MooringLine
    from .moordyn_peer import FINE_COUPLING, run_moordyn, segment_tensions, tension_error

    line = dict(analysis="dynamic", t_end=30.0, mass_per_length=28.4, EA=5e7, BA=3e5, surge_amplitude=5.0,
                surge_period=10.0)
    p = MooringLine(n_points=n_points, dt=0.1, **line)
    ends = [p.length * (1.0 - 0.5 / n_points), p.length * 0.5 / n_points]  # the end segments' midpoints
    fine = MooringLine(n_points=8 * n_points, dt=0.0125, record_every=8, **line)
    reference = create_integrator(fine.static_start(fine.build()), p.integrator, dt=fine.dt, t_end=p.t_end,
                                  record_every=8).solve()
    T_ref, after = segment_tensions(reference, ends), p.ramp_time()
    t_md, fair_md, anchor_md, _ = run_moordyn(p, dt=5e-4, record_dt=FINE_COUPLING)
    error_md = float(tension_error(t_md, np.stack([fair_md, anchor_md], 1), reference.t, T_ref, after).max())
    start = p.static_start(p.build())
    dt, errors = _as_accurate_and_fastest(
        start, p, steps, error_md,
        lambda run: float(tension_error(run.t, segment_tensions(run, ends), reference.t, T_ref, after).max()))
    wall, base, result = _against_peer(start, p, dt, lambda: run_moordyn(p, dt=5e-4)[3], repeats)
    return _peer_case(f"mooring-dynamic-N{n_points}", n_points, p, dt, errors, error_md, wall, base, result, log,
                      f"tension error (RMS over the amplitude, against N = {8 * n_points}, dt = {fine.dt:g})")


def spread_case(repeats, log, n_points=20, steps=(0.25, 0.2, 0.1)):
    """``spread-mooring-dynamic-N20``: three lines (N = 20 segments each) and a free buoy let go
    10 m from its still-water equilibrium, two minutes of decaying swing, against MoorDyn on
    the same system (RK2 at 5e-4 s), time stepping alone on both sides. Accuracy is matched
    as in :func:`mooring_case`: the RMS error of the buoy's horizontal path, relative to half
    its range, against a converged run of this project (4 N segments, a step of 0.025 s);
    ours at the fastest of ``steps`` as accurate as MoorDyn. Skipped without MoorDyn."""
    try:
        import moordyn  # noqa: F401
    except ImportError:
        log(f"  spread-mooring-dynamic-N{n_points}: skipped (moordyn is not installed: pip install '.[peers]')")
        return []
    from ..spread_mooring import SpreadMooring
    from .moordyn_peer import run_moordyn_spread, tension_error

    scene = dict(analysis="dynamic", current=0.0, buoy_offset=10.0, t_end=120.0)
    fine = SpreadMooring(n_points=4 * n_points, dt=0.025, record_every=4, **scene)
    reference = fine.solve()
    x_ref = np.asarray(reference.x)[:, fine.buoy, :1]
    p = SpreadMooring(n_points=n_points, dt=0.1, **scene)
    t_md, pos_md, _ = run_moordyn_spread(p, dt=5e-4)
    error_md = float(tension_error(t_md, pos_md[:, :1], reference.t, x_ref, 0.0)[0])
    start = p.dynamic_start(p.build())
    dt, errors = _as_accurate_and_fastest(
        start, p, steps, error_md,
        lambda run: float(tension_error(run.t, np.asarray(run.x)[:, p.buoy, :1], reference.t, x_ref, 0.0)[0]))
    wall, base, result = _against_peer(start, p, dt, lambda: run_moordyn_spread(p, dt=5e-4)[2], repeats)
    return _peer_case(f"spread-mooring-dynamic-N{n_points}", n_points, p, dt, errors, error_md, wall, base, result,
                      log, f"buoy path error (RMS over half its range, against N = {4 * n_points}, dt = {fine.dt:g})")


def sweep_cases(log, n_cases=64):
    """``sweep-64-workers-2``: 64 ring cases (about 0.4 s each) on 2 local worker processes
    against the same sweep run serially, pool start-up included; ``sweep-dask-overhead``: the
    time a Dask cluster of 2 workers adds to one trivial case (a 4-point catenary) submitted
    alone and awaited, against calling it directly, per case over 64 (skipped without dask)."""
    import tempfile

    from ...framework.meta import sweep as sweeps

    cases = [dict(n_points=32, t_end=10.0, spin0=1.0 + 0.01 * k) for k in range(n_cases)]
    walls = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            executor, close = sweeps.executor_for(workers)
            try:
                sweeps.sweep("rotating-circle", cases, out, executor, in_flight=4 * workers)
            finally:
                close()
            walls[workers] = time.perf_counter() - t0
    ratio = walls[2] / walls[1]
    log(f"  sweep-{n_cases}-workers-2: {walls[2]:.2f} s on 2 workers, serially {walls[1]:.2f} s; ratio {ratio:.3f} "
        f"(speed-up {1 / ratio:.2f}x)")
    out = [dict(name=f"sweep-{n_cases}-workers-2", n_points=32, wall_time_s=walls[2], us_per_point_per_iteration=None,
                baseline=f"sweep-{n_cases}-serial", baseline_wall_time_s=walls[1], ratio_to_baseline=ratio)]
    try:
        import distributed
    except ImportError:
        log("  sweep-dask-overhead: skipped (dask is not installed: pip install 'cosserat-strings[dask]')")
        return out
    trivial = [{"problem": "catenary", "params": {"n_points": 4, "length": 1.1 + 1e-3 * k}, "key": str(k)}
               for k in range(n_cases)]
    sweeps.run_case(trivial[0])
    t0 = time.perf_counter()
    for spec in trivial:
        sweeps.run_case(spec)
    direct = (time.perf_counter() - t0) / n_cases
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        executor = client.get_executor(pure=False)
        executor.submit(sweeps.run_case, trivial[0]).result()  # the workers warm
        t0 = time.perf_counter()
        for spec in trivial:
            executor.submit(sweeps.run_case, spec).result()
        remote = (time.perf_counter() - t0) / n_cases
    log(f"  sweep-dask-overhead: {1e3 * (remote - direct):.1f} ms a case ({1e3 * remote:.1f} ms through the cluster, "
        f"{1e3 * direct:.1f} ms directly)")
    out.append(dict(name="sweep-dask-overhead", n_points=4, wall_time_s=remote, us_per_point_per_iteration=None,
                    baseline="direct-call", baseline_wall_time_s=direct, ratio_to_baseline=remote / direct,
                    overhead_s=remote - direct))
    return out


CASES = ("newton-chain", "ring-N8-T5", "ring-work-precision-1e-4", "ring-work-precision-1e-6", "step-N8-implicit",
         "step-N8-explicit", "ring-newton-N100000", "ring-reduced-N2048", "ring-tol-1e-4", "catenary-N1000",
         "sweep-64-workers-2", "sweep-dask-overhead", "mooring-dynamic-N40", "spread-mooring-dynamic-N20",
         "law-expression-explicit", "law-table-explicit", "law-callable-explicit", "law-expression-implicit",
         "law-table-implicit", "law-callable-implicit", "step-N8-integrators")


def run_bench(sizes=(10**2, 10**3, 10**4, 10**5, 10**6), repeats=5, log=print, memory=True, cases=None) -> dict:
    """Run the cases (all, or those whose names start with one of ``cases``); returns
    ``{"cases": [...], "scaling_exponent": float, ...}``."""
    def wanted(name):
        return cases is None or any(name.startswith(c) or c.startswith(name) for c in cases)

    if cases is not None:
        unknown = [c for c in cases if not any(c.startswith(k) or k.startswith(c) for k in CASES)]
        if unknown:
            from ...framework.core.errors import InputError

            raise InputError("--case", unknown[0], "one of " + ", ".join(CASES))
    log("cosserat bench (medians; ratio = ours / baseline, lower is better)")
    out = {"cases": [], "scaling_exponent": None}
    start = time.perf_counter()
    if wanted("newton-chain"):
        chain, exponent = chain_cases(sizes, repeats, log)
        out["cases"] += chain
        out["scaling_exponent"] = exponent
        if exponent is not None:
            log(f"  time per Newton iteration grows as N^{exponent:.3f} (N >= 1e4)")
        if memory:
            peak = peak_memory_newton(max(sizes))
            out["peak_memory_bytes"] = {f"newton-chain-{max(sizes)}": peak}
            log(f"  peak traced memory, set-up + one iteration at N={max(sizes)}: {peak / 2**30:.2f} GiB")
    if wanted("ring-N8-T5"):
        out["cases"] += ring_cases(repeats, log)
    for target in (1e-4, 1e-6):
        if wanted(f"ring-work-precision-{target:.0e}".replace("e-0", "e-")):
            out["cases"] += ring_work_precision(target, min(repeats, 3), log)
    if wanted("step-N8-implicit") or wanted("step-N8-explicit"):
        out["cases"] += [c for c in step_cases(repeats, log) if wanted(c["name"])]
    if wanted("step-N8-integrators"):
        out["cases"] += integrator_step_cases(min(repeats, 3), log)
    if any(wanted(f"law-{k}-{m}") for k in ("expression", "table", "callable") for m in ("explicit", "implicit")):
        out["cases"] += [c for c in law_cases(min(repeats, 5), log) if wanted(c["name"])]
    if wanted("ring-newton-N100000"):
        out["cases"] += ring_newton_case(min(repeats, 3), log)
    if wanted("ring-reduced-N2048"):
        out["cases"] += reduced_ring_case(repeats, log)
    if wanted("ring-tol-1e-4"):
        out["cases"] += tolerance_case(min(repeats, 3), log)
    if wanted("catenary-N1000"):
        out["cases"] += catenary_case(repeats, log)
    if wanted("sweep-64-workers-2") or wanted("sweep-dask-overhead"):
        out["cases"] += sweep_cases(log)
    if wanted("mooring-dynamic-N40"):
        out["cases"] += mooring_case(min(repeats, 3), log)
    if wanted("spread-mooring-dynamic-N20"):
        out["cases"] += spread_case(min(repeats, 3), log)
    out["wall_time_s"] = time.perf_counter() - start
    log(f"  bench finished in {out['wall_time_s']:.0f} s")
    return out
