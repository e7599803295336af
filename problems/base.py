"""Parameters shared by the string problems, validated at the boundary."""
from __future__ import annotations

import attrs

from framework import registry
from framework.errors import InputError
from framework.material import Material
from framework.problem import Problem
from framework.validation import attrs_validator, integer, positive, real


def _material(instance, attribute, value):
    if isinstance(value, Material):
        return
    if not isinstance(value, str) or value not in registry.materials:
        raise InputError(attribute.name, value, "a registered material: " + ", ".join(registry.materials.names()))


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

    def law(self) -> Material:
        """The material instance (``material`` may be a registered name)."""
        if isinstance(self.material, Material):
            return self.material
        return registry.materials.get(self.material)()
