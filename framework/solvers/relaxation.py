"""Dynamic relaxation: damped pseudo-dynamics to rest, then a Newton polish.

It needs no definite tangent, so it succeeds from slack or compressed starts where
Newton fails or finds a spurious branch: the string simply falls into its equilibrium.
"""
from __future__ import annotations

import time

import attrs

from ..core.errors import ConvergenceError
from .newmark import AverageAcceleration
from .newton import NewtonOptions
from .static import StaticSolver


def dynamic_relaxation(model, *, dt: float, damping: float, t_max: float, rest: float = 1e-6,
                       newton: NewtonOptions | None = None, callbacks=()):
    """Integrate ``M acc + c M v + f_int = f_ext`` (average acceleration) until the kinetic
    energy has fallen below ``rest`` times its peak, then polish with Newton.

    ``callbacks`` see the polish (the relaxation's pseudo-time is no physical history).
    Returns the polished :class:`StaticResult` (``strategy = "dynamic-relaxation"``).
    """
    start = time.perf_counter()
    solver = AverageAcceleration(model, dt=dt, t_end=t_max, damping=damping, energy_growth=None,
                                 record_every=10**9)
    solver.start()
    settled, peak = False, 0.0
    while not solver.done:
        solver.step()
        if solver.step_index % 10 == 0:
            ke = solver.asm.kinetic_energy(solver.v)
            peak = max(peak, ke)
            if solver.step_index >= 50 and ke <= rest * max(peak, 1e-300):
                settled = True
                break
    if not settled:
        raise ConvergenceError(f"dynamic relaxation did not come to rest by t = {t_max:g} "
                               f"(damping {damping:g}, dt {dt:g})", time=solver.t, step=solver.step_index)
    polish = StaticSolver(model.with_state(x0=solver.x), load_steps=1, newton=newton, strategy="dynamic-relaxation")
    result = polish.solve(callbacks)
    return attrs.evolve(result, counters=solver.counters + result.counters,
                        wall_time_s=time.perf_counter() - start, model=model)
