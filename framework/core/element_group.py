"""The element-group contract: all elements of one type, evaluated at once.

An element group holds its connectivity ``conn (n_elems, n_nodes_e)`` and
per-element arrays. Every method works on the whole group with the element axis
first; the only Python loops allowed are over the tiny local sizes. Subclasses
register themselves by ``name`` so that tests and the command line can sweep them.
"""
from __future__ import annotations

from typing import ClassVar

import math

import numpy as np

from . import registry
from .errors import InputError
from .linalg import SingularMatrixError


class ElementGroup:
    """Base class of element groups.

    Parameters
    ----------
    conn : array_like of int, shape (n_elems, n_nodes_e)
        Node numbers of each element.

    Notes
    -----
    Subclasses implement :meth:`internal_force`, :meth:`stiffness`, :meth:`mass`
    and :meth:`energy`, and may override :meth:`force_and_stiffness` to share work.
    Groups that support energy-momentum integration add :meth:`algorithmic_force`
    and :meth:`algorithmic_tangent`. Solvers reach these methods only through the
    :class:`~cosserat_strings.framework.core.assembly.Assembler`. Sign convention:
    ``internal_force`` is the gradient of the strain energy with
    respect to the nodal positions, so that equilibrium reads ``f_int = f_ext`` and
    motion ``M acc + f_int = f_ext``.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    n_nodes_e: ClassVar[int] = 0
    #: Whether ``stiffness`` is symmetric (true of every hyperelastic element).
    symmetric: ClassVar[bool] = False
    #: False for inertia-only groups (point masses): no force, no stiffness.
    has_internal_force: ClassVar[bool] = True
    #: Whether every element mass is ``m_e (x) I_dim`` (the same in every direction).
    isotropic_mass: ClassVar[bool] = False
    #: Whether the record of :meth:`compiled_force` also has a compiled discrete gradient
    #: (:func:`~cosserat_strings.framework.core.compiled.element_algorithmic_force`).
    compiled_algorithmic_force: ClassVar[bool] = False
    #: Declared capabilities, which loads and plots read instead of probing a group:
    #: ``D``, the natural length of each element of a line (two-node elements that loads per
    #: unit length act on: strings, cables), None for a group that is no line;
    D = None
    #: ``volume``, the volume of water (or other fluid) each element displaces (point bodies:
    #: buoyancy), None for a group that declares none.
    volume = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.name:
            registry.elements.register(cls.name, cls)

    def __init__(self, conn):
        conn = np.asarray(conn)
        if conn.ndim == 1 and self.n_nodes_e == 1:
            conn = conn[:, None]
        if conn.ndim != 2 or conn.shape[1] != self.n_nodes_e or conn.shape[0] == 0:
            raise InputError("conn", f"array of shape {conn.shape}",
                             f"shape (n_elems >= 1, {self.n_nodes_e}) for {self.name or type(self).__name__}")
        if not np.issubdtype(conn.dtype, np.integer) or conn.min() < 0:
            raise InputError("conn", conn.min(), "non-negative integer node numbers")
        self.conn = conn.astype(np.intp)
        self.dim = None

    def _per_element(self, name, value, ok, expected) -> np.ndarray:
        """A property given as a scalar or one value per element, checked: shape (n_elems,),
        finite and ``ok`` elementwise, else an :class:`InputError` naming the offending entry
        (``expected`` says what is valid)."""
        n = self.n_elems
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(name, value, expected) from None
        scalar = arr.ndim == 0
        if scalar:  # one value checked once
            if not (math.isfinite(float(arr)) and ok(arr)):
                raise InputError(name, float(arr), expected)
            return np.full(n, float(arr))
        if arr.shape != (n,):
            raise InputError(name, f"array of shape {arr.shape}", f"a scalar or an array of shape ({n},)")
        bad = np.flatnonzero(~(np.isfinite(arr) & ok(arr)))
        if bad.size:
            raise InputError(name if scalar else f"{name}[{bad[0]}]", float(arr[bad[0]]), expected)
        return arr

    # -- declare, then finalize ---------------------------------------------------
    def setup(self, X: np.ndarray) -> None:
        """Bind the group to the reference nodes ``X (n_nodes, dim)`` of its model."""
        if self.conn.max() >= len(X):
            raise InputError("conn", int(self.conn.max()), f"node numbers < n_nodes = {len(X)}")
        self.dim = X.shape[1]

    @property
    def n_elems(self) -> int:
        return len(self.conn)

    @property
    def n_dofs_e(self) -> int:
        return self.n_nodes_e * self.dim

    def gather(self, x: np.ndarray) -> np.ndarray:
        """Element view of a nodal array: ``(n_nodes, dim) -> (n_elems, n_nodes_e, dim)``."""
        return x[self.conn]

    # -- the kernels ----------------------------------------------------------------
    def internal_force(self, x: np.ndarray) -> np.ndarray:
        """Gradient of the strain energy, shape (n_elems, n_nodes_e, dim)."""
        raise NotImplementedError

    def stiffness(self, x: np.ndarray) -> np.ndarray:
        """Tangent of :meth:`internal_force`, shape (n_elems, n_dofs_e, n_dofs_e)."""
        raise NotImplementedError

    def force_and_stiffness(self, x: np.ndarray, out=None):
        """Both at once; override to share the work.

        ``out = (f, K)``, when given, are preallocated arrays of the returned shapes that
        an override may fill and return instead of allocating.
        """
        return self.internal_force(x), self.stiffness(x)

    def mass(self) -> np.ndarray:
        """Element mass matrices, shape (n_elems, n_dofs_e, n_dofs_e)."""
        raise NotImplementedError

    def local_mass(self) -> np.ndarray | None:
        """The element mass per pair of nodes, shape (n_elems, n_nodes_e, n_nodes_e), where
        the element mass is it Kronecker'd with ``I_dim`` (:attr:`isotropic_mass`); else None."""
        if not self.isotropic_mass:
            return None
        return np.ascontiguousarray(self.mass()[:, ::self.dim, ::self.dim])

    def algorithmic_force(self, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
        """A discrete gradient of the strain energy between two states, for energy-momentum
        integration: ``sum f . (x1 - x0) = Psi(x1) - Psi(x0)`` exactly, and objective.
        Shape (n_elems, n_nodes_e, dim). Groups that provide none cannot use that integrator."""
        raise NotImplementedError(f"{self.name or type(self).__name__} has no algorithmic force")

    def algorithmic_tangent(self, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
        """``d algorithmic_force / d x1``, shape (n_elems, n_dofs_e, n_dofs_e); need not be symmetric."""
        raise NotImplementedError(f"{self.name or type(self).__name__} has no algorithmic tangent")

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Strain energy per element, shape (..., n_elems) for x of shape (..., n_nodes, dim)."""
        raise NotImplementedError

    def distributed_load(self, b: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Nodal forces of a body force per unit reference length ``b (dim,)`` or ``(n_elems, dim)``.

        Groups without extent (a point mass) take none: zeros.
        """
        return np.zeros((self.n_elems, self.n_nodes_e, self.dim))

    def weight(self, g: np.ndarray, shape) -> np.ndarray:
        """Nodal forces of uniform gravity ``g (dim,)``: ``M_e g`` for every element, shape
        (n_elems, n_nodes_e, dim), with ``shape`` the nodal arrays' (n_nodes, dim). A group whose
        mass includes inertia that is not weighed (a body's added mass) overrides it."""
        return self.mass_times(np.broadcast_to(g, shape))

    def mass_times(self, acc: np.ndarray) -> np.ndarray:
        """``M_e acc_e`` for every element, shape (..., n_elems, n_nodes_e, dim).

        Leading batch axes (e.g. time) are allowed: ``acc`` of shape (..., n_nodes, dim).
        """
        a_e = acc[..., self.conn, :]
        flat = a_e.reshape(a_e.shape[:-2] + (-1,))
        return np.einsum("eij,...ej->...ei", self.mass(), flat).reshape(a_e.shape)

    def contact_forces(self, x, acc, f_ext_e) -> np.ndarray:
        """Forces the neighbours and supports exert on each element's nodes.

        From the balance of each element: ``n = M_e acc_e + f_int_e - f_ext_e``,
        shape (n_elems, n_nodes_e, dim).
        """
        return self.mass_times(acc) + self.internal_force(x) - f_ext_e

    def compiled_force(self):
        """A data record for compiled integrators, or None (the numpy route is the reference).

        The group registers, for the record's type, an implementation of
        ``framework.core.compiled.element_force(x, data, out)`` (``numba.extending.overload``)
        that adds :meth:`internal_force` of every element, assembled, into ``out``; ``x`` and
        ``out`` have shape (n_nodes, dim). Groups without internal force
        (``has_internal_force = False``) need none.
        """
        return None

    def stiffness_scale(self) -> float | None:
        """A force that measures this group's stiffness (a string's ``P``), or None: a static
        solve of a model far stiffer than its loads starts softened (see :meth:`with_stiffness`)."""
        return None

    def with_stiffness(self, factor: float):
        """A copy with the stiffness scaled by ``factor`` (same nodes, masses and reference
        lengths), or None where the group offers none."""
        return None

    def force_roundoff(self, x: np.ndarray) -> float:
        """The absolute round-off of this group's element forces at ``x``: the floor below
        which a residual built from them cannot be driven (default: ``eps max |f_e|``)."""
        if not self.has_internal_force:
            return 0.0
        return float(np.finfo(float).eps * np.abs(self.internal_force(x)).max(initial=0.0))

    def reversed_element(self, x0: np.ndarray, x1: np.ndarray) -> int:
        """The first element whose configuration reversed between two successive states of a
        run, so that the motion between them passed outside the element's domain (a string's
        director through zero length), or -1. Time integrators check every step with it."""
        return -1

    def frequency_bound(self, x: np.ndarray) -> float:
        """``max_e omega_max^2`` of the element pairs ``(K_e(x), M_e)``: the square of an upper
        bound on the assembled system's highest frequency (Irons' element eigenvalue
        theorem). The general route solves every element's eigenproblem at once; a group
        with a closed form overrides it. Raises :class:`SingularMatrixError` where an
        element mass is singular and some motion has no inertia."""
        K = self.force_and_stiffness(x)[1]
        if not np.any(K):
            return 0.0
        try:
            L = np.linalg.cholesky(self.mass())
        except np.linalg.LinAlgError:
            raise SingularMatrixError(f"element masses of {self.name} are singular") from None
        # eigenvalues of L^-1 K L^-T, all elements at once
        A = np.linalg.solve(L, np.linalg.solve(L, K).transpose(0, 2, 1))
        return float(np.linalg.eigvalsh(0.5 * (A + A.transpose(0, 2, 1))).max())

    def singular_mass_note(self) -> str:
        """Why this group's element masses may be singular, and the remedy (for error messages)."""
        return ""

    def check(self, x: np.ndarray) -> list[str]:
        """Physical warnings about a converged state (empty when it is sound)."""
        return []

    def unstable_response(self, x: np.ndarray):
        """Where the constitutive response is unstable in any of the states ``x (rows, n_nodes, dim)``
        (a stiffness that is negative: no stable motion exists there), as ``(row, element, reason)``
        of the first such state, or None (the default: the group has no such check). Time
        integrators ask it of the recorded states."""
        return None

    def cell_data(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Per-element fields for output, each with the element axis first."""
        return {}
