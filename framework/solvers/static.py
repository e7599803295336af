"""Static equilibrium by Newton's method with adaptive load stepping."""
from __future__ import annotations

import attrs
import numpy as np

from ..core.errors import ConvergenceError, SolverError
from ..core.linalg import add_scaled, positive_semidefinite
from ..core.validation import integer, real
from ..services.results import State, StaticResult
from .base import Solver
from .newton import NewtonOptions, newton
from .relaxation import Relaxed, damped_relaxation, kinetic_relaxation


class StaticSolver(Solver):
    """Solve ``f_int(x) = lambda f_ext(x)`` for load factors up to ``lambda = 1``.

    Parameters
    ----------
    model : Model
    load_steps : int
        Number of equal load increments to try first (default 1).
    newton : NewtonOptions, optional
    min_increment : float
        A failed increment is halved and retried until it falls below this; then
        :class:`ConvergenceError` names the load factor reached.
    t : float
        Time at which constraints are evaluated.
    strategy : str
        ``"auto"`` (the default): Newton with load stepping from the model's start, and where
        that fails or ends on a flagged state (compressed string elements, an indefinite
        tangent) kinetic dynamic relaxation from the same start, polished by Newton
        (:func:`~cosserat_strings.framework.solvers.relaxation.kinetic_relaxation`). Any other
        value is Newton alone, and names how the start was chosen, for the record
        (``"newton"``, ``"tensioned-guess"``, ...).
    storage : {"dense", "banded", "sparse"}, optional
        Matrix storage; chosen from the sparsity pattern by default.

    Notes
    -----
    Loads that depend on the configuration (the centrifugal load of a rotating
    frame) enter both residual and tangent; the tangent is ``K - lambda K_ext``.
    """

    name = "static"

    def __init__(self, model, *, load_steps: int = 1, min_increment: float = 1e-6, t: float = 0.0,
                 strategy: str | None = None, **options):
        super().__init__(model, **options)
        self.load_steps = integer("load_steps", load_steps, low=1)
        self.min_increment = real("min_increment", min_increment, low=0.0, low_open=True)
        self.t = real("t", t)
        self.load_factor = 0.0
        self.strategy = strategy or "auto"
        self._newton_results = []
        self._factors = []
        self._element_scale = 0.0  # the largest element force at the converged increments' tangents
        self._forces = None  # the internal and external force at the current state, where known

    def _start(self):
        m = self.model
        xp, _, _ = m.prescribed(self.t)
        self.x = m.expand(m.free_part(m.x0), xp)
        self.v = np.zeros_like(self.x)
        self.acc = np.zeros_like(self.x)
        self._increment = 1.0 / self.load_steps
        self._path = [(0.0, m.free_part(self.x))]
        self._element_scale = 0.0
        self._forces = None

    @property
    def done(self):
        return self.load_factor >= 1.0

    def _system(self, lam):
        """Residual and tangent at load factor ``lam``, and the largest element force met where
        the tangent was formed (the scale of the residual's round-off: large chains need it).
        The residual is the internal force on the compiled route where the groups offer one;
        the tangent's pass reports the element forces' scale at no extra cost."""
        m, asm = self.model, self.asm
        xp = m.prescribed(self.t)[0]
        cache = {"scale": self._element_scale}  # from the last converged increment's tangents

        def fun(q):  # the force alone: line-search trials need no tangent
            x = m.expand(q, xp)
            f_int, f_ext = asm.internal_force(x), asm.external_force(x, self.t)
            # the last two residuals' parts (Newton may stand at the one before its last trial):
            # where it stops at one of them, the next increment's force scale
            cache["forces"] = [*cache.get("forces", [])[-1:], (q, f_int, f_ext)]
            return (f_int - lam * f_ext)[m.free]

        def stiffness(x, lower):
            assembled = asm.internal_force_and_stiffness(x, lower=lower)
            cache["scale"] = max(cache["scale"], assembled.force_scale)
            return assembled.stiffness

        def jac(q):
            x = m.expand(q, xp)
            Kext = asm.external_tangent(x, self.t)
            if Kext is None:  # the stiffness alone: its factor reads the lower half of the band
                return asm.as_matrix(stiffness(x, True), lower=True)
            lower = asm.lower_half(symmetric=asm.symmetric)
            K = stiffness(x, lower is not None)
            if lower is None:
                return asm.as_matrix(K - lam * Kext)
            add_scaled(K[lower], Kext[lower], -lam)  # in place, on the rows the factor reads
            return asm.as_matrix(K, lower=True)

        return fun, jac, cache

    def _scale(self, lam):
        """The force scale at the current state for load factor ``lam``: the largest internal and
        external force there, from the last residual where it was evaluated at this state."""
        if self._forces is not None:
            f_int, f_ext = self._forces
        else:
            f_int, f_ext = self.asm.internal_force(self.x), self.asm.external_force(self.x, self.t)
        f, g = f_int[self.model.free], lam * f_ext[self.model.free]
        s = max(float(np.max(np.abs(f), initial=0.0)), float(np.max(np.abs(g), initial=0.0)))
        return s if s > 0 else 1.0

    def _step_impl(self):
        m = self.model
        while True:
            target = min(1.0, self.load_factor + self._increment)
            fun, jac, cache = self._system(target)
            base = self._scale(target)

            def scale(q, base=base, cache=cache):  # grows with the element forces met at the iterates
                return max(base, cache["scale"])

            res = newton(fun, jac, self._predict(target), self._options(), scale=scale)
            self.counters.absorb(res)
            # keep the record, not the solution vector nor the factorisation (large models)
            self._newton_results.append(attrs.evolve(res, x=None, factorization=None))
            if res.converged:
                self._path = [*self._path[-1:], (target, res.x)]  # the secant predictor needs two
                self.x = m.expand(res.x, m.prescribed(self.t)[0])
                self.load_factor = target
                self._element_scale = cache["scale"]
                self._forces = next((f[1:] for f in cache.get("forces", []) if f[0] is res.x), None)
                self._factors.append(target)
                if res.iterations <= 4:  # easy: grow back towards the first increment
                    self._increment = min(2.0 * self._increment, 1.0 / self.load_steps)
                return
            self.counters.n_rejected += 1
            self._increment *= 0.5
            if self._increment < self.min_increment:
                raise ConvergenceError(
                    f"static solve stalled at load factor {self.load_factor:.6g} "
                    f"(increment below {self.min_increment:g}; last Newton: {res.message})" + self._mechanism(),
                    load_factor=self.load_factor)

    def solve(self, callbacks=()):
        """Solve (see ``strategy``): with ``"auto"``, a failed or flagged Newton solve is taken
        over by kinetic relaxation; the result's ``strategy`` says which path gave it."""
        if self.strategy != "auto":
            return super().solve(callbacks)
        try:
            result = super().solve(callbacks)
            if not result.flags:
                return attrs.evolve(result, strategy="auto: newton")
            why, short = "; ".join(result.flags), "Newton alone ended on a flagged state"
        except ConvergenceError as exc:
            if not self.model.constraints:  # nothing to come to rest against
                raise
            why, short = str(exc), "Newton alone failed"
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                result, how = self._relaxed(callbacks)
        except SolverError as exc:
            raise ConvergenceError(f"Newton from the start: {why}; then kinetic relaxation: {exc}") from None
        return attrs.evolve(result, strategy=f"auto: {how} ({short})")

    #: A model stiffer than ``STIFF`` times its load is relaxed softened, then stiffened.
    STIFF = 1e3

    def _relaxed(self, callbacks):
        """Kinetic relaxation from the model's start; for a model far stiffer than its loads
        (a steel cable: ``P`` up to 1e8 times its weight), relaxation of the model softened to
        ``STIFF`` times the load, then Newton with the stiffness raised tenfold at a time. The
        relaxation's step count grows as the square root of the stiffness over the load."""
        m = self.model
        scales = [g.stiffness_scale() for g in m.groups if g.has_internal_force]
        load = float(np.abs(self.asm.external_force(m.x0, self.t)[m.free]).sum())
        stiffness = max((sc for sc in scales if sc is not None), default=None)
        factor = self.STIFF * load / stiffness if stiffness and load > 0 else 1.0
        soft = m.with_stiffness(factor) if factor < 1.0 else None
        if soft is None:
            return (polish(m, kinetic_relaxation(m), "kinetic-relaxation", self.newton_options, callbacks),
                    "kinetic relaxation")
        relaxed = polish(soft, kinetic_relaxation(soft), "kinetic-relaxation", self.newton_options)
        result, stages = stiffness_continuation(m, relaxed.x, 10.0 * factor, self.newton_options, callbacks)
        return (attrs.evolve(result, counters=relaxed.counters + result.counters,
                             wall_time_s=relaxed.wall_time_s + result.wall_time_s),
                f"kinetic relaxation softened, then {stages} stiffnesses")

    def _mechanism(self) -> str:
        """Why a static solve cannot succeed, where the model says so: motion nothing resists."""
        m = self.model
        if not m.constraints:
            return (": the model has no supports, so it is free to move as a rigid body and a static "
                    "equilibrium under load does not exist (hold some nodes with Fixed, or integrate in time)")
        regularised = sum(r.n_regularized for r in self._newton_results)
        if regularised:
            slack = [msg for g in m.groups for msg in g.check(self.x)] if self.x is not None else []
            return (f": the tangent was singular ({regularised} times regularised), a mechanism: motion that "
                    "nothing resists at the start, such as string elements without tension, which carry no load "
                    "across themselves (a rope laid straight under a transverse load). Start from a tensioned "
                    "shape (x0), or reach the equilibrium by dynamic relaxation"
                    + (f"; {slack[0]}" if slack else ""))
        return ""

    def _options(self):
        """Newton's options with ``atol`` at least the residual's round-off floor: a few times
        the largest element force round-off at the current state (a node sums two elements,
        and each has ``dim`` components); without it a stiff cable's residual stalls above
        a tolerance set by its tension alone."""
        floor = 8.0 * self.asm.force_roundoff(self.x)
        opts = self.newton_options
        return opts if opts.atol >= floor else attrs.evolve(opts, atol=floor)

    def _predict(self, target):
        """Secant predictor along the load path (the current state on the first step)."""
        if len(self._path) < 2:
            return self.model.free_part(self.x)
        (l0, q0), (l1, q1) = self._path[-2], self._path[-1]
        return q1 + (target - l1) / (l1 - l0) * (q1 - q0)

    def output_time(self):
        return self.load_factor

    def state(self):
        v, a = self._frame_motion(self.x, self.load_factor)
        return State(self.x, v, a, self.step_index, self.load_factor, self.counters.newton_iterations)

    def _frame_motion(self, x, factor=1.0):
        v, a = np.zeros_like(x), np.zeros_like(x)
        for ld in self.model.loads:
            motion = ld.frame_motion(x, factor)
            if motion is not None:
                v, a = v + motion[0], a + motion[1]
        return v, a

    def check_state(self, x) -> tuple:
        """Warnings about an equilibrium: compressed string elements, an indefinite tangent."""
        flags = [msg for g in self.model.groups for msg in g.check(x)]
        fun, jac, _ = self._system(1.0)
        fun(self.model.free_part(x))
        J = jac(self.model.free_part(x))
        if self.model.n_free and self.asm.symmetric and positive_semidefinite(J) is False:
            flags.append("the tangent is not positive semi-definite: the equilibrium is unstable")
        return tuple(flags)

    def _result(self, wall_time_s):
        asm, x = self.asm, self.x
        v, a = self._frame_motion(x)
        if np.any(v):  # a state at rest in a moving frame: its momenta through the mass
            kinetic, linear, angular = asm.momenta(x, v)
        else:  # at rest: no momentum, and no mass to assemble for it (a third of a 1000-point catenary's solve)
            kinetic, linear, angular = 0.0, np.zeros(self.model.dim), np.zeros(3)
        return StaticResult(
            model=self.model, x=x, velocity=v, acceleration=a,
            contact_forces=asm.contact_forces(x, a, self.t),
            load_factors=tuple(self._factors), newton_results=tuple(self._newton_results),
            strain_energy=asm.strain_energy(x), kinetic_energy=kinetic,
            linear_momentum=linear, angular_momentum=angular,
            counters=self.counters, wall_time_s=wall_time_s, flags=self.check_state(x),
            strategy=self.strategy)


