"""Loads of a line in water: a current, and Morison drag on the velocity relative to it.

Drag acts per unit unstretched length, as MoorDyn's does, normal and tangential to the
line: a node's share of an element (half its natural length ``D``) feels

``f = -1/2 rho d [Cdn |u_n| u_n + pi Cdt |u_t| u_t] D / 2``,

with ``u = v - U(z)`` the node's velocity relative to the current, ``u_t = (u . e) e``
along the element's direction ``e`` and ``u_n = u - u_t``. The tangential coefficient
refers to the surface area ``pi d`` (MoorDyn's convention), the normal one to the
projected area ``d``. The force is exact for any state; its derivatives in the velocity
(a damping matrix) and in the positions (through ``e`` and a sheared current) are
given in closed form, so that implicit steps converge quadratically.
"""
from __future__ import annotations

import numpy as np

from .errors import InputError
from .loads import Load
from .validation import finite_array, real


class Current:
    """A steady current: uniform (``velocity``, a vector) or a depth profile (``profile``:
    rows ``(z, u_x, u_y[, u_z])`` in increasing ``z``, interpolated linearly and held
    constant beyond its ends)."""

    def __init__(self, velocity=None, profile=None):
        if (velocity is None) == (profile is None):
            raise InputError("current", (velocity, profile), "either a velocity vector or a profile table")
        if profile is not None:
            table = finite_array("profile", profile, ndim=2)
            if table.shape[0] < 2 or table.shape[1] < 3 or np.any(np.diff(table[:, 0]) <= 0):
                raise InputError("profile", f"a table of shape {table.shape}",
                                 "rows (z, u_x, u_y[, u_z]) with at least two strictly increasing depths z")
            self.z, self.u = table[:, 0], table[:, 1:]
            self.velocity = None
        else:
            self.velocity = finite_array("velocity", velocity, ndim=1)
            self.z = self.u = None

    def at(self, z, dim):
        """The current at heights ``z (...)``, shape (..., dim), and its derivative in ``z``."""
        if self.velocity is not None:
            U = np.zeros(z.shape + (dim,))
            U[..., :min(dim, self.velocity.size)] = self.velocity[:dim]
            return U, None
        U, dU = np.zeros(z.shape + (dim,)), np.zeros(z.shape + (dim,))
        slope = np.diff(self.u, axis=0) / np.diff(self.z)[:, None]
        k = np.clip(np.searchsorted(self.z, z, side="right") - 1, 0, len(self.z) - 2)
        inside = (z > self.z[0]) & (z < self.z[-1])
        for q in range(min(dim, self.u.shape[1])):
            U[..., q] = np.interp(z, self.z, self.u[:, q])
            dU[..., q] = np.where(inside, slope[k, q], 0.0)
        return U, dU

    def in_plane(self, axis: int) -> bool:
        u = self.velocity if self.velocity is not None else self.u
        return axis >= u.shape[-1] or bool(np.all(u[..., axis] == 0.0))


