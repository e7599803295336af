"""Bench cases of one Newton iteration: the open chain from 10^2 to 10^6 points, the closed ring."""
from __future__ import annotations

import gc
import tracemalloc

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ....elements import CosseratString
from ....framework import Fixed, Model, NodalForce, chain_connectivity
from ....framework.core.linalg import factorize, factorize_solve
from ....materials import Quadratic
from ...rotating_circle import RotatingCircle

from .timing import median_time, timed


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
        ours = median_time(lambda: newton_iteration(model, x, asm), reps)
        base = median_time(lambda: baseline_iteration(model, x), max(1, reps // 2 if n_points >= 10**5 else reps))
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
    wall, _ = timed(ours, repeats)
    base, _ = timed(baseline, max(1, repeats // 2))
    us = wall / n_points * 1e6
    log(f"  ring-newton-N{n_points}: {us:.3f} us/point/iteration ({factorize(asm.as_matrix(asm.mass())).kind}), "
        f"COO + splu {base / n_points * 1e6:.3f}; ratio {wall / base:.3f}")
    return [dict(name=f"ring-newton-N{n_points}", n_points=n_points, wall_time_s=wall, us_per_point_per_iteration=us,
                 baseline=f"baseline-coo-splu-ring-{n_points}", baseline_wall_time_s=base,
                 ratio_to_baseline=wall / base)]


def rotating_straight_case(repeats, log, n_points=200_000, gamma=10.0):
    """``rotating-straight-N200000``: the paper's straight string spinning about a fixed end
    through the problem (``RotatingStraight(...).solve()``, as ``cosserat run`` takes it: its
    load steps, the rotating frame's load and tangent, the phase constraint), per point and
    Newton iteration, against one Newton iteration of the bare tensioned chain of the same N.
    At the paper's ``gamma = 10`` (50 load steps, about 140 iterations: the set-up is a small
    part); one timed solve after a warm-up at ``gamma = 2``, as a solve takes tens of seconds."""
    from ...rotating_straight import RotatingStraight

    problem = RotatingStraight(n_points=n_points, gamma=gamma, alpha=1.0)
    model, x = tensioned_chain(n_points)
    asm = model.assembler()
    newton_iteration(model, x, asm)  # warm-up: buffers and page faults
    chain = median_time(lambda: newton_iteration(model, x, asm), repeats)
    problem.with_settings(gamma=2.0).solve()  # warm-up: page faults, compiled code
    wall, result = timed(problem.solve, 1)
    iterations = result.counters.newton_iterations
    us, chain_us = wall / iterations / n_points * 1e6, chain / n_points * 1e6
    log(f"  rotating-straight-N{n_points}: {us:.3f} us/point/iteration ({iterations} iterations, "
        f"{result.counters.n_fev} residuals), the bare chain's iteration {chain_us:.3f}; ratio {us / chain_us:.3f}")
    return [dict(name=f"rotating-straight-N{n_points}", n_points=n_points, wall_time_s=wall,
                 us_per_point_per_iteration=us, newton_iterations=iterations,
                 baseline=f"newton-chain-{n_points}", baseline_us_per_point_per_iteration=chain_us,
                 ratio_to_baseline=us / chain_us)]
