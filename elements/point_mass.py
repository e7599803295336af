"""A concentrated mass at a node: inertia only, no stiffness."""
from __future__ import annotations

import numpy as np

from ..framework.core.element_group import ElementGroup


class PointMass(ElementGroup):
    """Point masses ``m`` at nodes ``conn (n_elems,)`` or ``(n_elems, 1)``: bodies such as a buoy
    or a clump weight.

    Parameters
    ----------
    m : float or ndarray, shape (n_elems,)
        The mass of each point (> 0): what gravity weighs.
    volume : float or ndarray, optional
        The volume each displaces (>= 0; default 0), which the water's
        :class:`~cosserat_strings.problems.water.hydrodynamics.Buoyancy` pushes up.
    added_mass : float or ndarray, optional
        Inertia of the water moved with each point (>= 0; default 0; MoorDyn's ``Ca`` times
        ``rho volume``): in the mass matrix, but not weighed.
    """

    name = "point-mass"
    description = "a concentrated mass at a node (inertia, no stiffness)"
    n_nodes_e = 1
    symmetric = True
    has_internal_force = False
    isotropic_mass = True

    def __init__(self, conn, *, m, volume=0.0, added_mass=0.0):
        super().__init__(conn)
        self.m = self._per_element("m", m, lambda v: v > 0, "a finite mass > 0")
        self.volume = self._per_element("volume", volume, lambda v: v >= 0, "a finite volume >= 0")
        self.added_mass = self._per_element("added_mass", added_mass, lambda v: v >= 0, "a finite mass >= 0")

    def internal_force(self, x):
        return np.zeros((self.n_elems, 1, self.dim))

    def stiffness(self, x):
        return np.zeros((self.n_elems, self.dim, self.dim))

    def algorithmic_force(self, x0, x1):
        return np.zeros((self.n_elems, 1, self.dim))

    def algorithmic_tangent(self, x0, x1):
        return np.zeros((self.n_elems, self.dim, self.dim))

    def mass(self):
        return (self.m + self.added_mass)[:, None, None] * np.eye(self.dim)

    def cell_data(self, x):
        return {"mass": np.asarray(self.m, dtype=float) * np.ones(self.n_elems)}

    def weight(self, g, shape):
        """``m g`` at each point: its added mass is inertia only."""
        return np.broadcast_to(self.m[:, None, None] * np.asarray(g, dtype=float), (self.n_elems, 1, self.dim)).copy()

    def energy(self, x):
        return np.zeros(x.shape[:-2] + (self.n_elems,))
