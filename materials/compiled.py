"""Every law, compiled (numba), for compiled element kernels: three record types for all.

A law reaches the kernels as a record, whatever made it:

- :class:`ClosedLaw`: a closed form (linear, quadratic, logarithmic) by its ``code``,
  evaluated inline;
- :class:`TableLaw`: a table (:class:`~cosserat_strings.materials.tabulated.Tabulated`) by
  its PCHIP pieces, the breakpoints and the cubic and quartic (energy) coefficients;
- :class:`FunctionLaw`: any other law (``from_callable``, ``expr:TEXT``, a :class:`Material`
  subclass that gives :meth:`~cosserat_strings.materials.base.Material.scalar_law`, a law
  registered by another package) by three compiled scalar functions ``g(a)``, ``dg(a)``,
  ``energy(a)``, held by the addresses of their C entry points (:func:`compile_scalar_law`).

Because each record type is the same for every law of its kind, each kernel is compiled
once for the closed forms, once for all tables and once for all laws of functions, and
served from numba's disk cache; a law of functions costs the compile of its own three small
functions. Three types keep the tables' arrays and the function slots out of the built-in
laws' kernels, which compile as fast as before the laws were opened. ``slack`` makes any law carry no compression.

``law(rec, a) -> (g*(a), dg*/da)`` and ``energy(rec, a) -> integral_1^a g*``. Each law's
numpy :meth:`Material.response` and :meth:`Material.energy` are the reference; the
compiled functions of a callable are checked against them where they are made.
"""
from __future__ import annotations

import collections
import warnings
import weakref

import numpy as np

from ..framework.core import jit

LINEAR, QUADRATIC, LOGARITHMIC = 0, 1, 2

#: A closed-form law: its kind (``code``) and ``slack``.
ClosedLaw = collections.namedtuple("ClosedLaw", ["code", "slack"])
#: A tabulated law's PCHIP pieces: ``knots (m+1,)``, ``coef (4, m)``, ``anti (5, m)``, and
#: ``ends`` (g and slope at both ends, the primitive at the last knot and at a = 1).
TableLaw = collections.namedtuple("TableLaw", ["slack", "knots", "coef", "anti", "ends"])
#: A law of three compiled scalar functions ``g``, ``dg``, ``energy`` (and ``slack``), held by
#: the addresses of their C entry points ``double f(double)``: a record of plain numbers, which
#: numba's dispatcher types at C speed (a record of the function objects themselves was typed in
#: Python at every call: 0.24 ms a call on the N = 22 ring, against 5 us for a built-in law's).
FunctionLaw = collections.namedtuple("FunctionLaw", ["slack", "g", "dg", "energy"])

#: The compiled functions whose addresses :class:`FunctionLaw` records hold, kept alive for them.
_ENTRY_POINTS: dict = {}


def scalar_function(address):
    """The compiled scalar function at ``address`` (a field of a :class:`FunctionLaw`), callable
    from Python."""
    return _ENTRY_POINTS[address].ctypes


if jit.available():
    from llvmlite import ir
    from numba import types as _types
    from numba.extending import intrinsic

    @intrinsic
    def _call_at(typingctx, address, a):
        """``f(a)`` in compiled code, for the C function ``double f(double)`` at ``address``."""
        def codegen(context, builder, signature, args):
            function = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()])
            return builder.call(builder.inttoptr(args[0], function.as_pointer()), [args[1]])
        return _types.float64(address, _types.float64), codegen
else:  # pragma: no cover - without numba no law of functions is made
    def _call_at(address, a):
        return scalar_function(address)(a)

_COMPLEX_STEP = 1e-30
_GAUSS_T, _GAUSS_W = np.polynomial.legendre.leggauss(20)


class NotCompilable(Exception):
    """A law that numba cannot compile; the message says why."""


@jit.jit
def _piece(knots, a):
    """The piece ``k`` of ``knots`` that holds ``a`` (clamped to the table), by bisection."""
    lo, hi = 0, knots.size - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if knots[mid] <= a:
            lo = mid
        else:
            hi = mid
    return lo


# A table is inlined, as a closed form is: its kernels (compiled only for tables) take about
# 1 s more to compile on an empty cache (average acceleration on the ring: 10.9 s against
# 9.7 s), and a call, which passes the record's five arrays, cost more than the arithmetic
# (the ring by yoshida-4: 1.37-1.41 of the built-in law's time against 1.46-1.50 out of line).
@jit.jit(inline=True)
def _table(rec, a):
    knots, ends = rec.knots, rec.ends
    if a < knots[0]:
        return ends[0] + ends[2] * (a - knots[0]), ends[2]
    if a > knots[-1]:
        return ends[1] + ends[3] * (a - knots[-1]), ends[3]
    k = _piece(knots, a)
    t = a - knots[k]
    c = rec.coef
    g = ((c[0, k] * t + c[1, k]) * t + c[2, k]) * t + c[3, k]
    dg = (3.0 * c[0, k] * t + 2.0 * c[1, k]) * t + c[2, k]
    return g, dg


