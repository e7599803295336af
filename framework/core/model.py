"""The model: reference nodes, element groups, constraints, loads and the dof map.

Declare everything, then the constructor finalizes once: groups are bound to the
reference nodes, the constrained and free degrees of freedom are numbered, and
the initial state is checked. Degree of freedom ``node * dim + component``.
The model owns its assembled system: :meth:`Model.assembler` builds the scatter
indices once and every solver, callback and post-processor reuses them.
"""
from __future__ import annotations

import copy

import numpy as np

from .assembly import Assembler
from .constraints import Constraint
from .element_group import ElementGroup
from .errors import InputError
from .loads import Load
from .validation import finite_array, real


_NO_DOFS = (np.zeros(0), np.zeros(0), np.zeros(0))


class Model:
    """A discretised structure (element groups over shared nodes) ready for the assembler.

    Parameters
    ----------
    X : array_like, shape (n_nodes, dim)
        Reference positions, ``dim`` 2 or 3.
    groups : sequence of ElementGroup
    constraints : sequence of Constraint, optional
    loads : sequence of Load, optional
    x0 : array_like, shape (n_nodes, dim), optional
        Initial positions (default ``X``); also the static solver's first guess.
    v0 : array_like, shape (n_nodes, dim), optional
        Initial velocities (default zero).
    xi : array_like, shape (n_nodes,), optional
        Material coordinate of each node: the arc length of the natural (stress-free)
        length from the first node, for plots and output. Give it whenever the
        reference positions ``X`` are not stress-free (a line longer than its span,
        say); the default is the arc length of ``X`` (plots of a chain of string elements
        then use the arc length of the elements' natural lengths ``D`` instead).
    """

    def __init__(self, X, groups, constraints=(), loads=(), x0=None, v0=None, xi=None):
        X = finite_array("X", X, ndim=2)
        if X.shape[1] not in (2, 3) or X.shape[0] < 1:
            raise InputError("X", f"array of shape {X.shape}", "shape (n_nodes, dim) with dim 2 or 3")
        if np.abs(X).max() > 1e150:  # squared lengths and their forces would overflow
            raise InputError("X", f"a coordinate of {np.abs(X).max():.3g}", "coordinates within 1e150 in size, where "
                             "lengths squared stay finite in double precision: set the scene's lengths (length, span, "
                             "depth, ...) to values of a sensible unit")
        self.X = X
        self.n_nodes, self.dim = X.shape
        self.n_dofs = self.n_nodes * self.dim
        self.groups = list(groups)
        if not self.groups:
            raise InputError("groups", [], "at least one element group")
        for g in self.groups:
            if not isinstance(g, ElementGroup):
                raise InputError("groups", g, "ElementGroup instances")
            g.setup(X)
        used = np.zeros(self.n_nodes, bool)
        for g in self.groups:
            used[g.conn.ravel()] = True
        if not used.all():
            raise InputError("X", f"node {int(np.flatnonzero(~used)[0])} belongs to no element",
                             "every node in at least one element group")
        self.constraints = list(constraints)
        for c in self.constraints:
            if not isinstance(c, Constraint):
                raise InputError("constraints", c, "Constraint instances")
        self.loads = list(loads)
        for ld in self.loads:
            if not isinstance(ld, Load):
                raise InputError("loads", ld, "Load instances")
        self._number_dofs()
        for ld in self.loads:  # after the numbering: a load may ask which dofs are held
            ld.bind(self)
        self.x0 = X.copy() if x0 is None else finite_array("x0", x0, shape=X.shape)
        self.v0 = np.zeros_like(X) if v0 is None else finite_array("v0", v0, shape=X.shape)
        self.a0 = None  # accelerations of a continued run (with_state)
        self.resume = None
        self.t0 = 0.0  # the time a continued run starts at (with_state)
        self.xi_given = xi is not None
        if xi is None:
            xi = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))])
        self.xi = finite_array("xi", xi, shape=(self.n_nodes,))
        self._assemblers: dict = {}

    def assembler(self, storage: str | None = None) -> Assembler:
        """The assembled system of this model, built once per storage and cached.

        ``storage`` (``"dense"``, ``"banded"``, ``"sparse"``) defaults to the choice the
        sparsity pattern suggests; see :class:`~cosserat_strings.framework.core.assembly.Assembler`.
        """
        if storage not in self._assemblers:
            asm = Assembler(self, storage)
            self._assemblers[storage] = asm
            self._assemblers.setdefault(asm.storage, asm)
        return self._assemblers[storage]

    def with_stiffness(self, factor: float):
        """The model with every group's stiffness scaled by ``factor`` (a new model with its own
        assembler), or None unless every group with internal force can be scaled."""
        groups = [g.with_stiffness(factor) if g.has_internal_force else g for g in self.groups]
        if any(g is None for g in groups):
            return None
        return Model(self.X, groups, constraints=self.constraints, loads=self.loads, x0=self.x0, v0=self.v0,
                     xi=self.xi)

    def with_loads(self, loads) -> "Model":
        """The model with other loads (a new model with its own assembler), started as this one."""
        return Model(self.X, self.groups, constraints=self.constraints, loads=loads, x0=self.x0, v0=self.v0,
                     xi=self.xi)

    def with_state(self, x0=None, v0=None, a0=None, resume=None, t0: float = 0.0) -> "Model":
        """The same model (groups, constraints, loads and assembled system shared) started
        from other initial positions and velocities; a run that continues another also gives
        its accelerations ``a0`` (else they are computed from the balance), its solver's
        ``resume`` record (:meth:`TimeIntegrator.solver_state`) and the time ``t0`` it goes on
        from (a whole number of its steps: the loads and supports see the time as it runs on)."""
        other = copy.copy(self)
        other.t0 = real("t0", t0, low=0.0)
        if x0 is not None:
            other.x0 = finite_array("x0", x0, shape=self.X.shape)
        if v0 is not None:
            other.v0 = finite_array("v0", v0, shape=self.X.shape)
        other.a0 = None if a0 is None else finite_array("a0", a0, shape=self.X.shape)
        other.resume = resume
        return other

    def _number_dofs(self):
        if not self.constraints:  # every dof free, numbered as it stands
            self.fixed = np.zeros(0, np.intp)
            self.free, self.eq = np.arange(self.n_dofs, dtype=np.intp), np.arange(self.n_dofs, dtype=np.intp)
            self.n_free = self.n_dofs
            return
        parts = [np.asarray(c.dofs(self), dtype=np.intp) for c in self.constraints]
        fixed = np.concatenate(parts) if parts else np.zeros(0, np.intp)
        if len(np.unique(fixed)) != len(fixed):
            dup = int(fixed[np.argsort(fixed)][np.flatnonzero(np.diff(np.sort(fixed)) == 0)[0]])
            raise InputError("constraints", f"dof {dup} (node {dup // self.dim}) constrained twice",
                             "each degree of freedom constrained at most once")
        self.fixed = fixed
        mask = np.ones(self.n_dofs, bool)
        mask[fixed] = False
        self.free = np.flatnonzero(mask)
        self.eq = np.full(self.n_dofs, -1, np.intp)
        self.eq[self.free] = np.arange(len(self.free))
        self.n_free = len(self.free)

    # -- state vectors -------------------------------------------------------------------
    def prescribed(self, t: float):
        """Position, velocity and acceleration of the constrained dofs at ``t``, each (n_fixed,)."""
        if not self.constraints:
            return _NO_DOFS
        vals = [c.values(self, t) for c in self.constraints]
        return tuple(np.concatenate([v[k] for v in vals]) for k in range(3))

    def prescribed_many(self, times):
        """:meth:`prescribed` at each of ``times (n,)``: ``(x, v, a)``, each (n, n_fixed)."""
        n = np.size(times)
        if not self.constraints:
            return tuple(np.zeros((n, 0)) for _ in range(3))
        vals = [c.values_many(self, np.asarray(times, dtype=float)) for c in self.constraints]
        return tuple(np.concatenate([np.reshape(v[k], (n, -1)) for v in vals], axis=1) for k in range(3))

    def expand(self, q_free: np.ndarray, q_fixed: np.ndarray) -> np.ndarray:
        """Nodal array ``(n_nodes, dim)`` from its free and constrained parts."""
        if not self.fixed.size:
            return q_free.reshape(self.n_nodes, self.dim)
        flat = np.empty(self.n_dofs)
        flat[self.free] = q_free
        flat[self.fixed] = q_fixed
        return flat.reshape(self.n_nodes, self.dim)

    def free_part(self, nodal: np.ndarray) -> np.ndarray:
        """The free dofs of a nodal array ``(n_nodes, dim)`` (or a flat one), shape (n_free,)."""
        if not self.fixed.size:
            return nodal.reshape(-1)
        return nodal.reshape(-1)[self.free]

    def __repr__(self):
        groups = ", ".join(f"{g.n_elems} x {g.name}" for g in self.groups)
        return (f"Model(n_nodes={self.n_nodes}, dim={self.dim}, groups=[{groups}], "
                f"n_free={self.n_free}, loads={len(self.loads)})")
