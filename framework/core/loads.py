"""External loads: end forces, body forces per unit reference length, rotating frame.

A load contributes element-level forces (distributed loads, assembled like
internal forces), nodal forces (concentrated), and, when it depends on the
configuration, element-level tangents ``d f_ext / d x``. A load that describes a
moving frame of reference is *fictitious*: it enters the equations but not the
contact forces, which use the inertial acceleration it reports instead.
"""
from __future__ import annotations

import collections
import weakref
from typing import Callable

import numpy as np

from . import jit
from .compiled import load_element, record_class
from .errors import InputError
from .validation import finite_array, real


class Load:
    """Base class; every method may return ``None`` for "no contribution"."""

    fictitious = False
    #: Whether ``element_tangents`` is symmetric (dead loads have none; the centrifugal one is).
    symmetric_tangent = True
    #: Whether ``element_tangents`` is independent of the state and time (then it is assembled once).
    constant_tangent = False
    #: Whether the force itself is independent of the state and time (compiled integrators
    #: evaluate it once).
    constant_force = False
    #: Whether the force depends on the velocity too (drag, contact damping). The assembler then
    #: passes ``v`` (None: at rest) to ``element_forces`` and ``element_tangents`` as a keyword,
    #: and asks ``element_damping`` for ``-d f_ext / d v``; explicit integrators refuse such loads.
    velocity_dependent = False
    #: Whether the force depends on the acceleration too (added mass). The assembler then passes
    #: ``a`` (None: none) to ``element_forces`` and ``element_tangents`` as a keyword, and asks
    #: ``element_inertia`` for ``-d f_ext / d a``; explicit integrators refuse such loads.
    acceleration_dependent = False
    #: The height of a ground surface this load stands for (a seabed), drawn by the plots; None: none.
    ground_level: float | None = None
    #: What the plots call that surface.
    ground_label = "ground"

    def acts_on(self, group) -> bool:
        """Whether this load acts on ``group`` (every group, unless it selects some)."""
        return True

    def element_forces(self, group, x, t):
        """Per-element nodal forces, shape (n_elems, n_nodes_e, dim)."""
        return None

    def element_tangents(self, group, x, t):
        """``d f_ext / d x`` per element, shape (n_elems, n_dofs_e, n_dofs_e)."""
        return None

    def element_damping(self, group, x, t, v=None):
        """``-d f_ext / d v`` per element, shape (n_elems, n_dofs_e, n_dofs_e) (velocity-dependent loads)."""
        return None

    def element_inertia(self, group, x, t):
        """``-d f_ext / d a`` per element, shape (n_elems, n_dofs_e, n_dofs_e) (acceleration-dependent loads)."""
        return None

    def nodal_forces(self, model, x, t):
        """Concentrated forces, shape (n_nodes, dim)."""
        return None

    def frame_motion(self, x, factor=1.0):
        """Inertial velocity and acceleration of points at rest in this frame, or ``None``.

        ``factor`` is the static load factor: the frame's load scaled by it.
        """
        return None

    def in_plane(self, axis: int) -> bool:
        """Whether this load keeps a scene in the plane normal to coordinate ``axis`` (unknown: no)."""
        return False

    def bind(self, model) -> None:
        """Check this load against the model it is declared on (node numbers, shapes)."""

    def _state(self, v, a) -> dict:
        """The keywords of the state this load depends on beyond the positions."""
        out = {}
        if self.velocity_dependent:
            out["v"] = v
        if self.acceleration_dependent:
            out["a"] = a
        return out

    def forces(self, group, x, t, v=None, a=None):
        """:meth:`element_forces`, passed ``v`` and ``a`` where the load depends on them (a load
        that does not may leave them out of its signature)."""
        return self.element_forces(group, x, t, **self._state(v, a))

    def tangents(self, group, x, t, v=None, a=None):
        """:meth:`element_tangents`, passed ``v`` and ``a`` where the load depends on them."""
        return self.element_tangents(group, x, t, **self._state(v, a))

    def nodal_sum(self, model, x, t, v=None, a=None) -> np.ndarray:
        """This load's element forces summed at the nodes, shape (n_nodes, dim) (for output)."""
        out = np.zeros(x.shape)
        for g in model.groups:
            f = self.forces(g, x, t, v, a)
            if f is not None:
                np.add.at(out, g.conn, f)
        return out

    def compiled(self, group):
        """A record for compiled code of this load on ``group``'s elements (see
        :func:`~cosserat_strings.framework.core.compiled.load_element`), or None where the load
        offers no compiled route there (then integrators keep their numpy route). A load with
        ``constant_force`` needs none: compiled integrators evaluate it once."""
        return None

    def at_rest(self):
        """The load as it acts on a model at rest, for a static solve: itself, or (a load that
        depends on the velocity) the load frozen at ``v = 0``; None where it vanishes there."""
        return AtRest(self) if self.velocity_dependent or self.acceleration_dependent else self

    def point_data(self, model, x, t, v=None) -> dict:
        """Fields of this load per node for output (``{name: (n_nodes, ...)}``), e.g. a contact force;
        ``v`` is the velocity where known (a trajectory's states)."""
        return {}


