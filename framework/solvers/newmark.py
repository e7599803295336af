"""The Newmark beta-gamma family and HHT-alpha, with consistent initial acceleration.

Variants are data (:class:`NewmarkScheme`); the registered presets are tiny classes
that fix one. Implicit members solve each step for the new positions with
:func:`~cosserat_strings.framework.solvers.newton.newton`; ``beta = 0`` (central
difference) is explicit and needs only the mass matrix, factorised once.
"""
from __future__ import annotations

from typing import ClassVar

import attrs
import numpy as np

from ..core import jit
from ..core.errors import InputError
from ..core.linalg import factorize
from ..core.validation import attrs_validator, real
from .base import TimeIntegrator
from .implicit import Tangent, band_entries, matvec_mass, roundoff_options, solve_step, step_force_scale
from .newton import NewtonOptions


@attrs.frozen
class NewmarkScheme:
    """Newmark parameters (and Hilber-Hughes-Taylor ``alpha_hht`` in [-1/3, 0]).

    ``x1 = x + dt v + dt^2 [(1/2 - beta) acc + beta acc1]``,
    ``v1 = v + dt [(1 - gamma) acc + gamma acc1]``, and the balance
    ``M acc1 + (1 + alpha_hht) (f_int - f_ext)(x1) - alpha_hht (f_int - f_ext)(x) = 0``.
    """

    name: str
    beta: float = attrs.field(validator=attrs_validator(real, low=0.0, high=0.5))
    gamma: float = attrs.field(validator=attrs_validator(real, low=0.0, high=1.0))
    alpha_hht: float = attrs.field(default=0.0, validator=attrs_validator(real, low=-1.0 / 3.0, high=0.0))

    @property
    def explicit(self) -> bool:
        return self.beta == 0.0

    @classmethod
    def hht(cls, alpha: float = -0.1) -> "NewmarkScheme":
        """HHT-alpha: ``beta = (1 - alpha)^2 / 4``, ``gamma = 1/2 - alpha``: second order, damps high frequencies."""
        alpha = real("alpha_hht", alpha, low=-1.0 / 3.0, high=0.0)
        return cls(f"hht-alpha({alpha:g})", (1.0 - alpha) ** 2 / 4.0, 0.5 - alpha, alpha)


@attrs.frozen
class StepMemory:
    """What an implicit Newmark step carries to the next: the internal force at the current
    state (free dofs) and its scale, the previous acceleration (for the predictor) and the
    factorised tangent. One record, so that a rejected step restores it whole."""

    f_int: np.ndarray | None = None
    f_scale: float = 0.0
    acc_prev: np.ndarray | None = None
    tangent: Tangent | None = None