class MorisonDrag(Load):
    """Morison drag, normal (``Cdn``) and tangential (``Cdt``), on a line of ``diameter`` in
    water of density ``rho``, relative to a ``current`` (a :class:`Current`, a vector, or
    None for still water). It acts on the two-node groups with natural lengths ``D``
    (strings), or on those in ``groups`` (indices into the model's groups) where given.
    """

    velocity_dependent = True
    symmetric_tangent = False  # the direction's dependence on the positions is not symmetric

    def __init__(self, diameter, Cdn=1.2, Cdt=0.008, rho=1025.0, current=None, groups=None):
        self.diameter = real("diameter", diameter, low=0.0, low_open=True)
        self.Cdn = real("Cdn", Cdn, low=0.0)
        self.Cdt = real("Cdt", Cdt, low=0.0)
        self.rho = real("rho", rho, low=0.0, low_open=True)
        self.current = current if isinstance(current, Current) or current is None else Current(current)
        self.groups = None if groups is None else tuple(int(g) for g in groups)
        self._ids = None

    def bind(self, model):
        self._ids = [id(g) for k, g in enumerate(model.groups)
                     if (self.groups is None or k in self.groups) and self._applies(g)]
        if self.groups is not None:
            bad = [k for k in self.groups if not 0 <= k < len(model.groups) or not self._applies(model.groups[k])]
            if bad:
                raise InputError("groups", list(self.groups),
                                 f"indices of two-node string groups (0..{len(model.groups) - 1}); not {bad}")

    @staticmethod
    def _applies(group):
        return getattr(group, "D", None) is not None and group.n_nodes_e == 2

    def _on(self, group):
        return self._applies(group) and (self._ids is None or id(group) in self._ids)

    def _parts(self, group, x, v):
        """Per element end: the relative velocity ``u``, its tangential part ``s = u . e``, its
        normal part ``u_n``, the direction ``e``, the chord length, the current's slope, and the
        coefficients ``kn, kt`` of a node's share."""
        dim = group.dim
        d = x[group.conn[:, 1]] - x[group.conn[:, 0]]
        length = np.linalg.norm(d, axis=1)
        e = d / np.where(length > 0, length, 1.0)[:, None]
        vel = np.zeros((group.n_elems, 2, dim)) if v is None else v[group.conn]
        if self.current is not None:
            U, dU = self.current.at(x[group.conn, -1], dim)
            u = vel - U
        else:
            u, dU = vel, None
        s = np.einsum("eaj,ej->ea", u, e)
        un = u - s[..., None] * e[:, None, :]
        share = 0.25 * self.rho * self.diameter * np.asarray(group.D, dtype=float) * np.ones(group.n_elems)
        kn, kt = self.Cdn * share, np.pi * self.Cdt * share
        return u, s, un, e, length, dU, kn, kt

    def at_rest(self):
        """Drag at rest: none in still water; in a current, the current's drag on the line at rest."""
        return None if self.current is None else super().at_rest()

    def element_forces(self, group, x, t, v=None):
        if not self._on(group):
            return None
        u, s, un, e, _, _, kn, kt = self._parts(group, x, v)
        speed = np.linalg.norm(un, axis=-1)
        return -(kn[:, None, None] * speed[..., None] * un
                 + kt[:, None, None] * (np.abs(s) * s)[..., None] * e[:, None, :])

    def _velocity_jacobian(self, un, s, e, kn, kt):
        """``C = -d f_a / d u_a`` per element end, shape (n_elems, 2, dim, dim)."""
        dim = e.shape[1]
        speed = np.linalg.norm(un, axis=-1)
        P = np.eye(dim) - np.einsum("ei,ej->eij", e, e)
        nn = np.einsum("eai,eaj->eaij", un, un) / np.where(speed > 0, speed, 1.0)[..., None, None]
        tt = np.einsum("ei,ej->eij", e, e)
        return (kn[:, None, None, None] * (speed[..., None, None] * P[:, None] + nn)
                + (2.0 * kt)[:, None, None, None] * np.abs(s)[..., None, None] * tt[:, None])

    def element_damping(self, group, x, t, v=None):
        if not self._on(group):
            return None
        _, s, un, e, _, _, kn, kt = self._parts(group, x, v)
        C = self._velocity_jacobian(un, s, e, kn, kt)
        dim = group.dim
        out = np.zeros((group.n_elems, 2 * dim, 2 * dim))
        for a in range(2):
            out[:, a * dim:(a + 1) * dim, a * dim:(a + 1) * dim] = C[:, a]
        return out

    def element_tangents(self, group, x, t, v=None):
        """``d f / d x``: through the direction ``e`` of the chord ``d = x_1 - x_0``
        (``de/dd = (I - e e) / |d|``) and, for a sheared current, through ``U(z)``."""
        if not self._on(group):
            return None
        u, s, un, e, length, dU, kn, kt = self._parts(group, x, v)
        dim = group.dim
        I = np.eye(dim)
        speed = np.linalg.norm(un, axis=-1)
        G = speed[..., None, None] * I + np.einsum("eai,eaj->eaij", un, un) / np.where(speed > 0, speed, 1.0)[..., None, None]
        # d u_n / d e = -(e u^T + s I); d(|s| s e)/d e = 2|s| e u^T + |s| s I
        dun_de = -(np.einsum("ei,eaj->eaij", e, u) + s[..., None, None] * I)
        df_de = (-kn[:, None, None, None] * np.einsum("eaij,eajk->eaik", G, dun_de)
                 - kt[:, None, None, None] * (2.0 * np.abs(s)[..., None, None] * np.einsum("ei,eaj->eaij", e, u)
                                              + (np.abs(s) * s)[..., None, None] * I))
        P = I - np.einsum("ei,ej->eij", e, e)
        B = np.einsum("eaij,ejk->eaik", df_de, P / np.where(length > 0, length, 1.0)[:, None, None])
        K = np.zeros((group.n_elems, 2 * dim, 2 * dim))
        for a in range(2):
            rows = slice(a * dim, (a + 1) * dim)
            K[:, rows, :dim] -= B[:, a]
            K[:, rows, dim:] += B[:, a]
        if dU is not None:  # u = v - U(z_a): d f_a / d z_a = C_a dU/dz
            C = self._velocity_jacobian(un, s, e, kn, kt)
            for a in range(2):
                K[:, a * dim:(a + 1) * dim, a * dim + dim - 1] += np.einsum("eij,ej->ei", C[:, a], dU[:, a])
        return K

    def point_data(self, model, x, t, v=None) -> dict:
        """``drag_force``: the drag on each node, for ParaView."""
        return {"drag_force": self.nodal_sum(model, x, t, v)}

    def in_plane(self, axis):
        return self.current is None or self.current.in_plane(axis)

