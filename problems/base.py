"""Parameters shared by the string problems, validated at the boundary."""
from __future__ import annotations

import functools

import attrs
import numpy as np

from ..framework.core import registry
from ..framework.core.errors import InputError
from ..framework.core.validation import attrs_validator, integer, one_of, positive, real
from ..framework.meta.planar import planar_axis
from ..framework.meta.problem import Problem
from ..framework.meta.settings import RunSettings, TimeDependent
from ..materials.base import Material
from ..materials.expression import expression_law, is_expression
from ..materials.tabulated import Tabulated


def _material(instance, attribute, value):
    if isinstance(value, Material):
        return
    if isinstance(value, str) and value.lower().endswith(".csv"):
        Tabulated.from_csv(value, instance.P)  # read now, so that a bad file is bad input
        return
    if is_expression(value):
        expression_law(value)  # parsed now: a bad expression is bad input
        return
    if not isinstance(value, str) or value not in registry.materials:
        raise InputError(attribute.name, value, "a registered material (" + ", ".join(registry.materials.names())
                         + "), a CSV file of the tabulated law with the header 'stretch,force', or an "
                         "expression such as 'expr:(a-1)+5*(a-1)**3'")


def material_field(default):
    """A ``material`` field (a registered name or a Material) with another default."""
    return attrs.field(default=default, validator=_material)


def integrator_field(default="average-acceleration"):
    return RunSettings.default("integrator", default)


def dt_field(default=None):
    """A time step > 0, or None for the problem's default (see ``time_step``)."""
    return RunSettings.default("dt", default)


def _dim(instance, attribute, value):
    integer(attribute.name, value)
    if value not in (2, 3):
        raise InputError(attribute.name, value, "2 or 3")


_dim.expected = "2 or 3"


class PlanarScene:
    """A problem with a ``dim`` field whose 3-D scene may lie in a plane: then it is solved in 2-D."""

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


def dim_field():
    return attrs.field(default=3, validator=_dim)


@attrs.frozen
class StringProblem(PlanarScene, Problem):
    """A homogeneous string of reference length ``length`` with ``T = P g*(a)``."""

    alpha: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    length: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    P: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    rho0: float = attrs.field(default=1.0, validator=attrs_validator(positive))
    material: object = attrs.field(default="quadratic", validator=_material)
    dim: int = dim_field()

    #: The accuracy knob of every string problem: director inertia (eqn 16).
    knob = "alpha"

    meanings = {
        "alpha": "director inertia y11 = alpha/12 (eqn 16): 1 consistent, 3 lumped mass; 2 is fourth-order "
                 "accurate in space for waves",
        "length": "natural (unstretched) length L0 of the string",
        "P": "stiffness scale of the law T = P g*(a): a force",
        "rho0": "mass per unit natural length",
        "material": "the law g*(a): a registered name (cosserat list), a CSV file 'stretch,force' (tensions; "
                    "g = force / P) or 'stretch,g' (the law itself) of a tabulated law, or expr:TEXT, an expression in a (numbers, + - * / **, exp, log, sqrt, ...)",
        "dim": "space dimension: 3, or 2 for a scene that lies in a plane (chosen for you unless set)",
    }

    @functools.cached_property
    def _law(self) -> Material:
        if isinstance(self.material, Material):
            return self.material
        if self.material.lower().endswith(".csv"):
            return Tabulated.from_csv(self.material, self.P)  # g = force / P
        if is_expression(self.material):
            return expression_law(self.material)
        return registry.materials.get(self.material)()

    def law(self) -> Material:
        """The material instance (``material`` may be a registered name), resolved once."""
        return self._law


@attrs.frozen
class DynamicStringProblem(StringProblem, TimeDependent):
    """A string problem integrated in time: its run settings (:class:`RunSettings`) beside its
    physics, run by the one dynamic template; ``start=static`` starts it at rest in its static
    equilibrium."""

    start: str = attrs.field(default="given", validator=attrs_validator(one_of, options=("given", "static")))

    meanings = {
        "start": "given (the problem's own start) or static: the static equilibrium under the same loads, "
                 "found from the given start, then dynamics from rest in it",
    }

    def dynamic_start(self, model):
        return self.static_start(model) if self.start == "static" else model
