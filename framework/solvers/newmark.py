"""The Newmark beta-gamma family and HHT-alpha, with consistent initial acceleration.

Variants are data (:class:`NewmarkScheme`). Implicit members solve each step for
the new positions with :func:`newton`; ``beta = 0`` (central difference) is
explicit and needs only the mass matrix, factorised once.
"""
from __future__ import annotations

import math

import attrs
import numpy as np

from .. import registry
from ..errors import ConvergenceError, InputError, StabilityError
from ..linalg import SingularMatrixError, factorize
from ..results import Trajectory
from ..constraints import Prescribed
from ..stability import critical_time_step
from ..validation import attrs_validator, integer, positive, real
from .base import Solver
from .newton import NewtonOptions, newton


@attrs.frozen
class NewmarkScheme:
    """Newmark parameters (and Hilber-Hughes-Taylor ``alpha_hht`` in [-1/3, 0]).

    ``x1 = x + dt v + dt^2 [(1/2 - beta) a + beta a1]``,
    ``v1 = v + dt [(1 - gamma) a + gamma a1]``, and the balance
    ``M a1 + (1 + alpha_hht) (f_int - f_ext)(x1) - alpha_hht (f_int - f_ext)(x) = 0``.
    """

    name: str
    beta: float = attrs.field(validator=attrs_validator(real, low=0.0, high=0.5))
    gamma: float = attrs.field(validator=attrs_validator(real, low=0.0, high=1.0))
    alpha_hht: float = attrs.field(default=0.0, validator=attrs_validator(real, low=-1.0 / 3.0, high=0.0))
    description: str = ""

    @property
    def explicit(self) -> bool:
        return self.beta == 0.0

    @classmethod
    def hht(cls, alpha: float = -0.1) -> "NewmarkScheme":
        """HHT-alpha: ``beta = (1 - alpha)^2 / 4``, ``gamma = 1/2 - alpha``: second order, damps high frequencies."""
        alpha = real("alpha_hht", alpha, low=-1.0 / 3.0, high=0.0)
        return cls(f"hht-alpha({alpha:g})", (1.0 - alpha) ** 2 / 4.0, 0.5 - alpha, alpha,
                   "HHT-alpha: numerical damping of high frequencies, second order")


PRESETS = {
    "average-acceleration": NewmarkScheme("average-acceleration", 0.25, 0.5, 0.0,
                                          "trapezoidal rule: implicit, unconditionally stable (linear), second order"),
    "linear-acceleration": NewmarkScheme("linear-acceleration", 1.0 / 6.0, 0.5, 0.0,
                                         "implicit, conditionally stable, second order"),
    "central-difference": NewmarkScheme("central-difference", 0.0, 0.5, 0.0,
                                        "explicit, stable for dt <= 2/omega_max, second order"),
    "hht-alpha": NewmarkScheme.hht(-0.1),
}
for _name, _scheme in PRESETS.items():
    registry.integrators.register(_name, _scheme)


def get_scheme(scheme) -> NewmarkScheme:
    """A scheme from a preset name, ``"hht-alpha:<alpha>"``, or a :class:`NewmarkScheme`."""
    if isinstance(scheme, NewmarkScheme):
        return scheme
    if isinstance(scheme, str) and scheme.startswith("hht-alpha:"):
        try:
            return NewmarkScheme.hht(float(scheme.split(":", 1)[1]))
        except ValueError:
            raise InputError("integrator", scheme, "hht-alpha:<alpha> with alpha in [-1/3, 0]") from None
    if scheme in PRESETS:
        return PRESETS[scheme]
    raise InputError("integrator", scheme, "one of " + ", ".join(PRESETS) + " or hht-alpha:<alpha>")


