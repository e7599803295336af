"""Solvers: one Newton function, a static solver with load stepping, and time integrators.

Time integrators are plug-ins: every subclass of
:class:`~cosserat_strings.framework.solvers.base.TimeIntegrator` with a ``name`` is
registered in ``registry.integrators`` (the built-ins are also declared in the
``cosserat.integrators`` entry-point group, where third-party packages add theirs), and
:func:`create_integrator` builds one from its name with checked options.
"""
from __future__ import annotations

from ..core import registry
from ..core.errors import InputError
from .adaptive import AdaptiveNewmark
from .composition import BlanesMoan4, CentralDifference, Composition, Suzuki4, Yoshida4, Yoshida6
from .base import Recorder, Solver, TimeIntegrator
from .critical_step import critical_time_step, element_frequency_bound
from .energy_momentum import EnergyMomentum
from .newmark import (AverageAcceleration, HHTAlpha, LinearAcceleration, Newmark, NewmarkPreset, NewmarkScheme,
                      StepMemory)
from .newton import NewtonOptions, NewtonResult, newton
from .static import StaticSolver, dynamic_relaxation

__all__ = [
    "AdaptiveNewmark", "AverageAcceleration", "CentralDifference", "Composition", "EnergyMomentum", "HHTAlpha",
    "BlanesMoan4", "Suzuki4", "Yoshida4", "Yoshida6",
    "LinearAcceleration", "Newmark", "NewmarkPreset", "NewmarkScheme", "NewtonOptions", "NewtonResult",
    "Recorder", "Solver", "StaticSolver", "StepMemory", "TimeIntegrator", "critical_time_step",
    "create_integrator", "dynamic_relaxation", "element_frequency_bound", "integrator_class", "newton",
]


def integrator_class(spec: str):
    """The registered integrator class of ``spec`` and the options the spec sets.

    ``spec`` is a registered name (``average-acceleration``) or ``name:value`` for an
    integrator with an ``argument`` (``hht-alpha:-0.3``).
    """
    name, sep, value = str(spec).partition(":")
    names = registry.integrators.names()
    if name not in names:
        raise InputError("integrator", spec, "one of " + ", ".join(names))
    cls = registry.integrators.get(name)
    if not sep:
        return cls, {}
    if cls.argument is None:
        raise InputError("integrator", spec, f"{name} without ':' (it takes no argument)")
    try:
        return cls, {cls.argument: float(value)}
    except ValueError:
        raise InputError("integrator", spec, f"{name}:<number> ({cls.argument})") from None


def create_integrator(model, spec: str, *, adaptive: bool = False, rtol: float = 1e-4, **options):
    """The time integrator ``spec`` on ``model`` with checked ``options``.

    ``adaptive=True`` controls the step of an implicit Newmark preset by a local error
    estimate (``rtol``): :class:`AdaptiveNewmark` with that preset's scheme.
    """
    cls, arguments = integrator_class(spec)
    options = {**arguments, **options}
    if not adaptive:
        return cls.create(model, **options)
    if not (issubclass(cls, Newmark) and cls.fixed_options == ("scheme",)) or cls.explicit:
        raise InputError("adaptive", True, f"False for {spec} (adaptive steps need an implicit Newmark preset)")
    scheme = cls.scheme_for(**{k: options.pop(k) for k in list(options) if k == cls.argument})
    return AdaptiveNewmark.create(model, scheme=scheme, rtol=rtol, **options)
