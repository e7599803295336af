"""Internal (axial) damping of a line: a tension ``BA`` times the strain rate, as MoorDyn's ``BA``.

On a two-node element of natural length ``D``, chord ``d = x_1 - x_0`` and direction
``e = d / |d|``, the strain rate is ``e . (v_1 - v_0) / D``; the damping tension
``BA e . (v_1 - v_0) / D`` pulls the ends together along ``e`` while the element lengthens.
It is a force that depends on the velocity, given with both its derivatives (in the
velocity, a damping matrix; in the positions, through ``e``), so that implicit steps
converge quadratically. It dissipates ``BA (strain rate)^2 D`` per element: never negative.
"""
from __future__ import annotations

import collections

import numpy as np

from ...framework.core import jit
from ...framework.core.compiled import component
from ...framework.core.loads import LineLoad
from ...framework.core.validation import real


class AxialDamping(LineLoad):
    """Axial damping ``BA`` (a force x time, N s) on every two-node group with natural lengths
    (or on those in ``groups``)."""

    velocity_dependent = True
    symmetric_tangent = False

    def __init__(self, BA, groups=None):
        self.BA = real("BA", BA, low=0.0)
        self.select(groups)

    def _parts(self, group, x, v):
        d = x[group.conn[:, 1]] - x[group.conn[:, 0]]
        length = np.linalg.norm(d, axis=1)
        e = d / np.where(length > 0, length, 1.0)[:, None]
        dv = np.zeros_like(d) if v is None else v[group.conn[:, 1]] - v[group.conn[:, 0]]
        c = self.BA / (np.asarray(group.D, dtype=float) * np.ones(group.n_elems))  # BA / D
        return e, length, dv, c

    def element_forces(self, group, x, t, v=None):
        if not self._on(group) or self.BA == 0.0:
            return None
        e, _, dv, c = self._parts(group, x, v)
        pull = (c * np.einsum("ej,ej->e", e, dv))[:, None] * e  # the damping tension along e
        return np.stack([pull, -pull], axis=1)

    def element_damping(self, group, x, t, v=None):
        if not self._on(group) or self.BA == 0.0:
            return None
        e, _, _, c = self._parts(group, x, v)
        ee = c[:, None, None] * np.einsum("ei,ej->eij", e, e)
        return np.block([[ee, -ee], [-ee, ee]])

    def element_tangents(self, group, x, t, v=None):
        """``d f / d x`` through ``e``: ``d(c (e . dv) e)/d e = c (e dv^T + (e . dv) I)``, ``de/dd = (I - e e)/|d|``."""
        if not self._on(group) or self.BA == 0.0:
            return None
        e, length, dv, c = self._parts(group, x, v)
        dim = group.dim
        s = np.einsum("ej,ej->e", e, dv)
        dpull_de = c[:, None, None] * (np.einsum("ei,ej->eij", e, dv) + s[:, None, None] * np.eye(dim))
        P = np.eye(dim) - np.einsum("ei,ej->eij", e, e)
        B = np.einsum("eij,ejk->eik", dpull_de, P / np.where(length > 0, length, 1.0)[:, None, None])
        # f_0 = pull, f_1 = -pull; d/dx_1 = +B, d/dx_0 = -B
        return np.block([[-B, B], [B, -B]])

    def compiled(self, group):
        """The damping, compiled (:func:`_axial_damping_element`)."""
        if not self._on(group) or self.BA == 0.0:
            return None
        return AxialDampingData(group.conn, self.BA / (np.asarray(group.D, dtype=float) * np.ones(group.n_elems)))

    def dissipation(self, group, x, v) -> np.ndarray:
        """Power dissipated per element, ``BA (strain rate)^2 D`` (>= 0)."""
        e, _, dv, c = self._parts(group, x, v)
        rate = np.einsum("ej,ej->e", e, dv)
        return c * rate * rate


#: What the compiled damping needs (:meth:`AxialDamping.compiled`): connectivity and ``BA / D``.
AxialDampingData = collections.namedtuple("AxialDampingData", ["conn", "c"])


@jit.jit(inline=True)
def _axial_damping_element(state, data, e, fe, Ke, coef, work):
    """:meth:`AxialDamping.element_forces`, ``element_tangents`` and ``element_damping`` of
    element ``e``, compiled (see :func:`~cosserat_strings.framework.core.compiled.load_element`)."""
    x, v, a, t = state
    kx, kv, ka = coef
    dim = x.shape[1]
    i0, i1 = data.conn[e, 0], data.conn[e, 1]
    c = data.c[e]
    d = (component(x, i1, 0, dim) - component(x, i0, 0, dim), component(x, i1, 1, dim) - component(x, i0, 1, dim),
         component(x, i1, 2, dim) - component(x, i0, 2, dim))
    dv = (component(v, i1, 0, dim) - component(v, i0, 0, dim), component(v, i1, 1, dim) - component(v, i0, 1, dim),
          component(v, i1, 2, dim) - component(v, i0, 2, dim))
    length = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    inv = 1.0 / length if length > 0.0 else 1.0
    ed = (d[0] * inv, d[1] * inv, d[2] * inv)
    s = ed[0] * dv[0] + ed[1] * dv[1] + ed[2] * dv[2]
    for p in range(3):  # a constant trip count: unrolled
        if p < dim:
            fe[0, p] += c * s * ed[p]
            fe[1, p] -= c * s * ed[p]
    if kx == 0.0 and kv == 0.0:
        return
    for p in range(3):
        if p >= dim:
            continue
        for q in range(3):
            if q >= dim:
                continue
            # B = c (e dv^T + s I)(I - e e) / |d| = c (e dv^T + s I - (e . dv + s) e e^T) / |d|
            b = c * inv * (ed[p] * dv[q] + (s if p == q else 0.0) - 2.0 * s * ed[p] * ed[q])
            ee = kv * c * ed[p] * ed[q]
            # d f / d x = [[-B, B], [B, -B]], -d f / d v = c [[ee, -ee], [-ee, ee]]
            Ke[p, q] += kx * b + ee
            Ke[p, dim + q] += -kx * b - ee
            Ke[dim + p, q] += -kx * b - ee
            Ke[dim + p, dim + q] += kx * b + ee


if jit.available():
    from numba.extending import overload

    from ...framework.core.compiled import load_element, record_class

    @overload(load_element, inline="always")
    def _load_element_axial_damping(state, data, e, fe, Ke, coef, work):
        kernel = {AxialDampingData: _axial_damping_element}.get(record_class(data))
        return None if kernel is None else kernel.py_func
