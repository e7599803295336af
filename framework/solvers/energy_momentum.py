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
from ..core.linalg import factorize
from .base import TimeIntegrator
from .implicit import matvec_mass, roundoff_options, solve_step, step_force_scale
from .newton import NewtonOptions


class EnergyMomentum(TimeIntegrator):
    """Energy-momentum time integration; options as
    :class:`~cosserat_strings.framework.solvers.base.TimeIntegrator`.

    Newton is iterated to the round-off floor (``rtol = 1e-14`` by default), since the
    energy error of a step equals its final residual times its displacement.

    Where numba is installed, the supports are fixed, the loads constant and one group has a
    compiled force and discrete gradient, runs of steps go through one compiled loop
    (:func:`~.compiled.energy_momentum_run`) with the tangent the numpy step formed and kept
    (or, where that is a band LU compiled code does not solve with, the symmetric ``2/dt^2 M
    + K/2`` at the run's start): a step it cannot do (the kept tangent stops contracting)
    goes back to the numpy step, which forms a fresh one. The numpy step is the reference.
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
        self._numpy_next = False
        self._symmetric = None  # (dt, compiled parts) of the symmetric tangent, where formed

    def _start(self):
        super()._start()
        kdata = self.compiled_force()
        forced = [g for g in self.model.groups if g.has_internal_force]
        compiled = kdata is not None and forced[0].compiled_algorithmic_force and self.asm.storage != "sparse"
        self._route = None if not compiled else (
            kdata, self.model.free_part(self.asm.external_force(self.x, 0.0)).copy(), matvec_mass(self.asm),
            self.model.free.astype(np.intp))

    @staticmethod
    def default_newton() -> NewtonOptions:
        return NewtonOptions(rtol=1e-14, reuse_jacobian=True)

    def _step_impl(self):
        remaining = self.n_steps - self.step_index
        # whole steps compiled: all, where the last one is whole too, else up to the last
        full = remaining if abs(self.n_steps * self.dt - self.t_end) <= 1e-12 * self.t_end else remaining - 1
        if self._route is not None and full > 0 and not self._numpy_next:
            taken = self._compiled_run(min(full, self.steps_allowed()))
            if taken:
                return taken
        self._numpy_next = False
        self._numpy_step()
        return 1

    def _kept_factors(self):
        """The kept step tangent and the mass factor in compiled form, or None (no tangent yet)."""
        fac = self._tangent.reusable(self.dt) if self._tangent is not None else None
        mass = self.mass_factor().compiled()
        if fac is None or mass is None:
            return None
        parts = fac.compiled()
        if parts is None:  # a band LU: the symmetric 2/dt^2 M + K/2 serves modified Newton
            if self._symmetric is None or self._symmetric[0] != self.dt:
                K = self.asm.internal_force_and_stiffness(self.x).stiffness
                A = self.asm.as_matrix(2.0 / self.dt**2 * self.asm.mass() + 0.5 * K, symmetric=True)
                self._symmetric = (self.dt, factorize(A).compiled())
            parts = self._symmetric[1]
        return None if parts is None else (parts, mass)

    def _compiled_run(self, n_steps):
        """Up to ``n_steps`` compiled steps (:func:`.compiled.energy_momentum_run`); how many
        were taken (0: the next step needs the numpy route)."""
        factors = self._kept_factors()
        if factors is None:
            return 0
        from .compiled import energy_momentum_run

        kdata, f_ext, mass, free = self._route
        m, opts = self.model, self.newton_options
        f_int = m.free_part(self.asm.internal_force(self.x)).copy()
        self.x, self.v, self.acc = self.x.copy(), self.v.copy(), self.acc.copy()
        first = self.step_index
        rec, counts = self._records_for(n_steps)
        status, done = energy_momentum_run(
            (self.x, self.v, self.acc), (float(self.dt), int(n_steps), int(self.record_every), int(first)),
            (free, kdata, f_ext, mass), factors,
            (opts.atol, opts.rtol, opts.xtol, opts.max_iter, opts.contraction, self.asm.mass_norm()), f_int,
            (rec, counts))
        self.counters.newton_iterations += int(counts[0])
        self.counters.n_fev += int(counts[1])
        self.counters.n_solve += int(counts[2])
        self._numpy_next = status != 0
        if done:
            self._take_compiled_records(first, done, rec)
        return done

    def _numpy_step(self):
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
