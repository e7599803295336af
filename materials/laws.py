"""Closed-form laws: the paper's quadratic (A10), linear and logarithmic."""
from __future__ import annotations

import attrs
import numpy as np

from . import compiled
from .base import Material


@attrs.frozen
class Quadratic(Material):
    """g* = (a^2 - 1)/2, the paper's law (A10) (Green-Lagrange strain)."""

    name = "quadratic"
    description = "g* = (a^2 - 1)/2, the paper's law (A10)"

    def response(self, a):
        return 0.5 * (a * a - 1.0), np.asarray(a, dtype=float).copy()

    def compiled(self):
        return compiled.closed_form(compiled.QUADRATIC)

    def energy(self, a):
        return (a**3 - 3.0 * a + 2.0) / 6.0


@attrs.frozen
class Linear(Material):
    """g* = a - 1 (engineering strain; a Hookean string)."""

    name = "linear"
    description = "g* = a - 1, a Hookean string"

    def response(self, a):
        return a - 1.0, np.ones_like(a, dtype=float)

    def compiled(self):
        return compiled.closed_form(compiled.LINEAR)

    def energy(self, a):
        return 0.5 * (a - 1.0) ** 2


@attrs.frozen
class Logarithmic(Material):
    """g* = ln a (Hencky strain)."""

    name = "logarithmic"
    description = "g* = ln a, Hencky strain"

    def response(self, a):
        return np.log(a), 1.0 / a

    def compiled(self):
        return compiled.closed_form(compiled.LOGARITHMIC)

    def energy(self, a):
        return a * np.log(a) - a + 1.0
