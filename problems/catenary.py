"""A string hanging under its weight between two supports at equal height (the elastic catenary).

Exact: Irvine's elastic catenary (*Cable Structures*, 1981) for the linear law, and for any
law by quadrature of ``dx/ds = a H / T``, ``dz/ds = -a (V - w s) / T`` (z up) with
``T(s) = sqrt(H^2 + (V - w s)^2)`` and ``a = g*^-1(T / P)``, in the unstretched
arc length ``s``. Started from the straight line between the supports, a string longer
than the span is compressed there, with no transverse stiffness: the classic start
where Newton fails or finds the inverted arch; ``strategy`` chooses how to get past it.
"""
from __future__ import annotations

import math

import attrs
import numpy as np

from ..elements.cosserat_string import CosseratString
from ..framework import Fixed, Gravity, Model, StaticSolver, chain_connectivity
from ..framework.core.roots import bracketed_root
from ..framework.core.errors import ConvergenceError, InputError, SolverError
from ..framework.solvers import dynamic_relaxation
from ..framework.solvers.static import stiffness_continuation
from ..framework.core.validation import attrs_validator, integer, one_of, positive
from ..framework.meta.problem import Refinable, Studyable

from .base import StringProblem, material_field

_GT, _GW = np.polynomial.legendre.leggauss(160)
STRATEGIES = ("auto", "newton", "load-stepping", "dynamic-relaxation", "tensioned-guess")


def stretch_of_tension(law, tau):
    """Invert ``g*(a) = tau`` (tau = T / P) elementwise for a non-decreasing law: Newton's
    step where it stays inside a bracket ``[lo, hi]`` that holds the root, bisection elsewhere
    (so a law whose slope vanishes or blows up, such as ln a, cannot throw it out); ``inf``
    where no representable stretch carries the tension."""
    tau = np.asarray(tau, dtype=float)
    with np.errstate(all="ignore"):
        lo = np.full(tau.shape, 1e-12)
        hi = np.maximum(1.0 + np.abs(tau), 2.0)
        for _ in range(64):  # widen the bracket until g*(hi) >= tau
            short = law.response(hi)[0] < tau
            if not short.any():
                break
            hi = np.where(short, 2.0 * hi, hi)
        if np.any(law.response(lo)[0] > tau):
            raise ConvergenceError("could not invert the material law g*(a) = T/P: the law stays above the tension")
        beyond = law.response(hi)[0] < tau  # no representable stretch carries it: infinite
        a = np.clip(1.0 + tau, lo, hi)
        for _ in range(200):
            g, dg = law.response(a)
            r = g - tau
            lo, hi = np.where(r < 0, a, lo), np.where(r > 0, a, hi)
            newton = a - r / dg
            a_new = np.where(np.isfinite(newton) & (newton > lo) & (newton < hi), newton, 0.5 * (lo + hi))
            if np.max(np.abs(a_new - a)) <= 1e-15 * np.max(a) or not np.any(r):
                return np.where(beyond, np.inf, a_new)
            a = a_new
    raise ConvergenceError("could not invert the material law g*(a) = T/P")


