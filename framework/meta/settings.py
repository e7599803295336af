"""How a problem is run, apart from what it is: the run-settings record and the one dynamic solve.

A problem's fields are its physics (lengths, stiffnesses, loads, the mesh). How it is
integrated in time (the integrator, its step and span, what is recorded, the step control
and the numerical damping) is a :class:`RunSettings` record: a time-dependent problem takes
its fields by deriving from :class:`TimeDependent`, so that ``--set dt=...``, the JSON and
sweeps see them as before, and :meth:`TimeDependent.run_settings` hands them to the solver
as one record. :meth:`TimeDependent.solve` is the one template every dynamic problem runs:

1. build the model (unless one is given);
2. ``solve_static(model)`` where the settings choose a static analysis (:meth:`Dynamic.in_time`);
3. ``dynamic_start(model)``: the state the run starts from (the given one; a problem may start
   from its static equilibrium, :meth:`static_start`);
4. the integrator the settings name, with every option they carry, run with the callbacks;
   where the problem names ``events(model)`` (a line that breaks), the run goes on past each
   with the model it gives (:func:`~cosserat_strings.framework.solvers.events.run_with_events`).

A problem overrides the hooks of steps 2 and 3 and ``events``, never the template, so no
option is dropped.
"""
from __future__ import annotations

import attrs
import numpy as np

from ..core.errors import InputError, SolverError
from ..core.validation import attrs_validator, boolean, integer, positive, real
from ..solvers import StaticSolver, create_integrator, integrator_class
from ..solvers.events import run_with_events
from .problem import Dynamic, redefined


def _integrator(instance, attribute, value):
    integrator_class(value)  # raises InputError naming the valid choices


#: The metadata that marks a field as a run setting (``describe`` lists them after the physics).
RUN = {"run_setting": True}


def _setting(default, validator):
    return attrs.field(default=default, validator=validator, metadata=RUN)


@attrs.define(frozen=True, slots=False)
class RunSettings:
    """The run settings of a time-dependent problem (each a ``--set`` key, as every field)."""

    integrator: str = _setting("average-acceleration", _integrator)
    dt: float | None = _setting(None, attrs.validators.optional(attrs_validator(positive)))
    t_end: float = _setting(1.0, attrs_validator(positive))
    record_every: int = _setting(1, attrs_validator(integer, low=1))
    force: bool = _setting(False, attrs_validator(boolean))
    adaptive: bool = _setting(False, attrs_validator(boolean))
    rtol: float = _setting(1e-4, attrs_validator(positive))
    damping: float = _setting(0.0, attrs_validator(real, low=0.0))
    stiffness_damping: float = _setting(0.0, attrs_validator(real, low=0.0))

    meanings = {
        "integrator": "time integrator (cosserat list shows them)",
        "dt": "time step (a time); None: the problem's default",
        "t_end": "end time of the run",
        "record_every": "keep every k-th step in the result",
        "force": "run even where the integrator's stability check refuses the step",
        "adaptive": "adapt the time step to the local error estimate (rtol)",
        "rtol": "relative local error per step of the adaptive step control",
        "damping": "mass-proportional viscous damping c (per unit time): a force -c M v (implicit Newmark "
                   "integrators)",
        "stiffness_damping": "stiffness-proportional viscous damping b (a time): a force -b K v, K the tangent at "
                             "each step's start (with damping: Rayleigh damping, ratio c/(2w) + b w/2 for a mode w)",
    }

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in attrs.fields(RunSettings))

    @classmethod
    def default(cls, name: str, value):
        """A field that redeclares run setting ``name`` with another default (same validator)."""
        return redefined(RunSettings, name, value)

    def integrator_for(self, model, dt):
        """The integrator these settings name on ``model`` at step ``dt``, with every option they
        carry; a damping the integrator cannot take is refused naming the ones that can."""
        options = dict(dt=dt, t_end=self.t_end, record_every=self.record_every, force=self.force)
        if self.adaptive:
            options.update(adaptive=True, rtol=self.rtol)
        damped = {k: v for k, v in (("damping", self.damping), ("stiffness_damping", self.stiffness_damping)) if v}
        options.update(damped)
        try:
            return create_integrator(model, self.integrator, **options)
        except (TypeError, InputError) as exc:
            if not damped or (isinstance(exc, InputError) and exc.param not in damped):
                raise
            key = next(iter(damped))
            raise InputError(key, damped[key], f"0 with the {self.integrator} integrator (damping needs an "
                             "implicit Newmark-family one: average-acceleration, linear-acceleration, hht-alpha)") from None


class TimeDependent(RunSettings, Dynamic):
    """A problem run in time by the one dynamic template (see the module docstring)."""

    def run_settings(self) -> RunSettings:
        """This problem's run settings as one record."""
        return RunSettings(**{name: getattr(self, name) for name in RunSettings.names()})

    def solve(self, model=None, callbacks=()):
        model = self.build() if model is None else model
        if not self.in_time():
            return self.solve_static(model, callbacks)
        start = self.dynamic_start(model)
        settings, dt = self.run_settings(), self.time_step(start)
        events = self.events(start)
        if events:
            return run_with_events(lambda m, step: settings.integrator_for(m, step or dt), start, events, callbacks)
        return settings.integrator_for(start, dt).solve(callbacks)

    # -- the hooks ------------------------------------------------------------------------------
    def solve_static(self, model, callbacks=()):
        """The static analysis, where :meth:`in_time` says the settings choose one."""
        return StaticSolver(model).solve(callbacks)

    def dynamic_start(self, model):
        """The model the run starts from: as built (a problem may start at rest in its static
        equilibrium, :meth:`static_start`)."""
        return model

    def events(self, model) -> list:
        """What changes the model during the run (:mod:`~cosserat_strings.framework.solvers.events`:
        a line that breaks, say), started from ``model``; none by default."""
        return []

    def static_start(self, model):
        """The model at rest in its static equilibrium under the same loads: the static solver's
        default strategy from the given start; a flagged equilibrium (compressed elements, an
        unstable state) is a failure to start from."""
        return at_rest_in(model, StaticSolver(model).solve())


def at_rest_in(model, result):
    """``model`` started at rest in the static equilibrium ``result`` (refused where it is flagged)."""
    if result.flags:
        raise SolverError("the static equilibrium to start from is flagged (" + "; ".join(result.flags) + ")")
    return model.with_state(x0=result.x, v0=np.zeros_like(result.x))
