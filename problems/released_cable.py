"""A cable in its static equilibrium released under a new load: it sways about the new equilibrium.

The cable of :mod:`~cosserat_strings.problems.catenary` (supports at equal height ``span``
apart) hangs at rest in its equilibrium under ``start_gravity``; from ``t = 0`` it carries
``gravity`` instead and moves. ``start=static`` (the default) makes the first state that
static solve; the motion is integrated by the generic implicit solver on the same model.

Checked against the elastic catenary (Irvine; :func:`~cosserat_strings.problems.catenary.catenary_exact`)
at both loads: the first state's sag is the catenary's under ``start_gravity``, and the sag
averaged over the run is, to second order in the sway, the catenary's under ``gravity``; the
total energy (strain, kinetic and the weight's potential) is conserved.
"""
from __future__ import annotations

import attrs
import numpy as np

from ..framework.core.validation import attrs_validator, integer, one_of, positive
from .base import DynamicStringProblem, dt_field, material_field
from .catenary import Catenary


@attrs.frozen
class ReleasedCable(DynamicStringProblem):
    """A hanging cable released from its static equilibrium under a new load."""

    name = "released-cable"
    description = "cable released from its static equilibrium under a new load (sways about the new one)"
    #: The unit of each result key (any consistent units: the dimension).
    units = {"t": "time", "sag": "length", "initial_sag": "length", "mean_sag": "length",
             "total_energy": "force*length"}

    span: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    length: float = attrs.field(default=1.2, validator=attrs_validator(positive))
    P: float = attrs.field(default=100.0, validator=attrs_validator(positive))
    gravity: float = attrs.field(default=9.81, validator=attrs_validator(positive))
    start_gravity: float = attrs.field(default=8.829, validator=attrs_validator(positive))
    material: object = material_field("linear")
    n_points: int = attrs.field(default=20, validator=attrs_validator(integer, low=2))
    dt: float | None = dt_field(2e-3)
    t_end: float = attrs.field(default=10.0, validator=attrs_validator(positive))
    start: str = attrs.field(default="static", validator=attrs_validator(one_of, options=("given", "static")))

    meanings = {
        "span": "horizontal distance between the supports (a length)",
        "gravity": "gravitational acceleration from t = 0 (the new load)",
        "start_gravity": "gravitational acceleration of the static equilibrium the cable starts in",
        "n_points": "number of Cosserat points between the supports",
        "start": "static (the equilibrium under start_gravity, at rest) or given (the straight line)",
    }

    def _catenary(self, gravity) -> Catenary:
        return Catenary(span=self.span, length=self.length, P=self.P, gravity=gravity, n_points=self.n_points,
                        rho0=self.rho0, alpha=self.alpha, material=self.material, dim=self.dim)

    def build(self):
        return self._catenary(self.gravity).build()

    def static_start(self, model):
        """The catenary's equilibrium under ``start_gravity`` (its own strategies), at rest."""
        x = self._catenary(self.start_gravity).solve().x
        return model.with_state(x0=x, v0=np.zeros_like(x))

    def summary(self, result) -> dict:
        z = result.x[:, :, -1]
        sag = -z.min(axis=1)
        E = result.total_energy
        return {"t": result.t.tolist(), "sag": sag.tolist(), "initial_sag": float(sag[0]),
                "mean_sag": float(np.trapezoid(sag, result.t) / (result.t[-1] - result.t[0])),
                "total_energy": E.tolist()}

    def references(self, result):
        return self.exact(), None

    def exact(self) -> dict:
        """The catenary's sag under each load (Irvine)."""
        return {"initial_sag": self._catenary(self.start_gravity).exact()["sag"],
                "mean_sag": self._catenary(self.gravity).exact()["sag"]}

    def errors(self, summary, exact, reduced=None) -> dict:
        E = np.asarray(summary["total_energy"])
        return {"initial_sag": abs(summary["initial_sag"] - exact["initial_sag"]) / exact["initial_sag"],
                "mean_sag": abs(summary["mean_sag"] - exact["mean_sag"]) / exact["mean_sag"],
                "energy_drift": float(np.ptp(E) / np.abs(E).max())}
