"""External loads: end forces, body forces per unit reference length, rotating frame.

A load contributes element-level forces (distributed loads, assembled like
internal forces), nodal forces (concentrated), and, when it depends on the
configuration, element-level tangents ``d f_ext / d x``. A load that describes a
moving frame of reference is *fictitious*: it enters the equations but not the
contact forces, which use the inertial acceleration it reports instead.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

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

    def element_forces(self, group, x, t):
        """Per-element nodal forces, shape (n_elems, n_nodes_e, dim)."""
        return None

    def element_tangents(self, group, x, t):
        """``d f_ext / d x`` per element, shape (n_elems, n_dofs_e, n_dofs_e)."""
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


class BodyForce(_VectorLoad):
    """A uniform force per unit reference length ``b (dim,)`` on every group that has extent."""

    param = "b"

    @property
    def b(self):
        return self.vector

    def element_forces(self, group, x, t):
        return group.distributed_load(self._checked(group), t)


class Gravity(_VectorLoad):
    """Weight: the mass-proportional load ``M g`` on every group.

    Each group's own mass matrix carries it, so any mass distribution (consistent,
    lumped or in between) gets its weight right.
    """

    param = "g"

    @property
    def g(self):
        return self.vector

    def element_forces(self, group, x, t):
        return group.mass_times(np.broadcast_to(self._checked(group), x.shape))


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

    def _projector(self, dim):
        if dim == 2:
            return np.eye(2)  # a planar model spins about the normal to its plane
        return np.eye(3) - np.outer(self.axis, self.axis)

    def _perp(self, x):
        o = 0.0 if self.origin is None else self.origin
        return (x - o) @ self._projector(x.shape[1])

    def element_forces(self, group, x, t):
        return self.omega**2 * group.mass_times(self._perp(x))

    def element_tangents(self, group, x, t):
        block = np.kron(np.eye(group.n_nodes_e), self._projector(group.dim))
        return self.omega**2 * group.mass() @ block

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