class Newmark(TimeIntegrator):
    """Time integration by a member of the Newmark family.

    Parameters
    ----------
    model : Model
    scheme : NewmarkScheme
        ``beta``, ``gamma`` and ``alpha_hht`` (see the presets: ``average-acceleration``,
        ``linear-acceleration``, ``central-difference``, ``hht-alpha``).
    damping : float
        Mass-proportional viscous damping ``c``: a force ``-c M v`` on the free dofs
        (implicit schemes; used for dynamic relaxation to a static state, where supports
        are fixed; the mass coupling to moving supports is not damped).
    stiffness_damping : float
        Stiffness-proportional viscous damping ``b`` (a time): a force ``-b K v`` with the
        tangent stiffness ``K`` of the step's start (Rayleigh damping together with
        ``damping``: a mode of frequency ``w`` has the damping ratio ``c / (2 w) + b w / 2``).
    **options
        ``dt``, ``t_end``, ``record_every``, ``force``, ``energy_growth``, ``newton``,
        ``storage``: see :class:`~cosserat_strings.framework.solvers.base.TimeIntegrator`.
        Newton defaults to modified Newton, reusing the factorised tangent across steps
        while it contracts the residual tenfold per iteration.
    """

    name = "newmark"
    registered = False
    description = "the Newmark beta-gamma family with HHT-alpha (scheme=NewmarkScheme(...))"
    velocity_loads = True  # implicit steps evaluate drag (added mass) at the step's end velocity (acceleration)
    #: The widest half-bandwidth the compiled route under varying loads takes: its unpivoted
    #: band LU costs n u^2 a factorisation, which beyond this loses to LAPACK's dense LU on a
    #: numpy step at the sizes such patterns come in.
    LOADED_BANDWIDTH = 48

    def __init__(self, model, *, scheme: NewmarkScheme, damping: float = 0.0, stiffness_damping: float = 0.0,
                 **options):
        if not isinstance(scheme, NewmarkScheme):
            raise InputError("scheme", scheme, "a NewmarkScheme (or a registered preset such as average-acceleration)")
        self.scheme = scheme
        super().__init__(model, **options)
        self.damping = real("damping", damping, low=0.0)
        self.stiffness_damping = real("stiffness_damping", stiffness_damping, low=0.0)
        for name, value in (("damping", self.damping), ("stiffness_damping", self.stiffness_damping)):
            if value and self.scheme.explicit:
                raise InputError(name, value, f"0 for the explicit {self.label()} (damping needs an implicit scheme)")
        self.memory = StepMemory()
        self._floor = None
        self._stiffness = None

    @staticmethod
    def default_newton() -> NewtonOptions:
        return NewtonOptions(reuse_jacobian=True)

    def is_explicit(self) -> bool:
        return self.scheme.explicit

    def label(self) -> str:
        return self.scheme.name

    # -- one step -----------------------------------------------------------------------
    def _start(self):
        super()._start()
        self._fast = self._compiled_route()
        self._loaded = self._loaded_route() if self._fast is None else None
        self._numpy_next = self._compiled_last = False
        self._loaded_f_ext = self._supports = self._loaded_factor = None
        # nothing of an earlier run carries into this one: HHT's first step reads the internal
        # force the memory holds, and a solve again of the same solver began from the end of
        # the last (measured: 8.6e-4 m apart on a short mooring line)
        self.memory, self._floor, self._stiffness = StepMemory(), None, None
        resume = self.model.resume
        if resume:
            self._resume(resume)

    def solver_state(self):
        """The step memory: internal force, its scale, the previous acceleration, and where the
        reused tangent was formed (a restart forms it there again, so it takes the same steps)."""
        mem = self.memory
        if mem.f_int is None:
            return None
        out = {"f_int": mem.f_int, "f_scale": np.float64(mem.f_scale)}
        if mem.acc_prev is not None:
            out["acc_prev"] = mem.acc_prev
        if mem.tangent is not None and mem.tangent.at is not None and not self.stiffness_damping:
            out["tangent_at"], out["tangent_dt"] = mem.tangent.at, np.float64(mem.tangent.dt)
        return out

    def _resume(self, state):
        tangent = None
        if "tangent_at" in state:
            dt = float(state["tangent_dt"])
            q = np.asarray(state["tangent_at"], dtype=float)
            xp = self.model.prescribed(self.t)[0]
            tangent = Tangent(factorize(self._step_matrix(q, dt, 0.0, xp)), dt, at=q.copy())
        self.memory = StepMemory(np.asarray(state["f_int"], dtype=float).copy(), float(state["f_scale"]),
                                 None if "acc_prev" not in state else np.asarray(state["acc_prev"], dtype=float).copy(),
                                 tangent)

    def _step_matrix(self, q, dt, t1, xp, K_n=None, v=None, a=None):
        """The step's tangent ``c (1 + c_M gamma dt) M + w (K - K_ext + gamma dt c D_ext + c A_ext)
        (+ c_K gamma dt c K_n)`` at free positions ``q``, velocity ``v`` and acceleration ``a``
        (full; for loads that depend on them, ``D_ext = -d f_ext / d v`` and ``A_ext = -d f_ext / d a``)."""
        m, asm, s = self.model, self.asm, self.scheme
        c = 1.0 / (s.beta * dt * dt)
        w = 1.0 + s.alpha_hht
        x1 = m.expand(q, xp)
        K = asm.internal_force_and_stiffness(x1).stiffness
        Kext = asm.external_tangent(x1, t1, v, a) if m.loads else None
        data = c * (1.0 + self.damping * s.gamma * dt) * asm.mass() + w * (K if Kext is None else K - Kext)
        D = asm.external_damping(x1, t1, v) if m.loads else None
        if D is not None:
            data = data + (w * s.gamma * dt * c) * D
        A = asm.external_inertia(x1, t1) if m.loads else None
        if A is not None:
            data = data + (w * c) * A
        if K_n is not None:
            data = data + (self.stiffness_damping * s.gamma * dt * c) * K_n
        return asm.as_matrix(data)

    def _step_impl(self):
        remaining = self.n_steps - self.step_index
        allowed = self.steps_allowed()
        # full steps compiled: all, where the last one is full too, else up to the last
        full = remaining if abs(self.n_steps * self.dt - self.t_end) <= 1e-12 * self.t_end else remaining - 1
        if allowed >= 1 and full > 0 and not self._numpy_next:
            run = self._fast_run if self._fast is not None else self._loaded_run if self._loaded is not None else None
            taken = run(min(full, allowed)) if run is not None else 0
            if taken:
                return taken
        self._numpy_next = False
        self._compiled_last = False
        self._loaded_f_ext = None
        self.advance(self.next_time())
        return 1

    def advance(self, t1):
        """One step from ``self.t`` to ``t1``."""
        m, s = self.model, self.scheme
        dt = t1 - self.t
        xp, vp, ap = m.prescribed(t1)
        xf, vf, af = m.free_part(self.x), m.free_part(self.v), m.free_part(self.acc)
        x_pred = xf + dt * vf + dt * dt * (0.5 - s.beta) * af
        v_pred = vf + dt * (1.0 - s.gamma) * af
        if s.explicit:
            x1 = m.expand(x_pred, xp)
            a1 = self.acceleration(x1, t1, ap)
        else:
            a1, x1 = self._implicit(dt, t1, x_pred, xp, ap, v_pred)
        self.x = x1
        self.v = m.expand(v_pred + s.gamma * dt * a1, vp)
        self.acc = m.expand(a1, ap)
        self.t = t1
        self.check_energy()

    def _implicit(self, dt, t1, x_pred, xp, ap, v_pred):
        m, asm, s = self.model, self.asm, self.scheme
        c = 1.0 / (s.beta * dt * dt)
        w = 1.0 + s.alpha_hht
        loaded = bool(m.loads)
        M = asm.as_matrix(asm.mass())
        coupling = self.coupling(ap)
        memory = self.memory
        if memory.f_int is None:
            f_int = m.free_part(asm.internal_force(self.x)).copy()
            memory = attrs.evolve(memory, f_int=f_int, f_scale=float(np.abs(f_int).max(initial=0.0)))
        accelerated = asm.acceleration_dependent  # loads that see the step's end acceleration a1(q)
        f_ext0 = m.free_part(asm.external_force(self.x, self.t, self.v, self.acc)) if loaded else 0.0
        moving = asm.velocity_dependent  # loads that see the step's end velocity v1(q)
        vp = m.prescribed(t1)[1] if moving else None
        old = s.alpha_hht * (memory.f_int - f_ext0) if s.alpha_hht else 0.0
        cache = {}
        damp, stiff = self.damping, self.stiffness_damping
        extra = None if (np.isscalar(coupling) and coupling == 0.0 and np.isscalar(old)) else coupling - old
        if stiff:  # -b K_n v1, with K_n the tangent at the step's start (a copy: the buffer is reused)
            K_n = asm.internal_force_and_stiffness(self.x).stiffness.copy()
            K_nm = asm.as_matrix(K_n)

        def v_end(q):  # the step's end velocity, full, for the loads that depend on it
            return m.expand(v_pred + s.gamma * dt * c * (q - x_pred), vp) if moving else None

        def a_end(q):  # and its end acceleration
            return m.expand(c * (q - x_pred), ap) if accelerated else None

        def fun(q):
            x1 = m.expand(q, xp)
            f_int = m.free_part(asm.internal_force(x1))
            cache["q"], cache["x"], cache["f"] = q, x1, f_int
            acc = c * (q - x_pred)
            r = f_int - m.free_part(asm.external_force(x1, t1, v_end(q), a_end(q))) if loaded else f_int
            if w != 1.0:
                r = w * r
            r = r + M @ (acc if not damp else acc + damp * (v_pred + s.gamma * dt * acc))
            if stiff:
                r = r + stiff * (K_nm @ (v_pred + s.gamma * dt * acc))
            return r if extra is None else r + extra

        def jac(q):
            cache["jac_q"] = q.copy()
            return self._step_matrix(q, dt, t1, xp, K_n if stiff else None, v_end(q), a_end(q))

        scale = step_force_scale(memory.f_scale, f_ext0, asm.mass_norm(), m.free_part(self.v), dt)
        # predictor: the acceleration extrapolated linearly from the last two steps (constant
        # on the first); only Newton's starting point, the converged answer is the same
        a_guess = m.free_part(self.acc)
        same_dt = memory.tangent is not None and memory.tangent.reusable(dt) is not None
        if memory.acc_prev is not None and same_dt:
            a_guess = 2.0 * a_guess - memory.acc_prev
        q0 = x_pred + dt * dt * s.beta * a_guess
        q, tangent = solve_step(fun, jac, q0, self._options_for(dt, c, q0), scale, memory.tangent, (t1, dt),
                                self.counters)
        kept = memory.tangent is not None and tangent.factorization is memory.tangent.factorization
        tangent = attrs.evolve(tangent, at=memory.tangent.at if kept else cache.get("jac_q"))
        if cache.get("q") is not q:
            fun(q)
        f_int = cache["f"].copy()
        self.memory = StepMemory(f_int, float(np.abs(f_int).max(initial=0.0)), m.free_part(self.acc).copy(), tangent)
        return c * (q - x_pred), m.expand(q, xp)

    # -- the compiled route -----------------------------------------------------------------
    def _compiled_route(self):
        """``(kdata, f_ext, mass, free)`` when implicit steps compile (see
        :meth:`compiled_force`; no damping; dense, banded or cyclic storage), else None."""
        kdata = self.compiled_force()
        if kdata is None or self.scheme.explicit or self.damping or self.stiffness_damping \
                or self.asm.storage == "sparse":
            return None
        m = self.model
        f_ext = m.free_part(self.asm.external_force(self.x, 0.0)).copy()
        return kdata, f_ext, matvec_mass(self.asm), m.free.astype(np.intp)

    def _fast_run(self, n_steps):
        """Up to ``n_steps`` compiled steps of ``dt`` with the tangent kept from the last step
        (:func:`.compiled.newmark_run`); returns how many were taken: 0 where the next step
        needs the numpy route (no tangent for this dt yet, or one that no longer contracts).
        Energy growth is checked at the recorded states when the run ends."""
        memory = self.memory
        fac = memory.tangent.reusable(self.dt) if memory.tangent is not None else None
        parts = fac.compiled() if fac is not None else None
        if parts is None or memory.f_int is None:
            return 0
        from .compiled import newmark_run

        kdata, f_ext, mass, free = self._fast
        m, s = self.model, self.scheme
        f_int = memory.f_int.copy()
        acc_prev = (memory.acc_prev if memory.acc_prev is not None else m.free_part(self.acc)).copy()
        opts = self._options_for(self.dt, 1.0 / (s.beta * self.dt**2), m.free_part(self.x))
        self.x, self.v, self.acc = self.x.copy(), self.v.copy(), self.acc.copy()
        first, every = self.step_index, self.record_every
        rec, counts = self._records_for(n_steps)
        status, done = newmark_run(
            (self.x, self.v, self.acc), (s.beta, s.gamma, s.alpha_hht),
            (float(self.dt), int(n_steps), int(every), int(first)), (free, kdata, f_ext, mass), parts,
            (opts.atol, opts.rtol, opts.xtol, opts.max_iter, opts.contraction, self.asm.mass_norm()),
            (f_int, acc_prev), (rec, counts))
        return self._absorb(status, done, rec, counts, f_int, acc_prev)

    def _absorb(self, status, done, rec, counts, f_int, acc_prev):
        """Take over what a compiled run of ``done`` steps left: counters, memory, time, records."""
        first = self.step_index
        self.counters.newton_iterations += int(counts[0])
        self.counters.n_fev += int(counts[1])
        self.counters.n_solve += int(counts[2])
        self.counters.n_backtracks += int(counts[3])
        self.counters.n_factor += int(counts[4])
        self._numpy_next = status != 0
        self._compiled_last = done > 0
        if done:
            self.memory = StepMemory(f_int, float(np.abs(f_int).max(initial=0.0)), acc_prev, self.memory.tangent)
            self._take_compiled_records(first, done, rec)
        return done

    # -- the compiled route under varying loads ---------------------------------------------
    def _loaded_route(self):
        """The fixed inputs of :func:`.compiled.newmark_loaded_run` where implicit steps under
        loads that vary with the state or the velocity compile, else None: numba present, an
        implicit scheme without viscous damping, a banded pattern (an open chain, or a network
        numbered by levels; a half-bandwidth up to :attr:`LOADED_BANDWIDTH`), every group with
        internal force with a compiled force, and every load either constant or offering a
        compiled record on each group it acts on (:meth:`Load.compiled`: string groups and
        point masses alike, each with its own kinds of loads), and no nodal force."""
        m, asm = self.model, self.asm
        if not jit.available() or self.scheme.explicit or self.damping or self.stiffness_damping \
                or asm.storage not in ("dense", "banded") or asm.bandwidth > self.LOADED_BANDWIDTH:
            return None
        varying = [ld for ld in m.loads if not ld.constant_force]
        parts = asm.compiled_parts(varying) if varying else None
        if parts is None:
            return None
        u = asm.bandwidth
        mass, M_fp = asm.banded_mass()
        layout = (1, int(m.n_free), int(u), np.zeros(0, dtype=np.int64))
        system = (tuple(parts), m.eq, layout, asm.constant_external_force(), m.free.astype(np.intp))
        return dict(system=system, mass=band_entries(mass), band=mass, M_fp=M_fp, fixed=m.fixed.astype(np.intp))

    #: Steps one compiled call of the loaded route takes at most, over the number of element
    #: groups it visits. Its compiled loop's stack grows with each step it takes (measured: about
    #: 0.9 kB a step per group; the surging bridle's four groups overflowed the default 8 MB
    #: stack after about 2250 steps, a segmentation fault, and ran with a 64 MB one): batches of
    #: at most ``LOADED_STACK_STEPS / groups`` steps keep it under about 1 MB, one Python call each.
    LOADED_STACK_STEPS = 1024

    def _loaded_run(self, n_steps):
        """Up to ``n_steps`` compiled steps of ``dt`` under varying loads and moving supports
        (:func:`.compiled.newmark_loaded_run`; in batches, :attr:`LOADED_STACK_STEPS`); returns
        how many were taken (0: the next step needs the numpy route). The supports' motion is
        tabulated for the batch first."""
        from .compiled import newmark_loaded_run

        m, s, asm, route = self.model, self.scheme, self.asm, self._loaded
        n_steps = min(n_steps, max(8, self.LOADED_STACK_STEPS // max(1, len(route["system"][0]))))
        dt = self.dt
        c = 1.0 / (s.beta * dt * dt)
        first = self.step_index
        memory = self.memory
        f_int = (memory.f_int if memory.f_int is not None else m.free_part(asm.internal_force(self.x))).copy()
        kept = self._loaded_f_ext  # the force the last compiled run ended with, where no step came between
        f_ext = (kept[1] if kept is not None and kept[0] == first else
                 m.free_part(asm.external_force(self.x, self.t, self.v, self.acc))).copy()
        acc_prev = (memory.acc_prev if memory.acc_prev is not None else m.free_part(self.acc)).copy()
        tables = self._support_table(first, n_steps)
        opts = self._options_for(dt, c, m.free_part(self.x))
        self.x, self.v, self.acc = self.x.copy(), self.v.copy(), self.acc.copy()
        rec, counts = self._records_for(n_steps)
        kept = self._loaded_factor
        if kept is None or kept[0] != dt:  # the kept factor is of c M + ..., for this dt alone
            kept = self._loaded_factor = (dt, np.empty_like(route["band"]), np.zeros(1, dtype=np.int64))
        status, done = newmark_loaded_run(
            (self.x, self.v, self.acc), (s.beta, s.gamma, s.alpha_hht),
            (float(dt), int(n_steps), int(self.record_every), int(first)),
            route["system"] + ((route["mass"], c * route["band"]),),
            (route["fixed"], tables[0], tables[1], tables[2], route["M_fp"]),
            (opts.atol, opts.rtol, opts.xtol, opts.max_iter, opts.max_backtracks if opts.line_search else 0,
             opts.armijo, asm.mass_norm(), opts.contraction if opts.reuse_jacobian else -1.0),
            (f_int, f_ext, acc_prev, kept[1], kept[2]), (rec, counts))
        self._loaded_f_ext = (first + done, f_ext) if done else None
        return self._absorb(status, done, rec, counts, f_int, acc_prev)

    #: Steps of the supports' motion tabulated at once for the compiled route under varying
    #: loads: a run stepped one step at a time (a condition watched every step) reads them
    #: from one table instead of evaluating the motion each step.
    SUPPORT_TABLE_STEPS = 256

    def _support_table(self, first, n_steps):
        """The supports' ``(x, v, a)`` at the ends of steps ``first + 1 .. first + n_steps``
        (:meth:`Model.prescribed_many`), from a table made ahead."""
        table = self._supports
        if table is None or not (table[0] <= first and first + n_steps <= table[0] + len(table[1][0])):
            count = max(n_steps, min(self.SUPPORT_TABLE_STEPS, self.n_steps - first))
            arrays = self.model.prescribed_many((first + 1 + np.arange(count)) * self.dt)
            table = self._supports = (first, [np.ascontiguousarray(a) for a in arrays])
        lo = first - table[0]
        return [np.ascontiguousarray(a[lo:lo + n_steps]) for a in table[1]]

    def _check_step(self, before, taken):
        if not self._compiled_last:  # a compiled step checked its elements itself
            super()._check_step(before, taken)

    def _options_for(self, dt, c, q):
        """Newton options with the round-off floor, cached per step size."""
        if self._floor is None or abs(self._floor[0] - dt) > 1e-9 * dt:
            if self._stiffness is None:  # the stiffest dof at the start (a scale, kept for the run)
                K = self.asm.internal_force_and_stiffness(self.x).stiffness
                self._stiffness = float(np.abs(K[self.asm.diagonal_index]).max(initial=0.0))
            self._floor = (dt, roundoff_options(self.newton_options, c, self.asm.mass_norm(), q,
                                                stiffness=self._stiffness))
        return self._floor[1]


class NewmarkPreset(Newmark):
    """A registered member of the family: the scheme is fixed, the other options are Newmark's."""

    fixed_options = ("scheme",)
    preset: ClassVar[NewmarkScheme]

    def __init__(self, model, **options):
        super().__init__(model, scheme=self.scheme_for(), **options)

    @classmethod
    def scheme_for(cls, **arguments) -> NewmarkScheme:
        """The scheme this preset integrates with (for composition, e.g. adaptive steps)."""
        return cls.preset


class AverageAcceleration(NewmarkPreset):
    """Trapezoidal rule: implicit, unconditionally stable (linear), second order, no dissipation."""

    name = "average-acceleration"
    description = "trapezoidal rule: implicit, unconditionally stable (linear), second order"
    preset = NewmarkScheme("average-acceleration", 0.25, 0.5)


class LinearAcceleration(NewmarkPreset):
    """Implicit, conditionally stable (dt <= sqrt(12)/omega_max for linear systems), second order."""

    name = "linear-acceleration"
    description = "implicit, conditionally stable, second order"
    preset = NewmarkScheme("linear-acceleration", 1.0 / 6.0, 0.5)


class HHTAlpha(Newmark):
    """Hilber-Hughes-Taylor: implicit, second order, numerical damping of high frequencies.

    ``alpha_hht`` in [-1/3, 0] (``"hht-alpha:-0.3"`` as a spec); 0 is average acceleration.
    """

    name = "hht-alpha"
    description = "HHT-alpha: numerical damping of high frequencies, second order (hht-alpha:<alpha>)"
    argument = "alpha_hht"
    study_arguments = (-0.05, -0.1, -0.3)
    fixed_options = ("scheme",)

    def __init__(self, model, *, alpha_hht: float = -0.1, **options):
        super().__init__(model, scheme=self.scheme_for(alpha_hht=alpha_hht), **options)

    @classmethod
    def scheme_for(cls, alpha_hht: float = -0.1, **_) -> NewmarkScheme:
        return NewmarkScheme.hht(alpha_hht)
