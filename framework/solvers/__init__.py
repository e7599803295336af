"""Solvers: one Newton function, a static solver with load stepping, the Newmark family."""
from ..errors import InputError
from .adaptive import AdaptiveNewmark
from .base import Solver
from .energy_momentum import EnergyMomentum
from .newmark import PRESETS, Newmark, NewmarkScheme, get_scheme
from .newton import NewtonOptions, NewtonResult, newton
from .static import StaticSolver

__all__ = ["AdaptiveNewmark", "Solver", "EnergyMomentum", "integrator", "check_integrator", "StaticSolver", "Newmark", "NewmarkScheme", "PRESETS", "get_scheme",
           "NewtonOptions", "NewtonResult", "newton"]


def check_integrator(name) -> None:
    """Raise :class:`InputError` unless ``name`` is a known integrator."""
    if name != "energy-momentum":
        get_scheme(name)


def integrator(model, name, adaptive=False, rtol=1e-4, **options):
    """The time integrator ``name`` (a Newmark preset, ``hht-alpha:<a>`` or ``energy-momentum``),
    error-controlled with ``adaptive=True`` (implicit Newmark members)."""
    check_integrator(name)
    if name == "energy-momentum":
        if adaptive:
            raise InputError("adaptive", True, "False for energy-momentum (fixed steps keep its conservation)")
        return EnergyMomentum(model, **options)
    if adaptive:
        return AdaptiveNewmark(model, scheme=name, rtol=rtol, **options)
    return Newmark(model, scheme=name, **options)
