"""The solver contract, after SciPy's ``OdeSolver``.

1. ``__init__(model, **options)`` validates its options and takes the model's
   assembled system (:meth:`Model.assembler`); it does no work on the equations.
   :meth:`Solver.create` is the checked entry point: an option the class does not
   take is refused with :class:`InputError` listing the valid ones.
2. The base class owns the state (``t``, ``x``, ``v``, ``acc``: full nodal arrays of
   shape (n_nodes, dim)), the ``status`` (``"ready"``, ``"running"``,
   ``"finished"``, ``"failed"``) and the :class:`~cosserat_strings.framework.services.results.Counters`.
3. Subclasses implement ``_start()`` (initial state), ``_step_impl()`` (one load
   or time step, updating the state and counters), ``done`` and ``_result()``.
   ``_step_impl()`` may advance several steps at once, up to :meth:`Solver.steps_allowed`,
   and return how many: any number without callbacks; with callbacks, up to the next step
   one of them needs (a callback says so with ``next_step(solver)``, the index of the
   next step whose state it wants; one without it gets every step).
4. ``step()`` advances one step; any :class:`SolverError` from inside is located
   (time, step) and re-raised, and the status becomes ``"failed"``. A state that
   is not finite is a :class:`StabilityError`: no NaN reaches a result.
5. ``solve(callbacks)`` runs to the end, calling every ``callback(model, t, state)``
   after the start and after each accepted step (and ``callback.close(model, t,
   state)`` at the end, where a callback has it), and returns the result record.
   Output and monitoring live in callbacks, never in a solver.
6. A solver reaches the element groups only through the assembler: ``internal_force``,
   ``internal_force_and_stiffness``, ``mass``/``mass_times``/``mass_norm``,
   ``external_force``/``external_tangent``, ``algorithmic_force``/``algorithmic_tangent``
   (integrators that need a discrete gradient) and ``diagnostics``.

Time integrators (:class:`TimeIntegrator`) add:

7. options ``dt``, ``t_end``, ``record_every``, ``force`` and ``energy_growth``; step
   ``k`` ends at ``min(k dt, t_end)``, so a run lands exactly on ``t_end``;
8. class attributes ``name`` (the registry key, e.g. ``average-acceleration``),
   ``description``, ``order`` (of accuracy in ``dt``), ``explicit`` and
   ``conserves_energy``; a subclass with a ``name`` registers itself in
   ``registry.integrators`` (third-party ones also through the ``cosserat.integrators``
   entry-point group);
9. a consistent initial acceleration ``M acc0 = f_ext - f_int``, and a
   :class:`~cosserat_strings.framework.services.results.Trajectory` of the recorded states.
"""
from __future__ import annotations

import inspect
import math
import time
from typing import ClassVar

import numpy as np

from ..core import jit, registry
from ..core.constraints import Fixed, Prescribed
from ..core.errors import DomainError, InputError, SolverError, StabilityError
from ..core.linalg import SingularMatrixError, factorize
from ..core.validation import integer, positive, real
from ..services.results import Counters, State, Trajectory
from .critical_step import critical_time_step
from .newton import NewtonOptions


