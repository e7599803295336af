"""What an assembled model says of a state beyond its equations: energies, momenta, contact forces.

:class:`Diagnostics` is the part of the :class:`~cosserat_strings.framework.core.assembly.Assembler`
that reads states rather than assembling systems; it uses the assembler's layout
(``model``, ``vector``, ``mass``, ``mass_times``, ``element_external_forces``, the dead
force and the work arrays) and adds nothing to it.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse

#: The mass over all dofs is kept dense up to this many dofs, else as CSR: the diagnostics
#: multiply it into every recorded state, n^2 a state dense against about 10 n as CSR
#: (measured: 481 states of the spread mooring, 183 dofs, 4 ms dense), while a small
#: model's CSR costs more to build than its products save.
DENSE_MASS_MAX = 64


class Diagnostics:
    """Energies, momenta and contact forces of states of the assembled model (a mixin of the assembler)."""

    def diagnostics(self, x, v) -> dict:
        """Strain, kinetic and dead-load potential energy, linear and angular momentum (about the origin).

        ``x`` and ``v`` may carry leading batch axes: shape (..., n_nodes, dim). The momenta
        come from the nodal momentum ``M v`` (the mass over all dofs, assembled once), for
        every batch entry in one sparse product (``sum_I x_I x (M v)_I`` is the angular
        momentum). Returns arrays of shape (...) for the energies, (..., dim) and (..., 3).
        """
        batch = x.shape[:-2]
        n, dim = self.model.n_nodes, self.model.dim
        rows = int(np.prod(batch, dtype=int))
        xf, vf = x.reshape(rows, n, dim), v.reshape(rows, n, dim)
        strain = np.zeros(rows)
        for g in self.model.groups:
            if g.has_internal_force:
                strain = strain + g.energy(xf).sum(axis=-1)
        V = vf.reshape(rows, n * dim)
        P = (self.full_mass() @ V.T).T  # (rows, n dim): M v for every entry
        kinetic = 0.5 * np.einsum("ri,ri->r", V, P)
        P = P.reshape(rows, n, dim)
        linear = P.sum(axis=1)
        S = np.matmul(xf.transpose(0, 2, 1), P)  # sum_I x_I (x) (M v)_I: its skew part is the angular momentum
        angular = np.zeros((rows, 3))
        if dim == 2:
            angular[:, 2] = S[:, 0, 1] - S[:, 1, 0]
        else:
            angular[:] = S[:, [1, 2, 0], [2, 0, 1]] - S[:, [2, 0, 1], [1, 2, 0]]
        return {"strain_energy": strain.reshape(batch), "kinetic_energy": kinetic.reshape(batch),
                "potential_energy": self.potential_energy(xf).reshape(batch),
                "linear_momentum": linear.reshape(batch + (dim,)), "angular_momentum": angular.reshape(batch + (3,))}

    def potential_energy(self, x) -> np.ndarray:
        """``-f . x`` of the dead loads (those with ``constant_force``: gravity, constant end
        forces), for ``x`` of shape (..., n_nodes, dim); loads that vary in time or with the
        state have no potential here."""
        dead = self._dead_force()
        if dead is None:
            return np.zeros(x.shape[:-2])
        return -(x.reshape(x.shape[:-2] + (-1,)) @ dead)

    def full_mass(self):
        """The mass over all dofs, constrained ones included (dense or CSR, assembled once)."""
        n = self.model.n_dofs
        if "M_full" not in self._work and self.storage == "dense" and self.model.n_free == n and n <= DENSE_MASS_MAX:
            self._work["M_full"] = self.mass().reshape(self.model.n_dofs, -1)  # nothing constrained: the same
        if "M_full" not in self._work:
            rows, cols, vals = [], [], []
            for dofs, g in zip(self._dofs, self.model.groups):
                k = dofs.shape[1]
                rows.append(np.repeat(dofs, k, axis=1).ravel())
                cols.append(np.tile(dofs, (1, k)).ravel())
                vals.append(g.mass().ravel())
            vals, index = np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))
            if n <= DENSE_MASS_MAX:
                M = np.zeros((n, n))
                np.add.at(M, index, vals)
            else:
                M = scipy.sparse.csr_matrix((vals, index), shape=(n, n))
            self._work["M_full"] = M
        return self._work["M_full"]

    def strain_energy(self, x) -> float:
        return float(sum(g.energy(x).sum() for g in self.model.groups))

    def kinetic_energy(self, v) -> float:
        """``1/2 v^T M v``."""
        return 0.5 * float(self.mass_times(v) @ v.reshape(-1))

    def linear_momentum(self, v) -> np.ndarray:
        """``sum_I (M v)_I``, shape (dim,)."""
        return self.mass_times(v).reshape(-1, self.model.dim).sum(axis=0)

    def angular_momentum(self, x, v) -> np.ndarray:
        """``sum_I x_I x (M v)_I`` about the origin, shape (3,) (planar models: (0, 0, Lz))."""
        return self.momenta(x, v)[2]

    def momenta(self, x, v) -> tuple:
        """The kinetic energy, linear momentum (dim,) and angular momentum (3,) of one state, from
        one ``M v`` formed element by element (no mass is assembled for them)."""
        dim = self.model.dim
        Mv = self.mass_times(v)
        P, x = Mv.reshape(-1, dim), np.asarray(x).reshape(-1, dim)
        if dim == 2:
            angular = np.array([0.0, 0.0, float(np.sum(x[:, 0] * P[:, 1] - x[:, 1] * P[:, 0]))])
        else:
            angular = np.cross(x, P).sum(axis=0)
        return 0.5 * float(Mv @ np.asarray(v).reshape(-1)), P.sum(axis=0), angular

    def contact_forces(self, x, acc, t, v=None):
        """Per-group contact forces on each element's nodes (:meth:`ElementGroup.contact_forces`).

        Fictitious (frame) loads are left out: their effect is in ``acc``, which must
        be the inertial acceleration.
        """
        ext = self.element_external_forces(x, t, fictitious=False, v=v, a=acc)
        return [g.contact_forces(x, acc, np.zeros((g.n_elems, g.n_nodes_e, g.dim)) if f is None else f)
                for g, f in zip(self.model.groups, ext)]