def catenary_exact(span, length, P, w, law, s=None, linear_closed_form=False):
    """Horizontal tension ``H``, the vertical support reaction ``V = w L0 / 2`` and, at the
    unstretched arc lengths ``s``, positions ``x(s), z(s)`` (z up) and tension ``T(s)``."""
    V = 0.5 * w * length
    s = np.atleast_1d(np.asarray([] if s is None else s, dtype=float))

    def profile(H, upto):
        upto = np.atleast_1d(upto)
        if linear_closed_form:  # Irvine's closed form for T = P (a - 1)
            u = (V - w * upto) / H
            x = H * upto / P + H / w * (np.arcsinh(V / H) - np.arcsinh(u))
            z = -(upto / P * (V - 0.5 * w * upto) + H / w * (np.sqrt(1 + (V / H) ** 2) - np.sqrt(1 + u**2)))
            return x, z
        half = 0.5 * upto[:, None]
        sq = half * (_GT + 1.0)
        T = np.sqrt(H**2 + (V - w * sq) ** 2)
        a = stretch_of_tension(law, T / P)
        with np.errstate(invalid="ignore", over="ignore"):  # an infinite stretch: an infinite reach
            x = (half[:, 0]) * ((a * H / T) @ _GW)
            z = -(half[:, 0]) * ((a * (V - w * sq) / T) @ _GW)  # the string descends from the support
        return x, z

    def miss(log_h):
        return profile(math.exp(log_h), np.array([length]))[0][0] - span

    lo, hi = math.log(w * length * 1e-6), math.log(w * length * 1e6 + P * 10)
    for _ in range(40):  # a law that softens (ln a) cannot carry the largest tensions: come down
        if math.isfinite(miss(hi)) or hi <= lo:
            break
        hi -= math.log(10.0)
    if miss(hi) < 0:
        raise InputError("span", span, "a span the string can reach")
    H = math.exp(bracketed_root(miss, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=400))
    x, z = profile(H, s) if s.size else (s, s)
    T = np.sqrt(H**2 + (V - w * s) ** 2)
    sag = -profile(H, np.array([0.5 * length]))[1][0]
    return {"H": H, "V": V, "sag": sag, "x": x, "z": z, "T": T}