class Solver:
    """Base class of the static and dynamic solvers (see the module docstring).

    Parameters
    ----------
    model : Model
    newton : NewtonOptions, optional
    storage : {"dense", "banded", "sparse"}, optional
        Matrix storage of the model's assembler; chosen from the sparsity pattern by default.
    """

    name: ClassVar[str] = ""
    #: Options whose value a subclass fixes (refused by :meth:`create`).
    fixed_options: ClassVar[tuple[str, ...]] = ()

    def __init__(self, model, *, newton: NewtonOptions | None = None, storage: str | None = None):
        self.model = model
        self.asm = model.assembler(storage)
        self.newton_options = newton if newton is not None else self.default_newton()
        self.counters = Counters()
        self.status = "ready"
        self.t = 0.0
        self.step_index = 0
        self.per_step = True
        self._callbacks = ()
        self.x = self.v = self.acc = None

    @staticmethod
    def default_newton() -> NewtonOptions:
        return NewtonOptions()

    # -- checked construction ------------------------------------------------------------
    @classmethod
    def option_names(cls) -> list[str]:
        """Every keyword option of the constructor, along the class hierarchy."""
        cached = cls.__dict__.get("_option_names")
        if cached is not None:
            return cached
        names = []
        for klass in cls.__mro__:
            init = klass.__dict__.get("__init__")
            if init is None:
                continue
            for p in inspect.signature(init).parameters.values():
                if p.kind is p.KEYWORD_ONLY and p.name not in names:
                    names.append(p.name)
        cls._option_names = [n for n in names if n not in cls.fixed_options]
        return cls._option_names

    @classmethod
    def create(cls, model, **options):
        """Construct after checking every option name; unknown ones are refused."""
        valid = cls.option_names()
        for key, value in options.items():
            if key not in valid:
                raise InputError(key, value, f"an option of {cls.name or cls.__name__}: one of {', '.join(valid)}")
        return cls(model, **options)

    # -- the contract --------------------------------------------------------------
    def _start(self) -> None:
        raise NotImplementedError

    def _step_impl(self) -> None:
        raise NotImplementedError

    @property
    def done(self) -> bool:
        raise NotImplementedError

    def _result(self, wall_time_s: float):
        raise NotImplementedError

    # -- driver ----------------------------------------------------------------------
    def start(self) -> None:
        self.counters = Counters()  # a run's own work: an earlier run's result keeps its counts
        try:
            self._start()
            self._check_state()
        except SolverError as exc:
            self.status = "failed"
            raise exc.located(time=self.t, step=0) from exc
        self.status = "running"

    def step(self) -> None:
        if self.status != "running":
            raise RuntimeError(f"cannot step a solver whose status is {self.status!r}")
        before = self.x
        try:
            # overflow and NaN are not warned about: the state check below names them
            with np.errstate(over="ignore", invalid="ignore"):
                taken = self._step_impl() or 1
            self._check_state()
            self._check_step(before, taken)
        except SolverError as exc:
            self.status = "failed"
            raise exc.located(time=self.t, step=self.step_index + 1) from exc
        self.step_index += taken
        self.counters.n_steps += taken
        if self.done:
            self.status = "finished"

    def state(self) -> State:
        return State(self.x, self.v, self.acc, self.step_index,
                     newton_iterations=self.counters.newton_iterations)

    def solve(self, callbacks=(), until=None):
        """Run to the end; returns the result record.

        ``until``, a callable ``(model, t, state) -> bool`` asked after every step it wants
        (its ``next_step(solver)``, as a callback's), ends the run early where it says True:
        the result then ends at that state, ``status`` is ``"stopped"``, and the callbacks are
        not closed (a run that goes on from there, :func:`~.events.run_with_events`, closes them)."""
        start = time.perf_counter()
        watched = tuple(callbacks) + (() if until is None else (until,))
        self._callbacks = watched
        self.per_step = any(getattr(cb, "next_step", None) is None for cb in watched)
        self.start()
        self._notify(callbacks)
        while not self.done:
            self.step()
            self._notify(callbacks)
            if until is not None and not self.done and until(self.model, self.output_time(), self.state()):
                self.status = "stopped"
                return self._result(time.perf_counter() - start)
        self.status = "finished"
        for cb in callbacks:
            close = getattr(cb, "close", None)  # optional part of the callback protocol
            if close is not None:
                close(self.model, self.output_time(), self.state())
        return self._result(time.perf_counter() - start)

    def steps_allowed(self) -> int:
        """How many steps ``_step_impl`` may take at once: up to the next step a callback needs."""
        if self.per_step:
            return 1
        if not self._callbacks:
            return 2**62
        return max(1, min(int(cb.next_step(self)) for cb in self._callbacks) - self.step_index)

    def output_time(self) -> float:
        """The time stamp callbacks receive (static solvers report the load factor)."""
        return self.t

    def _notify(self, callbacks):
        self._record()
        if callbacks:
            state = self.state()
            for cb in callbacks:
                cb(self.model, self.output_time(), state)

    def _record(self) -> None:
        """Hook for subclasses that keep their own history."""

    def _check_step(self, before, taken: int) -> None:
        """Hook: a check of the step just taken from state ``before`` (``taken`` steps at once)."""

    def _check_state(self) -> None:
        # one reduction: any NaN or inf in the state makes the sum non-finite
        arrays = {"x": self.x, "v": self.v, "acc": self.acc}
        total = sum(float(arr.sum()) for arr in arrays.values() if arr is not None)
        if not math.isfinite(total):
            for name, arr in arrays.items():
                if arr is not None and not np.all(np.isfinite(arr)):
                    node = int(np.argwhere(~np.isfinite(arr))[0][0])
                    raise StabilityError(f"non-finite {name} at node {node}")


