"""A skipping rope: both ends on the spin axis, the rope bowed out and spinning steadily.

The ends sit at ``(0, 0, 0)`` and ``(span, 0, 0)`` on the spin axis ``e1``; a rope longer
than the span spins at ``omega`` and, in the co-rotating frame, is a static problem under
the centrifugal load of its own (alpha) mass matrix. The reference is an independent
boundary-value solve of the continuum (scipy ``solve_bvp``): in the unstretched arc length
``s``, with ``H`` the constant axial force and ``V`` the radial one,
``x' = a H / T``, ``r' = a V / T``, ``V' = -rho0 omega^2 r``, ``T = sqrt(H^2 + V^2)``,
``a = g*^-1(T / P)``, and ``x(0) = r(0) = r(L0) = 0``, ``x(L0) = span``.

A rope of a given length whirls in several shapes: one loop, or ``k`` loops that cross the
axis ``k - 1`` times, all equilibria of the continuum. ``loops`` says which one is asked
for: the start is a shape of that mode, and a solve that lands in another mode is a
failure that names what it found.
"""
from __future__ import annotations

import math

import attrs
import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

from ..elements.cosserat_string import CosseratString
from ..framework import Fixed, Model, RotatingFrame, StaticSolver, chain_connectivity
from ..framework.core.errors import ConvergenceError, InputError
from ..framework.core.validation import attrs_validator, integer, positive
from ..framework.meta.problem import Refinable, Studyable

from .base import StringProblem, material_field
from .catenary import stretch_of_tension


