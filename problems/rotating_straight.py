"""The paper's second example: a straight string spinning about one fixed end (Appendix C).

The end ``xi = 0`` is fixed at the origin, the end ``xi = L`` is free, and the string
spins at ``omega`` about ``e3`` with ``gamma^2 = rho0 omega^2 L^2 / P`` (eqn 40). In
the co-rotating frame the steady state is static; the generic Newton solver finds
it from the 3-D equations with the centrifugal load of the alpha mass matrix.
"""
from __future__ import annotations

import math
from typing import ClassVar

import attrs
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import beta as beta_fn
from scipy.special import betainc, betaincinv

from ..elements.cosserat_string import CosseratString
from ..framework import Fixed, Model, RotatingFrame, StaticSolver, chain_connectivity
from ..framework.core.errors import ConvergenceError, InputError
from ..framework.solvers import NewtonOptions
from ..framework.core.validation import attrs_validator, integer, real
from ..framework.meta.problem import Graded, Refinable, Studyable
from ..materials.laws import Quadratic

from .base import StringProblem


# -- exact solution, route 1: shooting on the two-point boundary-value problem ----------------
def _free_stretch(law) -> float:
    """The stretch at which the law carries no tension (the free-end condition g*(a(L)) = 0)."""
    if abs(float(law(np.array([1.0]))[0])) < 1e-14:
        return 1.0
    try:
        return brentq(lambda a: float(law(np.array([a]))[0]), 1e-3, 1e3, xtol=1e-15)
    except ValueError:
        raise InputError("material", law, "a law with g*(a) = 0 for some stretch in (0.001, 1000)") from None


def exact_by_shooting(gamma: float, law=Quadratic(), s=None, rtol=1e-13):
    """Exact solution by shooting on ``a(0)``: ``r' = a``, ``g*'(a) a' = -gamma^2 r`` (lengths in L).

    Valid for any law with ``g*' > 0``. Returns the root stretch ``a0`` and, at the
    points ``s = xi / L`` (default none), the radius ``r/L`` and stretch ``a``.
    """
    s = np.atleast_1d(np.asarray([] if s is None else s, dtype=float))
    a_free = _free_stretch(law)
    if gamma == 0.0:
        return a_free, a_free * s, np.full_like(s, a_free)

    def rhs(_, y):
        return [y[1], -gamma**2 * y[0] / law.response(np.array([y[1]]))[1][0]]

    def folded(_, y):
        return y[1] - 0.5 * a_free
    folded.terminal = True

    def miss(a0):
        sol = solve_ivp(rhs, (0.0, 1.0), [0.0, a0], method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                        events=folded)
        return sol.y[1, -1] - a_free

    lo, hi = a_free, 1.25 * a_free
    while miss(hi) < 0:
        lo, hi = hi, 1.25 * hi
        if hi > 1e9 * a_free:
            raise ConvergenceError(f"no steady state at gamma = {gamma:g}: the law is too soft for this spin "
                                   "(the free-end stretch never returns to the unstressed value)")
    a0 = brentq(miss, lo, hi, xtol=4 * np.finfo(float).eps * hi, rtol=4 * np.finfo(float).eps, maxiter=500)
    if s.size == 0:
        return a0, s, s
    order = np.argsort(s)
    sol = solve_ivp(rhs, (0.0, max(1.0, s.max())), [0.0, a0], method="DOP853", rtol=rtol,
                    atol=rtol * 1e-2, t_eval=s[order], dense_output=False)
    r, a = np.empty_like(s), np.empty_like(s)
    r[order], a[order] = sol.y[0], sol.y[1]
    return a0, r, a


# -- exact solution, route 2: quadrature of (C7) for the law (A10) ------------------------------
_B = beta_fn(2.0 / 3.0, 0.5)


