"""A point mass on an elastic string swinging under gravity (an elastic pendulum).

The string's root is fixed at the origin, the point-mass element sits at its free end,
gravity acts along ``-z``; the mass starts at rest at ``angle0`` from the downward vertical
with the string stretched to ``stretch0``. With one Cosserat point the generic equations
are exactly the elastic-pendulum ODE ``m_eff r'' = -P g*(|r|/D) r/|r| + w_eff g`` with
``m_eff = m + m_s (3 + alpha)/12`` (the point mass and the string's share, eqn 19) and
``w_eff = m + m_s / 2``; :meth:`exact` integrates it independently, tightly, with scipy.
"""
from __future__ import annotations

import math

import attrs
import numpy as np
from scipy.integrate import solve_ivp

from ..elements.cosserat_string import CosseratString
from ..elements.point_mass import PointMass
from ..framework import Fixed, Gravity, Model, chain_connectivity
from ..framework.core.validation import attrs_validator, integer, positive, real
from ..framework.meta.problem import Refinable

from .base import DynamicStringProblem, dt_field, material_field


@attrs.frozen
class TetheredMass(DynamicStringProblem, Refinable):
    """A point mass swinging on an elastic string under gravity (elastic pendulum)."""

    name = "tethered-mass"
    description = "point mass swinging on an elastic string under gravity (elastic pendulum)"
    #: The unit of each result key (any consistent units: the dimension).
    units = {"t": "time", "tip_x": "length", "tip_z": "length", "angle": "rad", "total_energy": "force*length"}

    material: object = material_field("linear")
    P: float = attrs.field(default=200.0, validator=attrs_validator(positive))
    rho0: float = attrs.field(default=0.1, validator=attrs_validator(positive))
    n_points: int = attrs.field(default=1, validator=attrs_validator(integer, low=1))
    mass: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    gravity: float = attrs.field(default=9.81, validator=attrs_validator(real, low=0.0))
    angle0: float = attrs.field(default=0.8, validator=attrs_validator(real))
    stretch0: float = attrs.field(default=1.05, validator=attrs_validator(positive))
    dt: float | None = dt_field(1e-3)
    t_end: float = attrs.field(default=2.0, validator=attrs_validator(positive))

    meanings = {
        "n_points": "number of Cosserat points along the string",
        "mass": "the point mass at the free end",
        "gravity": "gravitational acceleration (along -z)",
        "angle0": "start angle from the downward vertical (radians)",
        "stretch0": "start stretch of the string",
    }

    quantities = ("tip_x", "tip_z")

    def _direction(self):
        e = np.zeros(self.dim)
        e[0], e[-1] = math.sin(self.angle0), -math.cos(self.angle0)
        return e

    def build(self) -> Model:
        N = self.n_points
        s = np.linspace(0.0, self.length, N + 1)
        X = s[:, None] * self._direction()[None, :]
        string = CosseratString(chain_connectivity(N + 1), P=self.P, rho0=self.rho0, alpha=self.alpha,
                                material=self.law(), D=self.length / N)
        g = np.zeros(self.dim)
        g[-1] = -self.gravity
        return Model(X, [string, PointMass([N], m=self.mass)], constraints=[Fixed([0])],
                     loads=[Gravity(g)], x0=self.stretch0 * X, xi=s)

    def total_energy(self, result) -> np.ndarray:
        """Kinetic + strain + gravitational potential, per recorded time."""
        return result.total_energy

    def summary(self, result) -> dict:
        tip = result.x[:, -1]
        return {"t": result.t.tolist(), "tip_x": tip[:, 0].tolist(), "tip_z": tip[:, -1].tolist(),
                "angle": np.arctan2(tip[:, 0], -tip[:, -1]).tolist(),
                "total_energy": self.total_energy(result).tolist()}

    def references(self, result):
        return self.exact(t=result.t), None

    def exact(self, t=None):
        """The elastic-pendulum ODE of one Cosserat point (None for n_points > 1)."""
        if self.n_points != 1:
            return None
        t = np.asarray([0.0] if t is None else t, dtype=float)
        m_s = self.rho0 * self.length
        m_eff = self.mass + m_s * (3.0 + self.alpha) / 12.0
        w_eff = self.mass + 0.5 * m_s
        law, D, P, g = self.law(), self.length, self.P, self.gravity

        def rhs(_, y):
            r = y[:2]
            length = math.hypot(*r)
            T = P * law(np.array([length / D]))[0]
            acc = (-T * r / length + w_eff * np.array([0.0, -g])) / m_eff
            return [y[2], y[3], acc[0], acc[1]]

        r0 = self.stretch0 * self.length * np.array([math.sin(self.angle0), -math.cos(self.angle0)])
        sol = solve_ivp(rhs, (0.0, float(t.max())), [r0[0], r0[1], 0.0, 0.0], method="DOP853",
                        rtol=1e-12, atol=1e-14, t_eval=t)
        return {"t": t.tolist(), "tip_x": sol.y[0].tolist(), "tip_z": sol.y[1].tolist(),
                "angle": np.arctan2(sol.y[0], -sol.y[1]).tolist()}

    def errors(self, summary, exact, reduced=None) -> dict:
        if exact is None:
            return {}
        dx = np.asarray(summary["tip_x"]) - exact["tip_x"]
        dz = np.asarray(summary["tip_z"]) - exact["tip_z"]
        E = np.asarray(summary["total_energy"])
        return {"tip_position": float(np.max(np.hypot(dx, dz)) / self.length),
                "energy_drift": float(np.max(np.abs(E - E[0])) / abs(E[0]))}
