"""Internal (axial) damping of a line: a tension ``BA`` times the strain rate, as MoorDyn's ``BA``.

On a two-node element of natural length ``D``, chord ``d = x_1 - x_0`` and direction
``e = d / |d|``, the strain rate is ``e . (v_1 - v_0) / D``; the damping tension
``BA e . (v_1 - v_0) / D`` pulls the ends together along ``e`` while the element lengthens.
It is a force that depends on the velocity, given with both its derivatives (in the
velocity, a damping matrix; in the positions, through ``e``), so that implicit steps
converge quadratically. It dissipates ``BA (strain rate)^2 D`` per element: never negative.
"""
from __future__ import annotations

import numpy as np

from .loads import Load
from .validation import real


class AxialDamping(Load):
    """Axial damping ``BA`` (a force x time, N s) on every two-node group with natural lengths."""

    velocity_dependent = True
    symmetric_tangent = False

    def __init__(self, BA):
        self.BA = real("BA", BA, low=0.0)

    @staticmethod
    def _applies(group):
        return getattr(group, "D", None) is not None and group.n_nodes_e == 2

    def _parts(self, group, x, v):
        d = x[group.conn[:, 1]] - x[group.conn[:, 0]]
        length = np.linalg.norm(d, axis=1)
        e = d / np.where(length > 0, length, 1.0)[:, None]
        dv = np.zeros_like(d) if v is None else v[group.conn[:, 1]] - v[group.conn[:, 0]]
        c = self.BA / (np.asarray(group.D, dtype=float) * np.ones(group.n_elems))  # BA / D
        return e, length, dv, c

    def element_forces(self, group, x, t, v=None):
        if not self._applies(group) or self.BA == 0.0:
            return None
        e, _, dv, c = self._parts(group, x, v)
        pull = (c * np.einsum("ej,ej->e", e, dv))[:, None] * e  # the damping tension along e
        return np.stack([pull, -pull], axis=1)

    def element_damping(self, group, x, t, v=None):
        if not self._applies(group) or self.BA == 0.0:
            return None
        e, _, _, c = self._parts(group, x, v)
        ee = c[:, None, None] * np.einsum("ei,ej->eij", e, e)
        return np.block([[ee, -ee], [-ee, ee]])

    def element_tangents(self, group, x, t, v=None):
        """``d f / d x`` through ``e``: ``d(c (e . dv) e)/d e = c (e dv^T + (e . dv) I)``, ``de/dd = (I - e e)/|d|``."""
        if not self._applies(group) or self.BA == 0.0:
            return None
        e, length, dv, c = self._parts(group, x, v)
        dim = group.dim
        s = np.einsum("ej,ej->e", e, dv)
        dpull_de = c[:, None, None] * (np.einsum("ei,ej->eij", e, dv) + s[:, None, None] * np.eye(dim))
        P = np.eye(dim) - np.einsum("ei,ej->eij", e, e)
        B = np.einsum("eij,ejk->eik", dpull_de, P / np.where(length > 0, length, 1.0)[:, None, None])
        # f_0 = pull, f_1 = -pull; d/dx_1 = +B, d/dx_0 = -B
        return np.block([[-B, B], [B, -B]])

    def dissipation(self, group, x, v) -> np.ndarray:
        """Power dissipated per element, ``BA (strain rate)^2 D`` (>= 0)."""
        e, _, dv, c = self._parts(group, x, v)
        rate = np.einsum("ej,ej->e", e, dv)
        return c * rate * rate