class GroupSelection:
    """A load restricted to some of the model's element groups: ``groups`` (indices into the
    model's groups; None: every group the load applies to). Each model the load is declared
    on resolves the indices to its own groups when it binds the load; the groups of every such
    model stay selected (weakly held), so one load may serve a model and the models derived
    from it (``with_stiffness``, ``with_loads``)."""

    groups = None
    _selected = None

    def select(self, groups):
        self.groups = None if groups is None else tuple(int(g) for g in groups)
        self._selected = None

    def _applies(self, group) -> bool:
        return True

    def bind(self, model):
        if self.groups is None:
            return
        bad = [k for k in self.groups if not 0 <= k < len(model.groups) or not self._applies(model.groups[k])]
        if bad:
            raise InputError("groups", list(self.groups),
                             f"indices of the groups it applies to (0..{len(model.groups) - 1}); not {bad}")
        if self._selected is None:
            self._selected = weakref.WeakSet()
        self._selected.update(model.groups[k] for k in self.groups)

    def acts_on(self, group) -> bool:
        """Whether this load acts on ``group`` (a group of a model it was bound to)."""
        return self._on(group)

    def _on(self, group) -> bool:
        if not self._applies(group):
            return False
        return self.groups is None or self._selected is None or group in self._selected


class LineLoad(GroupSelection, Load):
    """A load on the two-node groups with natural lengths ``D`` (strings), or on those in
    ``groups`` (indices into the model's groups) where given."""

    @staticmethod
    def _applies(group):
        return group.D is not None and group.n_nodes_e == 2


class NodalForce(Load):
    """Dead forces at nodes, e.g. an end force, optionally scaled by ``scale(t)``.

    Parameters
    ----------
    nodes : sequence of int
    force : array_like, shape (dim,) or (len(nodes), dim)
    scale : callable, optional
        ``scale(t) -> float`` multiplies the force (default 1).
    """

    def __init__(self, nodes, force, scale: Callable | None = None):
        self.nodes = np.atleast_1d(np.asarray(nodes, dtype=np.intp))
        self.force = finite_array("force", force)
        self.scale = scale
        self.constant_force = scale is None

    def bind(self, model):
        n = model.n_nodes
        if self.nodes.size == 0 or self.nodes.min() < -n or self.nodes.max() >= n:
            raise InputError("nodes", self.nodes.tolist(), f"node numbers in [-{n}, {n}) (the model has {n} nodes)")
        if self.force.shape not in ((model.dim,), (len(self.nodes), model.dim)):
            raise InputError("force", f"array of shape {self.force.shape}",
                             f"shape ({model.dim},) or ({len(self.nodes)}, {model.dim})")

    def nodal_forces(self, model, x, t):
        f = np.zeros((model.n_nodes, model.dim))
        force = np.broadcast_to(self.force, (len(self.nodes), model.dim))
        np.add.at(f, np.mod(self.nodes, model.n_nodes), force)
        return f * (1.0 if self.scale is None else float(self.scale(t)))

    def in_plane(self, axis):
        return bool(np.all(np.asarray(self.force)[..., axis] == 0.0))


class _VectorLoad(Load):
    """A load given by one constant vector of length ``dim`` (named ``param``)."""

    constant_force = True
    param = ""

    def __init__(self, vector):
        self.vector = finite_array(self.param, vector, ndim=1)

    def _checked(self, group):
        if self.vector.shape != (group.dim,):
            raise InputError(self.param, self.vector.tolist(), f"a vector of length dim = {group.dim}")
        return self.vector

    def in_plane(self, axis):
        return self.vector[axis] == 0.0


class BodyForce(GroupSelection, _VectorLoad):
    """A uniform force per unit reference length ``b (dim,)`` on every group that has extent
    (or on those in ``groups``: indices into the model's groups)."""

    param = "b"

    def __init__(self, vector, groups=None):
        super().__init__(vector)
        self.select(groups)

    @property
    def b(self):
        return self.vector

    def element_forces(self, group, x, t):
        return group.distributed_load(self._checked(group), t) if self._on(group) else None