class Recorder:
    """The recorded states of a run, in arrays that grow by doubling (no per-step allocation)."""

    def __init__(self, shape, capacity: int):
        self.t = np.empty(max(capacity, 2))
        self.states = np.empty((3, max(capacity, 2)) + tuple(shape))
        self.n = 0

    def _reserve(self, k: int) -> None:
        while self.n + k > len(self.t):  # double: no per-record allocation
            self.t = np.concatenate([self.t, np.empty_like(self.t)])
            self.states = np.concatenate([self.states, np.empty_like(self.states)], axis=1)

    def add(self, t, x, v, acc) -> None:
        if self.n and self.t[self.n - 1] == t:
            return
        self._reserve(1)
        self.t[self.n] = t
        self.states[0, self.n], self.states[1, self.n], self.states[2, self.n] = x, v, acc
        self.n += 1

    def extend(self, t, states) -> None:
        """Add many records at once: ``t (k,)`` increasing, ``states (k, 3, n_nodes, dim)``."""
        k = len(t)
        if not k:
            return
        self._reserve(k)
        self.t[self.n:self.n + k] = t
        self.states[:, self.n:self.n + k] = np.moveaxis(states, 1, 0)
        self.n += k

    def thin(self) -> None:
        """Keep every other record, the first included (the run then records half as often)."""
        keep = np.arange(0, self.n, 2)
        self.t[:keep.size] = self.t[keep]
        self.states[:, :keep.size] = self.states[:, keep]
        self.n = keep.size

    def arrays(self):
        """``t (n,)`` and ``x, v, acc (n, n_nodes, dim)``."""
        n = self.n
        return self.t[:n].copy(), self.states[0, :n], self.states[1, :n], self.states[2, :n]


