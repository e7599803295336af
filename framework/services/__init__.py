"""Services over a model and its results: result records, ParaView output, plots, progress.

They import the core only; solvers produce their records, and the command line wires
output and progress in as callbacks.
"""
from .results import Counters, State, StaticResult, Trajectory, trajectory_from_states

__all__ = ["Counters", "State", "StaticResult", "Trajectory", "trajectory_from_states"]
