"""The paper's first example: a closed circular string spinning and breathing (Appendix B).

A closed ring of N Cosserat points, started on a circle with stretch ``stretch0``,
stretch rate ``stretch_rate0`` and spin ``spin0``, is integrated in 3-D by the
generic Newmark solver. By symmetry every chord keeps the same stretch ``a``
(chord / D), and the general equations reduce to (35a, b); the continuum answer
is (B2a, b), the same ODE with ``f = 1``.
"""
from __future__ import annotations

import math

import attrs
import numpy as np
from scipy.integrate import solve_ivp

from ..elements.cosserat_string import CosseratString
from ..framework import Model, chain_connectivity
from ..framework.core.errors import InputError, SolverError
from ..framework.core.validation import attrs_validator, integer, one_of, positive, real
from ..framework.meta.problem import Refinable, Studyable
from ..framework.services.results import Counters, LazyStates, State, Trajectory
from ..framework.solvers import critical_time_step, integrator_class
from .base import DynamicStringProblem


def f_factor(N, alpha):
    """``f(beta_N, alpha)`` of eqn (31b), ``beta_N = 2 pi / N``."""
    b = 2.0 * np.pi / np.asarray(N, dtype=float)
    return 6.0 / ((3.0 + alpha) + (3.0 - alpha) * np.cos(b)) * (np.sin(b / 2) / (b / 2)) ** 2


def h_factor(N, alpha):
    """``h(beta_N, alpha)`` of eqn (33): the ratio of Cosserat to exact contact force."""
    b = 2.0 * np.pi / np.asarray(N, dtype=float)
    return 6.0 * np.cos(b / 2) / ((3.0 + alpha) + (3.0 - alpha) * np.cos(b))


def breathing_ode(t, law, omega0_sq, stretch0, stretch_rate0, spin0, f=1.0, rtol=1e-12):
    """Integrate ``a'' - b3^2/a^3 + omega0^2 f g*(a) = 0``, ``theta' = b3/a^2`` (eqns 35, B2).

    ``omega0^2 = 4 pi^2 P / (rho0 L^2)``; ``f = 1`` is the exact (B2a), ``f(beta_N, alpha)``
    the N-point reduced model (35a). Returns ``a(t)`` and ``theta(t)``, with ``theta(0) = 0``.
    """
    t = np.asarray(t, dtype=float)
    b3 = stretch0**2 * spin0  # eqn (35b) at t = 0

    def rhs(_, y):
        a = y[0]
        return [y[1], b3**2 / a**3 - omega0_sq * f * law(np.array([a]))[0], b3 / a**2]

    sol = solve_ivp(rhs, (0.0, float(t.max())), [stretch0, stretch_rate0, 0.0], method="DOP853",
                    rtol=rtol, atol=rtol * 1e-2, t_eval=t)
    if not sol.success:
        raise RuntimeError(f"reference ODE failed: {sol.message}")
    return sol.y[0], sol.y[2]