@jit.jit(inline=True)
def _table_primitive(rec, a):
    knots, ends = rec.knots, rec.ends
    if a < knots[0]:
        lo = a - knots[0]
        return ends[0] * lo + 0.5 * ends[2] * lo * lo
    if a > knots[-1]:
        hi = a - knots[-1]
        return ends[4] + ends[1] * hi + 0.5 * ends[3] * hi * hi
    k = _piece(knots, a)
    t = a - knots[k]
    c = rec.anti
    return (((c[0, k] * t + c[1, k]) * t + c[2, k]) * t + c[3, k]) * t + c[4, k]


@jit.jit(inline=True)
def _closed_law(rec, a):
    if rec.slack and a < 1.0:
        return 0.0, 0.0
    code = rec.code
    if code == LINEAR:
        return a - 1.0, 1.0
    if code == QUADRATIC:
        return 0.5 * (a * a - 1.0), a
    return np.log(a), 1.0 / a


@jit.jit(inline=True)
def _table_law(rec, a):
    if rec.slack and a < 1.0:
        return 0.0, 0.0
    return _table(rec, a)


@jit.jit(inline=True)
def _table_energy(rec, a):
    if rec.slack and a < 1.0:
        return 0.0
    return _table_primitive(rec, a) - rec.ends[5]


@jit.jit(inline=True)
def _closed_energy(rec, a):
    if rec.slack and a < 1.0:
        return 0.0
    code = rec.code
    if code == LINEAR:
        return 0.5 * (a - 1.0) ** 2
    if code == QUADRATIC:
        return (a**3 - 3.0 * a + 2.0) / 6.0
    return a * np.log(a) - a + 1.0


@jit.jit(inline=True)
def _function_law(rec, a):
    if rec.slack and a < 1.0:
        return 0.0, 0.0
    return _call_at(rec.g, a), _call_at(rec.dg, a)


@jit.jit(inline=True)
def _function_energy(rec, a):
    if rec.slack and a < 1.0:
        return 0.0
    return _call_at(rec.energy, a)


def law(rec, a):
    """``(g*(a), dg*/da)`` of a law record, in compiled code (by the record's type)."""
    raise NotImplementedError("materials.compiled.law runs in compiled code")


def energy(rec, a):
    """``integral_1^a g*`` of a law record, in compiled code (by the record's type)."""
    raise NotImplementedError("materials.compiled.energy runs in compiled code")


if jit.available():
    from numba import types
    from numba.extending import overload

    #: The implementations of each record type, ``(law, energy)``: the functions themselves,
    #: inlined where they are called.
    _BY_KIND = {ClosedLaw: (_closed_law, _closed_energy), TableLaw: (_table_law, _table_energy),
                FunctionLaw: (_function_law, _function_energy)}

    def _implementation(rec, which):
        kind = rec.instance_class if isinstance(rec, types.BaseNamedTuple) else None
        return _BY_KIND[kind][which].py_func if kind in _BY_KIND else None

    @overload(law, inline="always")
    def _law(rec, a):
        return _implementation(rec, 0)

    @overload(energy, inline="always")
    def _energy(rec, a):
        return _implementation(rec, 1)


def closed_form(code: int) -> ClosedLaw | None:
    """The record of a closed-form law (None without numba)."""
    return ClosedLaw(code, False) if jit.available() else None


def table(knots, coef, anti, ends) -> TableLaw | None:
    """The record of a PCHIP table: ``coef (4, m)`` and ``anti (5, m)`` in local powers
    ``(a - knots[k])^p``, highest first (scipy's ``PPoly.c``)."""
    if not jit.available():
        return None
    c = np.ascontiguousarray
    return TableLaw(False, c(knots, dtype=float), c(coef, dtype=float), c(anti, dtype=float), c(ends, dtype=float))


