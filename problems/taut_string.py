"""A pre-stretched straight string fixed at both ends: vibration modes and waves.

Reference length ``length`` (L0) stretched to ``stretch0 * L0`` between the supports, with
tension ``T0 = P g*(a0)``. Exact small-amplitude frequencies:
transverse ``omega_n = (n pi / L0) sqrt(T0 / (rho0 a0))`` and longitudinal
``omega_n = (n pi / L0) sqrt(P g*'(a0) / rho0)``. A dynamic run starts from the first
mode's shape (``mode``, amplitude ``amplitude``) at rest: ``u(t) = A cos(omega_1 t)``.
"""
from __future__ import annotations

import math

import attrs
import numpy as np

from ..elements.cosserat_string import CosseratString
from ..framework import Fixed, Model, chain_connectivity
from ..framework.core.errors import InputError
from ..framework.meta.modal import modes
from ..framework.core.validation import attrs_validator, integer, one_of, positive, real
from ..framework.meta.problem import Refinable, Studyable
from ..framework.solvers import integrator_class

from .base import DynamicStringProblem, material_field


@attrs.frozen
class TautString(DynamicStringProblem, Refinable, Studyable):
    """Pre-stretched string between fixed supports: modes, and a first-mode vibration in time."""

    name = "taut-string"
    description = "pre-stretched string between fixed supports: natural frequencies and vibration"
    #: The unit of each result key (any consistent units: the dimension).
    units = {"t": "time", "midpoint_displacement": "length", "frequencies": "rad/time",
             "first_frequency": "rad/time", "total_energy": "force*length"}

    material: object = material_field("linear")
    n_points: int = attrs.field(default=16, validator=attrs_validator(integer, low=2))
    stretch0: float = attrs.field(default=1.2, validator=attrs_validator(positive))
    mode: str = attrs.field(default="transverse", validator=attrs_validator(one_of, options=("transverse", "longitudinal")))
    shape: str = attrs.field(default="mode1", validator=attrs_validator(one_of, options=("mode1", "pluck")))
    pluck_at: float = attrs.field(default=0.3, validator=attrs_validator(real, low=0.0, high=1.0))
    amplitude: float = attrs.field(default=1e-3, validator=attrs_validator(real))
    t_end: float = attrs.field(default=2.0, validator=attrs_validator(positive))

    meanings = {
        "n_points": "number of Cosserat points between the supports",
        "stretch0": "pre-stretch: the supports are stretch0 * length apart",
        "mode": "transverse or longitudinal vibration",
        "shape": "start shape: mode1 (the first mode's shape) or pluck (a triangle)",
        "pluck_at": "where the pluck is, as a fraction of the length (shape=pluck)",
        "amplitude": "amplitude of the start shape (a length)",
    }

    quantities = ("midpoint_displacement", "first_frequency")
    knob_values = (1.0, 2.0)
    study_errors = ("first_frequency", "max_frequency")

    def nominal_order(self) -> float:
        """Frequencies converge at order 4 for alpha = 2, order 2 otherwise."""
        return 4.0 if self.alpha == 2.0 else 2.0

    def __attrs_post_init__(self):
        if self.shape == "pluck" and not 0.0 < self.pluck_at < 1.0:
            raise InputError("pluck_at", self.pluck_at, "a fraction of the length strictly between 0 and 1")
        if self.law()(np.array([self.stretch0]))[0] <= 0:
            raise InputError("stretch0", self.stretch0, "a stretch at which the string is in tension")

    @property
    def tension0(self) -> float:
        return float(self.P * self.law()(np.array([self.stretch0]))[0])

    def exact_frequencies(self, n, mode=None) -> np.ndarray:
        """``omega_n`` of the continuum for ``n = 1, 2, ...``."""
        n = np.atleast_1d(np.asarray(n, dtype=float))
        law, a0 = self.law(), self.stretch0
        if (mode or self.mode) == "transverse":
            c = math.sqrt(self.tension0 / (self.rho0 * a0))
        else:
            c = math.sqrt(self.P * law.response(np.array([a0]))[1][0] / self.rho0)
        return n * math.pi / self.length * c

    def _profile(self, s):
        """Initial displacement at the fractions ``s`` of the length: the first mode, or a
        triangle of height ``amplitude`` peaked at ``pluck_at`` (a plucked string)."""
        if self.shape == "pluck":
            p = self.pluck_at
            return self.amplitude * np.where(s <= p, s / p, (1.0 - s) / (1.0 - p))
        return self.amplitude * np.sin(np.pi * s)

    def _shape(self):
        N = self.n_points
        u = np.zeros((N + 1, self.dim))
        u[:, 0 if self.mode == "longitudinal" else 1] = self._profile(np.linspace(0.0, 1.0, N + 1))
        return u

    def modal_series(self, s, t, terms=400):
        """The continuum's small-amplitude answer from rest: ``sum_n b_n sin(n pi s) cos(omega_n t)``
        (d'Alembert's standing-wave form), ``b_n`` from the initial profile."""
        n = np.arange(1, terms + 1)
        if self.shape == "pluck":
            p = self.pluck_at
            b = 2.0 * self.amplitude * np.sin(n * np.pi * p) / (n**2 * np.pi**2 * p * (1.0 - p))
        else:
            b = np.where(n == 1, self.amplitude, 0.0)
        omega = self.exact_frequencies(n)
        s, t = np.atleast_1d(s), np.atleast_1d(t)
        return np.einsum("n,sn,tn->ts", b, np.sin(np.pi * np.outer(s, n)), np.cos(np.outer(t, omega)))

    def build(self) -> Model:
        N = self.n_points
        X = np.zeros((N + 1, self.dim))
        X[:, 0] = np.linspace(0.0, self.stretch0 * self.length, N + 1)
        string = CosseratString(chain_connectivity(N + 1), P=self.P, rho0=self.rho0, alpha=self.alpha,
                                material=self.law(), D=self.length / N)
        return Model(X, [string], constraints=[Fixed([0, -1])], x0=X + self._shape(),
                     xi=np.linspace(0.0, self.length, N + 1))

    def frequencies(self, k=4, mode=None, model=None):
        """The Cosserat model's ``k`` lowest frequencies of one family (transverse or longitudinal),
        about the reference state of ``model`` (built if not given). The lowest modes of both
        families are searched, more of them until ``k`` of the family are found (fewer only
        where the model has fewer: N - 1 per family and direction)."""
        model = self.build() if model is None else model
        longitudinal = (mode or self.mode) == "longitudinal"
        count = min(3 * k + 2, model.n_free - 1)
        while True:
            omega, shapes = modes(model, model.X, k=count)
            out = []
            for w, sh in zip(omega, shapes):
                axial = np.abs(sh[:, 0]).max() > 0.5 * np.abs(sh).max()
                if axial == longitudinal and not (out and abs(w - out[-1]) <= 1e-8 * w):  # 3-D: transverse pairs
                    out.append(w)
            if len(out) >= k or count >= model.n_free - 1:
                return np.asarray(out[:k])
            count = min(2 * count, model.n_free - 1)

    def time_step(self, model=None):
        if self.dt is not None:
            return self.dt
        if integrator_class(self.integrator)[0].explicit:
            return None
        return 2.0 * math.pi / self.exact_frequencies(1)[0] / 200.0

    def summary(self, result) -> dict:
        axis = 0 if self.mode == "longitudinal" else 1
        mid = self.n_points // 2
        return {"t": result.t.tolist(),
                "midpoint_displacement": (result.x[:, mid, axis] - result.model.X[mid, axis]).tolist(),
                "frequencies": (freq := self.frequencies(model=result.model)).tolist(),
                "first_frequency": float(freq[0]),
                "total_energy": result.total_energy.tolist()}

    def references(self, result):
        return self.exact(t=result.t), None

    def exact(self, t=None) -> dict:
        t = np.asarray([] if t is None else t, dtype=float)
        mid = self.n_points // 2
        omega = self.exact_frequencies(np.arange(1, 5))
        u = self.modal_series(mid / self.n_points, t)[:, 0] if t.size else np.zeros(0)
        return {"t": t.tolist(), "midpoint_displacement": u.tolist(), "frequencies": omega.tolist()}

    def errors(self, summary, exact, reduced=None) -> dict:
        f = np.asarray(summary["frequencies"])
        fe = np.asarray(exact["frequencies"][: len(f)])
        return {"first_frequency": float(abs(f[0] - fe[0]) / fe[0]),
                "max_frequency": float(np.max(np.abs(f - fe) / fe))}
