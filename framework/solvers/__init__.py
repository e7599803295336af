"""Solvers: one Newton function, a static solver with load stepping, the Newmark family."""
from .base import Solver
from .energy_momentum import EnergyMomentum
from .newmark import PRESETS, Newmark, NewmarkScheme, get_scheme
from .newton import NewtonOptions, NewtonResult, newton
from .static import StaticSolver

__all__ = ["Solver", "EnergyMomentum", "integrator", "check_integrator", "StaticSolver", "Newmark", "NewmarkScheme", "PRESETS", "get_scheme",
           "NewtonOptions", "NewtonResult", "newton"]


def check_integrator(name) -> None:
    """Raise :class:`InputError` unless ``name`` is a known integrator."""
    if name != "energy-momentum":
        get_scheme(name)


def integrator(model, name, **options):
    """The time integrator ``name`` (a Newmark preset, ``hht-alpha:<a>`` or ``energy-momentum``)."""
    check_integrator(name)
    if name == "energy-momentum":
        return EnergyMomentum(model, **options)
    return Newmark(model, scheme=name, **options)
