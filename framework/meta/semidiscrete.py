"""The semi-discrete equations ``M r'' = F(r, t)`` of a model as a first-order ODE for scipy.

This is what a user would write to integrate a model with ``scipy.integrate.solve_ivp``;
the benchmarks and studies use it as the baseline against the Newmark family.
"""
from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from ..core.errors import ConvergenceError, InputError
from ..core.linalg import factorize
from ..services.results import Counters, trajectory_from_states


def first_order_rhs(model):
    """``y' = f(t, y)`` with ``y = (q, v)`` over the free dofs (constraints must be fixed)."""
    if any(np.any(v) for v in model.prescribed(0.0)[1:]):
        raise InputError("model", "prescribed motion", "fixed constraints only for the first-order form")
    asm = model.assembler()
    M = factorize(asm.as_matrix(asm.mass()))
    xp = model.prescribed(0.0)[0]
    n = model.n_free
    counter = {"nfev": 0}

    def rhs(t, y):
        counter["nfev"] += 1
        x = model.expand(y[:n], xp)
        force = model.free_part(asm.external_force(x, t) - asm.internal_force(x))
        return np.concatenate([y[n:], M.solve(force)])

    return rhs, counter


def solve_with_scipy(model, t_end, method="RK45", rtol=1e-6, atol=1e-9, t_eval=None):
    """Integrate a model with ``solve_ivp``; returns a :class:`Trajectory`."""
    rhs, counter = first_order_rhs(model)
    y0 = np.concatenate([model.free_part(model.x0), model.free_part(model.v0)])
    start = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t_end), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
    wall = time.perf_counter() - start
    if not sol.success:
        raise ConvergenceError(f"solve_ivp {method}: {sol.message}")
    n = model.n_free
    xp = model.prescribed(0.0)[0]
    x = np.stack([model.expand(q, xp) for q in sol.y[:n].T])
    v = np.stack([model.expand(w, np.zeros_like(xp)) for w in sol.y[n:].T])
    acc = np.stack([model.expand(rhs(t, y)[n:], np.zeros_like(xp)) for t, y in zip(sol.t, sol.y.T)])
    counters = Counters(n_fev=counter["nfev"], n_steps=int(sol.t.size))
    return trajectory_from_states(model, sol.t, (x, v, acc), scheme=f"solve_ivp-{method}", dt=float("nan"),
                                  counters=counters, wall_time_s=wall)
