"""The meta layer: the problem contract and its capabilities, tolerance-driven solves,
planar detection, modal analysis, the semi-discrete export, studies and the command line."""
from .problem import Capability, Dynamic, Graded, Problem, Refinable, Studyable, jsonable, redefined, require

__all__ = ["Capability", "Dynamic", "Graded", "Problem", "Refinable", "Studyable", "jsonable", "redefined",
           "require"]
