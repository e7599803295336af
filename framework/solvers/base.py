"""The solver contract, after SciPy's ``OdeSolver``.

1. ``__init__(model, ...)`` validates its options and builds the assembler; it
   does no work on the equations.
2. The base class owns the state (``t``, ``x``, ``v``, ``a``: full nodal arrays of
   shape (n_nodes, dim)), the ``status`` (``"ready"``, ``"running"``,
   ``"finished"``, ``"failed"``) and the :class:`~framework.results.Counters`.
3. Subclasses implement ``_start()`` (initial state), ``_step_impl()`` (one load
   or time step, updating the state and counters), ``done`` and ``_result()``.
4. ``step()`` advances one step; any :class:`SolverError` from inside is located
   (time, step) and re-raised, and the status becomes ``"failed"``. A state that
   is not finite is a :class:`StabilityError`: no NaN reaches a result.
5. ``solve(callbacks)`` runs to the end, calling every ``callback(model, t, state)``
   after the start and after each accepted step (and ``callback.close(model, t,
   state)`` at the end, where a callback has it), and returns the result record.
   Output and monitoring live in callbacks, never in a solver.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..assembly import Assembler
from ..errors import SolverError, StabilityError
from ..results import Counters, State
from .newton import NewtonOptions


class Solver:
    """Base class of the static and dynamic solvers (see the module docstring)."""

    name = ""

    def __init__(self, model, newton: NewtonOptions | None = None, storage: str | None = None):
        self.model = model
        self.asm = Assembler(model, storage)
        self.newton_options = newton if newton is not None else NewtonOptions()
        self.counters = Counters()
        self.status = "ready"
        self.t = 0.0
        self.step_index = 0
        self.x = self.v = self.a = None

    # -- the contract --------------------------------------------------------------
    def _start(self) -> None:
        raise NotImplementedError

    def _step_impl(self) -> None:
        raise NotImplementedError

    @property
    def done(self) -> bool:
        raise NotImplementedError

    def _result(self, wall_time_s: float):
        raise NotImplementedError

    # -- driver ----------------------------------------------------------------------
    def start(self) -> None:
        try:
            self._start()
            self._check_state()
        except SolverError as exc:
            self.status = "failed"
            raise exc.located(time=self.t, step=0) from exc
        self.status = "running"

    def step(self) -> None:
        if self.status != "running":
            raise RuntimeError(f"cannot step a solver whose status is {self.status!r}")
        try:
            # overflow and NaN are not warned about: the state check below names them
            with np.errstate(over="ignore", invalid="ignore"):
                self._step_impl()
            self._check_state()
        except SolverError as exc:
            self.status = "failed"
            raise exc.located(time=self.t, step=self.step_index + 1) from exc
        self.step_index += 1
        self.counters.n_steps += 1
        if self.done:
            self.status = "finished"

    def state(self) -> State:
        return State(self.x, self.v, self.a, self.step_index,
                     newton_iterations=self.counters.newton_iterations)

    def solve(self, callbacks=()):
        """Run to the end; returns the result record."""
        start = time.perf_counter()
        self.start()
        self._notify(callbacks)
        while not self.done:
            self.step()
            self._notify(callbacks)
        self.status = "finished"
        for cb in callbacks:
            if hasattr(cb, "close"):
                cb.close(self.model, self.output_time(), self.state())
        return self._result(time.perf_counter() - start)

    def output_time(self) -> float:
        """The time stamp callbacks receive (static solvers report the load factor)."""
        return self.t

    def _notify(self, callbacks):
        self._record()
        if callbacks:
            state = self.state()
            for cb in callbacks:
                cb(self.model, self.output_time(), state)

    def _record(self) -> None:
        """Hook for subclasses that keep their own history."""

    def _check_state(self) -> None:
        # one reduction: any NaN or inf in x or v makes the sum non-finite (a follows x)
        x, v, a = self.x, self.v, self.a
        total = (float(x.sum()) if x is not None else 0.0) + (float(v.sum()) if v is not None else 0.0) \
            + (float(a.sum()) if a is not None else 0.0)
        if not math.isfinite(total):
            for name in ("x", "v", "a"):
                arr = getattr(self, name)
                if arr is not None and not np.all(np.isfinite(arr)):
                    node = int(np.argwhere(~np.isfinite(arr))[0][0])
                    raise StabilityError(f"non-finite {name} at node {node}")
