"""Dynamic relaxation: damped pseudo-dynamics to rest, then a Newton polish.

It needs no definite tangent, so it succeeds from slack or compressed starts where
Newton fails or finds a spurious branch: the string simply falls into its equilibrium.
"""
from __future__ import annotations

import time

import attrs

from ..errors import ConvergenceError
from ..model import Model
from ..results import Counters
from .newmark import Newmark
from .newton import NewtonOptions
from .static import StaticSolver


def dynamic_relaxation(model, *, dt: float, damping: float, t_max: float, rest: float = 1e-6,
                       newton: NewtonOptions | None = None):
    """Integrate ``M a + c M v + f_int = f_ext`` (average acceleration) until the kinetic
    energy has fallen below ``rest`` times its peak, then polish with Newton.

    Returns the polished :class:`StaticResult` (``strategy = "dynamic-relaxation"``).
    """
    start = time.perf_counter()
    solver = Newmark(model, dt=dt, t_end=t_max, damping=damping, energy_growth=None, record_every=10**9)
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
    relaxed = Model(model.X, model.groups, model.constraints, model.loads, x0=solver.x, xi=model.xi)
    polish = StaticSolver(relaxed, load_steps=1, newton=newton)
    polish.strategy = "dynamic-relaxation"
    result = polish.solve()
    counters = _merged(solver.counters, result.counters)
    return attrs.evolve(result, counters=counters, wall_time_s=time.perf_counter() - start, model=model)


def _merged(a: Counters, b: Counters) -> Counters:
    return Counters(**{k: getattr(a, k) + getattr(b, k) for k in a.asdict()})
