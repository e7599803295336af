"""An energy-momentum conserving integrator (Simo and Tarnow, 1992) for hyperelastic strings.

Midpoint kinematics ``x1 - x0 = dt (v0 + v1)/2`` and the balance
``M (v1 - v0)/dt + f_alg(x0, x1) = f_ext(t_mid)``, where ``f_alg`` is each element's
discrete gradient (``ElementGroup.algorithmic_force``): each step's work equals its
energy change exactly, and ``f_alg`` parallel to the mid director keeps angular momentum.
For conservative problems both are kept to round-off, at any step size.
"""
from __future__ import annotations

import attrs
import numpy as np

from .. import registry
from ..errors import ConvergenceError, InputError
from .newmark import Newmark, NewmarkScheme
from .newton import NewtonOptions, newton

SCHEME = NewmarkScheme("energy-momentum", 0.25, 0.5, 0.0,
                       "Simo-Tarnow energy-momentum scheme: energy and angular momentum kept to round-off")
registry.integrators.register("energy-momentum", SCHEME)


class EnergyMomentum(Newmark):
    """Energy-momentum time integration; options as :class:`Newmark` (``scheme`` is fixed).

    Newton is iterated to the round-off floor (``rtol = 1e-14`` by default), since the
    energy error of a step equals its final residual times its displacement.
    """

    name = "energy-momentum"

    def __init__(self, model, *, dt, t_end, newton: NewtonOptions | None = None, **kwargs):
        kwargs.pop("scheme", None)
        opts = newton if newton is not None else NewtonOptions(rtol=1e-14, reuse_jacobian=True)
        super().__init__(model, dt=dt, t_end=t_end, scheme=SCHEME, newton=opts, **kwargs)
        for g in model.groups:
            try:
                g.algorithmic_force(model.x0, model.x0)
            except NotImplementedError:
                raise InputError("integrator", "energy-momentum",
                                 f"element groups with an algorithmic force ({g.name} has none)") from None

    def _step_impl(self):
        m, asm = self.model, self.asm
        t1 = min((self.step_index + 1) * self.dt, self.t_end)
        dt = t1 - self.t
        t_mid = 0.5 * (self.t + t1)
        xp, vp, ap = m.prescribed(t1)
        x0, v0_full = self.x, self.v
        q0, v0 = m.free_part(x0).copy(), m.free_part(v0_full).copy()
        loaded = bool(m.loads)
        c = 2.0 / (dt * dt)
        M = self._mass_matrix()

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
            K = asm.matrix([g.algorithmic_tangent(x0, x1) for g in m.groups])
            if loaded:
                Kext = asm.external_tangent(0.5 * (x0 + x1), t_mid)
                if Kext is not None:
                    K = K - 0.5 * Kext
            return asm.as_matrix(c * asm.mass() + K, symmetric=False)  # the discrete gradient's tangent is not symmetric

        if self._lumped is None:
            self._lumped = float((np.abs(M) @ np.ones(m.n_free)).max(initial=0.0)) if isinstance(M, np.ndarray) \
                else float((abs(asm.csr(asm.mass())) @ np.ones(m.n_free)).max(initial=0.0))
        f_scale = float(np.abs(m.free_part(asm.internal_force(x0))).max(initial=0.0))
        scale = max(f_scale, self._lumped * float(np.abs(v0).max(initial=0.0)) / dt, 1e-300)
        same_dt = self._jacobian_dt is not None and abs(self._jacobian_dt - dt) <= 1e-9 * dt
        guess = q0 + dt * v0 + 0.5 * dt * dt * m.free_part(self.a)
        # round-off floor of the residual: the inertia term carries eps |x| c M
        floor = np.finfo(float).eps * c * self._lumped * float(np.abs(q0).max(initial=0.0))
        options = self.newton_options if self.newton_options.atol >= floor else attrs.evolve(
            self.newton_options, atol=floor)
        res = newton(fun, jac, guess, options, scale=scale, factorization=self._jacobian if same_dt else None)
        self.counters.absorb(res)
        if not res.converged:
            raise ConvergenceError(f"Newton did not converge in the time step ({res.message})", time=t1, dt=dt)
        self._jacobian, self._jacobian_dt = res.factorization, dt
        self.x = m.expand(res.x, xp)
        self.v = velocity(res.x)
        self.a = m.expand(self._acceleration(self.x, t1, ap), ap)  # consistent, for output only
        self.t = t1
        self._check_energy()