@attrs.frozen
class WhirlingRope(StringProblem, Refinable, Studyable):
    """Skipping rope: both ends on the spin axis, steady rotation (co-rotating static solve)."""

    name = "whirling-rope"
    description = "skipping rope: both ends on the spin axis, steady whirling (solve_bvp reference)"
    #: The unit of each result key (any consistent units: the dimension).
    units = {"midspan_radius": "length", "midspan_tension": "force", "max_radius": "length",
             "support_tension": "force", "loops": "1", "xi": "length", "radius": "length", "tension": "force"}

    material: object = material_field("linear")
    P: float = attrs.field(default=50.0, validator=attrs_validator(positive))
    span: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    length: float = attrs.field(default=1.3, validator=attrs_validator(positive))
    omega: float = attrs.field(default=10.0, validator=attrs_validator(positive))
    n_points: int = attrs.field(default=20, validator=attrs_validator(integer, low=2))
    loops: int = attrs.field(default=1, validator=attrs_validator(integer, low=1))

    meanings = {
        "span": "distance between the ends on the spin axis (a length)",
        "omega": "spin rate (radians per unit time)",
        "n_points": "number of Cosserat points along the rope",
        "loops": "which whirling mode: 1 loop, or k loops crossing the axis k - 1 times",
    }

    study_errors = ("midspan_radius", "midspan_tension")
    quantities = ("midspan_radius", "midspan_tension")
    knob_values = (1.0, 2.0)

    def __attrs_post_init__(self):
        if not self.length > self.span:
            raise InputError("length", self.length, f"a rope longer than the span {self.span:g}: a rope no "
                             "longer than the distance between its ends cannot bow out and whirl")
        if self.n_points < 2 * self.loops:
            raise InputError("n_points", self.n_points, f"at least {2 * self.loops} points for {self.loops} loops")

    def _guess(self):
        """``loops`` half sines in the e1-e2 plane, 0.1 % longer than the rope (so it starts in tension)."""
        N, S = self.n_points, self.span
        target = self.length * 1.001
        t = np.linspace(0.0, 1.0, 4001)

        def curve(A):
            x, y = S * t, A * np.sin(self.loops * np.pi * t)
            return x, y, np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])

        A = brentq(lambda A: curve(A)[2][-1] - target, 0.0, 10.0 * self.length) if target > S else 0.0
        x, y, arc = curve(A)
        s = np.linspace(0.0, arc[-1], N + 1)
        guess = np.zeros((N + 1, self.dim))
        guess[:, 0], guess[:, 1] = np.interp(s, arc, x), np.interp(s, arc, y)
        return guess

    def build(self) -> Model:
        N = self.n_points
        X = np.zeros((N + 1, self.dim))
        X[:, 0] = np.linspace(0.0, self.span, N + 1)
        rope = CosseratString(chain_connectivity(N + 1), P=self.P, rho0=self.rho0, alpha=self.alpha,
                              material=self.law(), D=self.length / N)
        return Model(X, [rope], constraints=[Fixed([0, -1])],
                     loads=[RotatingFrame(self.omega, axis=(1.0, 0.0, 0.0) if self.dim == 3 else None)],
                     x0=self._guess(), xi=np.linspace(0.0, self.length, N + 1))

    def solve(self, model=None, callbacks=()):
        # from a shape of the mode asked for, the spin raised in steps (omega^2 is the load
        # factor): Newton at the full spin from the guess lands in another mode at many N
        result = StaticSolver(self.build() if model is None else model, load_steps=4,
                              strategy="mode-guess, spin-up").solve(callbacks)
        found = loops_of(result.x)
        if found != self.loops:
            raise ConvergenceError(f"converged to a {found}-loop equilibrium, not the {self.loops}-loop one asked for "
                                   f"(it is an equilibrium too: loops={found} asks for it)")
        return result

    def summary(self, result) -> dict:
        x, cf = result.x, result.contact_forces[0]
        radius = np.linalg.norm(x[:, 1:], axis=1)
        tension = np.concatenate([np.linalg.norm(cf[:, 0], axis=1), [np.linalg.norm(cf[-1, 1])]])
        xi = np.asarray(result.model.xi)
        mid = self.n_points // 2
        # mid-span is node N/2 for even N, the middle of element (N-1)/2 for odd N: there the
        # element's own tension P g*(a) (eqn 26)
        mid_tension = tension[mid] if self.n_points % 2 == 0 else float(result.model.groups[0].tension(x)[mid])
        return {"midspan_radius": abs(_at(xi, _signed_distance(x), 0.5 * self.length)),
                "midspan_tension": float(mid_tension),
                "max_radius": float(radius.max()), "support_tension": float(tension[0]), "loops": loops_of(x),
                "xi": xi.tolist(), "radius": radius.tolist(), "tension": tension.tolist()}

    def exact(self) -> dict:
        L0, S, w2 = self.length, self.span, self.rho0 * self.omega**2
        law, P = self.law(), self.P
        s = np.linspace(0.0, L0, 201)
        A = max(self._guess()[:, 1].max(), 1e-3)
        H0 = w2 * L0**2 / math.pi**2 * 1.0 + 1e-12

        def ode(s, y, p):
            H = p[0]
            T = np.sqrt(H**2 + y[2] ** 2)
            a = stretch_of_tension(law, T / P)
            return np.vstack([a * H / T, a * y[2] / T, -w2 * y[1]])

        def bc(ya, yb, p):
            return np.array([ya[0], ya[1], yb[0] - S, yb[1]])

        k = self.loops
        y0 = np.vstack([S * s / L0, A * np.sin(k * np.pi * s / L0),
                        H0 * A * k * math.pi / L0 * np.cos(k * np.pi * s / L0)])
        sol = solve_bvp(ode, bc, s, y0, p=[H0], tol=1e-10, max_nodes=100000)
        fine = np.linspace(0.0, L0, 2001)
        r_fine = sol.sol(fine)[1]
        if not sol.success:
            raise ConvergenceError(f"the reference boundary-value solve failed ({sol.message})")
        if loops_of(np.column_stack([fine, r_fine])) != k:
            raise ConvergenceError(f"the reference boundary-value solve found {loops_of(np.column_stack([fine, r_fine]))} "
                                   f"loops, not {k}")
        xi = np.linspace(0.0, L0, self.n_points + 1)
        y = sol.sol(xi)
        H = float(sol.p[0])
        T = np.sqrt(H**2 + y[2] ** 2)
        return {"midspan_radius": float(abs(sol.sol(0.5 * L0)[1])),
                "midspan_tension": float(math.hypot(H, sol.sol(0.5 * L0)[2])),
                "max_radius": float(np.abs(r_fine).max()), "support_tension": float(math.hypot(H, sol.sol(0.0)[2])),
                "loops": k, "xi": xi.tolist(), "radius": np.abs(y[1]).tolist(), "tension": T.tolist()}

    def errors(self, summary, exact, reduced=None) -> dict:
        """Relative errors; the mid-span radius relative to the largest (it vanishes for an even
        number of loops)."""
        scale = {"midspan_radius": exact["max_radius"]}
        return {k: abs(summary[k] - exact[k]) / abs(scale.get(k, exact[k]))
                for k in ("midspan_radius", "midspan_tension", "max_radius", "support_tension")}


def loops_of(x) -> int:
    """The number of loops of a whirling shape: one more than the sign changes, along the
    rope, of the distance from the spin axis ``e1`` signed by the side of the plane through
    the axis and the farthest point (points within 1e-6 of the largest distance are left
    out, so the ends and the crossings do not count)."""
    signed = _signed_distance(x)
    if not np.any(signed):
        return 0
    signs = np.sign(signed[np.abs(signed) > 1e-6 * np.abs(signed).max()])
    return int(np.count_nonzero(np.diff(signs))) + 1


def _signed_distance(x):
    """The distance of each point from the axis ``e1``, signed by the side of the plane through
    the axis and the farthest point."""
    off = np.asarray(x, dtype=float)[:, 1:]
    far = off[np.argmax(np.linalg.norm(off, axis=1))]
    return off @ (far / np.linalg.norm(far)) if np.any(far) else np.zeros(len(off))


def _at(xi, values, s):
    """``values`` at ``s`` by the cubic through the four nodes nearest to it (the node's own
    value where ``s`` is a node): an interpolation error below the discretisation's."""
    near = np.sort(np.argsort(np.abs(xi - s))[:4])
    exact_node = np.flatnonzero(np.isclose(xi, s, rtol=0.0, atol=1e-12 * max(abs(s), 1.0)))
    if exact_node.size:
        return float(values[exact_node[0]])
    return float(np.polyval(np.polyfit(xi[near] - s, values[near], len(near) - 1), 0.0))
