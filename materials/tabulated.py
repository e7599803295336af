"""A law from measured stretch-force data, interpolated monotonically (PCHIP)."""
from __future__ import annotations

import csv
from pathlib import Path

import attrs
import numpy as np

from ..framework.core.errors import InputError
from . import compiled
from .base import Material


def _as_table(name, value):
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, value, "a sequence of real numbers") from None
    if arr.ndim != 1 or arr.size < 2:
        raise InputError(name, value, "a 1-D sequence of at least two values")
    if not np.all(np.isfinite(arr)):
        raise InputError(name, value, "finite values only")
    return arr


@attrs.frozen(eq=False)
class Tabulated(Material):
    """``g*`` interpolated through measured points ``(stretch_k, g_k)``.

    Stretch must increase strictly and ``g`` must not decrease, so the law stays
    monotone and the tangent non-negative. Between points the interpolant is
    piecewise-cubic Hermite (PCHIP), which preserves monotonicity; beyond the table
    it continues linearly with the end slopes. Force data are given as
    ``g = T / P``: with ``P = 1`` in the problem, ``g`` is the tension itself.
    """

    stretch: np.ndarray = attrs.field(converter=lambda v: _as_table("stretch", v))
    g: np.ndarray = attrs.field(converter=lambda v: _as_table("g", v))
    _spline: object = attrs.field(init=False, repr=False)  # a scipy PchipInterpolator
    _slope: object = attrs.field(init=False, repr=False)  # its derivative, and its antiderivative:
    _anti: object = attrs.field(init=False, repr=False)  # made once (each is a new PPoly), not per call
    _end_values: tuple = attrs.field(init=False, repr=False)  # the table's ends: stretch, g, slope

    name = "tabulated"
    description = "monotone interpolation of measured stretch-force data"

    def __attrs_post_init__(self):
        s, g = self.stretch, self.g
        if s.shape != g.shape:
            raise InputError("g", f"{g.size} values", f"as many values as stretches ({s.size})")
        bad = np.flatnonzero(np.diff(s) <= 0)
        if bad.size:
            k = int(bad[0])
            raise InputError("stretch", f"{s[k]:g} then {s[k + 1]:g} at rows {k}, {k + 1}",
                             "strictly increasing stretches")
        bad = np.flatnonzero(np.diff(g) < 0)
        if bad.size:
            k = int(bad[0])
            raise InputError("g", f"{g[k]:g} then {g[k + 1]:g} at rows {k}, {k + 1}",
                             "non-decreasing force (a string stiffens or holds as it stretches)")
        if np.any(s <= 0):
            raise InputError("stretch", s[s <= 0][0], "stretches > 0")
        from scipy.interpolate import PchipInterpolator  # scipy.interpolate costs 0.2 s to import: when a table is made

        spline = PchipInterpolator(s, g, extrapolate=False)
        object.__setattr__(self, "_spline", spline)
        object.__setattr__(self, "_slope", spline.derivative())
        object.__setattr__(self, "_anti", spline.antiderivative())
        d = self._slope
        object.__setattr__(self, "_end_values", (s[0], s[-1], g[0], g[-1], float(d(s[0])), float(d(s[-1]))))

    @classmethod
    def from_csv(cls, path, P: float = 1.0) -> "Tabulated":
        """Read a CSV with a header row ``stretch,force`` or ``stretch,g``.

        The one rule for what the second column means: ``force`` is a tension (a force), and the
        law is ``g = force / P`` with ``P`` the string's stiffness scale (a problem's ``P``, which
        it passes here), so that ``T = P g`` gives the table's tensions back; ``g`` is the
        dimensionless law itself, taken as it is whatever ``P``.
        """
        path = Path(path)
        try:
            with path.open(newline="", encoding="utf-8") as fh:
                rows = list(csv.reader(fh))
        except OSError as exc:
            raise InputError("path", str(path), f"a readable CSV file ({exc.strerror})") from None
        except UnicodeDecodeError as exc:
            raise InputError("path", str(path), f"a UTF-8 text file (byte {exc.object[exc.start]:#04x} at offset "
                             f"{exc.start} is not UTF-8)") from None
        header = [h.strip().lower() for h in rows[0]] if rows else []
        if len(header) != 2 or header[0] != "stretch" or header[1] not in ("force", "g"):
            raise InputError("path", str(path), "a CSV whose header is 'stretch,force' (two columns)")
        data = []
        for line, r in enumerate(rows[1:], start=2):
            if not r or all(not c.strip() for c in r):
                continue
            if len(r) != 2:
                raise InputError("path", str(path), f"two values a row (row {line} has {len(r)}: {','.join(r)!r})")
            try:
                data.append([float(c) for c in r])
            except ValueError:
                raise InputError("path", str(path), f"numbers in every row (row {line}: {','.join(r)!r})") from None
        data = np.array(data, dtype=float).reshape(-1, 2)
        if data.ndim != 2 or len(data) < 2:
            raise InputError("path", str(path), "at least two data rows")
        if not (np.isfinite(P) and P > 0):
            raise InputError("P", P, "a stiffness scale P > 0 to read a 'stretch,force' table as g = force / P")
        return cls(data[:, 0], data[:, 1] / (P if header[1] == "force" else 1.0))

    def _ends(self):
        return self._end_values

    def response(self, a):
        a = np.asarray(a, dtype=float)
        s0, s1, g0, g1, d0, d1 = self._ends()
        inside = np.clip(a, s0, s1)
        g = np.where(a < s0, g0 + d0 * (a - s0),
                     np.where(a > s1, g1 + d1 * (a - s1), self._spline(inside)))
        dg = np.where(a < s0, d0, np.where(a > s1, d1, self._slope(inside)))
        return g, dg

    def compiled(self):
        return compiled.memo(self, self._compile)

    def _compile(self):
        s0, s1, g0, g1, d0, d1 = self._ends()
        anti = self._anti
        ends = [g0, g1, d0, d1, float(anti(s1)), float(self._primitive(np.float64(1.0)))]
        return compiled.table(self._spline.x, self._spline.c, anti.c, ends)

    def _primitive(self, a):
        s0, s1, g0, g1, d0, d1 = self._ends()
        anti = self._anti
        inside = np.clip(a, s0, s1)
        lo = a - s0
        hi = a - s1
        return np.where(a < s0, g0 * lo + 0.5 * d0 * lo**2,
                        np.where(a > s1, anti(s1) + g1 * hi + 0.5 * d1 * hi**2, anti(inside)))

    def energy(self, a):
        a = np.asarray(a, dtype=float)
        return self._primitive(a) - self._primitive(np.float64(1.0))


def tabulated(stretch, g) -> Tabulated:
    """A monotone law through the points ``(stretch_k, g_k)``."""
    return Tabulated(stretch, g)
