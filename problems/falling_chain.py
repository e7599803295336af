"""The folded falling chain (Calkin and March, 1989): one end fixed, the other released.

A string of length ``length`` hangs folded in two from the fixed end, both ends at the top
``gap`` apart, the fold a half circle at the bottom; released from rest under gravity.
In the energy-conserving stiff limit the free end, having fallen ``x``, moves at
``v^2 = g x (2 L - x) / (L - x)``: faster than free fall, without bound as ``x -> L``
(the whip). A hard case for integrators: the speed and the stretch rate grow sharply.
"""
from __future__ import annotations

import math

import attrs
import numpy as np

from ..elements.cosserat_string import CosseratString
from ..framework import Fixed, Gravity, Model, chain_connectivity
from ..framework.core.errors import InputError
from ..framework.core.validation import attrs_validator, integer, positive
from ..framework.meta.problem import Refinable, redefined

from .base import DynamicStringProblem, dt_field, integrator_field, material_field


def calkin_march_speed(x, length, g):
    """``v(x) = sqrt(g x (2 L - x) / (L - x))`` for a fall ``0 <= x < L``."""
    x = np.asarray(x, dtype=float)
    return np.sqrt(g * x * (2.0 * length - x) / (length - x))


@attrs.frozen
class FallingChain(DynamicStringProblem, Refinable):
    """Folded chain, one end fixed, the other released (Calkin & March): tip speed vs fall."""

    name = "falling-chain"
    description = "folded chain released with one end fixed (Calkin & March); the whip"
    #: The unit of each result key (any consistent units: the dimension).
    units = {"t": "time", "fall": "length", "tip_speed": "length/time"}

    material: object = material_field("linear")
    P: float = attrs.field(default=2000.0, validator=attrs_validator(positive))
    dim: int = redefined(DynamicStringProblem, "dim", 2)
    n_points: int = attrs.field(default=60, validator=attrs_validator(integer, low=4))
    gap: float = attrs.field(default=0.02, validator=attrs_validator(positive))
    gravity: float = attrs.field(default=9.81, validator=attrs_validator(positive))
    integrator: str = integrator_field("energy-momentum")
    dt: float | None = dt_field(2e-4)
    t_end: float = attrs.field(default=0.4, validator=attrs_validator(positive))
    record_every: int = attrs.field(default=10, validator=attrs_validator(integer, low=1))

    meanings = {
        "n_points": "number of Cosserat points along the chain",
        "gap": "horizontal distance between the fixed and the released end at the top (a length)",
        "gravity": "gravitational acceleration",
    }

    quantities = ("tip_speed",)

    def __attrs_post_init__(self):
        widest = 2.0 * self.length / math.pi  # the fold's half circle takes the whole chain
        if not self.gap < widest:
            raise InputError("gap", self.gap, f"a gap below 2 length / pi = {widest:.4g}: the fold, a half circle "
                             f"of diameter gap, must leave two legs of positive length (and the reference "
                             f"speed assumes a fold narrow against the length {self.length:g})")

    def build(self) -> Model:
        N, L, r = self.n_points, self.length, 0.5 * self.gap
        s = np.linspace(0.0, L, N + 1)
        arc = math.pi * r
        straight = 0.5 * (L - arc)
        pts = np.zeros((N + 1, self.dim))
        down = s <= straight
        pts[down, -1] = -s[down]
        bend = (s > straight) & (s < straight + arc)
        phi = (s[bend] - straight) / r
        pts[bend, 0] = r - r * np.cos(phi)
        pts[bend, -1] = -straight - r * np.sin(phi)
        up = s >= straight + arc
        pts[up, 0] = 2 * r
        pts[up, -1] = -straight + (s[up] - straight - arc)
        D = np.linalg.norm(np.diff(pts, axis=0), axis=1)  # stress-free as laid out
        chain = CosseratString(chain_connectivity(N + 1), P=self.P, rho0=self.rho0, alpha=self.alpha,
                               material=self.law(), D=D)
        g = np.zeros(self.dim)
        g[-1] = -self.gravity
        return Model(pts, [chain], constraints=[Fixed([0])], loads=[Gravity(g)], xi=s)

    def summary(self, result) -> dict:
        fall = result.x[0, -1, -1] - result.x[:, -1, -1]
        speed = np.linalg.norm(result.v[:, -1], axis=1)
        return {"t": result.t.tolist(), "fall": fall.tolist(), "tip_speed": speed.tolist()}

    def references(self, result):
        return self.exact(np.asarray(self.summary(result)["fall"])), None

    def exact(self, fall=None) -> dict:
        fall = np.asarray([] if fall is None else fall, dtype=float)
        ok = fall < 0.999 * self.length
        v = np.full(fall.shape, np.nan)
        v[ok] = calkin_march_speed(fall[ok], self.length, self.gravity)
        return {"fall": fall.tolist(), "tip_speed": [None if not np.isfinite(u) else float(u) for u in v]}

    def errors(self, summary, exact, reduced=None) -> dict:
        """Relative tip-speed error where the end has fallen between 20 % and 70 % of L."""
        x = np.asarray(summary["fall"])
        v = np.asarray(summary["tip_speed"])
        ref = np.array([np.nan if u is None else u for u in exact["tip_speed"]], dtype=float)
        window = (x > 0.2 * self.length) & (x < 0.7 * self.length) & np.isfinite(ref)
        if not window.any():
            return {}
        return {"tip_speed": float(np.max(np.abs(v[window] - ref[window]) / ref[window]))}
