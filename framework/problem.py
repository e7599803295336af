"""The problem protocol: a frozen attrs record of physical parameters with defaults.

``build()`` returns a :class:`~framework.model.Model`; ``solve()`` runs the right
solver on it; ``exact()`` returns the exact solution where one is known. Variants
are made with :func:`attrs.evolve` or :meth:`Problem.with_settings`. Subclasses
register themselves by ``name`` (entry points make them visible to the CLI).
"""
from __future__ import annotations

from typing import ClassVar

import attrs
import numpy as np

from . import registry
from .errors import InputError


@attrs.frozen
class Problem:
    """Base class of problem definitions."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("name"):
            registry.problems.register(cls.name, cls)

    # -- to be provided by subclasses ------------------------------------------------
    def build(self):
        """The :class:`~framework.model.Model` of this problem."""
        raise NotImplementedError

    def solve(self, model=None, callbacks=()):
        """Solve (building the model unless one is given); returns a result record."""
        raise NotImplementedError

    def exact(self) -> dict | None:
        """The exact solution as a dict of the same keys as :meth:`summary`, or None."""
        return None

    def reduced(self) -> dict | None:
        """A reduced model's answer (e.g. a symmetry-reduced ODE), or None."""
        return None

    def references(self, result):
        """``(exact, reduced)`` to compare ``result`` with (default: ``exact()``, ``reduced()``)."""
        return self.exact(), self.reduced()

    def summary(self, result) -> dict:
        """The quantities of interest of a result, as plain numbers and lists."""
        raise NotImplementedError

    def errors(self, summary: dict, exact: dict | None, reduced: dict | None) -> dict:
        """Named errors of a summary against the exact (and reduced) answers; empty if none."""
        return {}

    # -- generic --------------------------------------------------------------------------
    @classmethod
    def fields(cls) -> list[str]:
        return [f.name for f in attrs.fields(cls)]

    def params(self) -> dict:
        out = {}
        for f in attrs.fields(type(self)):
            v = getattr(self, f.name)
            out[f.name] = v if isinstance(v, (int, float, str, bool, type(None))) else repr(v)
        return out

    def with_settings(self, **settings):
        """A copy with some fields changed; unknown keys and bad values raise :class:`InputError`."""
        names = self.fields()
        for key in settings:
            if key not in names:
                raise InputError(key, settings[key], f"a parameter of {self.name}: one of {', '.join(names)}")
        return attrs.evolve(self, **settings)

    def solver_summary(self, result) -> dict:
        c = result.counters
        out = {"wall_time_s": float(result.wall_time_s), "newton_iterations": int(c.newton_iterations)}
        out.update({k: int(v) for k, v in c.asdict().items() if k != "newton_iterations"})
        if hasattr(result, "strategy"):
            out["strategy"] = result.strategy
            out["flags"] = list(result.flags)
        return out


def jsonable(value):
    """Convert numpy scalars and arrays (recursively) to plain Python for JSON."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value
