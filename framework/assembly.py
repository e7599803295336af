"""Vectorised assembly of residual, tangent and mass over all element groups.

The sparsity pattern of the free-dof matrices and the scatter index of every
element entry are computed once per model; each call then only fills values,
with one ``bincount`` per group. There is no Python loop over elements or nodes.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse


class Assembler:
    """Assembles a :class:`~framework.model.Model`.

    Vectors are full (``n_dofs``, constrained dofs included) so that reactions and
    contact forces can be read off; matrices are over the free dofs only, as
    ``data`` arrays in one shared CSR pattern (``indptr``, ``indices``), so that
    stiffness, load tangents and mass can be combined by adding data arrays.
    """

    def __init__(self, model):
        self.model = model
        dim, eq, n_free = model.dim, model.eq, model.n_free
        self._dofs, rows, cols = [], [], []
        for g in model.groups:
            dofs = (g.conn[:, :, None] * dim + np.arange(dim)).reshape(g.n_elems, -1)
            self._dofs.append(dofs)
            red = eq[dofs]
            rows.append(np.repeat(red, red.shape[1], axis=1).ravel())
            cols.append(np.tile(red, (1, red.shape[1])).ravel())
        rows.append(np.arange(n_free))  # keep the diagonal in the pattern
        cols.append(np.arange(n_free))
        sizes = [len(r) for r in rows]
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        keep = (rows >= 0) & (cols >= 0)
        key = rows[keep].astype(np.int64) * max(n_free, 1) + cols[keep]
        unique, inverse = np.unique(key, return_inverse=True)
        self.nnz = len(unique)
        self.indices = (unique % max(n_free, 1)).astype(np.int32)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(unique // max(n_free, 1),
                                                                 minlength=n_free))]).astype(np.int32)
        target = np.full(len(rows), -1, np.intp)
        target[keep] = inverse.ravel()
        self._scatter = []
        for part in np.split(target, np.cumsum(sizes)[:-1])[:-1]:
            mask = part >= 0
            self._scatter.append((mask, part[mask]))
        self.diagonal = target[-n_free:] if n_free else np.zeros(0, np.intp)
        self._mass_data = None

    # -- generic scatter -----------------------------------------------------------------
    def vector(self, per_group) -> np.ndarray:
        """Assemble element vectors ``[(n_elems, n_nodes_e, dim), ...]`` into ``(n_dofs,)``."""
        out = np.zeros(self.model.n_dofs)
        for dofs, vec in zip(self._dofs, per_group):
            if vec is not None:
                out += np.bincount(dofs.ravel(), weights=vec.ravel(), minlength=self.model.n_dofs)
        return out

    def matrix(self, per_group) -> np.ndarray:
        """Assemble element matrices ``[(n_elems, n_dofs_e, n_dofs_e), ...]`` into CSR ``data``."""
        data = np.zeros(self.nnz)
        for (mask, index), mat in zip(self._scatter, per_group):
            if mat is not None:
                data += np.bincount(index, weights=mat.reshape(-1)[mask], minlength=self.nnz)
        return data

    def csr(self, data) -> scipy.sparse.csr_matrix:
        n = self.model.n_free
        return scipy.sparse.csr_matrix((data, self.indices, self.indptr), shape=(n, n))

    # -- the physics, assembled ----------------------------------------------------------
    def internal_force(self, x) -> np.ndarray:
        """``f_int = d Psi / d x``, shape (n_dofs,)."""
        return self.vector([g.internal_force(x) for g in self.model.groups])

    def internal_force_and_stiffness(self, x):
        """``f_int`` (n_dofs,) and the free-dof stiffness ``K`` as CSR data (nnz,)."""
        pairs = [g.force_and_stiffness(x) for g in self.model.groups]
        return self.vector([p[0] for p in pairs]), self.matrix([p[1] for p in pairs])

    def element_external_forces(self, x, t, fictitious=True):
        """Per-group element-level external forces (``None`` where a group has none)."""
        out = []
        for g in self.model.groups:
            total = None
            for ld in self.model.loads:
                if ld.fictitious and not fictitious:
                    continue
                f = ld.element_forces(g, x, t)
                if f is not None:
                    total = f if total is None else total + f
            out.append(total)
        return out

    def external_force(self, x, t) -> np.ndarray:
        """``f_ext`` from every load at state ``x`` and time ``t``, shape (n_dofs,)."""
        f = self.vector(self.element_external_forces(x, t))
        for ld in self.model.loads:
            fn = ld.nodal_forces(self.model, x, t)
            if fn is not None:
                f += fn.reshape(-1)
        return f

    def external_tangent(self, x, t):
        """``d f_ext / d x`` over the free dofs as CSR data, or ``None`` for dead loads."""
        mats = []
        for g in self.model.groups:
            total = None
            for ld in self.model.loads:
                k = ld.element_tangents(g, x, t)
                if k is not None:
                    total = k if total is None else total + k
            mats.append(total)
        return None if all(m is None for m in mats) else self.matrix(mats)

    def mass(self) -> np.ndarray:
        """Free-dof mass matrix as CSR data (nnz,), computed once."""
        if self._mass_data is None:
            self._mass_data = self.matrix([g.mass() for g in self.model.groups])
        return self._mass_data

    def mass_times(self, acc) -> np.ndarray:
        """``M acc`` over all dofs (constrained ones included), shape (n_dofs,)."""
        return self.vector([g.mass_times(acc) for g in self.model.groups])

    # -- energies and momenta ----------------------------------------------------------
    def strain_energy(self, x) -> float:
        return float(sum(g.energy(x).sum() for g in self.model.groups))

    def kinetic_energy(self, v) -> float:
        """``1/2 v^T M v`` (eqn 10 summed over the Cosserat points)."""
        return 0.5 * float(self.mass_times(v) @ v.reshape(-1))

    def linear_momentum(self, v) -> np.ndarray:
        """``sum_I (M v)_I``, shape (dim,)."""
        return self.mass_times(v).reshape(-1, self.model.dim).sum(axis=0)

    def angular_momentum(self, x, v) -> np.ndarray:
        """``sum_I x_I x (M v)_I`` about the origin, shape (3,) (planar models: (0, 0, Lz))."""
        p = self.mass_times(v).reshape(-1, self.model.dim)
        if self.model.dim == 2:
            return np.array([0.0, 0.0, float(np.sum(x[:, 0] * p[:, 1] - x[:, 1] * p[:, 0]))])
        return np.cross(x, p).sum(axis=0)

    def contact_forces(self, x, acc, t):
        """Per-group contact forces on each element's nodes (eqn 18 for the string).

        Fictitious (frame) loads are left out: their effect is in ``acc``, which must
        be the inertial acceleration.
        """
        ext = self.element_external_forces(x, t, fictitious=False)
        return [g.contact_forces(x, acc, np.zeros((g.n_elems, g.n_nodes_e, g.dim)) if f is None else f)
                for g, f in zip(self.model.groups, ext)]