def compile_scalar_law(g, dg=None, energy_fn=None, slope="complex-step") -> FunctionLaw:
    """The record of a law given as scalar Python functions (numba compiles them).

    ``dg`` missing: the slope by complex step (``slope="complex-step"``) or by central
    difference, as the numpy route takes it; ``energy_fn`` missing: 20-point Gauss-Legendre
    quadrature of ``g`` from 1 to ``a``. Raises :class:`NotCompilable` naming numba's reason.
    """
    import numba

    sig = numba.float64(numba.float64)
    try:
        gj = numba.njit(g)
        gj.compile(sig)
        if dg is not None:
            dgj = numba.njit(dg)
            dgj.compile(sig)

            def slope_fn(a):
                return dgj(a)
        elif slope == "complex-step" and _takes_complex(gj):
            def slope_fn(a):
                return gj(complex(a, _COMPLEX_STEP)).imag / _COMPLEX_STEP
        else:  # as the numpy route's central difference
            def slope_fn(a):
                h = 1e-6 * max(abs(a), 1.0)
                return (gj(a + h) - gj(a - h)) / (2.0 * h)
        if energy_fn is not None:
            ej = numba.njit(energy_fn)
            ej.compile(sig)

            def energy_of(a):
                return ej(a)
        else:
            nodes, weights = _GAUSS_T, _GAUSS_W

            def energy_of(a):
                half = 0.5 * (a - 1.0)
                s = 0.0
                for k in range(nodes.size):
                    s += weights[k] * gj(1.0 + half * (nodes[k] + 1.0))
                return half * s

        def value(a):
            return gj(a)

        funcs = [numba.cfunc(sig)(f) for f in (value, slope_fn, energy_of)]
        for f in funcs:
            _ENTRY_POINTS[int(f.address)] = f
    except Exception as exc:  # noqa: BLE001 - numba's typing and lowering errors have no common base
        first = str(exc).strip().splitlines()
        raise NotCompilable(first[0] if first else type(exc).__name__) from None
    return FunctionLaw(False, *(int(f.address) for f in funcs))


def compile_checked(material, label, g, dg=None, energy_fn=None, slope="complex-step"):
    """:func:`compile_scalar_law`, held to ``material``'s numpy law (:func:`check_against`);
    a complex step that numba's complex arithmetic spoils (a power of a negative base by
    ``exp(log)``) gives way to the central difference. None, said once, where no compiled
    form agrees or numba cannot compile the functions."""
    try:
        try:
            rec = compile_scalar_law(g, dg, energy_fn, slope)
            check_against(rec, material)
        except NotCompilable:
            if dg is not None or slope != "complex-step":
                raise
            rec = compile_scalar_law(g, None, energy_fn, "central-difference")
            check_against(rec, material)
    except NotCompilable as exc:
        numpy_route(label, str(exc))
        return None
    return rec


def _takes_complex(gj) -> bool:
    import numba

    try:
        gj.compile(numba.complex128(numba.complex128))
    except Exception:  # noqa: BLE001 - no complex arithmetic in the law: the central difference
        return False
    return True


def check_against(rec: FunctionLaw, material, stretches=(0.6, 0.9, 1.0, 1.1, 1.4, 2.0)) -> None:
    """Raise :class:`NotCompilable` where the compiled law differs from the numpy one
    (``material.response``, ``material.energy``) beyond round-off at a few stretches."""
    a = np.asarray(stretches, dtype=float)
    g, dg = material.response(a)
    e = material.energy(a)
    g_, dg_, e_ = (scalar_function(f) for f in (rec.g, rec.dg, rec.energy))
    got = np.array([[g_(s), dg_(s), e_(s)] for s in a]).T
    for name, ref, val in zip(("g", "dg/da", "energy"), (g, dg, e), got):
        ref = np.asarray(ref, dtype=float) * np.ones_like(a)
        ok = np.isfinite(ref)
        if np.any(np.abs(val[ok] - ref[ok]) > 1e-8 * np.maximum(np.abs(ref[ok]), 1.0)):
            k = int(np.flatnonzero(ok & (np.abs(val - ref) > 1e-8 * np.maximum(np.abs(ref), 1.0)))[0])
            raise NotCompilable(f"its compiled {name} at a = {a[k]:g} is {val[k]:.12g}, numpy's {ref[k]:.12g}")


_memo: dict[int, tuple] = {}


def memo(material, make):
    """``make()``, the record of ``material``, made once per instance (None without numba)."""
    if not jit.available():
        return None
    key = id(material)
    hit = _memo.get(key)
    if hit is not None and hit[0]() is material:
        return hit[1]
    rec = make()
    try:
        ref = weakref.ref(material, lambda _, key=key: _memo.pop(key, None))
    except TypeError:  # a law that takes no weak reference is kept for the process
        def ref(material=material):
            return material
    _memo[key] = (ref, rec)
    return rec


_said = set()


def numpy_route(label: str, reason: str) -> None:
    """Say once per law that its runs take the numpy route, and why."""
    if label in _said:
        return
    _said.add(label)
    warnings.warn(f"the law {label} has no compiled form ({reason}); its runs take the numpy route, "
                  "which is correct but slower", RuntimeWarning, stacklevel=3)
