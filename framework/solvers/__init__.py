"""Solvers: one Newton function, a static solver with load stepping, the Newmark family."""
from .base import Solver
from .newmark import PRESETS, Newmark, NewmarkScheme, get_scheme
from .newton import NewtonOptions, NewtonResult, newton
from .static import StaticSolver

__all__ = ["Solver", "StaticSolver", "Newmark", "NewmarkScheme", "PRESETS", "get_scheme",
           "NewtonOptions", "NewtonResult", "newton"]
