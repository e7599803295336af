"""A law from any Python callable, with its derivative by complex step if missing."""
from __future__ import annotations

from typing import Callable

import attrs
import numpy as np

from ..framework.core.errors import InputError
from . import compiled
from .base import Material

_GAUSS_T, _GAUSS_W = np.polynomial.legendre.leggauss(20)
_COMPLEX_STEP = 1e-30


@attrs.frozen
class FromCallable(Material):
    """A law given as a callable ``g(a)``, optionally with ``dg(a)`` and ``energy(a)``.

    Without ``dg`` the derivative is taken by complex step,
    ``dg = Im g(a + i h) / h``, exact to round-off for real-analytic ``g`` written
    with numpy ufuncs. Functions that are not analytic (``abs``, ``maximum``) give a
    wrong complex step, so at construction it is compared with a central difference at a
    few stretches; where they disagree, or ``g`` does not take complex numbers, the
    slope is the central difference (``slope`` says which: ``"complex-step"``,
    ``"central-difference"`` or ``"given"``).
    Without ``energy`` the integral ``int_1^a g`` is taken by 20-point
    Gauss-Legendre quadrature (exact for polynomials up to degree 39).
    """

    g: Callable = attrs.field()
    dg: Callable | None = None
    energy_fn: Callable | None = None
    label: str = "from_callable"
    slope: str = attrs.field(default="auto", eq=False)

    name = "from_callable"
    description = "a law given as a Python callable g(a)"

    @g.validator
    def _check(self, attribute, value):
        if not callable(value):
            raise InputError("g", value, "a callable g(a) -> array")
        try:
            out = np.asarray(value(np.array([1.0, 1.5])), dtype=float)
        except Exception as exc:  # noqa: BLE001 - report any failure of user code
            raise InputError("g", value, f"a callable accepting an array of stretches ({exc})") from None
        if out.shape != (2,) or not np.all(np.isfinite(out)):
            raise InputError("g", value, "a callable returning one finite value per stretch")

    def __attrs_post_init__(self):
        if self.dg is not None:
            object.__setattr__(self, "slope", "given")
        elif self.slope not in ("complex-step", "central-difference"):
            object.__setattr__(self, "slope", "complex-step" if self._analytic() else "central-difference")

    def _analytic(self) -> bool:
        """Whether the complex step agrees with a central difference where ``g`` is finite."""
        a = np.array([0.7, 0.95, 1.05, 1.3, 1.8])
        with np.errstate(all="ignore"):
            try:
                cs = np.imag(np.asarray(self.g(a + 1j * _COMPLEX_STEP))) / _COMPLEX_STEP * np.ones_like(a)
            except Exception:  # noqa: BLE001 - no complex arithmetic in user code: use the difference
                return False
            cd = self._difference(a)
        ok = np.isfinite(cd)
        return bool(np.all(np.abs(cs[ok] - cd[ok]) <= 1e-6 * np.maximum(np.abs(cd[ok]), 1.0)))

    def _difference(self, a):
        h = 1e-6 * np.maximum(np.abs(a), 1.0)
        return (self._g(a + h) - self._g(a - h)) / (2.0 * h)

    def _g(self, a):
        return np.asarray(self.g(a), dtype=float) * np.ones_like(a, dtype=float)

    def response(self, a):
        a = np.asarray(a, dtype=float)
        if self.dg is not None:
            dg = np.asarray(self.dg(a), dtype=float) * np.ones_like(a)
        elif self.slope == "central-difference":
            dg = self._difference(a)
        else:
            dg = np.imag(self.g(a + 1j * _COMPLEX_STEP)) / _COMPLEX_STEP * np.ones_like(a)
        return self._g(a), dg

    def _compile(self):
        return compiled.compile_checked(self, self.label, self.g, self.dg, self.energy_fn, self.slope)

    def energy(self, a):
        a = np.asarray(a, dtype=float)
        if self.energy_fn is not None:
            return np.asarray(self.energy_fn(a), dtype=float)
        half = 0.5 * (a - 1.0)
        s = 1.0 + half[..., None] * (_GAUSS_T + 1.0)
        return half * (self._g(s) @ _GAUSS_W)


def from_callable(g, dg=None, energy=None, label="from_callable") -> FromCallable:
    """Wrap ``g(a)`` (and optionally ``dg(a)``, ``energy(a)``) as a material."""
    return FromCallable(g=g, dg=dg, energy_fn=energy, label=label)
