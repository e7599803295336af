"""cosserat-strings: the generic core (it knows nothing of strings).

The path is ``problem -> Model -> Assembler -> solver -> result -> output``. The
sub-packages are the layers, each importing only those below it:

- ``core``: model, assembly, element groups, loads, constraints, linear algebra,
  errors, validation and the registries;
- ``services``: result records, ParaView output, plots, progress;
- ``solvers``: Newton, the static solver, the time integrators (plug-ins);
- ``meta``: the problem contract and its capabilities, tolerance-driven solves,
  planar detection, modal analysis, the semi-discrete export, studies, the command line.
"""
from .core import (Assembled, Assembler, BodyForce, Constraint, ConvergenceError, CosseratError, DomainError,
                   ElementGroup, Fixed, Gravity, InputError, Load, Model, NodalForce, Prescribed, RotatingFrame,
                   SolverError, StabilityError, chain_connectivity)
from .meta import registry
from .services import Counters, SavedState, Series, State, StaticResult, Trajectory, load
from .solvers import (AdaptiveNewmark, AverageAcceleration, CentralDifference, EnergyMomentum, HHTAlpha,
                      LinearAcceleration, Newmark, NewmarkScheme, NewtonOptions, StaticSolver, TimeIntegrator,
                      create_integrator, newton)

__all__ = [
    "Assembled", "Assembler", "BodyForce", "Constraint", "ConvergenceError", "CosseratError", "DomainError",
    "ElementGroup", "Fixed", "Gravity", "InputError", "Load", "Model", "NodalForce", "Prescribed",
    "RotatingFrame", "SolverError", "StabilityError", "chain_connectivity", "Counters", "State",
    "StaticResult", "Trajectory", "SavedState", "Series", "load", "AdaptiveNewmark", "AverageAcceleration", "CentralDifference",
    "EnergyMomentum", "HHTAlpha", "LinearAcceleration", "Newmark", "NewmarkScheme", "NewtonOptions",
    "StaticSolver", "TimeIntegrator", "create_integrator", "newton", "registry",
]
__version__ = "0.2.0"