class Newmark(Solver):
    """Time integration of ``M acc + f_int(x) = f_ext(x, t)`` from ``t = 0`` to ``t_end``.

    Parameters
    ----------
    model : Model
        Initial state ``model.x0``, ``model.v0``; the initial acceleration is
        consistent: ``M a0 = f_ext(x0) - f_int(x0)`` (not zero).
    dt : float or None
        Time step (the last step is shortened to land on ``t_end``). For the explicit
        central difference, None picks ``0.9 dt_crit``, and a step above ``dt_crit`` is
        refused (:class:`InputError`) unless ``force=True``.
    t_end : float
    scheme : str or NewmarkScheme
        ``average-acceleration`` (default), ``linear-acceleration``,
        ``central-difference``, ``hht-alpha`` or ``hht-alpha:<alpha>``.
    newton : NewtonOptions, optional
        Default: modified Newton, reusing the factorised tangent across steps while it
        contracts the residual tenfold per iteration (``reuse_jacobian=True``).
    record_every : int
        Keep every k-th step in the trajectory (the first and last always).
    storage : {"dense", "banded", "sparse"}, optional
        Matrix storage; chosen from the sparsity pattern by default.
    force : bool
        Run an explicit scheme above its critical step anyway.
    damping : float
        Mass-proportional viscous damping ``c``: a force ``-c M v`` on the free dofs
        (implicit schemes; used for dynamic relaxation to a static state, where supports
        are fixed; the mass coupling to moving supports is not damped).
    energy_growth : float or None
        For a conservative model (no loads, no prescribed motion), stop with
        :class:`StabilityError` when the total energy exceeds its initial value by this
        fraction (checked every step of an explicit scheme, every 16 of an implicit one);
        None disables the check.
    """

    name = "newmark"

    def __init__(self, model, *, dt: float | None, t_end: float, scheme="average-acceleration",
                 newton: NewtonOptions | None = None, record_every: int = 1, storage: str | None = None,
                 force: bool = False, energy_growth: float | None = 0.1, damping: float = 0.0):
        super().__init__(model, newton if newton is not None else NewtonOptions(reuse_jacobian=True), storage)
        self.scheme = get_scheme(scheme)
        self.t_end = positive("t_end", t_end)
        self.dt_crit = critical_time_step(model) if self.scheme.explicit else None
        if dt is None:
            if not self.scheme.explicit:
                raise InputError("dt", dt, f"a time step > 0 for the implicit scheme {self.scheme.name}")
            dt = 0.9 * self.dt_crit
        self.dt = positive("dt", dt)
        if self.scheme.explicit and self.dt > self.dt_crit and not force:
            raise InputError("dt", self.dt, f"dt <= dt_crit = {self.dt_crit:.4g} for {self.scheme.name} "
                             f"(2/omega_max of the linearised system at t = 0; dt/dt_crit = "
                             f"{self.dt / self.dt_crit:.3g}), or force=True to run anyway")
        self.record_every = integer("record_every", record_every, low=1)
        self.damping = real("damping", damping, low=0.0)
        if self.damping and self.scheme.explicit:
            raise InputError("damping", damping, f"0 for the explicit {self.scheme.name} (damping needs an implicit scheme)")
        self.energy_growth = None if energy_growth is None else real("energy_growth", energy_growth, low=0.0)
        self._conservative = not model.loads and not any(isinstance(c, Prescribed) for c in model.constraints)
        self._mass_lu = None
        self._M = None
        self._lumped = None
        self._jacobian, self._jacobian_dt = None, None
        self._a_prev = None
        self._E0 = None
        self._floor_options = None

    # -- set-up -------------------------------------------------------------------------
    def _mass_factor(self):
        if self._mass_lu is None:
            try:
                self._mass_lu = factorize(self._mass_matrix())
            except SingularMatrixError:
                raise StabilityError(
                    "singular mass matrix: some free motion has no inertia (with alpha = 0 the zig-zag "
                    "mode of each Cosserat point carries none; a free chain or a closed ring with an "
                    "even number of points is singular). Use alpha > 0, or constrain that motion") from None
        return self._mass_lu

    def _mass_matrix(self):
        if self._M is None:
            self._M = self.asm.as_matrix(self.asm.mass())
        return self._M

    def _coupling(self, ap):
        """``(M a)_free`` of the prescribed accelerations alone (zero without constraints)."""
        m = self.model
        if not len(ap) or not np.any(ap):
            return 0.0
        return m.free_part(self.asm.mass_times(m.expand(np.zeros(m.n_free), ap)))

    def _acceleration(self, x, t, ap):
        """Free accelerations from the balance ``M a = f_ext - f_int`` at ``x`` (full (n_nodes, dim))."""
        m, asm = self.model, self.asm
        rhs = m.free_part(asm.external_force(x, t) - asm.internal_force(x)) - self._coupling(ap)
        self.counters.n_fev += 1
        self.counters.n_solve += 1
        return self._mass_factor().solve(rhs)

    def _start(self):
        m = self.model
        xp, vp, ap = m.prescribed(0.0)
        self.t = 0.0
        self.x = m.expand(m.free_part(m.x0).copy(), xp)
        self.v = m.expand(m.free_part(m.v0).copy(), vp)
        self.a = m.expand(self._acceleration(self.x, 0.0, ap), ap)
        n_rec = self.n_steps // self.record_every + 2
        self._hist_t = np.empty(n_rec)
        self._hist = np.empty((3, n_rec) + self.x.shape)
        self._n_rec = 0
        self._f_int = None

    @property
    def n_steps(self) -> int:
        """Number of steps to ``t_end``; step k ends at ``min(k dt, t_end)`` (no drift in t)."""
        return math.ceil(self.t_end / self.dt - 1e-9)

    @property
    def done(self):
        return self.step_index >= self.n_steps

    # -- one step -----------------------------------------------------------------------
    def _step_impl(self):
        self._advance(min((self.step_index + 1) * self.dt, self.t_end))

    def _advance(self, t1):
        """One step from ``self.t`` to ``t1``."""
        m, s = self.model, self.scheme
        dt = t1 - self.t
        xp, vp, ap = m.prescribed(t1)
        xf, vf, af = m.free_part(self.x), m.free_part(self.v), m.free_part(self.a)
        x_pred = xf + dt * vf + dt * dt * (0.5 - s.beta) * af
        v_pred = vf + dt * (1.0 - s.gamma) * af
        if s.explicit:
            x1 = m.expand(x_pred, xp)
            a1 = self._acceleration(x1, t1, ap)
        else:
            a1, x1 = self._implicit(dt, t1, x_pred, xp, ap, v_pred)
        self.x = x1
        self.v = m.expand(v_pred + s.gamma * dt * a1, vp)
        self.a = m.expand(a1, ap)
        self.t = t1
        self._check_energy()

    def _check_energy(self):
        every = 1 if self.scheme.explicit else 16  # an explicit blow-up is fast
        if self.energy_growth is None or not self._conservative or (self.step_index + 1) % every:
            return
        x, v = self.x, self.v
        if not (np.isfinite(x.sum()) and np.isfinite(v.sum())):
            return  # reported, with its node, by the state check
        E = self.asm.strain_energy(x) + self.asm.kinetic_energy(v)
        if self._E0 is None:
            self._E0 = self.asm.strain_energy(self.model.x0) + self.asm.kinetic_energy(self.model.v0)
        if E > self._E0 * (1.0 + self.energy_growth) + 1e-300:
            hint = (f" (dt = {self.dt:.4g}, dt_crit at t = 0 was {self.dt_crit:.4g})" if self.dt_crit
                    else f" (dt = {self.dt:.4g})")
            raise StabilityError(f"total energy grew from {self._E0:.6g} to {E:.6g} "
                                 f"({100 * (E / self._E0 - 1):.3g} %): the integration is unstable{hint}",
                                 energy=E, initial_energy=self._E0)

    def _implicit(self, dt, t1, x_pred, xp, ap, v_pred=None):
        m, asm, s = self.model, self.asm, self.scheme
        c = 1.0 / (s.beta * dt * dt)
        w = 1.0 + s.alpha_hht
        loaded = bool(m.loads)
        M = self._mass_matrix()
        coupling = self._coupling(ap)
        if self._f_int is None:
            self._f_int = m.free_part(asm.internal_force(self.x)).copy()
            self._f_scale = float(np.abs(self._f_int).max(initial=0.0))
        f_ext0 = m.free_part(asm.external_force(self.x, self.t)) if loaded else 0.0
        old = s.alpha_hht * (self._f_int - f_ext0) if s.alpha_hht else 0.0
        cache = {}

        damp = self.damping
        extra = None if (np.isscalar(coupling) and coupling == 0.0 and np.isscalar(old)) else coupling - old

        def fun(q):
            x1 = m.expand(q, xp)
            f_int = m.free_part(asm.internal_force(x1))
            cache["q"], cache["x"], cache["f"] = q, x1, f_int
            r = f_int - m.free_part(asm.external_force(x1, t1)) if loaded else f_int
            if w != 1.0:
                r = w * r
            acc = c * (q - x_pred)
            r = r + M @ (acc if not damp else acc + damp * (v_pred + s.gamma * dt * acc))
            return r if extra is None else r + extra

        def jac(q):
            x1 = m.expand(q, xp)
            K = asm.internal_force_and_stiffness(x1)[1]
            Kext = asm.external_tangent(x1, t1) if loaded else None
            data = c * (1.0 + damp * s.gamma * dt) * asm.mass() + w * (K if Kext is None else K - Kext)
            return asm.as_matrix(data)

        same_dt = self._jacobian_dt is not None and abs(self._jacobian_dt - dt) <= 1e-9 * dt
        # force scale of the step: internal and external force, and the force that would
        # stop the current motion within one step (never zero while anything moves)
        if self._lumped is None:
            lumped = np.abs(M) @ np.ones(m.n_free) if isinstance(M, np.ndarray) else \
                np.abs(asm.csr(asm.mass())) @ np.ones(m.n_free)
            self._lumped = float(lumped.max(initial=0.0))
        scale = max(self._f_scale, float(np.abs(f_ext0).max(initial=0.0)) if loaded else 0.0,
                    self._lumped * float(np.abs(m.free_part(self.v)).max(initial=0.0)) / dt, 1e-300)
        # predictor: the acceleration extrapolated linearly from the last two steps (constant
        # on the first); only Newton's starting point, the converged answer is the same
        a_guess = m.free_part(self.a)
        if self._a_prev is not None and same_dt:
            a_guess = 2.0 * a_guess - self._a_prev
        q0 = x_pred + dt * dt * s.beta * a_guess
        reuse = self._jacobian if same_dt else None  # the tangent depends on dt
        res = newton(fun, jac, q0, self._options_for(dt, c, q0), scale=scale, factorization=reuse)
        self.counters.absorb(res)
        if not res.converged:
            raise ConvergenceError(f"Newton did not converge in the time step ({res.message})",
                                   time=t1, dt=dt)
        self._jacobian, self._jacobian_dt = res.factorization, dt
        if cache.get("q") is not res.x:
            fun(res.x)
        self._f_int = cache["f"].copy()
        self._f_scale = float(np.abs(self._f_int).max(initial=0.0))
        self._a_prev = m.free_part(self.a).copy()
        return c * (res.x - x_pred), m.expand(res.x, xp)

    def _options_for(self, dt, c, q):
        """Newton options whose absolute tolerance is at least the residual's round-off floor,
        ``eps c M |x|`` from the inertia term (cached per step size)."""
        cached = self._floor_options
        if cached is not None and abs(cached[0] - dt) <= 1e-9 * dt:
            return cached[1]
        floor = 4.0 * np.finfo(float).eps * c * self._lumped * max(float(np.abs(q).max(initial=0.0)), 1e-300)
        opts = self.newton_options
        if floor > opts.atol:
            opts = attrs.evolve(opts, atol=floor)
        self._floor_options = (dt, opts)
        return opts

    # -- record ---------------------------------------------------------------------------
    def _record(self):
        if not (self.step_index % self.record_every == 0 or self.step_index == self.n_steps):
            return
        k = self._n_rec
        if k and self._hist_t[k - 1] == self.t:
            return
        self._hist_t[k] = self.t
        self._hist[0, k], self._hist[1, k], self._hist[2, k] = self.x, self.v, self.a
        self._n_rec = k + 1

    def _result(self, wall_time_s):
        n = self._n_rec
        x, v, a = self._hist[0, :n], self._hist[1, :n], self._hist[2, :n]
        diag = self.asm.diagnostics(x, v)  # all recorded states at once
        return Trajectory(model=self.model, scheme=self.scheme.name, dt=self.dt, t=self._hist_t[:n].copy(),
                          x=x, v=v, a=a, strain_energy=diag["strain_energy"],
                          kinetic_energy=diag["kinetic_energy"], linear_momentum=diag["linear_momentum"],
                          angular_momentum=diag["angular_momentum"], counters=self.counters,
                          wall_time_s=wall_time_s)