class Gravity(GroupSelection, _VectorLoad):
    """Weight: the mass-proportional load ``M g`` on every group (or on those in ``groups``:
    indices into the model's groups).

    Each group's own mass matrix carries it, so any mass distribution (consistent,
    lumped or in between) gets its weight right; a point body's added mass is not weighed
    (:meth:`ElementGroup.weight`).
    """

    param = "g"

    def __init__(self, vector, groups=None):
        super().__init__(vector)
        self.select(groups)

    @property
    def g(self):
        return self.vector

    def element_forces(self, group, x, t):
        return group.weight(self._checked(group), x.shape) if self._on(group) else None


class RotatingFrame(Load):
    """Steady rotation at rate ``omega`` about ``axis`` through ``origin``.

    In the co-rotating frame a steady state is static under the centrifugal load
    ``omega^2 M x_perp`` built from each group's own mass matrix, with
    ``x_perp`` the part of each position normal to the axis. The load depends on
    the configuration, so its tangent ``omega^2 M (I (x) P_perp)`` enters Newton.
    Coriolis forces vanish in a steady state and are not included.
    """

    fictitious = True
    constant_tangent = True  # omega^2 M (I (x) P_perp) depends on neither x nor t

    def __init__(self, omega, axis=(0.0, 0.0, 1.0), origin=None):
        self.omega = real("omega", omega)
        axis = finite_array("axis", axis, ndim=1)
        norm = np.linalg.norm(axis)
        if norm == 0:
            raise InputError("axis", axis.tolist(), "a non-zero vector")
        self.axis = axis / norm
        self.origin = None if origin is None else finite_array("origin", origin, ndim=1)
        self._records = {}

    def _projector(self, dim):
        if dim == 2:
            return np.eye(2)  # a planar model spins about the normal to its plane
        return np.eye(3) - np.outer(self.axis, self.axis)

    def _perp(self, x):
        o = 0.0 if self.origin is None else self.origin
        return (x - o) @ self._projector(x.shape[1])

    def element_forces(self, group, x, t):
        data = self.compiled(group)
        if data is None:  # a group whose mass is not isotropic
            return self.omega**2 * group.mass_times(self._perp(x))
        F = np.empty((group.n_elems, group.n_nodes_e, group.dim))
        _frame_all(data, np.ascontiguousarray(x, dtype=float), (F, np.zeros((0, 0, 0))), 0.0, self._scratch(group))
        return F

    def element_tangents(self, group, x, t):
        data = self.compiled(group)
        if data is None:
            block = np.kron(np.eye(group.n_nodes_e), self._projector(group.dim))
            return self.omega**2 * group.mass() @ block
        nd = group.n_dofs_e
        K = np.empty((group.n_elems, nd, nd))
        F = np.empty((group.n_elems, group.n_nodes_e, group.dim))
        _frame_all(data, np.ascontiguousarray(x, dtype=float), (F, K), -1.0, self._scratch(group))
        return K

    @staticmethod
    def _scratch(group):
        """One element's force and matrix, the scratch of :func:`_frame_all`."""
        return np.zeros((group.n_nodes_e, group.dim)), np.zeros((group.n_dofs_e, group.n_dofs_e))

    def compiled(self, group):
        """The centrifugal load on ``group``'s elements for compiled code (:func:`_frame_element`),
        where its element mass is isotropic (:meth:`ElementGroup.local_mass`); else None. The
        numpy route runs the same kernel over every element."""
        key = id(group)
        cached = self._records.get(key)
        if cached is not None and cached[0]() is group:
            return cached[1]
        mass = group.local_mass()
        data = None
        if mass is not None:
            dim = group.dim
            origin = np.zeros(dim) if self.origin is None else np.broadcast_to(self.origin, (dim,)).astype(float)
            data = FrameData(np.ascontiguousarray(group.conn, dtype=np.int64), np.ascontiguousarray(mass, dtype=float),
                             float(self.omega**2), np.ascontiguousarray(self._projector(dim)), np.ascontiguousarray(origin))
        self._records[key] = (weakref.ref(group), data)
        return data

    def frame_motion(self, x, factor=1.0):
        omega = self.omega * np.sqrt(factor)  # the load scales with omega^2
        perp = self._perp(x)
        if x.shape[1] == 2:
            v = omega * np.stack([-perp[:, 1], perp[:, 0]], axis=1)
        else:
            v = omega * np.cross(self.axis, perp)
        return v, -omega**2 * perp

    def in_plane(self, axis):
        """Only a spin about the plane's normal keeps the scene in the plane."""
        normal = np.zeros(len(self.axis))
        normal[axis] = 1.0
        return (abs(abs(float(self.axis @ normal)) - 1.0) < 1e-15
                and (self.origin is None or self.origin[axis] == 0.0))


