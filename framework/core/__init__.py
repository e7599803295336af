"""The core: model, assembly, element groups, loads, constraints, linear algebra.

It imports nothing from the layers above it (services, solvers, meta) and nothing from
``elements``, ``materials`` or ``problems``.
"""
from .assembly import Assembled, Assembler
from .constraints import Constraint, Fixed, Prescribed, chain_connectivity
from .element_group import ElementGroup
from .errors import ConvergenceError, CosseratError, DomainError, InputError, SolverError, StabilityError
from .loads import BodyForce, Gravity, Load, NodalForce, RotatingFrame
from .model import Model

__all__ = [
    "Assembled", "Assembler", "Constraint", "Fixed", "Prescribed", "chain_connectivity", "ElementGroup",
    "ConvergenceError", "CosseratError", "DomainError", "InputError", "SolverError", "StabilityError",
    "BodyForce", "Gravity", "Load", "NodalForce", "RotatingFrame", "Model",
]