def exact_by_quadrature(gamma: float, s=None):
    """Exact solution of Appendix C for ``g* = (a^2 - 1)/2`` by (C7), in closed form.

    ``int_{eta(L)}^{eta(xi)} sin^{1/3} = sqrt(3 / (2 a0)) gamma (1 - xi/L)`` with
    ``int_0^eta sin^{1/3} = B/2 I(sin^2 eta; 2/3, 1/2)`` (regularised incomplete beta
    function), ``a = a0 sin^{2/3} eta``, and from the first integral of the ODE
    ``r = L sqrt(2/3) / gamma sqrt(a0^3 - a^3)``. Returns ``a0``, ``r/L``, ``a``.
    """
    s = np.atleast_1d(np.asarray([] if s is None else s, dtype=float))
    if gamma == 0.0:
        return 1.0, s.copy(), np.ones_like(s)

    def c7_at_root(u):  # u = ln a0; eqn (C7) at xi = 0, written to avoid cancellation near a0 = 1
        return 0.5 * _B * betainc(0.5, 2.0 / 3.0, -math.expm1(-3.0 * u)) - math.sqrt(1.5 * math.exp(-u)) * gamma

    hi = 1.0
    while c7_at_root(hi) < 0:
        hi *= 2.0
    u = brentq(c7_at_root, 1e-300, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=1000)
    a0 = math.exp(u)
    c = math.sqrt(1.5 / a0) * gamma
    cos2 = betaincinv(0.5, 2.0 / 3.0, np.clip(2.0 * c / _B * s, 0.0, 1.0))
    sin2 = betaincinv(2.0 / 3.0, 0.5, np.clip(betainc(2.0 / 3.0, 0.5, a0**-3.0) + 2.0 * c / _B * (1.0 - s), 0, 1))
    sin2 = np.where(sin2 < 0.5, sin2, 1.0 - cos2)
    cos2 = np.where(sin2 < 0.5, 1.0 - sin2, cos2)
    a = a0 * np.cbrt(sin2)
    r = math.sqrt(2.0 / 3.0) / gamma * a0**1.5 * np.sqrt(cos2)
    return a0, r, a


def _mesh_fractions(mesh):
    """``mesh`` as increasing node positions in [0, 1] (None passes); InputError otherwise."""
    if mesh is None:
        return None
    try:
        m = np.asarray(mesh, dtype=float) if np.ndim(mesh) == 1 else None
    except (TypeError, ValueError):
        m = None
    if m is None or m.size < 2 or m[0] != 0.0 or m[-1] != 1.0 or np.any(np.diff(m) <= 0):
        raise InputError("mesh", mesh, "None, or increasing node positions as fractions of the length, from 0 to 1")
    return m