@attrs.frozen
class RotatingCircle(DynamicStringProblem, Refinable, Studyable):
    """Closed circular string spinning and breathing (paper, Appendix B): 3-D Newmark dynamics."""

    name = "rotating-circle"
    description = "closed ring spinning and breathing (Appendix B); 3-D Newmark dynamics"
    #: The unit of each result key (any consistent units: the dimension).
    units = {"t": "time", "stretch": "1", "stretch_spread": "1", "angle": "rad",
             "angular_momentum": "mass*length^2/time", "strain_energy": "force*length",
             "kinetic_energy": "force*length"}

    n_points: int = attrs.field(default=8, validator=attrs_validator(integer, low=3))
    stretch0: float = attrs.field(default=1.5, validator=attrs_validator(positive))
    stretch_rate0: float = attrs.field(default=0.0, validator=attrs_validator(real))
    spin0: float = attrs.field(default=3.0, validator=attrs_validator(real))

    representation: str = attrs.field(default="full", validator=attrs_validator(one_of, options=("full", "reduced")))

    meanings = {
        "n_points": "number of Cosserat points around the ring",
        "stretch0": "initial stretch of every chord",
        "stretch_rate0": "initial rate of the stretch",
        "spin0": "initial spin (angular velocity about the axis)",
        "representation": "full (the generic 3-D equations) or reduced (the symmetry-reduced ODE 35a, b)",
    }

    study_errors = ("stretch_vs_exact",)
    quantities = ("stretch",)
    knob_values = (1.0, 2.0)

    def difference(self, a, b) -> float:
        """Point by point, as :meth:`errors` measures: ``max |a / b - 1|``."""
        return float(np.max(np.abs(np.asarray(a) / np.asarray(b) - 1.0)))

    def nominal_order(self) -> float:
        """Order in N of the breathing error: ``f = 1 + (2 - alpha) beta^2/12 + O(beta^4)``
        (the expansion of eqn 31b), so alpha = 2 is fourth order."""
        return 4.0 if self.alpha == 2.0 else 2.0

    def stability_variants(self) -> dict:
        return {f"alpha={a:g}": {"alpha": a} for a in (0.5, 1.0, 2.0, 3.0)}

    def large_amplitude(self, level: float):
        """The ring breathing between stretch ``level`` and its turning point, spinning at ``level``."""
        return self.with_settings(stretch0=level, spin0=level, alpha=1.0)

    def study_methods(self) -> dict:
        """Work-precision sweep: implicit Newmark (and HHT) for alpha = 1, 2, 3, the classical
        lumped-mass (alpha = 3) central difference, and the higher-order explicit compositions
        with alpha = 2 (fourth order in N, so that the time order can keep up)."""
        methods = {f"{i}, alpha={a:g}": {"integrator": i, "alpha": a}
                   for i in ("average-acceleration", "hht-alpha") for a in (1.0, 2.0, 3.0)}
        methods["central-difference, alpha=3 (lumped)"] = {"integrator": "central-difference", "alpha": 3.0}
        for i in ("yoshida-4", "suzuki-4", "blanes-moan-4", "yoshida-6"):
            methods[f"{i}, alpha=2"] = {"integrator": i, "alpha": 2.0}
        return methods

    def study_refinements(self) -> list:
        return [{"n_points": n, "dt": dt} for n in (4, 8, 16, 32) for dt in (4e-3, 2e-3, 1e-3, 5e-4)]

    def __attrs_post_init__(self):
        if self.alpha == 0 and self.n_points % 2 == 0:
            raise InputError("alpha", self.alpha,
                             f"alpha > 0, or an odd n_points: with alpha = 0 the zig-zag mode of a ring of "
                             f"{self.n_points} points has no inertia and the mass matrix is singular")
        if self.dt is not None and self.dt > self.t_end:
            raise InputError("dt", self.dt, f"a step no longer than t_end = {self.t_end:g}")

    def time_step(self, model=None) -> float:
        """``dt``, or its default: 1e-3 for implicit integrators, 0.9 of its own critical step
        for an explicit one."""
        if self.dt is not None:
            return self.dt
        cls = integrator_class(self.integrator)[0]
        if cls.explicit:
            return 0.9 * cls.stability_factor * critical_time_step(self.build() if model is None else model)
        return 1e-3

    @property
    def omega0_sq(self) -> float:
        """``4 pi^2 P / (rho0 L^2)``, the coefficient of g* in (35a) and (B2a)."""
        return 4.0 * math.pi**2 * self.P / (self.rho0 * self.length**2)

    def build(self) -> Model:
        N, D = self.n_points, self.length / self.n_points
        beta = 2.0 * math.pi / N
        chord_to_radius = 1.0 / (2.0 * math.sin(beta / 2.0))  # eqn (29a)
        phi = beta * np.arange(N)
        er = np.zeros((N, self.dim))
        er[:, 0], er[:, 1] = np.cos(phi), np.sin(phi)
        et = np.zeros((N, self.dim))
        et[:, 0], et[:, 1] = -np.sin(phi), np.cos(phi)
        X = D * chord_to_radius * er  # stress-free circle: every chord has length D
        r0 = self.stretch0 * D * chord_to_radius
        x0 = r0 * er
        v0 = self.stretch_rate0 * D * chord_to_radius * er + r0 * self.spin0 * et
        ring = CosseratString(chain_connectivity(N, closed=True), P=self.P, rho0=self.rho0,
                              alpha=self.alpha, material=self.law(), D=D)
        return Model(X, [ring], x0=x0, v0=v0, xi=D * np.arange(N))

    def solve(self, model=None, callbacks=()):
        """The generic run, or with ``representation="reduced"`` the symmetry-reduced model:
        (35a, b) for a(t) and theta(t). Its nodes (on the circle, eqn 28) are placed only where
        they are read (:class:`LazyStates`), and its energies and momenta follow from the
        symmetry: every element alike, ``(M v)_I = mu v_I``. The model's own assembler
        evaluates them on the full states of the first and last records as a check."""
        if self.representation == "full":
            return super().solve(model, callbacks)
        import time as _time

        model = self.build() if model is None else model
        start = _time.perf_counter()
        t = self.record_times()
        f = float(f_factor(self.n_points, self.alpha))
        b3 = self.stretch0**2 * self.spin0
        law = self.law()

        def a_ddot(a):
            return b3**2 / a**3 - self.omega0_sq * f * law(np.asarray(a, dtype=float))[0]

        sol = solve_ivp(lambda _, y: [y[1], a_ddot(y[0:1])[0], b3 / y[0] ** 2], (0.0, float(t[-1])),
                        [self.stretch0, self.stretch_rate0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t)
        if not sol.success:
            raise SolverError(f"the reduced ODE (35a) failed: {sol.message}", time=float(sol.t[-1]))
        a, a_dot, theta = sol.y
        N, D = self.n_points, self.length / self.n_points
        c = D / (2.0 * math.sin(math.pi / N))  # radius per unit stretch, eqn (29a)
        r, r_dot, theta_dot = c * a, c * a_dot, b3 / a**2
        radial = c * a_ddot(a) - r * theta_dot**2  # the tangential acceleration vanishes (35b)
        dim = self.dim

        def placed(coef_r, coef_t):
            def make(records, nodes):
                phi = theta[records, None] + 2.0 * math.pi * nodes[None, :] / N
                out = np.zeros((len(records), len(nodes), dim))
                cr, ct = coef_r[records, None], coef_t[records, None]
                out[..., 0] = cr * np.cos(phi) - ct * np.sin(phi)
                out[..., 1] = cr * np.sin(phi) + ct * np.cos(phi)
                return out
            return LazyStates(make, (len(t), N, dim))

        zero = np.zeros_like(a)
        x, v, acc = placed(r, zero), placed(r_dot, r * theta_dot), placed(radial, zero)
        ring = model.groups[0]
        m, alpha, beta = float(ring.m[0]), float(ring.alpha[0]), 2.0 * math.pi / N
        mu = m / 6.0 * ((3.0 + alpha) + (3.0 - alpha) * math.cos(beta))  # (M v)_I = mu v_I
        angular = np.zeros((len(t), 3))
        angular[:, 2] = N * mu * r**2 * theta_dot
        diag = {"strain_energy": N * float(ring.D[0] * ring.P[0]) * law.energy(a),
                "kinetic_energy": 0.5 * N * mu * (r_dot**2 + (r * theta_dot) ** 2),
                "potential_energy": np.zeros(len(t)),  # no loads
                "linear_momentum": np.zeros((len(t), dim)), "angular_momentum": angular}
        ends = [0, len(t) - 1]
        check = model.assembler().diagnostics(x[ends], v[ends])
        speed = np.hypot(r_dot, r * theta_dot)[ends]
        for key, value in diag.items():
            scale = N * mu * speed.max() if key == "linear_momentum" else np.abs(value[ends]).max()
            if not np.allclose(check[key], value[ends], rtol=1e-9, atol=1e-12 * max(float(scale), 1e-300)):
                raise RuntimeError(f"the reduced ring's {key} disagrees with the assembler's: "
                                   f"{value[ends]} against {check[key]}")
        traj = Trajectory(model=model, scheme="reduced (35a, b)", dt=float("nan"), t=t, x=x, v=v, acc=acc,
                          **diag, counters=Counters(n_steps=len(t) - 1, n_fev=int(sol.nfev)),
                          wall_time_s=_time.perf_counter() - start)
        for k in range(len(t) if callbacks else 0):
            state = State(x[k], v[k], acc[k], k)
            for cb in callbacks:
                cb(model, float(t[k]), state)
        for cb in callbacks:
            close = getattr(cb, "close", None)
            if close is not None:
                close(model, float(t[-1]), State(x[-1], v[-1], acc[-1], len(t) - 1))
        return traj

    def summary(self, result) -> dict:
        ring = result.model.groups[0]
        stretch = ring.stretch(np.asarray(result.x))
        angle = np.unwrap(np.arctan2(result.x[:, 0, 1], result.x[:, 0, 0]))
        return {
            "t": result.t.tolist(),
            "stretch": stretch.mean(axis=1).tolist(),
            "stretch_spread": float(np.max(stretch.max(axis=1) - stretch.min(axis=1))),
            "angle": angle.tolist(),
            "angular_momentum": result.angular_momentum[:, 2].tolist(),
            "strain_energy": result.strain_energy.tolist(),
            "kinetic_energy": result.kinetic_energy.tolist(),
        }

    def errors(self, summary, exact, reduced) -> dict:
        """Max over t of |a - a_ref| / a_ref against (B2a) and (35a); angular-momentum drift."""
        a = np.asarray(summary["stretch"])
        out = {}
        for key, ref in (("stretch_vs_exact", exact), ("stretch_vs_reduced", reduced)):
            if ref is not None:
                a_ref = np.asarray(ref["stretch"])
                out[key] = float(np.max(np.abs(a - a_ref) / a_ref))
        L = np.asarray(summary["angular_momentum"])
        out["angular_momentum_drift"] = float(np.max(np.abs(L - L[0])) / max(abs(L[0]), 1e-300))
        return out

    def references(self, result):
        """``exact`` and ``reduced`` at the result's own times (adaptive runs choose their own)."""
        return self.exact(t=result.t), self.reduced(t=result.t)

    def _ode(self, f, t):
        t = self.record_times() if t is None else np.asarray(t, dtype=float)
        a, theta = breathing_ode(t, self.law(), self.omega0_sq, self.stretch0, self.stretch_rate0,
                                 self.spin0, f=f)
        return {"t": t.tolist(), "stretch": a.tolist(), "angle": theta.tolist()}

    def exact(self, t=None) -> dict:
        """The continuum answer (B2a, b), integrated tightly (DOP853, rtol 1e-12)."""
        return self._ode(1.0, t)

    def reduced(self, t=None) -> dict:
        """The N-point reduced ODE (35a, b) with ``f(beta_N, alpha)``: a check on the 3-D run."""
        return self._ode(float(f_factor(self.n_points, self.alpha)), t)
