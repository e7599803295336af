"""A concentrated mass at a node: inertia only, no stiffness."""
from __future__ import annotations

import numpy as np

from ..framework.core.element_group import ElementGroup
from ..framework.core.errors import InputError


class PointMass(ElementGroup):
    """Point masses ``m`` at nodes ``conn (n_elems,)`` or ``(n_elems, 1)``."""

    name = "point-mass"
    description = "a concentrated mass at a node (inertia, no stiffness)"
    n_nodes_e = 1
    symmetric = True
    has_internal_force = False
    isotropic_mass = True

    def __init__(self, conn, *, m):
        super().__init__(conn)
        m = np.asarray(m, dtype=float)
        m = np.full(self.n_elems, float(m)) if m.ndim == 0 else m
        if m.shape != (self.n_elems,):
            raise InputError("m", f"array of shape {m.shape}", f"a scalar or shape ({self.n_elems},)")
        bad = np.flatnonzero(~(np.isfinite(m) & (m > 0)))
        if bad.size:
            raise InputError("m", float(m[bad[0]]), "a finite mass > 0")
        self.m = m

    def internal_force(self, x):
        return np.zeros((self.n_elems, 1, self.dim))

    def stiffness(self, x):
        return np.zeros((self.n_elems, self.dim, self.dim))

    def algorithmic_force(self, x0, x1):
        return np.zeros((self.n_elems, 1, self.dim))

    def algorithmic_tangent(self, x0, x1):
        return np.zeros((self.n_elems, self.dim, self.dim))

    def mass(self):
        return self.m[:, None, None] * np.eye(self.dim)

    def energy(self, x):
        return np.zeros(x.shape[:-2] + (self.n_elems,))