@attrs.frozen
class Catenary(StringProblem, Refinable, Studyable):
    """String hanging between supports at equal height under gravity (Irvine's elastic catenary)."""

    name = "catenary"
    description = "string hanging between two supports under gravity (Irvine); slack-start strategies"
    #: The unit of each result key (any consistent units: the dimension).
    units = {"sag": "length", "horizontal_tension": "force", "support_tension": "force", "tension": "force",
             "x": "length", "z": "length", "xi": "length"}

    span: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    length: float = attrs.field(default=1.2, validator=attrs_validator(positive))
    P: float = attrs.field(default=100.0, validator=attrs_validator(positive))
    gravity: float = attrs.field(default=9.81, validator=attrs_validator(positive))
    material: object = material_field("linear")
    n_points: int = attrs.field(default=20, validator=attrs_validator(integer, low=2))
    strategy: str = attrs.field(default="auto", validator=attrs_validator(one_of, options=STRATEGIES))

    meanings = {
        "span": "horizontal distance between the supports (a length)",
        "gravity": "gravitational acceleration (weight per length w = rho0 gravity)",
        "n_points": "number of Cosserat points (elements)",
        "strategy": "how the static solve gets past the compressed straight start: auto (Newton, then "
                    "kinetic relaxation), newton, load-stepping, dynamic-relaxation, tensioned-guess",
    }

    study_errors = ("sag", "horizontal_tension")
    quantities = ("sag", "horizontal_tension")
    knob_values = (1.0, 2.0)

    @property
    def weight(self) -> float:
        """Weight per unit unstretched length, ``w = rho0 g``."""
        return self.rho0 * self.gravity

    def _straight(self):
        N = self.n_points
        X = np.zeros((N + 1, self.dim))
        X[:, 0] = np.linspace(0.0, self.span, N + 1)
        return X

    def tensioned_guess(self) -> np.ndarray:
        """A parabola through the supports slightly longer than the string (so every element
        starts in tension), its nodes equally spaced in arc length. The stretch is about the
        weight's over the stiffness, ``w L / P``, at most 0.1 %: a stiff cable started at 0.1 %
        would carry a thousand times its equilibrium tension."""
        X = self._straight()
        target = self.length * (1.0 + min(1e-3, 0.5 * self.weight * self.length / self.P))
        if target <= self.span:
            return X
        t = np.linspace(0.0, 1.0, 4001)

        def curve(f):
            x = self.span * t
            z = -4.0 * f * t * (1.0 - t)
            return x, z, np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(z)))])

        f = bracketed_root(lambda f: curve(f)[2][-1] - target, 0.0, 10.0 * self.length)
        x, z, arc = curve(f)
        s = np.linspace(0.0, arc[-1], self.n_points + 1)
        guess = X.copy()
        guess[:, 0] = np.interp(s, arc, x)
        guess[:, -1] = np.interp(s, arc, z)
        return guess

    def build(self) -> Model:
        N = self.n_points
        X = self._straight()
        g = np.zeros(self.dim)
        g[-1] = -self.gravity
        string = CosseratString(chain_connectivity(N + 1), P=self.P, rho0=self.rho0, alpha=self.alpha,
                                material=self.law(), D=self.length / N)
        return Model(X, [string], constraints=[Fixed([0, -1])], loads=[Gravity(g)],
                     xi=np.linspace(0.0, self.length, N + 1))

    def _relax(self, model, callbacks=()):
        omega = math.sqrt(self.gravity / self.length)  # pendulum-like sway of the hanging string
        return dynamic_relaxation(model, dt=0.01 / omega, damping=2.0 * omega, t_max=400.0 / omega,
                                  callbacks=callbacks)

    def solve(self, model=None, callbacks=()):
        """Solve by ``strategy`` on one model; every strategy passes the callbacks on."""
        model = self.build() if model is None else model
        strategy = self.strategy
        if strategy in ("newton", "load-stepping"):
            return StaticSolver(model, load_steps=1 if strategy == "newton" else 20, strategy=strategy).solve(callbacks)
        if strategy == "dynamic-relaxation":
            return self._relax(model, callbacks)
        guess = StaticSolver(model.with_state(x0=self.tensioned_guess()), strategy="tensioned-guess")
        if strategy == "tensioned-guess":
            return guess.solve(callbacks)
        if self.P > StaticSolver.STIFF * self.weight * self.length:  # auto, a stiff cable: continuation in P
            try:
                return self._stiffening(model, callbacks)
            except SolverError:
                pass
        try:  # auto: the tensioned guess, and dynamic relaxation if that fails or is flagged
            result = guess.solve(callbacks)
            if not result.flags:
                return attrs.evolve(result, model=model)
        except SolverError:
            pass
        return self._relax(model, callbacks)

    def _stiffening(self, model, callbacks=()):
        """Continuation in stiffness for a nearly inextensible cable
        (:func:`~cosserat_strings.framework.solvers.static.stiffness_continuation`): solved first
        at ``P = StaticSolver.STIFF w L`` from that cable's tensioned guess, then stiffened tenfold at a time."""
        soft = StaticSolver.STIFF * self.weight * self.length
        res, stages = stiffness_continuation(model, self.with_settings(P=soft).tensioned_guess(), soft / self.P,
                                             callbacks=callbacks)
        if res.flags:
            raise ConvergenceError("stiffness continuation ended on a flagged state: " + "; ".join(res.flags))
        return attrs.evolve(res, strategy=f"stiffness continuation ({stages} stiffnesses)")

    def summary(self, result) -> dict:
        x, cf = result.x, result.contact_forces[0]
        z = x[:, -1]
        tension = np.concatenate([np.linalg.norm(cf[:, 0], axis=1), [np.linalg.norm(cf[-1, 1])]])
        return {
            "sag": float(-z.min()),
            "horizontal_tension": float(abs(cf[0, 0, 0])),
            "support_tension": float(np.linalg.norm(cf[0, 0])),
            "xi": result.model.xi.tolist(),
            "x": x[:, 0].tolist(),
            "z": z.tolist(),
            "tension": tension.tolist(),
        }

    def exact(self) -> dict:
        s = np.linspace(0.0, self.length, self.n_points + 1)
        law = self.law()
        linear = isinstance(self.material, str) and self.material == "linear"
        ex = catenary_exact(self.span, self.length, self.P, self.weight, law, s, linear_closed_form=linear)
        return {"sag": ex["sag"], "horizontal_tension": ex["H"], "support_tension": math.hypot(ex["H"], ex["V"]),
                "xi": s.tolist(), "x": ex["x"].tolist(), "z": ex["z"].tolist(), "tension": ex["T"].tolist()}

    def errors(self, summary, exact, reduced=None) -> dict:
        if exact is None:
            return {}
        return {k: abs(summary[k] - exact[k]) / abs(exact[k]) for k in ("sag", "horizontal_tension",
                                                                        "support_tension")}