class TimeIntegrator(Solver):
    """Base class of time integrators of ``M acc + f_int(x) = f_ext(x, t)`` from 0 to ``t_end``.

    Parameters
    ----------
    model : Model
        Initial state ``model.x0``, ``model.v0``; the initial acceleration is
        consistent: ``M acc0 = f_ext(x0) - f_int(x0)``.
    dt : float or None
        Time step (the last step is shortened to land on ``t_end``). An explicit
        integrator takes ``0.9 dt_crit`` for None and refuses a step above ``dt_crit``
        (:class:`InputError`) unless ``force=True``.
    t_end : float
    record_every : int
        Keep every k-th step in the trajectory (the first and last always).
    max_records : int, optional
        Records kept at most (default: ``MAX_RECORDS``, or fewer to stay within
        ``RECORD_BYTES``); beyond, every other record is dropped and ``record_every`` doubled,
        so memory stays flat however many steps a run takes. Write a long run's every step
        with a series writer (``--xdmf``) instead.
    force : bool
        Run an explicit integrator above its critical step anyway.
    energy_growth : float or None
        For a conservative model (no loads, no prescribed motion), stop with
        :class:`StabilityError` when the total energy exceeds its initial value by this
        fraction (checked every step of an explicit scheme, every 16 of an implicit one);
        None disables the check.
    newton, storage
        As :class:`Solver`.
    """

    description: ClassVar[str] = ""
    #: Order of accuracy in dt (the contract test observes it).
    order: ClassVar[int] = 2
    explicit: ClassVar[bool] = False
    #: Whether energy (and angular momentum) of a conservative model is kept to round-off.
    conserves_energy: ClassVar[bool] = False
    #: Whether the steps pass the velocity to loads that depend on it (drag): else such a model is refused.
    velocity_loads: ClassVar[bool] = False
    #: An explicit integrator's stable step as a fraction of central difference's ``2/omega_max``.
    stability_factor: ClassVar[float] = 1.0
    #: Set by integrators whose steps run in compiled batches: energy growth is then checked
    #: at the recorded states (all of them, when the run ends) rather than every step.
    checks_records: bool = False
    #: The option a spec ``"name:value"`` sets (e.g. ``hht-alpha:-0.3``), if any, and the
    #: values the stability study tries.
    argument: ClassVar[str | None] = None
    study_arguments: ClassVar[tuple[float, ...]] = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        # building blocks that need more than options (a scheme record) say registered = False
        if cls.__dict__.get("name") and cls.__dict__.get("registered", True):
            registry.integrators.register(cls.name, cls)

    #: Records kept at most: beyond, every other one is dropped and ``record_every`` doubled, so a
    #: long run's memory stays flat in its number of steps (and at most ``RECORD_BYTES``).
    MAX_RECORDS = 100_000
    RECORD_BYTES = 64 * 2**20
    #: The most steps a run takes unless ``force=True``: past it a step is almost surely mistyped.
    MAX_STEPS = 10**8

    def __init__(self, model, *, dt: float | None, t_end: float, record_every: int = 1, force: bool = False,
                 energy_growth: float | None = 0.1, max_records: int | None = None, **options):
        super().__init__(model, **options)
        self.t_end = positive("t_end", t_end)
        self.dt_crit = critical_time_step(model) * self.stability_factor if self.is_explicit() else None
        if dt is None:
            if not self.is_explicit():
                raise InputError("dt", dt, f"a time step > 0 for the implicit integrator {self.label()}")
            dt = min(0.9 * self.dt_crit, self.t_end)
        self.dt = positive("dt", dt)
        steps = self.t_end / self.dt
        if steps > self.MAX_STEPS and not force:
            raise InputError("dt", self.dt, f"a step that reaches t_end = {self.t_end:.6g} in at most {self.MAX_STEPS:.0e} "
                             f"steps (this one takes {steps:.3g}: hours to years of computing), or force=True to run "
                             "anyway")
        if self.dt > self.t_end * (1.0 + 1e-12):
            raise InputError("dt", self.dt, f"a time step no longer than the run (t_end = {self.t_end:.6g}): one "
                             f"step would be cut to {self.t_end:.6g} and the step asked for never taken")
        if self.is_explicit() and self.dt > self.dt_crit and not force:
            raise InputError("dt", self.dt, f"dt <= dt_crit = {self.dt_crit:.4g} for {self.label()} "
                             f"({self.stability_factor:.3g} x 2/omega_max of the linearised system at t = 0; dt/dt_crit = "
                             f"{self.dt / self.dt_crit:.3g}), or force=True to run anyway")
        if (self.asm.velocity_dependent or self.asm.acceleration_dependent) and (self.is_explicit()
                                                                                 or not self.velocity_loads):
            names = ", ".join(sorted({type(ld).__name__ for ld in model.loads
                                      if ld.velocity_dependent or ld.acceleration_dependent}))
            raise InputError("integrator", self.label(),
                             f"an implicit Newmark integrator (average-acceleration, linear-acceleration, hht-alpha): "
                             f"the model has loads that depend on the velocity or the acceleration ({names}), which "
                             f"{self.label()} does not evaluate at the step's own velocity and acceleration")
        self.record_every = integer("record_every", record_every, low=1)
        per_record = 3 * model.X.size * 8
        self.max_records = (integer("max_records", max_records, low=2) if max_records is not None
                            else max(2, min(self.MAX_RECORDS, self.RECORD_BYTES // per_record)))
        self.energy_growth = None if energy_growth is None else real("energy_growth", energy_growth, low=0.0)
        self._conservative = not model.loads and not any(isinstance(c, Prescribed) for c in model.constraints)
        self._mass_lu = None
        self._E0 = None
        self.recorder = None

    def is_explicit(self) -> bool:
        return self.explicit

    def label(self) -> str:
        """The name the trajectory records (an integrator with parameters may say more)."""
        return self.name or type(self).__name__

    # -- shared pieces of every time integrator ---------------------------------------------
    def compiled_force(self):
        """The compiled force record of the one group with internal force, where a whole step
        can run compiled (numba present, fixed supports only, constant loads); else None."""
        m = self.model
        if not jit.available() or any(not isinstance(c, Fixed) for c in m.constraints) \
                or any(not ld.constant_force for ld in m.loads):
            return None
        forced = [g for g in m.groups if g.has_internal_force]
        return forced[0].compiled_force() if len(forced) == 1 else None


    def mass_factor(self):
        """The factorised free-dof mass matrix, computed once (banded, or banded with a low-rank
        corner correction for closed rings, where the pattern allows)."""
        if self._mass_lu is None:
            try:
                self._mass_lu = factorize(self.asm.as_matrix(self.asm.mass()))
            except SingularMatrixError:
                notes = "; ".join(n for n in (g.singular_mass_note() for g in self.model.groups) if n)
                raise StabilityError(
                    "singular mass matrix: some free motion has no inertia"
                    + (f" ({notes})" if notes else "") + ". Give that motion inertia, or constrain it") from None
        return self._mass_lu

    def coupling(self, acc_fixed):
        """``(M acc)_free`` of the prescribed accelerations alone (zero without constraints)."""
        m = self.model
        if not len(acc_fixed) or not np.any(acc_fixed):
            return 0.0
        return m.free_part(self.asm.mass_times(m.expand(np.zeros(m.n_free), acc_fixed)))

    def acceleration(self, x, t, acc_fixed, v=None):
        """Free accelerations from the balance ``M acc = f_ext - f_int`` at ``x`` (full (n_nodes, dim))
        and velocity ``v`` (None: at rest; only loads that depend on it see it)."""
        m, asm = self.model, self.asm
        a = m.expand(np.zeros(m.n_free), acc_fixed) if asm.acceleration_dependent else None
        rhs = m.free_part(asm.external_force(x, t, v, a) - asm.internal_force(x)) - self.coupling(acc_fixed)
        self.counters.n_fev += 1
        self.counters.n_solve += 1
        if a is not None:  # an added mass: (M + A(x)) acc = f_ext(acc = 0 on the free dofs) - f_int
            return factorize(asm.as_matrix(asm.mass() + asm.external_inertia(x, t))).solve(rhs)
        return self.mass_factor().solve(rhs)

    def _start(self):
        m = self.model
        self.step_index = self._first_step(m.t0)
        self.t = min(self.step_index * self.dt, self.t_end)
        xp, vp, ap = m.prescribed(self.t)
        self.x = m.expand(m.free_part(m.x0).copy(), xp)
        self.v = m.expand(m.free_part(m.v0).copy(), vp)
        a0 = m.a0  # a continued run: the accelerations it stopped with, to the bit
        self.acc = m.expand(self.acceleration(self.x, self.t, ap, self.v) if a0 is None else m.free_part(a0).copy(),
                            ap)
        self.recorder = Recorder(self.x.shape, min(self.n_steps // self.record_every, self.max_records) + 2)

    def _first_step(self, t0: float) -> int:
        """The step a run that goes on from time ``t0`` (:meth:`Model.with_state`) starts at:
        ``t0`` must be a whole number of steps before ``t_end``, so that every step still
        ends at ``k dt``."""
        if t0 == 0.0:
            return 0
        k = round(t0 / self.dt)
        if abs(k * self.dt - t0) > 1e-9 * max(self.dt, t0) or not t0 < self.t_end:
            raise InputError("t0", t0, f"a whole number of steps of dt = {self.dt:.6g} before t_end = "
                             f"{self.t_end:.6g} (the time a continued run starts at)")
        return k

    def solver_state(self) -> dict | None:
        """What the integrator carries from step to step beyond the state (plain arrays), for a run
        that continues this one to take the same steps (:meth:`Model.with_state`'s ``resume``);
        None where it carries nothing."""
        return None

    def steps_allowed(self) -> int:
        """As the callbacks allow, and no further than the records kept may grow (a compiled
        batch stores its records before they can be thinned)."""
        room = max(1, self.max_records - self.recorder.n + 1) * self.record_every
        return min(super().steps_allowed(), room)

    @property
    def n_steps(self) -> int:
        """Number of steps to ``t_end``; step k ends at ``min(k dt, t_end)`` (no drift in t)."""
        return math.ceil(self.t_end / self.dt - 1e-9)

    @property
    def done(self):
        return self.step_index >= self.n_steps

    def next_time(self) -> float:
        return min((self.step_index + 1) * self.dt, self.t_end)

    def check_energy(self):
        """Stop an unstable run of a conservative model (see ``energy_growth``)."""
        every = 1 if self.is_explicit() else 16  # an explicit blow-up is fast
        if self.energy_growth is None or not self._conservative or (self.step_index + 1) % every:
            return
        x, v = self.x, self.v
        if not (np.isfinite(x.sum()) and np.isfinite(v.sum())):
            return  # reported, with its node, by the state check
        E = self.asm.strain_energy(x) + self.asm.kinetic_energy(v)
        if self._E0 is None:
            self._E0 = self.asm.strain_energy(self.model.x0) + self.asm.kinetic_energy(self.model.v0)
        if E > self._E0 * (1.0 + self.energy_growth) + 1e-300:
            self._check_recorded_response(np.array([self.t]), x[None])  # a law that decreases is the cause
            raise StabilityError(f"total energy grew from {self._E0:.6g} to {E:.6g} "
                                 f"({100 * (E / self._E0 - 1):.3g} %): the integration is unstable{self._hint()}",
                                 energy=E, initial_energy=self._E0)

    def start(self) -> None:
        super().start()
        self._check_recorded_response(np.array([self.t]), self.x[None])  # a law unstable at the start

    def _hint(self) -> str:
        return (f" (dt = {self.dt:.4g}, dt_crit at t = 0 was {self.dt_crit:.4g})" if self.dt_crit
                else f" (dt = {self.dt:.4g})")

    def _check_step(self, before, taken):
        """An element reversed within a single step passed outside its domain on the way; a
        batch of compiled steps checks each of its steps itself."""
        if taken != 1 or before is None:
            return
        for g in self.model.groups:
            bad = g.reversed_element(before, self.x)
            if bad >= 0:
                raise DomainError(f"element {bad} of {g.name} reversed within the step: the motion passed "
                                  "through a vanished director (stretch a = 0, eqn 1c), or the step is far "
                                  "too long to follow it", element=bad)

    def _check_recorded_energy(self, t, diag):
        """Energy growth at the recorded states, for integrators that step many states at once
        (the per-step check is :meth:`check_energy`); a no-op unless ``checks_records``."""
        if not self.checks_records or self.energy_growth is None or not self._conservative:
            return
        E = diag["strain_energy"] + diag["kinetic_energy"]
        bad = np.flatnonzero(~(E <= E[0] * (1.0 + self.energy_growth) + 1e-300))
        if bad.size:
            k = int(bad[0])
            self.status = "failed"
            raise StabilityError(f"total energy grew from {E[0]:.6g} to {E[k]:.6g} "
                                 f"({100 * (E[k] / E[0] - 1):.3g} %): the integration is unstable{self._hint()}",
                                 time=float(t[k]), step=int(round(t[k] / self.dt)), energy=float(E[k]))

    def _check_recorded_response(self, t, x):
        """A run whose material response turned unstable at a recorded state (each group's
        :meth:`~cosserat_strings.framework.core.element_group.ElementGroup.unstable_response`)
        is a failure, at that state's time, with the group's reason."""
        for group in self.model.groups:
            found = group.unstable_response(x)
            if found is not None:
                row, element, reason = found
                self.status = "failed"
                raise DomainError(f"{reason} ({group.name})", time=float(t[row]),
                                  step=int(round(t[row] / self.dt)), element=element)

    # -- record ---------------------------------------------------------------------------
    def _records_for(self, n_steps):
        """The record rows a compiled run of ``n_steps`` fills, and the counters it increments
        (iterations, residuals, solves, backtracks, factorisations)."""
        first, every = self.step_index, self.record_every
        return (np.empty(((first + n_steps) // every - first // every, 3) + self.x.shape),
                np.zeros(5, dtype=np.int64))

    def _take_compiled_records(self, first, done, rec):
        """After ``done`` compiled steps from step ``first``: the time, and the rows of ``rec``
        they recorded; energy growth is then checked at the records (``checks_records``)."""
        every = self.record_every
        self.t = min((first + done) * self.dt, self.t_end)
        kept = (first + done) // every - first // every
        self.recorder.extend(np.minimum((first // every + 1 + np.arange(kept)) * every * self.dt, self.t_end),
                             rec[:kept])
        self.checks_records = True

    def _record(self):
        if self.step_index % self.record_every == 0 or self.done:
            self.recorder.add(self.t, self.x, self.v, self.acc)
        while self.recorder.n > self.max_records and not self.done:  # steps 0, 2r, 4r, ... stay
            self.recorder.thin()
            self.record_every *= 2

    def _result(self, wall_time_s, **extra):
        t, x, v, acc = self.recorder.arrays()
        diag = self.asm.diagnostics(x, v)  # all recorded states at once
        self._check_recorded_energy(t, diag)
        self._check_recorded_response(t, x)
        return Trajectory(model=self.model, scheme=self.label(), dt=self.dt, t=t, x=x, v=v, acc=acc,
                          solver_state=self.solver_state(),
                          strain_energy=diag["strain_energy"], kinetic_energy=diag["kinetic_energy"],
                          potential_energy=diag["potential_energy"], linear_momentum=diag["linear_momentum"],
                          angular_momentum=diag["angular_momentum"],
                          counters=self.counters, wall_time_s=wall_time_s, **extra)
