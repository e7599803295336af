"""Dynamic relaxation: damped pseudo-dynamics to rest.

It needs no definite tangent, so it succeeds from slack or compressed starts where
Newton fails or finds a spurious branch: the string simply falls into its equilibrium.
Each function returns the state it came to rest in (:class:`Relaxed`); the static solver
polishes it by Newton (:func:`~cosserat_strings.framework.solvers.static.polish`).
"""
from __future__ import annotations

import math
import time

import attrs
import numpy as np

from ..core.errors import ConvergenceError
from ..services.results import Counters
from .composition import CentralDifference
from .critical_step import critical_time_step
from .newmark import AverageAcceleration


@attrs.frozen
class Relaxed:
    """A state a relaxation came to rest in: positions ``x``, its counters and wall time."""

    x: np.ndarray
    counters: Counters
    wall_time_s: float


def damped_relaxation(model, *, dt: float, damping: float, t_max: float, rest: float = 1e-6) -> Relaxed:
    """Integrate ``M acc + c M v + f_int = f_ext`` (average acceleration) until the kinetic
    energy has fallen below ``rest`` times its peak; the state it came to rest in."""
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
    return Relaxed(solver.x, solver.counters, time.perf_counter() - start)


def kinetic_relaxation(model, *, max_steps: int = 200_000, rtol: float = 1e-4) -> Relaxed:
    """Dynamic relaxation with kinetic damping (Barnes), which needs no parameters: undamped
    central-difference steps at 0.9 of the critical step, every velocity set to zero at each
    peak of the kinetic energy, until the out-of-balance force is below ``rtol`` of the
    largest force. It finds the equilibrium a string falls into from any start (slack,
    compressed, inside out), where Newton has no definite tangent; the state it came to
    rest in."""
    start = time.perf_counter()
    dt = 0.9 * critical_time_step(model)
    if not math.isfinite(dt):
        raise ConvergenceError("kinetic relaxation: the start has no stiffness (every element slack), so no "
                               "step to relax with")
    solver = CentralDifference(model, dt=dt, t_end=max_steps * dt, energy_growth=None, record_every=10**9)
    solver.start()
    asm, free = solver.asm, model.free
    last_ke, settled = 0.0, False
    while not solver.done:
        solver.step()
        ke = asm.kinetic_energy(solver.v)
        if ke < last_ke:  # a peak of the kinetic energy: start again from rest here
            solver.v = np.zeros_like(solver.v)
            f_int, f_ext = asm.internal_force(solver.x), asm.external_force(solver.x, solver.t)
            scale = max(float(np.abs(f_int[free]).max(initial=0.0)), float(np.abs(f_ext[free]).max(initial=0.0)), 1e-300)
            if float(np.abs((f_int - f_ext)[free]).max(initial=0.0)) <= rtol * scale:
                settled = True
                break
            ke = 0.0
        last_ke = ke
    if not settled:
        raise ConvergenceError(f"kinetic relaxation did not settle in {max_steps} steps (dt {dt:.3g})",
                               time=solver.t, step=solver.step_index)
    return Relaxed(solver.x, solver.counters, time.perf_counter() - start)