#: The rotating frame's record for compiled code (:meth:`RotatingFrame.compiled`): the group's
#: connectivity, its local mass (n_elems, n_nodes_e, n_nodes_e), ``omega^2``, the projector
#: ``P`` normal to the axis (dim, dim) and the origin (dim,).
FrameData = collections.namedtuple("FrameData", ["conn", "mass", "omega2", "perp", "origin"])


@jit.jit(inline=True)
def _frame_element(x, data, e, fe, Ke, kx):
    """Element ``e``'s centrifugal force ``omega^2 sum_b m_ab P (x_b - o)`` into ``fe`` and, where
    ``kx`` is nonzero, ``-kx`` times its (constant) tangent ``omega^2 m_ab P`` into ``Ke``.
    Each node's ``P (x_b - o)`` is formed once, from ``P`` and ``o`` held as tuples (read from
    their arrays inside the loops, they were read again after every store: measured 2.1x slower
    on the spinning string's residual)."""
    dim = x.shape[1]
    n_n = data.conn.shape[1]
    P, o = data.perp, data.origin
    P0 = (P[0, 0], P[0, 1], P[0, 2] if dim == 3 else 0.0)
    P1 = (P[1, 0], P[1, 1], P[1, 2] if dim == 3 else 0.0)
    P2 = (P[2, 0], P[2, 1], P[2, 2]) if dim == 3 else (0.0, 0.0, 0.0)
    oo = (o[0], o[1], o[2] if dim == 3 else 0.0)
    for b in range(n_n):
        node = data.conn[e, b]
        r = (x[node, 0] - oo[0], x[node, 1] - oo[1], x[node, 2] - oo[2] if dim == 3 else 0.0)
        y = (P0[0] * r[0] + P0[1] * r[1] + P0[2] * r[2], P1[0] * r[0] + P1[1] * r[1] + P1[2] * r[2],
             P2[0] * r[0] + P2[1] * r[1] + P2[2] * r[2])
        for a in range(n_n):
            m = data.omega2 * data.mass[e, a, b]
            for p in range(dim):
                fe[a, p] += m * y[p]
            if kx != 0.0:
                for p in range(dim):
                    for q in range(dim):
                        Ke[a * dim + p, b * dim + q] -= kx * m * P[p, q]


@jit.jit(refcounts=False)
def _frame_all(data, x, out, kx, scratch):
    """Every element's centrifugal force into ``F (n_elems, n_nodes_e, dim)`` and, where ``K
    (n_elems, n_dofs_e, n_dofs_e)`` is not empty, ``-kx`` times its tangent (``out = (F, K)``;
    the numpy route's, from the same kernel), element by element in ``scratch = (fe, Ke)``
    (no views of ``F`` and ``K`` per element, and no reference counts: with them the spinning
    string's 2e5 elements took 12.6 ms, without 7.8-8.7 ms)."""
    F, K = out
    fe, Ke = scratch
    n_n, dim = fe.shape
    nd = n_n * dim
    for e in range(data.conn.shape[0]):
        for a in range(n_n):
            for p in range(dim):
                fe[a, p] = 0.0
        for i in range(nd):
            for j in range(nd):
                Ke[i, j] = 0.0
        _frame_element(x, data, e, fe, Ke, kx)
        for a in range(n_n):
            for p in range(dim):
                F[e, a, p] = fe[a, p]
        if K.shape[0]:
            for i in range(nd):
                for j in range(nd):
                    K[e, i, j] = Ke[i, j]


class AtRest(Load):
    """A load that depends on the velocity, frozen at ``v = 0`` (:meth:`Load.at_rest`): its
    force and position tangent there, for a static solve (a current's drag on a line at rest,
    a damped seabed's penalty)."""

    def __init__(self, load):
        self.load = load
        self.symmetric_tangent = load.symmetric_tangent

    def bind(self, model):
        self.load.bind(model)

    def element_forces(self, group, x, t):
        return self.load.forces(group, x, t)

    def element_tangents(self, group, x, t):
        return self.load.tangents(group, x, t)

    def nodal_forces(self, model, x, t):
        return self.load.nodal_forces(model, x, t)

    def point_data(self, model, x, t, v=None) -> dict:
        return self.load.point_data(model, x, t, None)

    def in_plane(self, axis):
        return self.load.in_plane(axis)


if jit.available():
    from numba.extending import overload

    @overload(load_element, inline="always")
    def _load_element_frame(state, data, e, fe, Ke, coef, work):
        if record_class(data) is not FrameData:
            return None

        def impl(state, data, e, fe, Ke, coef, work):
            _frame_element(state[0], data, e, fe, Ke, coef[0])
        return impl
