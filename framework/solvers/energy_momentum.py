"""An energy-momentum conserving integrator (Simo and Tarnow, 1992) for hyperelastic models.

Midpoint kinematics ``x1 - x0 = dt (v0 + v1)/2`` and the balance
``M (v1 - v0)/dt + f_alg(x0, x1) = f_ext(t_mid)``, where ``f_alg`` is each element's
discrete gradient (``ElementGroup.algorithmic_force``): each step's work equals its
energy change exactly, and an ``f_alg`` parallel to the mid director keeps angular
momentum. For conservative problems both are kept to round-off, at any step size.
"""
from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from .base import TimeIntegrator
from .implicit import roundoff_options, solve_step, step_force_scale
from .newton import NewtonOptions


class EnergyMomentum(TimeIntegrator):
    """Energy-momentum time integration; options as
    :class:`~cosserat_strings.framework.solvers.base.TimeIntegrator`.

    Newton is iterated to the round-off floor (``rtol = 1e-14`` by default), since the
    energy error of a step equals its final residual times its displacement.
    """

    name = "energy-momentum"
    description = "Simo-Tarnow energy-momentum scheme: energy and angular momentum kept to round-off"
    conserves_energy = True

    def __init__(self, model, **options):
        super().__init__(model, **options)
        for g in model.groups:
            try:
                g.algorithmic_force(model.x0, model.x0)
            except NotImplementedError:
                raise InputError("integrator", self.name,
                                 f"element groups with an algorithmic force ({g.name} has none)") from None
        self._tangent = None

    @staticmethod
    def default_newton() -> NewtonOptions:
        return NewtonOptions(rtol=1e-14, reuse_jacobian=True)

    def _step_impl(self):
        m, asm = self.model, self.asm
        t1 = self.next_time()
        dt = t1 - self.t
        t_mid = 0.5 * (self.t + t1)
        xp, vp, ap = m.prescribed(t1)
        x0, v0_full = self.x, self.v
        q0, v0 = m.free_part(x0).copy(), m.free_part(v0_full).copy()
        loaded = bool(m.loads)
        c = 2.0 / (dt * dt)

        def velocity(q):
            return m.expand(2.0 * (q - q0) / dt - v0, vp)

        def fun(q):
            x1 = m.expand(q, xp)
            inertia = m.free_part(asm.mass_times((velocity(q) - v0_full) / dt))
            r = inertia + m.free_part(asm.algorithmic_force(x0, x1))
            if loaded:
                r = r - m.free_part(asm.external_force(0.5 * (x0 + x1), t_mid))
            return r

        def jac(q):
            x1 = m.expand(q, xp)
            K = asm.algorithmic_tangent(x0, x1)
            if loaded:
                Kext = asm.external_tangent(0.5 * (x0 + x1), t_mid)
                if Kext is not None:
                    K = K - 0.5 * Kext
            return asm.as_matrix(c * asm.mass() + K, symmetric=False)  # the discrete gradient's tangent is not symmetric

        f_scale = float(np.abs(m.free_part(asm.internal_force(x0))).max(initial=0.0))
        scale = step_force_scale(f_scale, 0.0, asm.mass_norm(), v0, dt)
        guess = q0 + dt * v0 + 0.5 * dt * dt * m.free_part(self.acc)
        # the energy error of a step is its final residual times its displacement: iterate to 1 eps
        options = roundoff_options(self.newton_options, c, asm.mass_norm(), q0, factor=1.0)
        q, self._tangent = solve_step(fun, jac, guess, options, scale, self._tangent, (t1, dt), self.counters)
        self.x = m.expand(q, xp)
        self.v = velocity(q)
        self.acc = m.expand(self.acceleration(self.x, t1, ap), ap)  # consistent, for output only
        self.t = t1
        self.check_energy()
