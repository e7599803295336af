"""Vectorised assembly of residual, tangent and mass over all element groups.

The sparsity pattern of the free-dof matrices and the scatter index of every
element entry are computed once per model; each call then only fills values,
with one ``bincount`` per group. There is no Python loop over elements or nodes.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse

from . import jit, linalg
from .compiled import NoForce, add_element_force, add_element_tangent, add_step_system
from .diagnostics import Diagnostics
from .errors import DomainError
from .loads import Load


@jit.jit
def _scatter_add(out, index, values):
    """``out[index[k]] += values[k]`` for every k (``np.add.at``, compiled)."""
    for k in range(index.size):
        out[index[k]] += values[k]


class Assembled(NamedTuple):
    """Internal force and tangent from one evaluation, with the scale of the force's round-off."""

    force: np.ndarray        #: ``f_int``, shape (n_dofs,)
    stiffness: np.ndarray    #: free-dof ``K`` as flat ``data`` (size,): a buffer, overwritten by the next call
    force_scale: float       #: the largest element force before assembly


class Assembler(Diagnostics):
    """Assembles a :class:`~cosserat_strings.framework.core.model.Model`; get it from
    :meth:`Model.assembler <cosserat_strings.framework.core.model.Model.assembler>`,
    which builds it once.

    Vectors are full (``n_dofs``, constrained dofs included) so that reactions and
    contact forces can be read off. Matrices are over the free dofs only, as flat
    ``data`` arrays in one shared storage, so that stiffness, load tangents and mass
    combine by adding data arrays; :meth:`as_matrix` wraps ``data`` for the solver.
    The storage is chosen once from the sparsity pattern:

    - ``"dense"`` for tiny systems (``n_free <= DENSE_MAX``);
    - ``"banded"`` (LAPACK band storage) when the bandwidth is small, as for open chains;
    - ``"cyclic"`` (band storage plus a few corner entries) when only some entries lie far
      from the diagonal, as for closed rings: solved by a banded factor and a low-rank
      correction, at the cost per point of an open chain;
    - ``"sparse"`` (CSR) otherwise, as for nets.
    """

    def __init__(self, model, storage: str | None = None):
        self.model = model
        dim, eq, n = model.dim, model.eq, model.n_free
        self._dofs, reduced = [], []
        bandwidth, n_entries = 0, n
        for g in model.groups:
            dofs = (g.conn[:, :, None] * dim + np.arange(dim)).reshape(g.n_elems, -1)
            self._dofs.append(dofs)
            red = eq[dofs]
            reduced.append(red)
            valid = red >= 0
            if valid.any():
                hi = np.where(valid, red, -1).max(axis=1)
                lo = np.where(valid, red, np.iinfo(red.dtype).max).min(axis=1)
                some = valid.any(axis=1)
                bandwidth = max(bandwidth, int(np.max(hi[some] - lo[some])))
            n_entries += red.shape[0] * red.shape[1] ** 2
        self.bandwidth = bandwidth
        dense = storage == "dense" or (storage is None and n <= linalg.DENSE_MAX)
        banded = storage == "banded" or (storage is None and not dense and (2 * bandwidth + 1) * n <= 4 * n_entries)
        # the far entries of a closed ring, where the band would not do (an open chain's set-up skips them)
        corners, near_width = (None, 0) if dense or banded else self._corners(reduced, n)
        if storage is None:
            if dense:
                storage = "dense"
            elif banded:
                storage = "banded"
            elif (corners is not None and (2 * near_width + 1) * n <= 4 * n_entries
                  and np.unique(corners % n).size <= max(8, n // 16)):
                storage = "cyclic"
            else:
                storage = "sparse"
        if storage not in ("dense", "banded", "sparse", "cyclic"):
            raise ValueError(f"unknown storage {storage!r}")
        if storage == "cyclic" and corners is None:
            raise ValueError("cyclic storage needs entries far from the diagonal (a closed ring)")
        self.storage = storage
        diag = np.arange(n, dtype=np.int64)
        if storage == "cyclic":
            self.bandwidth = near_width
            self._corner_keys = corners
            band = (2 * near_width + 1) * n
            self.size = band + len(corners)
            self.diagonal_index = near_width * n + diag
        elif storage == "dense":
            self.size = n * n
            self.diagonal_index = diag * n + diag
        elif storage == "banded":
            self.size = (2 * bandwidth + 1) * n
            self.diagonal_index = bandwidth * n + diag
        else:
            keys = [diag * n + diag]
            for red in reduced:
                r, c = red[:, :, None].astype(np.int64), red[:, None, :]
                keys.append(np.where((r >= 0) & (c >= 0), r * n + c, -1).ravel())
            key = np.unique(np.concatenate(keys))
            key = key[key >= 0]
            self.size = len(key)
            self.indices = (key % n).astype(np.int32)
            self.indptr = np.concatenate([[0], np.cumsum(np.bincount(key // n, minlength=n))]).astype(np.int32)
            self.diagonal_index = np.searchsorted(key, diag * n + diag)
            self._key = key
        index_type = np.int32 if self.size < 2**31 - 1 else np.int64
        # each element entry's place in ``data``; entries that touch a constrained dof go
        # to a dump slot at index ``size``
        self._scatter = [self._flat_index(red, index_type) for red in reduced]
        self._key = None
        self._mass_data = None
        self._work = {}
        self._mass_norm = None
        self.symmetric_stiffness = all(g.symmetric for g in model.groups)
        self.symmetric = self.symmetric_stiffness and all(ld.symmetric_tangent for ld in model.loads)

    @staticmethod
    def _corners(reduced, n):
        """Sorted keys ``r n + c`` of the free-dof entries with ``|r - c| > n/2`` (None if none),
        and the largest ``|r - c|`` of the others."""
        keys, width = [], 0
        for red in reduced:
            r, c = red[:, :, None].astype(np.int64), red[:, None, :].astype(np.int64)
            valid = (r >= 0) & (c >= 0)
            off = np.abs(r - c)
            far = valid & (off > n // 2)
            width = max(width, int(np.where(valid & ~far, off, 0).max(initial=0)))
            keys.append((r * n + c)[far])
        keys = np.unique(np.concatenate(keys)) if keys else np.zeros(0, np.int64)
        return (keys if keys.size else None), width

    def _flat_index(self, red, index_type):
        n = self.model.n_free
        r = red[:, :, None].astype(np.int64)
        c = red[:, None, :].astype(np.int64)
        if self.storage == "dense":
            flat = r * n + c
        elif self.storage == "banded":
            flat = (self.bandwidth + r - c) * n + c
        elif self.storage == "cyclic":
            band = (2 * self.bandwidth + 1) * n
            far = np.abs(r - c) > n // 2
            flat = np.where(far, band + np.searchsorted(self._corner_keys, r * n + c),
                            (self.bandwidth + r - c) * n + c)
        else:
            flat = np.searchsorted(self._key, r * n + c)
        flat[(r < 0) | (c < 0)] = self.size
        return flat.astype(index_type).ravel()

    # -- generic scatter -----------------------------------------------------------------
    def vector(self, per_group) -> np.ndarray:
        """Assemble element vectors ``[(n_elems, n_nodes_e, dim), ...]`` into ``(n_dofs,)``."""
        out = np.zeros(self.model.n_dofs)
        for dofs, vec in zip(self._dofs, per_group):
            if vec is None:
                continue
            if jit.available() and dofs.size >= 100_000:  # large: no temporary the size of out per group
                _scatter_add(out, dofs.reshape(-1), np.ascontiguousarray(vec, dtype=float).reshape(-1))
            else:
                out += np.bincount(dofs.ravel(), weights=vec.ravel(), minlength=self.model.n_dofs)
        return out

    def matrix(self, per_group, out=None) -> np.ndarray:
        """Assemble element matrices ``[(n_elems, n_dofs_e, n_dofs_e), ...]`` into flat ``data``.

        ``out``, an array of shape (size + 1,), is overwritten and its first ``size``
        entries returned (the last is the dump slot of constrained entries).
        """
        if out is None or self.size < 100_000:  # small: bincount's per-call cost is lower
            data = None
            for index, mat in zip(self._scatter, per_group):
                if mat is not None:
                    part = np.bincount(index, weights=mat.reshape(-1), minlength=self.size + 1)
                    data = part if data is None else data + part
            return np.zeros(self.size) if data is None else data[:self.size]
        out.fill(0.0)  # large: accumulate into the caller's buffer, no new pages to fault in
        for index, mat in zip(self._scatter, per_group):
            if mat is not None:
                if jit.available():
                    _scatter_add(out, index, mat.reshape(-1))
                else:
                    np.add.at(out, index, mat.reshape(-1))
        return out[:self.size]

    def as_matrix(self, data, symmetric: bool | None = None, lower: bool = False):
        """The free-dof matrix of ``data`` in this assembler's storage, ready for :func:`factorize`.

        ``symmetric`` (default: every group and load declares a symmetric tangent) lets
        banded systems try Cholesky first. ``lower``: ``data`` is the stiffness of
        :meth:`internal_force_and_stiffness` asked for with ``lower=True`` (a symmetric band
        matrix then, its upper half filled in only if something needs it).
        """
        n = self.model.n_free
        symmetric = self.symmetric if symmetric is None else symmetric
        if self.storage == "dense":
            return data.reshape(n, n)
        if self.storage == "banded":
            lower = self._lower(lower)
            return linalg.BandedMatrix(data.reshape(2 * self.bandwidth + 1, n), self.bandwidth, symmetric or lower,
                                       lower)
        if self.storage == "cyclic":
            band = (2 * self.bandwidth + 1) * n
            keys = self._corner_keys
            return linalg.CyclicBandedMatrix(data[:band].reshape(2 * self.bandwidth + 1, n), self.bandwidth,
                                             keys // n, keys % n, data[band:self.size], symmetric)
        return scipy.sparse.csr_matrix((data, self.indices, self.indptr), shape=(n, n))

    def csr(self, data) -> scipy.sparse.csr_matrix:
        """``data`` as a scipy CSR matrix, whatever the storage (for inspection and tests)."""
        A = self.as_matrix(data)
        if isinstance(A, linalg.BandedMatrix):
            return A.tocsr()
        return scipy.sparse.csr_matrix(A)

    # -- the physics, assembled ----------------------------------------------------------
    def internal_force(self, x):
        """``f_int = d Psi / d x``, shape (n_dofs,) (the largest element force comes with the
        tangent: :meth:`internal_force_and_stiffness`)."""
        compiled = self._compiled_forces()
        if compiled is not None:  # every group with a force has a compiled one: assembled at once
            f = np.zeros((self.model.n_nodes, self.model.dim))
            for data in compiled:
                bad = add_element_force(x, data, f)
                if bad >= 0:
                    raise DomainError("the state left the element's domain (a vanished director, "
                                      "stretch a <= 0)", element=int(bad))
            return f.reshape(-1)
        return self.vector([g.internal_force(x) for g in self.model.groups])

    def force_roundoff(self, x) -> float:
        """The largest round-off of an element force at ``x`` (:meth:`ElementGroup.force_roundoff`)."""
        return max((g.force_roundoff(x) for g in self.model.groups), default=0.0)

    def _compiled_forces(self):
        """The compiled-force records of the groups with internal force, or None unless all have one."""
        if "compiled_forces" not in self._work:
            groups = [g for g in self.model.groups if g.has_internal_force]
            data = [g.compiled_force() for g in groups] if jit.available() else [None]
            self._work["compiled_forces"] = None if any(d is None for d in data) else data
        return self._work["compiled_forces"]

    def compiled_parts(self, loads):
        """Per group, ``(force record, connectivity, load records)`` for the compiled passes over
        elements and loads (:func:`~.compiled.add_step_system`) under ``loads``: every group with
        internal force has a compiled force, every load offers a compiled record on each group
        it acts on (:meth:`Load.compiled`; a point group, without force, visits the loads on it
        through :data:`~.compiled.NoForce`), every group with force has some load on it, and
        none gives nodal forces; else None. Each group's records are sorted by kind: one
        compiled signature per set of load kinds."""
        key = ("compiled_parts",) + tuple(id(ld) for ld in loads)  # the model's loads: fixed for it
        if key not in self._work:
            self._work[key] = self._compiled_parts(loads)
        return self._work[key]

    def _compiled_parts(self, loads):
        m = self.model
        forced = [g for g in m.groups if g.has_internal_force]
        if not jit.available() or not forced or any(g.compiled_force() is None for g in forced):
            return None
        if any(ld.nodal_forces(m, m.X, 0.0) is not None for ld in loads):
            return None
        zero = np.zeros_like(m.X)
        parts = []
        for group in m.groups:  # each group with internal force or with loads on it
            records = []
            for ld in loads:
                data = ld.compiled(group)
                if data is None:
                    if ld.forces(group, m.X, 0.0, zero, zero) is not None:
                        return None  # a load on this group without a compiled record
                    continue
                records.append(data)
            if group.has_internal_force and not records:
                return None  # the compiled pass unrolls the loads on each group: none is no tuple to unroll
            if records:
                records.sort(key=lambda data: type(data).__name__)
                force = group.compiled_force() if group.has_internal_force else NoForce(group.n_elems)
                parts.append((force, group.conn, tuple(records)))
        return tuple(parts)

    def _real_forces(self, x, t, v, a):
        """``(f_int, f_ext)`` (n_dofs,) at state ``x`` (velocity ``v``, acceleration ``a``) and
        time ``t``, the fictitious loads left out: through one compiled pass over elements and
        loads where every load compiles (:meth:`compiled_parts`), else :meth:`internal_force` and
        the numpy loads, the reference the compiled pass is tested against. (The solvers' starts
        and the static residual keep the numpy loads: there the pass would be compiled for each
        new combination of loads; measured on an empty cache, a first ``cosserat run
        mooring-line --set analysis=dynamic`` took 59 s against 47 s, to save half a
        millisecond a run warm.)"""
        m = self.model
        varying = [ld for ld in m.loads if not ld.constant_force and not ld.fictitious]
        dead = self._real_dead_force().copy()
        parts = self.compiled_parts(varying) if varying else None
        if parts is None:
            return self.internal_force(x), dead + self._external(varying, x, t, v, a) if varying else dead
        state = (x, v, a, float(t))
        layout = (1, int(m.n_free), int(self.bandwidth), np.zeros(0, dtype=np.int64))
        f_int = np.zeros(m.n_dofs)
        for data, conn, records in parts:
            bad = add_step_system(state, data, records, (conn, m.eq, layout), (0.0, 0.0, 0.0), (f_int, dead),
                                  np.zeros(0))
            if bad >= 0:
                raise DomainError("the state left the element's domain", element=int(bad))
        return f_int, dead

    def _real_dead_force(self):
        """The force of the loads with ``constant_force`` that are not fictitious, assembled once."""
        if "fext_constant_real" not in self._work:
            constant = [ld for ld in self.model.loads if ld.constant_force and not ld.fictitious]
            self._work["fext_constant_real"] = (self._external(constant, self.model.X, 0.0) if constant
                                                else np.zeros(self.model.n_dofs))
        return self._work["fext_constant_real"]

    def support_forces(self, nodes, t, x, v, acc) -> np.ndarray:
        """The force the rest of the world exerts at ``nodes`` in each of the states ``x``, ``v``,
        ``acc`` (n_states, n_nodes, dim) at times ``t`` (n_states,): ``f_int + M acc - f_ext``
        there (fictitious loads left out, as in :meth:`contact_forces`), shape (n_states,
        len(nodes), dim): the supports' reaction, the loads there (nodal ones too) left out. At a
        node that one element alone touches and no nodal load acts on, it is that element's
        contact force there (each state by :meth:`_real_forces`)."""
        m = self.model
        nodes = np.asarray(nodes, dtype=np.intp)
        M = self.full_mass()
        out = np.empty((len(t), nodes.size, m.dim))
        for r in range(len(t)):  # a state at a time: one compiled pass (or a vectorised assembly) each
            xr, vr, ar = (np.ascontiguousarray(a[r], dtype=float) for a in (x, v, acc))
            f_int, f_ext = self._real_forces(xr, float(t[r]), vr, ar)
            out[r] = (f_int + M @ ar.reshape(-1) - f_ext).reshape(-1, m.dim)[nodes]
        return out

    def _buffers(self, g):
        """Per-group output arrays reused across calls (large chains then allocate nothing)."""
        key = id(g)
        if key not in self._work:
            self._work[key] = (np.empty((g.n_elems, g.n_nodes_e, g.dim)),
                               np.empty((g.n_elems, g.n_dofs_e, g.n_dofs_e)))
        return self._work[key]

    def internal_force_and_stiffness(self, x, lower: bool = False) -> Assembled:
        """``f_int`` (n_dofs,), the free-dof stiffness ``K`` as flat ``data`` (size,) and the
        largest element force (the scale of the assembled force's round-off).

        ``lower``: the caller reads no more than the diagonal and the rows below it of the
        symmetric tangent (a Cholesky factor; pass the data on as ``as_matrix(K, lower=True)``).
        In band storage, with every group's tangent symmetric, the rows above are then
        neither zeroed nor assembled: measured, 12 % of a Newton iteration on a long chain.

        The ``K`` array is a buffer of this assembler, overwritten by the next call:
        copy it to keep it.
        """
        if "K" not in self._work:
            self._work["K"] = np.empty(self.size + 1)
        compiled = self._compiled_forces() if self.storage != "sparse" else None
        if compiled is not None:  # one compiled pass per group: each element scattered as it is formed
            f, K, scale = np.zeros(self.model.n_dofs), self._work["K"], np.zeros(1)
            lower = self._lower(lower)
            if lower:  # the diagonal's row of the band and those below it
                K[self.bandwidth * self.model.n_free:self.size] = 0.0
            else:
                K.fill(0.0)
            layout = self._layout(lower)
            forced = [g for g in self.model.groups if g.has_internal_force]
            for g, data in zip(forced, compiled):
                bad = add_element_tangent(x, data, g.conn, self.model.eq, layout, f, K, scale)
                if bad >= 0:
                    raise DomainError("the state left the element's domain (a vanished director, "
                                      "stretch a <= 0)", element=int(bad))
            return Assembled(f, K[:self.size], float(scale[0]))
        pairs = [g.force_and_stiffness(x, out=self._buffers(g)) for g in self.model.groups]
        scale = max(float(np.abs(p[0]).max(initial=0.0)) for p in pairs)
        return Assembled(self.vector([p[0] for p in pairs]),
                         self.matrix([p[1] for p in pairs], out=self._work["K"]), scale)

    def lower_half(self, symmetric: bool = True):
        """The slice of flat matrix data that holds the diagonal and the rows below it, where a
        request for the lower half alone is taken (:meth:`internal_force_and_stiffness` with
        ``lower``) and ``symmetric`` (what is added to it is symmetric too); else None."""
        if not (symmetric and self._lower(True)):
            return None
        return slice(self.bandwidth * self.model.n_free, self.size)

    def _lower(self, lower: bool) -> bool:
        """Whether a request for the lower half alone is taken: band storage, every group symmetric."""
        return bool(lower) and self.storage == "banded" and self.symmetric_stiffness

    def _layout(self, lower: bool = False):
        """The storage as :func:`~cosserat_strings.framework.core.compiled.add_element_tangent` reads it
        (``lower``: the band's lower half alone)."""
        key = ("layout", lower)
        if key not in self._work:
            kind = 3 if lower else {"dense": 0, "banded": 1, "cyclic": 2}[self.storage]
            keys = self._corner_keys if self.storage == "cyclic" else np.zeros(0, dtype=np.int64)
            u = 0 if self.storage == "dense" else self.bandwidth
            self._work[key] = (kind, int(self.model.n_free), int(u), np.ascontiguousarray(keys, dtype=np.int64))
        return self._work[key]

    def algorithmic_force(self, x0, x1) -> np.ndarray:
        """Discrete gradient of the strain energy between two states, shape (n_dofs,)."""
        return self.vector([g.algorithmic_force(x0, x1) for g in self.model.groups])

    def algorithmic_tangent(self, x0, x1) -> np.ndarray:
        """``d f_alg / d x1`` over the free dofs as flat data (not symmetric in general)."""
        return self.matrix([g.algorithmic_tangent(x0, x1) for g in self.model.groups])

    def element_external_forces(self, x, t, fictitious=True, loads=None, v=None, a=None):
        """Per-group element-level external forces (``None`` where a group has none); ``v``
        (None: at rest) reaches the velocity-dependent loads, ``a`` (None: none) the
        acceleration-dependent ones."""
        out = []
        for g in self.model.groups:
            total = None
            for ld in self.model.loads if loads is None else loads:
                if ld.fictitious and not fictitious:
                    continue
                f = ld.forces(g, x, t, v, a)
                if f is not None:
                    total = f if total is None else total + f
            out.append(total)
        return out

    @property
    def velocity_dependent(self) -> bool:
        """Whether a load depends on the velocity (then pass ``v`` to the external force)."""
        return any(ld.velocity_dependent for ld in self.model.loads)

    @property
    def acceleration_dependent(self) -> bool:
        """Whether a load depends on the acceleration (added mass: pass ``a`` to the external force)."""
        return any(ld.acceleration_dependent for ld in self.model.loads)

    def _external(self, loads, x, t, v=None, a=None):
        f = self.vector(self.element_external_forces(x, t, loads=loads, v=v, a=a))
        for ld in loads:
            fn = ld.nodal_forces(self.model, x, t)
            if fn is not None:
                f += fn.reshape(-1)
        return f

    def external_force(self, x, t, v=None, a=None) -> np.ndarray:
        """``f_ext`` from every load at state ``x`` and time ``t``, shape (n_dofs,); ``v``, the
        velocity (None: at rest), and ``a``, the acceleration (None: none), reach the loads
        that depend on them.

        Loads that declare a ``constant_force`` are assembled once and kept."""
        fixed, varying = self._dead_force(), self._work["fext_varying"]
        if not varying:
            return np.zeros(self.model.n_dofs) if fixed is None else fixed.copy()
        f = self._external(varying, x, t, v, a)
        return f if fixed is None else f + fixed

    def constant_external_force(self) -> np.ndarray:
        """The force of the loads with ``constant_force`` alone, shape (n_dofs,) (compiled
        integrators add the others themselves)."""
        fixed = self._dead_force()
        return np.zeros(self.model.n_dofs) if fixed is None else fixed.copy()

    def _dead_force(self):
        """The force of the loads with ``constant_force``, assembled once (None without any)."""
        if "fext_constant" not in self._work:
            constant = [ld for ld in self.model.loads if ld.constant_force]
            self._work["fext_constant"] = self._external(constant, self.model.X, 0.0) if constant else None
            self._work["fext_varying"] = [ld for ld in self.model.loads if not ld.constant_force]
        return self._work["fext_constant"]

    def external_tangent(self, x, t, v=None, a=None):
        """``d f_ext / d x`` over the free dofs as flat data, or ``None`` for dead loads (``v``
        and ``a`` as in :meth:`external_force`).

        Assembled once when every load with a tangent declares it constant."""
        loads = [ld for ld in self.model.loads if type(ld).element_tangents is not Load.element_tangents]
        if loads and all(ld.constant_tangent for ld in loads):
            if "Kext" not in self._work:
                self._work["Kext"] = self._external_tangent(x, t)
            return self._work["Kext"]
        return self._external_tangent(x, t, v, a)

    def external_inertia(self, x, t):
        """``-d f_ext / d a`` over the free dofs as flat data (added mass), or ``None`` where no
        load depends on the acceleration."""
        if not self.acceleration_dependent:
            return None
        return self._per_group(lambda ld, g: ld.element_inertia(g, x, t))

    def external_damping(self, x, t, v=None):
        """``-d f_ext / d v`` over the free dofs as flat data, or ``None`` where no load depends
        on the velocity."""
        if not self.velocity_dependent:
            return None
        return self._per_group(lambda ld, g: ld.element_damping(g, x, t, v=v))

    def _external_tangent(self, x, t, v=None, a=None):
        return self._per_group(lambda ld, g: ld.tangents(g, x, t, v, a))

    def _per_group(self, element_matrix):
        """The sum over loads of ``element_matrix(load, group)`` assembled, or None if all are None."""
        mats = []
        for g in self.model.groups:
            total = None
            for ld in self.model.loads:
                k = element_matrix(ld, g)
                if k is not None:
                    total = k if total is None else total + k
            mats.append(total)
        return None if all(m is None for m in mats) else self.matrix(mats)

    def mass(self) -> np.ndarray:
        """Free-dof mass matrix as flat ``data`` (size,) in this storage, computed once."""
        if self._mass_data is None:
            self._mass_data = self.matrix([g.mass() for g in self.model.groups])
        return self._mass_data

    def scalar_mass(self):
        """The free-node mass ``M_s`` where the free-dof mass is ``M_s (x) I_dim`` (every group's
        mass isotropic, every node wholly free or wholly constrained), read off :meth:`mass`
        (every ``dim``-th row and column), in this storage: a dense array, a
        :class:`~.linalg.BandedMatrix` (or its cyclic kind) or CSR. None where it has no such part."""
        m = self.model
        dim, n = m.dim, m.n_free
        if n % dim or not all(g.isotropic_mass for g in m.groups):
            return None
        free = m.free.reshape(-1, dim)
        if np.any(free != free[:, :1] + np.arange(dim)):
            return None
        data = self.mass()
        if self.storage == "dense":
            return data.reshape(n, n)[::dim, ::dim]
        if self.storage == "sparse":
            return self.as_matrix(data)[::dim][:, ::dim]
        u = self.bandwidth
        us = u // dim  # M_s[i, j] = M[dim i, dim j] = ab[u + dim (i - j), dim j]
        ab = data[:(2 * u + 1) * n].reshape(2 * u + 1, n)[u - dim * us:u + dim * us + 1:dim, ::dim]
        if self.storage == "banded":
            return linalg.BandedMatrix(np.ascontiguousarray(ab), us, True)
        keys = self._corner_keys
        r, c = keys // n, keys % n
        scalar = (r % dim == 0) & (c % dim == 0)
        return linalg.CyclicBandedMatrix(np.ascontiguousarray(ab), us, r[scalar] // dim, c[scalar] // dim,
                                         data[(2 * u + 1) * n:self.size][scalar], True)

    def mass_norm(self) -> float:
        """``max_i sum_j |M_ij|`` over the free dofs (the lumped mass of the heaviest dof)."""
        if self._mass_norm is None:
            M = abs(self.csr(self.mass()))
            self._mass_norm = float((M @ np.ones(self.model.n_free)).max(initial=0.0))
        return self._mass_norm

    def banded_mass(self):
        """The free-dof mass in LAPACK general band storage (the assembler's half-bandwidth) and
        its block ``M_fp`` (n_free, n_fixed) coupling the constrained dofs' accelerations to the
        free dofs, formed once (a study that runs one model many times forms them once)."""
        if "banded_mass" not in self._work:
            m = self.model
            band = linalg.BandedMatrix.from_matrix(self.csr(self.mass()), self.bandwidth).ab
            M = self.full_mass()  # the free rows' entries in the constrained columns
            M_fp = M[np.ix_(m.free, m.fixed)] if isinstance(M, np.ndarray) else M[m.free][:, m.fixed].toarray()
            self._work["banded_mass"] = (band, np.ascontiguousarray(M_fp, dtype=float))
        return self._work["banded_mass"]

    def mass_times(self, acc) -> np.ndarray:
        """``M acc`` over all dofs (constrained ones included), shape (n_dofs,)."""
        return self.vector([g.mass_times(acc) for g in self.model.groups])
