"""The project's exception types.

Each carries the offending parameter, element, time or step, so that the command
line can print one precise line and scripts can inspect the fields.
"""
from __future__ import annotations


class CosseratError(Exception):
    """Base of every error this project raises on purpose."""


class InputError(CosseratError, ValueError):
    """A parameter, mesh, material or option that is not valid.

    Parameters
    ----------
    param : str
        Name of the offending parameter (``n_points``, ``alpha``, ...).
    value : object
        The value that was given.
    expected : str
        What would be valid, in words (``"an integer >= 3"``).
    """

    def __init__(self, param: str, value, expected: str):
        self.param, self.value, self.expected = param, value, expected
        super().__init__(f"invalid {param}={value!r}: expected {expected}")


class SolverError(CosseratError, RuntimeError):
    """A solver failure, located in time, step and element where known."""

    def __init__(self, reason: str, *, time=None, step=None, element=None, **details):
        self.reason, self.time, self.step, self.element = reason, time, step, element
        self.details = details
        where = []
        if time is not None:
            where.append(f"t={time:.6g}")
        if step is not None:
            where.append(f"step {step}")
        if element is not None:
            where.append(f"element {element}")
        prefix = (", ".join(where) + ": ") if where else ""
        super().__init__(prefix + reason)

    def located(self, **where) -> "SolverError":
        """A copy of this error with more location fields filled in."""
        fields = dict(time=self.time, step=self.step, element=self.element)
        fields.update({k: v for k, v in where.items() if fields.get(k) is None})
        return type(self)(self.reason, **fields, **self.details)


class ConvergenceError(SolverError):
    """Newton (or a load or time step) did not converge."""


class StabilityError(SolverError):
    """The state left the physical domain or the integrator became unstable."""


class DomainError(StabilityError):
    """A kinematic quantity left its domain, e.g. a stretch a <= 0 (eqn 1c).

    Raised by element groups while evaluating a trial state; Newton's line
    search treats it as a rejected trial and backtracks.
    """
