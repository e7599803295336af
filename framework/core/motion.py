"""Prescribed motions of a point: sinusoids or a time series, ramped in smoothly.

A :class:`Motion` is an offset ``r(t)`` from a base position, given with its velocity and
acceleration in closed form, for :class:`~cosserat_strings.framework.core.constraints.Prescribed`
(``Prescribed(nodes, m.position, m.velocity, m.acceleration)``). The offset is multiplied by
a ramp that rises from 0 to 1 over ``ramp`` seconds with zero slope and curvature at both
ends (``10 s^3 - 15 s^4 + 6 s^5``, ``s = t / ramp``): the motion starts from rest, with no
jump in velocity or acceleration, from a static equilibrium.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .errors import InputError
from .validation import finite_array, real


def _ramp(t, T):
    """The ramp and its first two time derivatives at times ``t`` (an array)."""
    t = np.asarray(t, dtype=float)
    if T <= 0.0:
        return np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
    s = np.clip(t / T, 0.0, 1.0)
    return (s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2 / T, 60 * s * (1 - s) * (1 - 2 * s) / T**2)


class PointStates:
    """What a prescribed point offers :class:`~cosserat_strings.framework.core.constraints.Prescribed`,
    from its ``states(times) -> (positions, velocities, accelerations)``, each (n, dim)."""

    def states(self, times):
        raise NotImplementedError

    def state(self, t):
        """Position, velocity and acceleration at ``t``, each (dim,)."""
        return tuple(c[0] for c in self.states([t]))

    def position(self, t):
        return self.state(t)[0][None, :]

    def velocity(self, t):
        return self.state(t)[1][None, :]

    def acceleration(self, t):
        return self.state(t)[2][None, :]


class Motion(PointStates):
    """``base + ramp(t) r(t)`` for one point.

    Parameters
    ----------
    base : array_like (dim,)
        The position at rest.
    harmonics : sequence of (axis, amplitude, period)
        Sinusoids ``amplitude sin(2 pi t / period)`` along coordinate ``axis``.
    table : (times, offsets), optional
        A time series of offsets (n, dim), interpolated by a cubic spline (continuous
        acceleration) and held at its last value beyond its end; read one from CSV with
        :meth:`from_csv`.
    ramp : float
        Seconds over which the motion is ramped in (0: none).
    """

    def __init__(self, base, harmonics=(), table=None, ramp=0.0):
        self.base = finite_array("base", base, ndim=1)
        dim = self.base.size
        self.harmonics = []
        for axis, amplitude, period in harmonics:
            if not 0 <= int(axis) < dim:
                raise InputError("axis", axis, f"a coordinate in [0, {dim})")
            self.harmonics.append((int(axis), real("amplitude", amplitude),
                                   real("period", period, low=0.0, low_open=True)))
        self.ramp = real("ramp", ramp, low=0.0)
        self._spline = None
        if table is not None:
            times, offsets = np.asarray(table[0], dtype=float), np.asarray(table[1], dtype=float)
            if offsets.ndim != 2 or offsets.shape != (times.size, dim) or times.size < 2 \
                    or np.any(np.diff(times) <= 0) or not np.all(np.isfinite(offsets)):
                raise InputError("motion", f"a table of {times.size} times and offsets of shape {offsets.shape}",
                                 f"at least two strictly increasing times, each with {dim} finite offsets")
            import scipy.interpolate  # 0.2 s to import: only where a table is given

            self._spline = scipy.interpolate.CubicSpline(times, offsets, bc_type="clamped")
            self._t_end = float(times[-1])

    @classmethod
    def from_csv(cls, path, base, ramp=0.0):
        """A time series from a CSV file of rows ``t, x, y, z`` (a header line is skipped),
        offsets from ``base``."""
        dim = np.asarray(base).size
        times, values = read_table(path, dim, "rows t, x, y, z" if dim == 3 else f"rows t and {dim} offsets")
        return cls(base, table=(times, values), ramp=ramp)

    def _offset(self, t):
        """``r, r', r''`` at times ``t (n,)``, each (n, dim)."""
        r, dr, ddr = (np.zeros((t.size, self.base.size)) for _ in range(3))
        for axis, A, T in self.harmonics:
            w = 2.0 * math.pi / T
            sin, cos = np.sin(w * t), np.cos(w * t)
            r[:, axis] += A * sin
            dr[:, axis] += A * w * cos
            ddr[:, axis] -= A * w * w * sin
        if self._spline is not None:
            s = np.clip(t, self._spline.x[0], self._t_end)
            inside = ((self._spline.x[0] < t) & (t < self._t_end))[:, None]
            r += self._spline(s)
            dr += np.where(inside, self._spline(s, 1), 0.0)
            ddr += np.where(inside, self._spline(s, 2), 0.0)
        return r, dr, ddr

    def states(self, times):
        """Position, velocity and acceleration at ``times (n,)``, each (n, dim)."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        g, dg, ddg = (c[:, None] for c in _ramp(t, self.ramp))
        r, dr, ddr = self._offset(t)
        return self.base + g * r, g * dr + dg * r, g * ddr + 2.0 * dg * dr + ddg * r


def read_table(path, n_values: int, what: str):
    """``(times (n,), values (n, n_values))`` from a CSV file of rows ``t, v_1 .. v_n_values``
    (a header line is skipped); a file that is missing or holds anything else is refused,
    naming the line."""
    p = Path(path)
    if not p.is_file():
        raise InputError("motion", str(path), f"a CSV file of {what}")
    rows = []
    with p.open(newline="") as fh:
        for k, row in enumerate(csv.reader(fh)):
            try:
                rows.append([float(c) for c in row])
            except ValueError:
                if k == 0:
                    continue  # a header
                raise InputError("motion", f"{path}, line {k + 1}: {row}", f"numbers: {what}") from None
    data = np.asarray(rows, dtype=float)
    if data.ndim != 2 or data.shape[1] != n_values + 1:
        raise InputError("motion", f"{path}: rows of {data.shape[-1] if data.ndim == 2 else 0} columns",
                         f"rows of {n_values + 1} columns: {what}")
    return data[:, 0], data[:, 1:]
