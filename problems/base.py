"""Parameters shared by the string problems, validated at the boundary."""
from __future__ import annotations

import functools

import attrs
import numpy as np

from ..framework.core import registry
from ..framework.core.errors import InputError
from ..framework.core.validation import attrs_validator, boolean, integer, positive, real
from ..framework.meta.planar import planar_axis
from ..framework.meta.problem import Dynamic, Problem
from ..framework.solvers import create_integrator, integrator_class
from ..materials.base import Material
from ..materials.tabulated import Tabulated


def _material(instance, attribute, value):
    if isinstance(value, Material):
        return
    if isinstance(value, str) and value.lower().endswith(".csv"):
        Tabulated.from_csv(value)  # a tabulated law: read now, so that a bad file is bad input
        return
    if not isinstance(value, str) or value not in registry.materials:
        raise InputError(attribute.name, value, "a registered material (" + ", ".join(registry.materials.names())
                         + ") or a CSV file of the tabulated law, with the header 'stretch,force'")


def _integrator(instance, attribute, value):
    integrator_class(value)  # raises InputError naming the valid choices


def material_field(default):
    """A ``material`` field (a registered name or a Material) with another default."""
    return attrs.field(default=default, validator=_material)


def integrator_field(default="average-acceleration"):
    return attrs.field(default=default, validator=_integrator)


def dt_field(default=None):
    """A time step > 0, or None for the problem's default (see ``time_step``)."""
    return attrs.field(default=default, validator=attrs.validators.optional(attrs_validator(positive)))


def _dim(instance, attribute, value):
    integer(attribute.name, value)
    if value not in (2, 3):
        raise InputError(attribute.name, value, "2 or 3")


@attrs.frozen
class StringProblem(Problem):
    """A homogeneous string of reference length ``length`` with ``T = P g*(a)``."""

    alpha: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    length: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    P: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    rho0: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    material: object = attrs.field(default="quadratic", validator=_material)
    dim: int = attrs.field(default=3, validator=_dim)

    #: The accuracy knob of every string problem: director inertia (eqn 16).
    knob = "alpha"

    def planar_variant(self, model=None):
        """``(problem, model, note)``: the same problem in 2-D when the 3-D scene lies in a plane
        (checked on the built model: positions, velocities, supports and loads), else
        ``(self, model, None)``. The 2-D model is accepted only if it is the 3-D one with
        that axis dropped; each model is built once."""
        model = self.build() if model is None else model
        if self.dim != 3:
            return self, model, None
        k = planar_axis(model)
        if k is None:
            return self, model, None
        flat = attrs.evolve(self, dim=2)
        keep = [i for i in range(3) if i != k]
        m2 = flat.build()
        if not (np.array_equal(m2.X, model.X[:, keep]) and np.array_equal(m2.x0, model.x0[:, keep])):
            return self, model, None
        return flat, m2, (f"the scene lies in a plane (no {'xyz'[k]} component anywhere): solved in 2-D; "
                          "set dim=3 to keep it 3-D")

    @functools.cached_property
    def _law(self) -> Material:
        if isinstance(self.material, Material):
            return self.material
        if self.material.lower().endswith(".csv"):
            return Tabulated.from_csv(self.material)
        return registry.materials.get(self.material)()

    def law(self) -> Material:
        """The material instance (``material`` may be a registered name), resolved once."""
        return self._law


@attrs.frozen
class DynamicStringProblem(StringProblem, Dynamic):
    """A string problem integrated in time: the integrator and its options as parameters."""

    integrator: str = integrator_field()
    dt: float | None = dt_field()
    t_end: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    record_every: int = attrs.field(default=1, validator=attrs_validator(integer, low=1))
    force: bool = attrs.field(default=False, validator=attrs_validator(boolean))
    adaptive: bool = attrs.field(default=False, validator=attrs_validator(boolean))
    rtol: float = attrs.field(default=1e-4, validator=attrs_validator(positive))

    def solve(self, model=None, callbacks=()):
        model = self.build() if model is None else model
        options = dict(dt=self.time_step(model), t_end=self.t_end, record_every=self.record_every, force=self.force)
        if self.adaptive:
            options.update(adaptive=True, rtol=self.rtol)
        return create_integrator(model, self.integrator, **options).solve(callbacks)
