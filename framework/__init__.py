"""cosserat-strings: the generic core (it knows nothing of strings).

The path is ``problem -> Model -> Assembler -> solver -> result -> output``.
"""
from .assembly import Assembler
from .constraints import Fixed, Prescribed, chain_connectivity
from .element_group import ElementGroup
from .errors import ConvergenceError, CosseratError, DomainError, InputError, SolverError, StabilityError
from .loads import BodyForce, Gravity, Load, NodalForce, RotatingFrame
from .material import Material
from .model import Model
from .results import Counters, State, StaticResult, Trajectory
from .solvers import Newmark, NewmarkScheme, NewtonOptions, StaticSolver, newton

__all__ = [
    "Assembler", "Fixed", "Prescribed", "chain_connectivity", "ElementGroup", "ConvergenceError",
    "CosseratError", "DomainError", "InputError", "SolverError", "StabilityError", "BodyForce",
    "Gravity", "Load", "NodalForce", "RotatingFrame", "Material", "Model", "Counters", "State",
    "StaticResult", "Trajectory", "Newmark", "NewmarkScheme", "NewtonOptions", "StaticSolver", "newton",
]
__version__ = "0.1.0"
