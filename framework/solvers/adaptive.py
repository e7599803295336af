"""Adaptive time stepping for the implicit Newmark family.

A step is rejected and retried with a smaller ``dt`` when Newton fails or when the
local error estimate of Zienkiewicz and Xie, ``e = dt^2 |beta - 1/6| (acc1 - acc0)``,
exceeds ``rtol`` times the step's displacement; ``dt`` grows back (at most twofold a
step) when the estimate is comfortably small. Every accepted and rejected step is
recorded in the result.
"""
from __future__ import annotations

import math

import numpy as np

from ..core.errors import ConvergenceError, InputError
from ..core.validation import positive
from .newmark import Newmark


class AdaptiveNewmark(Newmark):
    """:class:`Newmark` with error-controlled steps (implicit schemes only).

    Parameters (beyond :class:`Newmark`'s)
    --------------------------------------
    rtol : float
        Local error tolerance relative to each step's displacement.
    dt_min, dt_max : float, optional
        Bounds on the step (defaults ``1e-6 dt`` and ``t_end / 10``); ``dt`` is the first try.
    """

    name = "adaptive-newmark"
    registered = False
    description = "implicit Newmark with error-controlled steps (Zienkiewicz-Xie estimate)"

    def __init__(self, model, *, rtol: float = 1e-4, dt_min=None, dt_max=None, **options):
        super().__init__(model, **options)
        if self.scheme.explicit:
            raise InputError("adaptive", True, f"an implicit scheme (not {self.scheme.name})")
        self.rtol = positive("rtol", rtol)
        self.dt_min = positive("dt_min", dt_min) if dt_min is not None else 1e-6 * self.dt
        self.dt_max = positive("dt_max", dt_max) if dt_max is not None else self.t_end / 10.0
        self._h = min(self.dt, self.dt_max)
        self.accepted_dt: list[float] = []
        self.rejected: list[tuple[float, float, str]] = []

    def label(self) -> str:
        return f"adaptive {self.scheme.name}"

    def _start(self):
        super()._start()
        self._h = min(self.dt, self.dt_max)  # a solve again starts from the first try, not the last run's step
        self.accepted_dt, self.rejected = [], []

    @property
    def done(self):
        return self.t >= self.t_end * (1.0 - 1e-14)

    def _step_impl(self):
        coefficient = abs(self.scheme.beta - 1.0 / 6.0)
        while True:
            remaining, h = self.t_end - self.t, self._h
            if remaining <= h * (1.0 + 1e-9):
                h = remaining
            elif remaining < 2.0 * h:  # two equal steps rather than one and a sliver
                h = 0.5 * remaining
            snap = (self.x, self.v, self.acc, self.t, self.memory)
            try:
                self.advance(self.t + h)
            except ConvergenceError as exc:
                self.x, self.v, self.acc, self.t, self.memory = snap
                self._reject(h, f"Newton: {exc.reason}")
                continue
            estimate = h * h * max(coefficient, 1e-3) * float(np.abs(self.acc - snap[2]).max())
            size = max(float(np.abs(self.x - snap[0]).max()), 1e-300)
            eta = estimate / (self.rtol * size)
            if eta > 1.0:
                self.x, self.v, self.acc, self.t, self.memory = snap
                if h <= self.dt_min:  # accepted there, the run went on at dt_min for ever (the estimate no smaller)
                    raise ConvergenceError(
                        f"the local error estimate is {eta:.3g} times the tolerance even at dt_min = "
                        f"{self.dt_min:.3g}: relative to the step's displacement ({size:.3g}) it does not fall "
                        "with the step here (a start from rest, whose first steps barely move, or an acceleration "
                        "that jumps from step to step); raise rtol or dt_min, or take fixed steps", time=self.t)
                self._reject(h, f"error estimate {eta:.3g} x tolerance", factor=max(0.2, 0.9 / math.sqrt(eta)))
                continue
            self.accepted_dt.append(h)
            grow = 2.0 if eta < 1e-8 else min(2.0, 0.9 / math.sqrt(eta))
            self._h = min(self.dt_max, max(h * grow, self.dt_min))
            return

    def _reject(self, h, reason, factor=0.5):
        self.rejected.append((self.t, h, reason))
        self.counters.n_rejected += 1
        if h <= self.dt_min:
            raise ConvergenceError(f"step size fell below dt_min = {self.dt_min:.3g} ({reason})", time=self.t)
        self._h = max(h * factor, self.dt_min)

    def _result(self, wall_time_s):
        return super()._result(wall_time_s, accepted_dt=np.asarray(self.accepted_dt), rejected=tuple(self.rejected))
