"""Adaptive time stepping for the implicit Newmark family.

A step is rejected and retried with a smaller ``dt`` when Newton fails or when the
local error estimate of Zienkiewicz and Xie, ``e = dt^2 |beta - 1/6| (a1 - a0)``,
exceeds ``rtol`` times the step's displacement; ``dt`` grows back (at most twofold a
step) when the estimate is comfortably small. Every accepted and rejected step is
recorded in the result.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ConvergenceError, InputError
from ..results import Trajectory
from ..validation import positive
from .newmark import Newmark


class AdaptiveNewmark(Newmark):
    """:class:`Newmark` with error-controlled steps (implicit schemes only).

    Parameters (beyond :class:`Newmark`'s)
    --------------------------------------
    rtol : float
        Local error tolerance relative to each step's displacement.
    dt_min, dt_max : float, optional
        Bounds on the step (defaults ``1e-6 dt`` and ``t_end / 10``).
    """

    name = "adaptive-newmark"

    def __init__(self, model, *, dt, t_end, rtol: float = 1e-4, dt_min=None, dt_max=None, **kwargs):
        super().__init__(model, dt=dt, t_end=t_end, **kwargs)
        if self.scheme.explicit:
            raise InputError("adaptive", True, f"an implicit scheme (not {self.scheme.name})")
        self.rtol = positive("rtol", rtol)
        self.dt_min = positive("dt_min", dt_min) if dt_min is not None else 1e-6 * self.dt
        self.dt_max = positive("dt_max", dt_max) if dt_max is not None else self.t_end / 10.0
        self._h = min(self.dt, self.dt_max)
        self.accepted_dt: list[float] = []
        self.rejected: list[tuple[float, float, str]] = []

    def _start(self):
        super()._start()
        self._lists = {"t": [], "x": [], "v": [], "a": []}

    @property
    def done(self):
        return self.t >= self.t_end * (1.0 - 1e-14)

    def _snapshot(self):
        return (self.x, self.v, self.a, self.t, self._f_int, getattr(self, "_f_scale", None), self._a_prev,
                self._jacobian, self._jacobian_dt)

    def _restore(self, snap):
        (self.x, self.v, self.a, self.t, self._f_int, self._f_scale, self._a_prev,
         self._jacobian, self._jacobian_dt) = snap

    def _step_impl(self):
        coefficient = abs(self.scheme.beta - 1.0 / 6.0)
        while True:
            remaining, h = self.t_end - self.t, self._h
            if remaining <= h * (1.0 + 1e-9):
                h = remaining
            elif remaining < 2.0 * h:  # two equal steps rather than one and a sliver
                h = 0.5 * remaining
            snap = self._snapshot()
            try:
                self._advance(self.t + h)
            except ConvergenceError as exc:
                self._restore(snap)
                self._reject(h, f"Newton: {exc.reason}")
                continue
            a0, a1 = snap[2], self.a
            estimate = h * h * max(coefficient, 1e-3) * float(np.abs(a1 - a0).max())
            size = max(float(np.abs(self.x - snap[0]).max()), 1e-300)
            eta = estimate / (self.rtol * size)
            if eta > 1.0 and h > self.dt_min:
                self._restore(snap)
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

    def _record(self):
        if not (self.step_index % self.record_every == 0 or self.done):
            return
        lists = self._lists
        if lists["t"] and lists["t"][-1] == self.t:
            return
        for key, value in (("t", self.t), ("x", self.x.copy()), ("v", self.v.copy()), ("a", self.a.copy())):
            lists[key].append(value)

    def _result(self, wall_time_s):
        lists = {k: np.asarray(v) for k, v in self._lists.items()}
        diag = self.asm.diagnostics(lists["x"], lists["v"])
        return Trajectory(model=self.model, scheme=f"adaptive {self.scheme.name}", dt=self.dt, t=lists["t"],
                          x=lists["x"], v=lists["v"], a=lists["a"], strain_energy=diag["strain_energy"],
                          kinetic_energy=diag["kinetic_energy"], linear_momentum=diag["linear_momentum"],
                          angular_momentum=diag["angular_momentum"], counters=self.counters,
                          wall_time_s=wall_time_s, accepted_dt=np.asarray(self.accepted_dt),
                          rejected=tuple(self.rejected))
