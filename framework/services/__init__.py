"""Services over a model and its results: result records, ParaView output, reading back, plots, progress.

They import the core only; solvers produce their records, and the command line wires
output and progress in as callbacks.
"""
from .loading import SavedState, Series, load
from .results import Counters, State, StaticResult, Trajectory, trajectory_from_states

__all__ = ["Counters", "SavedState", "Series", "State", "StaticResult", "Trajectory", "load",
           "trajectory_from_states"]
