"""Slack wrapper: a law that carries no compression (g = 0 for a < 1)."""
from __future__ import annotations

import attrs
import numpy as np

from ..framework.core.errors import InputError
from .base import Material


@attrs.frozen
class TensionOnly(Material):
    """``g = law(a)`` for ``a >= 1`` and 0 (slack) for ``a < 1``.

    The wrapped law should vanish at ``a = 1`` so that the response is continuous.
    """

    law: Material = attrs.field()

    name = "tension_only"
    description = "slack wrapper: g = 0 for a < 1"

    @law.validator
    def _check(self, attribute, value):
        if not isinstance(value, Material):
            raise InputError("law", value, "a Material instance")

    def response(self, a):
        g, dg = self.law.response(a)
        taut = a >= 1.0
        return np.where(taut, g, 0.0), np.where(taut, dg, 0.0)

    def energy(self, a):
        return np.where(a >= 1.0, self.law.energy(np.maximum(a, 1.0)), 0.0)

    def compiled(self):
        inner = self.law.compiled()
        return None if inner is None else inner._replace(slack=True)


def tension_only(law: Material) -> TensionOnly:
    """Make ``law`` slack in compression."""
    return TensionOnly(law)


@attrs.frozen
class SlackLinear(TensionOnly):
    """g* = a - 1 in tension, 0 when slack (a < 1): a Hookean rope."""

    law: Material = attrs.field(factory=lambda: _laws().Linear())
    name = "slack-linear"
    description = "g* = a - 1 in tension, 0 when slack (a < 1)"


@attrs.frozen
class SlackQuadratic(TensionOnly):
    """The paper's (A10) in tension, 0 when slack (a < 1)."""

    law: Material = attrs.field(factory=lambda: _laws().Quadratic())
    name = "slack-quadratic"
    description = "g* = (a^2 - 1)/2 in tension, 0 when slack (a < 1)"


def _laws():
    from . import laws

    return laws