@attrs.frozen
class RotatingStraight(StringProblem, Refinable, Graded, Studyable):
    """Straight string spinning about a fixed end (paper, Appendix C): static in the co-rotating frame."""

    name = "rotating-straight"
    description = "straight string spinning about a fixed end (Appendix C); static, co-rotating frame"
    #: The unit of each result key (any consistent units: the dimension).
    units = {"tip_displacement": "length", "root_tension": "force", "xi": "length", "displacement": "length",
             "tension": "force", "stretch": "1"}

    n_points: int = attrs.field(default=10, validator=attrs_validator(integer, low=1))
    gamma: float = attrs.field(default=10.0, validator=attrs_validator(real, low=0.0))
    load_steps: int = attrs.field(default=0, validator=attrs_validator(integer, low=0))
    mesh: tuple | None = attrs.field(default=None, validator=lambda i, a, v: _mesh_fractions(v))
    grading: float = attrs.field(default=0.0, validator=attrs_validator(real, low=0.0, high=20.0))

    meanings = {
        "n_points": "number of Cosserat points from the fixed to the free end",
        "gamma": "spin parameter gamma = omega L sqrt(rho0 / P) (eqn 40)",
        "load_steps": "load steps in gamma^2 (0: adaptive, from the full load)",
        "mesh": "node positions in [0, 1] along the string (a tuple), or None for a uniform or graded mesh",
        "grading": "mesh grading towards the fixed end (0: uniform)",
    }

    study_errors = ("tip_displacement", "root_tension")
    quantities = ("tip_displacement", "root_tension")
    knob_values = (1.0, 1.5, 2.0)

    def __attrs_post_init__(self):
        if self.mesh is not None:
            m = _mesh_fractions(self.mesh)
            object.__setattr__(self, "mesh", tuple(float(v) for v in m))
            object.__setattr__(self, "n_points", len(m) - 1)

    def indicator(self, result) -> np.ndarray:
        """Per element: the stretch jump to its neighbours, large in the free-end layer."""
        a = np.asarray(result.model.groups[0].stretch(result.x))
        jump = np.abs(np.diff(a))
        out = np.zeros_like(a)
        out[:-1] += jump
        out[1:] += jump
        return out

    def node_fractions(self) -> np.ndarray:
        """Reference node positions as fractions of the length: ``mesh`` if given, else
        ``(1 - exp(-g s)) / (1 - exp(-g))`` on a uniform ``s`` (g = ``grading``; 0 is uniform),
        finer towards the free end, where the stretch layer is; doubling N nests the meshes."""
        if self.mesh is not None:
            return np.asarray(self.mesh)
        s = np.linspace(0.0, 1.0, self.n_points + 1)
        g = self.grading
        return s if g == 0.0 else -np.expm1(-g * s) / -math.expm1(-g)

    def with_grading(self, grading: float):
        """The exponential mesh family at ``grading`` (an explicit ``mesh`` is dropped)."""
        return self.with_settings(mesh=None, grading=grading)

    def study_methods(self) -> dict:
        return {f"alpha={a:g}": {"alpha": a} for a in (0.0, 1.0, 1.5, 2.0, 3.0)}

    def study_refinements(self) -> list:
        return [{"n_points": n} for n in (1, 2, 4, 8, 16, 32, 64, 128)]

    #: The most load steps the default stepping takes (gamma <= 200); ``load_steps`` overrides it.
    MAX_LOAD_STEPS: ClassVar[int] = 20_000

    @property
    def omega(self) -> float:
        """Spin rate from eqn (40)."""
        return self.gamma * math.sqrt(self.P / (self.rho0 * self.length**2))

    def build(self) -> Model:
        N = self.n_points
        X = np.zeros((N + 1, self.dim))
        X[:, 0] = self.length * self.node_fractions()  # eqn (23) when uniform
        string = CosseratString(chain_connectivity(N + 1), P=self.P, rho0=self.rho0, alpha=self.alpha,
                                material=self.law())
        # The co-rotating frame's phase: a steady state turned about the axis is one too, so the
        # tangent has that rigid rotation as a null vector (and a factor meets a zero pivot). The
        # free end's coordinate along the spin direction is held at 0 (its reaction vanishes).
        phase = Fixed([N], components=[1])
        return Model(X, [string], constraints=[Fixed([0]), phase], loads=[RotatingFrame(self.omega)])

    def solve(self, model=None, callbacks=()):
        model = self.build() if model is None else model
        # Stepping in omega^2 keeps the first step below the first axial resonance of the
        # unstretched string ((pi/2)^2 in gamma^2), past which Newton may find a folded branch.
        steps = self.load_steps or max(1, math.ceil(self.gamma**2 / 2.0))
        if not self.load_steps and steps > self.MAX_LOAD_STEPS:
            raise InputError("gamma", self.gamma, f"gamma <= {math.sqrt(2.0 * self.MAX_LOAD_STEPS):.0f}: this one takes "
                             f"{steps:.3g} load steps (gamma^2 / 2, each below the first axial resonance, a Newton "
                             "solve each); or set load_steps to take fewer")
        solver = StaticSolver(model, load_steps=steps, newton=NewtonOptions(rtol=1e-12), strategy="load-stepping")
        result = solver.solve(callbacks)
        d = np.diff(result.x, axis=0)
        if np.any(d[:, 0] <= 0):
            raise ConvergenceError("converged to a folded equilibrium (a director points back to the "
                                   "axis); raise load_steps", element=int(np.flatnonzero(d[:, 0] <= 0)[0]))
        return result

    def summary(self, result) -> dict:
        x, cf = result.x, result.contact_forces[0]
        radius = np.linalg.norm(x[:, :2], axis=1)
        tension = np.concatenate([np.linalg.norm(cf[:, 0], axis=1), [np.linalg.norm(cf[-1, 1])]])
        string = result.model.groups[0]
        return {
            "tip_displacement": float(radius[-1] - self.length),
            "root_tension": float(tension[0]),
            "xi": result.model.xi.tolist(),
            "displacement": (radius - result.model.xi).tolist(),
            "tension": tension.tolist(),
            "stretch": string.stretch(x).tolist(),
        }

    def errors(self, summary, exact, reduced=None) -> dict:
        """Relative errors of tip displacement and root tension against Appendix C."""
        if exact is None:
            return {}
        out = {}
        for key in ("tip_displacement", "root_tension"):
            ref = exact[key]
            out[key] = abs(summary[key] - ref) / abs(ref) if ref != 0 else abs(summary[key])
        return out

    def exact(self, xi=None) -> dict:
        """Appendix C by shooting (any law); ``xi`` defaults to the nodes of :meth:`build`."""
        L = self.length
        if xi is None:
            xi = L * self.node_fractions()
        xi = np.asarray(xi, dtype=float)
        law = self.law()
        a0, r, a = exact_by_shooting(self.gamma, law, xi / L)
        tension = self.P * law(a)
        return {
            "tip_displacement": float(L * (exact_by_shooting(self.gamma, law, [1.0])[1][0] - 1.0)),
            "root_tension": float(self.P * law(np.array([a0]))[0]),
            "xi": xi.tolist(),
            "displacement": (L * r - xi).tolist(),
            "tension": tension.tolist(),
            "stretch": a.tolist(),
        }