def polish(model, relaxed: Relaxed, strategy: str, newton: NewtonOptions | None = None, callbacks=()) -> StaticResult:
    """The equilibrium by Newton from the state a relaxation came to rest in (one load step),
    with the relaxation's counters and time added; ``callbacks`` see the polish alone (the
    relaxation's pseudo-time is no physical history)."""
    solver = StaticSolver(model.with_state(x0=relaxed.x), load_steps=1, newton=newton, strategy=strategy)
    result = solver.solve(callbacks)
    return attrs.evolve(result, counters=relaxed.counters + result.counters,
                        wall_time_s=relaxed.wall_time_s + result.wall_time_s, model=model)


def dynamic_relaxation(model, *, dt: float, damping: float, t_max: float, rest: float = 1e-6,
                       newton: NewtonOptions | None = None, callbacks=()) -> StaticResult:
    """Damped relaxation to rest (:func:`~cosserat_strings.framework.solvers.relaxation.damped_relaxation`:
    average acceleration with ``c M v`` until the kinetic energy is below ``rest`` of its peak),
    then a Newton polish (``strategy = "dynamic-relaxation"``)."""
    relaxed = damped_relaxation(model, dt=dt, damping=damping, t_max=t_max, rest=rest)
    return polish(model, relaxed, "dynamic-relaxation", newton, callbacks)


def stiffness_continuation(model, x, factor, newton=None, callbacks=()):
    """Newton on ``model`` with its stiffness scaled by ``factor`` (see
    :meth:`Model.with_stiffness`) from positions ``x``, then with the stiffness raised tenfold
    at a time up to the model's own, each solve started from the last shape; the callbacks
    see the last. For nearly inextensible strings, where Newton at the full stiffness from
    a guess fails: a lateral error of the shape changes the length at second order, which
    the axial stiffness turns into forces that dwarf the loads.

    Returns the last :class:`StaticResult`, with the work of every solve, and their number.
    """
    counters, wall, stages = None, 0.0, 0
    while True:
        last = factor >= 1.0
        stage = model if last else model.with_stiffness(factor)
        res = StaticSolver(stage.with_state(x0=x), newton=newton, strategy="stiffness continuation").solve(
            callbacks if last else ())
        x, wall, stages = res.x, wall + res.wall_time_s, stages + 1
        counters = res.counters if counters is None else counters + res.counters
        if last:
            return attrs.evolve(res, counters=counters, wall_time_s=wall, model=model), stages
        factor = min(1.0, 10.0 * factor)
