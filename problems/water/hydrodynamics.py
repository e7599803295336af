"""Loads of a line in water: a current, and Morison drag on the velocity relative to it.

Drag acts per unit unstretched length, as MoorDyn's does, normal and tangential to the
line: a node's share of an element (half its natural length ``D``) feels

``f = -1/2 rho d [Cdn |u_n| u_n + pi Cdt |u_t| u_t] D / 2``,

with ``u = v - U(z) - u_w(x, t)`` the node's velocity relative to the current and the waves
(:mod:`.waves`), ``u_t = (u . e) e``
along the element's direction ``e`` and ``u_n = u - u_t``. The tangential coefficient
refers to the surface area ``pi d`` (MoorDyn's convention), the normal one to the
projected area ``d``. The force is exact for any state; its derivatives in the velocity
(a damping matrix) and in the positions (through ``e`` and a sheared current) are
given in closed form, so that implicit steps converge quadratically. (The waves' own gradient
in space, ``k |u_w|``, is left out of the step's matrix: Newton still converges, at a rate
of about that over the drag's damping.)

In waves, the water's acceleration ``a_w`` pushes too (the Froude-Krylov force and the
inertia of the water the body moves with, MoorDyn's): :class:`WaveInertia` on lines,
``rho V [(1 + Can) a_n + (1 + Cat) a_t]``, and :class:`PointWaveInertia` on point bodies,
``(rho V + Ca rho V) a_w``.
"""
from __future__ import annotations

import collections
import copy

import numpy as np

from ...framework.core import jit
from ...framework.core.compiled import component
from ...framework.core.errors import InputError
from ...framework.core.loads import GroupSelection, LineLoad, Load
from ...framework.core.validation import finite_array, real
from .waves import sea_at_node, sea_wet_fraction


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

    def table(self, dim):
        """``(z, u)``: the heights (k,) and the velocities (k, dim) there, for compiled code
        (one row: uniform)."""
        if self.velocity is not None:
            return np.zeros(1), self.at(np.zeros(1), dim)[0]
        u = np.zeros((len(self.z), dim))
        u[:, :min(dim, self.u.shape[1])] = self.u[:, :dim]
        return self.z.copy(), u

    def in_plane(self, axis: int) -> bool:
        u = self.velocity if self.velocity is not None else self.u
        return axis >= u.shape[-1] or bool(np.all(u[..., axis] == 0.0))


class MorisonDrag(LineLoad):
    """Morison drag, normal (``Cdn``) and tangential (``Cdt``), on a line of ``diameter`` in
    water of density ``rho``, relative to a ``current`` (a :class:`Current`, a vector, or
    None for still water). It acts on the two-node groups with natural lengths ``D``
    (strings), or on those in ``groups`` (indices into the model's groups) where given.
    ``waves`` (a :class:`~.waves.Sea`) move the water too.
    """

    velocity_dependent = True
    symmetric_tangent = False  # the direction's dependence on the positions is not symmetric

    def __init__(self, diameter, Cdn=1.2, Cdt=0.008, rho=1025.0, current=None, groups=None, waves=None):
        self.diameter = real("diameter", diameter, low=0.0, low_open=True)
        self.Cdn = real("Cdn", Cdn, low=0.0)
        self.Cdt = real("Cdt", Cdt, low=0.0)
        self.rho = real("rho", rho, low=0.0, low_open=True)
        self.current = current if isinstance(current, Current) or current is None else Current(current)
        self.waves = waves
        self.select(groups)

    def _parts(self, group, x, v, t=0.0, gradient=False):
        """Per element end: the relative velocity ``u``, its tangential part ``s = u . e``, its
        normal part ``u_n``, the direction ``e``, the chord length, the water's velocity gradient
        (with ``gradient``, where the water's velocity varies in space; else None), and the
        coefficients ``kn, kt`` of a node's share."""
        dim = group.dim
        d = x[group.conn[:, 1]] - x[group.conn[:, 0]]
        length = np.linalg.norm(d, axis=1)
        e = d / np.where(length > 0, length, 1.0)[:, None]
        vel = np.zeros((group.n_elems, 2, dim)) if v is None else v[group.conn]
        u, dU = _relative_to_water(self, x[group.conn], vel, t, gradient)
        s = np.einsum("eaj,ej->ea", u, e)
        un = u - s[..., None] * e[:, None, :]
        share = 0.25 * self.rho * self.diameter * np.asarray(group.D, dtype=float) * np.ones(group.n_elems)
        if self.waves is not None:  # only the wet part of an element feels the water
            share = share * self.waves.wet_fraction(x[group.conn[:, 0]], x[group.conn[:, 1]], t)
        kn, kt = self.Cdn * share, np.pi * self.Cdt * share
        return u, s, un, e, length, dU, kn, kt

    def at_rest(self):
        """Drag at rest: none in still water; in a current, the current's drag on the line at rest
        (in waves too: a static solve is the mean sea's)."""
        return None if self.current is None else super(MorisonDrag, _without_waves(self)).at_rest()

    def element_forces(self, group, x, t, v=None):
        if not self._on(group):
            return None
        u, s, un, e, _, _, kn, kt = self._parts(group, x, v, t)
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
        _, s, un, e, _, _, kn, kt = self._parts(group, x, v, t)
        C = self._velocity_jacobian(un, s, e, kn, kt)
        dim = group.dim
        out = np.zeros((group.n_elems, 2 * dim, 2 * dim))
        for a in range(2):
            out[:, a * dim:(a + 1) * dim, a * dim:(a + 1) * dim] = C[:, a]
        return out

    def element_tangents(self, group, x, t, v=None):
        """``d f / d x``: through the direction ``e`` of the chord ``d = x_1 - x_0``
        (``de/dd = (I - e e) / |d|``) and, in a sheared current or waves, through the water's
        velocity ``U(x)``: ``d f_a / d x_a = C_a dU/dx``."""
        if not self._on(group):
            return None
        u, s, un, e, length, dU, kn, kt = self._parts(group, x, v, t, gradient=True)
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
        if dU is not None:  # u = v - U(x_a): d f_a / d x_a = C_a dU/dx
            C = self._velocity_jacobian(un, s, e, kn, kt)
            for a in range(2):
                rows = slice(a * dim, (a + 1) * dim)
                K[:, rows, rows] += np.einsum("eij,ejk->eik", C[:, a], dU[:, a])
        return K

    def compiled(self, group):
        """The drag, compiled (:func:`_drag_element`)."""
        if not self._on(group):
            return None
        z, u = self.current.table(group.dim) if self.current is not None else (np.zeros(1), np.zeros((1, group.dim)))
        share = 0.25 * self.rho * self.diameter * np.asarray(group.D, dtype=float) * np.ones(group.n_elems)
        uniform = tuple(float(c) for c in np.pad(u[0], (0, 3 - group.dim)))
        fields = (group.conn, self.Cdn * share, np.pi * self.Cdt * share, z, np.ascontiguousarray(u), uniform)
        if self.waves is not None:
            return WaveDragData(*fields, self.waves.compiled())
        return (DragData if z.size == 1 else ShearedDragData)(*fields)

    def point_data(self, model, x, t, v=None) -> dict:
        """``drag_force``: the drag on each node, for ParaView."""
        return {"drag_force": self.nodal_sum(model, x, t, v)}

    def in_plane(self, axis):
        return _in_plane(self, axis)


def _relative_to_water(load, points, vel, t, gradient):
    """The velocity ``vel`` relative to the water of ``load``'s current and waves at ``points``
    (..., dim), and (with ``gradient``; None in uniform water) the water velocity's gradient
    ``dU_p / dx_q`` there (..., dim, dim)."""
    dim = points.shape[-1]
    u, G = vel, None
    if load.current is not None:
        U, dU = load.current.at(points[..., -1], dim)
        u = u - U
        if gradient and dU is not None:
            G = np.zeros(points.shape + (dim,))
            G[..., :, -1] = dU
    if load.waves is not None:
        parts = load.waves.kinematics(points, t, gradient=gradient)
        u = u - parts[0]
        if gradient:
            G = parts[2] if G is None else G + parts[2]
    return u, G


def _without_waves(load):
    """A copy of ``load`` in still water (its groups kept)."""
    still = copy.copy(load)
    still.waves = None
    return still


def _in_plane(load, axis) -> bool:
    """Whether a load in a ``current`` and ``waves`` keeps a scene in the plane normal to ``axis``."""
    return ((load.current is None or load.current.in_plane(axis))
            and (load.waves is None or load.waves.in_plane(axis)))


class AddedMass(LineLoad):
    """Added mass of a line of ``diameter`` in water of density ``rho``, normal (``Can``) and
    tangential (``Cat``) to the line, as MoorDyn's: a node's share of an element (half its
    natural length ``D``) feels ``f = -rho (pi d^2 / 4) (D / 2) [Can a_n + Cat a_t]`` with
    ``a_t = (a . e) e`` along the element's direction ``e`` and ``a_n = a - a_t`` (the current
    is steady: no Froude-Krylov force). The mass it adds depends on the state through ``e``;
    its derivatives in the acceleration (a mass matrix) and in the positions are in closed
    form. It acts on the two-node groups with natural lengths, or those in ``groups``."""

    acceleration_dependent = True
    symmetric_tangent = False

    def __init__(self, diameter, Can=1.0, Cat=0.0, rho=1025.0, groups=None):
        self.diameter = real("diameter", diameter, low=0.0, low_open=True)
        self.Can = real("Can", Can, low=0.0)
        self.Cat = real("Cat", Cat, low=0.0)
        self.rho = real("rho", rho, low=0.0, low_open=True)
        self.select(groups)

    def at_rest(self):
        return None  # no force without acceleration

    def _parts(self, group, x):
        d = x[group.conn[:, 1]] - x[group.conn[:, 0]]
        length = np.linalg.norm(d, axis=1)
        e = d / np.where(length > 0, length, 1.0)[:, None]
        m = 0.125 * self.rho * np.pi * self.diameter**2 * np.asarray(group.D, dtype=float) * np.ones(group.n_elems)
        return e, length, m

    def element_forces(self, group, x, t, a=None):
        if not self._on(group) or a is None:
            return None
        e, _, m = self._parts(group, x)
        return -_along_line(a[group.conn], e, self.Can * m, (self.Cat - self.Can) * m)

    def element_inertia(self, group, x, t):
        if not self._on(group):
            return None
        e, _, m = self._parts(group, x)
        dim = group.dim
        block = m[:, None, None] * (self.Can * np.eye(dim) + (self.Cat - self.Can) * np.einsum("ei,ej->eij", e, e))
        out = np.zeros((group.n_elems, 2 * dim, 2 * dim))
        for end in range(2):
            out[:, end * dim:(end + 1) * dim, end * dim:(end + 1) * dim] = block
        return out

    def element_tangents(self, group, x, t, a=None):
        """``d f / d x`` through ``e`` (:func:`_along_line_tangent`)."""
        if not self._on(group) or a is None:
            return None
        e, length, m = self._parts(group, x)
        return -_along_line_tangent(a[group.conn], e, length, (self.Cat - self.Can) * m)

    def compiled(self, group):
        """The added mass, compiled (:func:`_added_mass_element`)."""
        if not self._on(group):
            return None
        m = 0.125 * self.rho * np.pi * self.diameter**2 * np.asarray(group.D, dtype=float) * np.ones(group.n_elems)
        return AddedMassData(group.conn, self.Can * m, (self.Cat - self.Can) * m)

    def in_plane(self, axis):
        return True


def _along_line(acc, e, mn, dm):
    """Per element end, ``mn a + dm (a . e) e`` for accelerations ``acc (n_elems, 2, dim)`` and
    directions ``e (n_elems, dim)`` (per element ``mn``, ``dm``): the force of a mass that
    differs along the line and across it."""
    s = np.einsum("eaj,ej->ea", acc, e)
    return mn[:, None, None] * acc + dm[:, None, None] * s[..., None] * e[:, None, :]


def _along_line_tangent(acc, e, length, dm):
    """``d/dx`` of :func:`_along_line` at fixed ``acc``, through ``e = d / |d|`` of the chord ``d``:
    ``d/de = dm (e a^T + (a . e) I)`` and ``de/dd = (I - e e) / |d|``; shape (n_elems, 2 dim, 2 dim)."""
    n, dim = e.shape
    s = np.einsum("eaj,ej->ea", acc, e)
    P = np.eye(dim) - np.einsum("ei,ej->eij", e, e)
    K = np.zeros((n, 2 * dim, 2 * dim))
    for end in range(2):
        df_de = dm[:, None, None] * (np.einsum("ei,ej->eij", e, acc[:, end]) + s[:, end, None, None] * np.eye(dim))
        B = np.einsum("eij,ejk->eik", df_de, P / np.where(length > 0, length, 1.0)[:, None, None])
        rows = slice(end * dim, (end + 1) * dim)
        K[:, rows, :dim] -= B
        K[:, rows, dim:] += B
    return K


class WaveInertia(LineLoad):
    """The waves' push on a line of ``diameter`` (the Froude-Krylov force and the inertia of the
    water it moves with, MoorDyn's): a node's share of an element (half its natural length
    ``D``) feels ``f = rho (pi d^2 / 4) (D / 2) [(1 + Can) a_n + (1 + Cat) a_t]`` with ``a_t =
    (a_w . e) e`` along the element's direction ``e`` and ``a_n = a_w - a_t``, the water's
    acceleration ``a_w`` of the ``waves`` (a :class:`~.waves.Sea`) at the node, on the wet part
    of the element (:meth:`~.waves.Sea.wet_fraction`). Its tangent through ``e`` and through
    ``a_w(x)`` is in closed form (the wet part's own change with the positions is left out).
    It acts on the two-node groups with natural lengths, or those in ``groups``."""

    symmetric_tangent = False

    def __init__(self, diameter, waves, Can=1.0, Cat=0.0, rho=1025.0, groups=None):
        self.diameter = real("diameter", diameter, low=0.0, low_open=True)
        self.Can = real("Can", Can, low=0.0)
        self.Cat = real("Cat", Cat, low=0.0)
        self.rho = real("rho", rho, low=0.0, low_open=True)
        self.waves = waves
        self.select(groups)

    def at_rest(self):
        return None  # the mean sea is still

    def _parts(self, group, x, t):
        d = x[group.conn[:, 1]] - x[group.conn[:, 0]]
        length = np.linalg.norm(d, axis=1)
        e = d / np.where(length > 0, length, 1.0)[:, None]
        m = 0.125 * self.rho * np.pi * self.diameter**2 * np.asarray(group.D, dtype=float) * np.ones(group.n_elems)
        m = m * self.waves.wet_fraction(x[group.conn[:, 0]], x[group.conn[:, 1]], t)
        return e, length, (1.0 + self.Can) * m, (self.Cat - self.Can) * m

    def element_forces(self, group, x, t):
        if not self._on(group):
            return None
        e, _, mn, dm = self._parts(group, x, t)
        return _along_line(self.waves.kinematics(x[group.conn], t)[1], e, mn, dm)

    def element_tangents(self, group, x, t):
        """Through ``e`` (:func:`_along_line_tangent`) and through the water's acceleration
        ``a_w(x_a)``: ``d f_a / d x_a = (mn I + dm e e^T) da_w/dx``."""
        if not self._on(group):
            return None
        e, length, mn, dm = self._parts(group, x, t)
        _, aw, _, Ga = self.waves.kinematics(x[group.conn], t, gradient=True)
        K = _along_line_tangent(aw, e, length, dm)
        dim = group.dim
        M = mn[:, None, None] * np.eye(dim) + dm[:, None, None] * np.einsum("ei,ej->eij", e, e)
        for end in range(2):
            rows = slice(end * dim, (end + 1) * dim)
            K[:, rows, rows] += np.einsum("eij,ejk->eik", M, Ga[:, end])
        return K

    def compiled(self, group):
        """The waves' push, compiled (:func:`_wave_inertia_element`)."""
        if not self._on(group):
            return None
        m = 0.125 * self.rho * np.pi * self.diameter**2 * np.asarray(group.D, dtype=float) * np.ones(group.n_elems)
        return WaveInertiaData(group.conn, (1.0 + self.Can) * m, (self.Cat - self.Can) * m, self.waves.compiled())

    def point_data(self, model, x, t, v=None) -> dict:
        return {"wave_inertia_force": self.nodal_sum(model, x, t)}

    def in_plane(self, axis):
        return self.waves.in_plane(axis)


class EmergedBuoyancy(LineLoad):
    """The buoyancy a line of ``diameter`` loses where the ``waves`` leave it out of the water:
    a line's wet weight counts it wholly submerged, so each end of an element whose wet part
    is ``F`` (:meth:`~.waves.Sea.wet_fraction`) is pulled down by ``(1 - F) rho g (pi d^2 / 4)
    D / 2``. (Its small stiffness, ``rho g A`` per unit height the element rises, is left out
    of the step matrix.) It acts on the two-node groups with natural lengths, or those in
    ``groups``."""

    def __init__(self, diameter, waves, rho=1025.0, g=9.81, groups=None):
        self.diameter = real("diameter", diameter, low=0.0, low_open=True)
        self.rho = real("rho", rho, low=0.0, low_open=True)
        self.g = real("g", g, low=0.0, low_open=True)
        self.waves = waves
        self.select(groups)

    def at_rest(self):
        return None  # the mean sea wets the line wholly

    def _weight(self, group):
        """Each element end's share of the buoyancy of the whole element, ``rho g A D / 2``."""
        area = 0.25 * np.pi * self.diameter**2
        return 0.5 * self.rho * self.g * area * np.asarray(group.D, dtype=float) * np.ones(group.n_elems)

    def element_forces(self, group, x, t):
        if not self._on(group):
            return None
        dry = 1.0 - self.waves.wet_fraction(x[group.conn[:, 0]], x[group.conn[:, 1]], t)
        f = np.zeros((group.n_elems, 2, group.dim))
        f[:, :, -1] = -(self._weight(group) * dry)[:, None]
        return f

    def compiled(self, group):
        """The lost buoyancy, compiled (:func:`_emerged_element`)."""
        if not self._on(group):
            return None
        return EmergedData(group.conn, self._weight(group), self.waves.compiled())

    def in_plane(self, axis):
        return True


class PointWaveInertia(GroupSelection, Load):
    """The waves' push on point bodies: ``(rho V + m_a) a_w`` on each point of displaced volume
    ``V`` and added mass ``m_a`` (``Ca rho V``; both the point mass's own), with ``a_w`` the
    water's acceleration of the ``waves`` there. With it, a neutrally buoyant point without
    drag moves with the water. It acts on the point groups with a volume, or those in ``groups``."""

    def __init__(self, waves, rho=1025.0, groups=None):
        self.rho = real("rho", rho, low=0.0, low_open=True)
        self.waves = waves
        self.select(groups)

    @staticmethod
    def _applies(group):
        return group.volume is not None

    def at_rest(self):
        return None

    def _mass(self, group):
        return self.rho * np.asarray(group.volume, dtype=float) + np.asarray(group.added_mass, dtype=float)

    def element_forces(self, group, x, t):
        if not self._on(group):
            return None
        return self._mass(group)[:, None, None] * self.waves.kinematics(x[group.conn], t)[1]

    def element_tangents(self, group, x, t):
        """``(rho V + m_a) da_w/dx``."""
        if not self._on(group):
            return None
        return self._mass(group)[:, None, None] * self.waves.kinematics(x[group.conn], t, gradient=True)[3][:, 0]

    def compiled(self, group):
        """The waves' push on the points, compiled (:func:`_point_wave_inertia_element`)."""
        if not self._on(group):
            return None
        return PointWaveInertiaData(group.conn, self._mass(group) * np.ones(group.n_elems), self.waves.compiled())

    def in_plane(self, axis):
        return self.waves.in_plane(axis)


class PointDrag(GroupSelection, Load):
    """Drag on point masses (a buoy, a clump weight): ``f = -1/2 rho CdA |u| u`` on the velocity
    ``u`` relative to the ``current``, with ``CdA`` the drag coefficient times the area (m^2),
    as MoorDyn's points take it. It acts on the one-node groups (point masses), or on those in
    ``groups``; its derivatives in the velocity (and, in a sheared current, the height) are
    given, for implicit steps."""

    velocity_dependent = True
    symmetric_tangent = False

    def __init__(self, CdA, rho=1025.0, current=None, groups=None, waves=None):
        self.CdA = real("CdA", CdA, low=0.0)
        self.rho = real("rho", rho, low=0.0, low_open=True)
        self.current = current if isinstance(current, Current) or current is None else Current(current)
        self.waves = waves
        self.select(groups)

    @staticmethod
    def _applies(group):
        return group.n_nodes_e == 1

    def _relative(self, group, x, v, t=0.0, gradient=False):
        vel = np.zeros((group.n_elems, 1, group.dim)) if v is None else v[group.conn]
        return _relative_to_water(self, x[group.conn], vel, t, gradient)

    def at_rest(self):
        return None if self.current is None else super(PointDrag, _without_waves(self)).at_rest()

    def element_forces(self, group, x, t, v=None):
        if not self._on(group):
            return None
        u, _ = self._relative(group, x, v, t)
        return -0.5 * self.rho * self.CdA * np.linalg.norm(u, axis=-1, keepdims=True) * u

    def _jacobian(self, u):
        """``-d f / d u``: ``1/2 rho CdA (|u| I + u u^T / |u|)``, shape (n_elems, dim, dim)."""
        speed = np.linalg.norm(u[:, 0], axis=-1)
        nn = np.einsum("ei,ej->eij", u[:, 0], u[:, 0]) / np.where(speed > 0, speed, 1.0)[:, None, None]
        return 0.5 * self.rho * self.CdA * (speed[:, None, None] * np.eye(u.shape[-1]) + nn)

    def element_damping(self, group, x, t, v=None):
        if not self._on(group):
            return None
        return self._jacobian(self._relative(group, x, v, t)[0])

    def element_tangents(self, group, x, t, v=None):
        """Only a sheared current and waves depend on the position: ``d f / d x = C dU/dx``."""
        if not self._on(group):
            return None
        u, dU = self._relative(group, x, v, t, gradient=True)
        K = np.zeros((group.n_elems, group.dim, group.dim))
        if dU is not None:
            K[:] = np.einsum("eij,ejk->eik", self._jacobian(u), dU[:, 0])
        return K

    def compiled(self, group):
        """The drag on the points, compiled (:func:`_point_drag_element`)."""
        if not self._on(group):
            return None
        z, u = self.current.table(group.dim) if self.current is not None else (np.zeros(1), np.zeros((1, group.dim)))
        fields = (group.conn, 0.5 * self.rho * self.CdA, z, np.ascontiguousarray(u))
        return PointDragData(*fields) if self.waves is None else WavePointDragData(*fields, self.waves.compiled())

    def point_data(self, model, x, t, v=None) -> dict:
        return {"point_drag_force": self.nodal_sum(model, x, t, v)}

    def in_plane(self, axis):
        return _in_plane(self, axis)


#: What the compiled added mass needs (:meth:`AddedMass.compiled`): connectivity, and per
#: element a node's share ``Can m`` and ``(Cat - Can) m`` (``m = rho pi d^2 D / 8``).
AddedMassData = collections.namedtuple("AddedMassData", ["conn", "mn", "dm"])
#: What the compiled waves' push needs (:meth:`WaveInertia.compiled`): the same coefficients,
#: ``(1 + Can) m`` and ``(Cat - Can) m``, and the sea's record.
WaveInertiaData = collections.namedtuple("WaveInertiaData", ["conn", "mn", "dm", "sea"])
#: The same on points (:meth:`PointWaveInertia.compiled`): the points and ``rho V + m_a`` each.
PointWaveInertiaData = collections.namedtuple("PointWaveInertiaData", ["conn", "m", "sea"])
#: What the compiled lost buoyancy needs (:meth:`EmergedBuoyancy.compiled`): ``rho g A D / 2`` per element.
EmergedData = collections.namedtuple("EmergedData", ["conn", "w", "sea"])


#: What the compiled point drag needs (:meth:`PointDrag.compiled`): the points, ``k = rho CdA / 2``
#: and the current's table (one row: uniform).
PointDragData = collections.namedtuple("PointDragData", ["conn", "k", "cz", "cu"])
#: The same in waves: the sea's record (:meth:`~.waves.Sea.compiled`) besides.
WavePointDragData = collections.namedtuple("WavePointDragData", PointDragData._fields + ("sea",))


#: What the compiled drag needs (:meth:`MorisonDrag.compiled`): the group's connectivity, the
#: normal and tangential coefficients of a node's share per element, the current's table, and
#: a uniform current as a 3-tuple (padded with 0 in a plane).
DragData = collections.namedtuple("DragData", ["conn", "kn", "kt", "cz", "cu", "uniform"])
#: The same, in a current with a depth profile (its own type: its own compiled kernel).
ShearedDragData = collections.namedtuple("ShearedDragData", DragData._fields)
#: The same in waves (and any current): the sea's record besides.
WaveDragData = collections.namedtuple("WaveDragData", DragData._fields + ("sea",))


class Buoyancy(GroupSelection, Load):
    """The water's push on the displaced volumes of point bodies (buoys, clump weights):
    ``-rho V g`` at each point of every group with a ``volume`` (point masses), or of those
    in ``groups``. A dead load: with :class:`~cosserat_strings.framework.core.loads.Gravity`
    on the same groups, a point's net weight is ``(m - rho V) g``. (A line's buoyancy is in
    its wet weight per length.)"""

    constant_force = True

    def __init__(self, rho=1025.0, g=(0.0, 0.0, -9.81), groups=None):
        self.rho = real("rho", rho, low=0.0, low_open=True)
        self.g = finite_array("g", g, ndim=1)
        self.select(groups)

    @staticmethod
    def _applies(group):
        return group.volume is not None

    def in_plane(self, axis):
        return self.g[axis] == 0.0

    def element_forces(self, group, x, t):
        if not self._on(group):
            return None
        if self.g.shape != (group.dim,):
            raise InputError("g", self.g.tolist(), f"a vector of length dim = {group.dim}")
        f = -self.rho * group.volume[:, None, None] * self.g
        return np.broadcast_to(f, (group.n_elems, group.n_nodes_e, group.dim)).copy()


@jit.jit(inline=True)
def _current_at(cz, cu, z, dim):
    """The current at height ``z`` and its slope in ``z`` (:meth:`Current.at`), as 3-tuples:
    uniform where the table has one row, else interpolated in the depth profile (a linear
    scan: profiles have a few rows, and a call here was measured to slow every element)."""
    m = cz.size
    k = 0
    while k < m - 1 and z >= cz[k + 1]:
        k += 1
    if k == m - 1 or z <= cz[0]:
        return (component(cu, k, 0, dim), component(cu, k, 1, dim), component(cu, k, 2, dim)), (0.0, 0.0, 0.0)
    h = 1.0 / (cz[k + 1] - cz[k])
    s0 = (component(cu, k + 1, 0, dim) - component(cu, k, 0, dim)) * h
    s1 = (component(cu, k + 1, 1, dim) - component(cu, k, 1, dim)) * h
    s2 = (component(cu, k + 1, 2, dim) - component(cu, k, 2, dim)) * h
    dz = z - cz[k]
    return ((component(cu, k, 0, dim) + s0 * dz, component(cu, k, 1, dim) + s1 * dz,
             component(cu, k, 2, dim) + s2 * dz), (s0, s1, s2))


#: The gradient of water that is the same everywhere (a 9-tuple, as :func:`_drag_end` takes it).
NO_GRADIENT = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@jit.jit(inline=True)
def _height_column(dU, dim):
    """A depth profile's slope ``dU/dz`` (a 3-tuple) as a gradient 9-tuple: its column ``dim - 1``."""
    if dim == 3:
        return (0.0, 0.0, dU[0], 0.0, 0.0, dU[1], 0.0, 0.0, dU[2])
    return (0.0, dU[0], 0.0, 0.0, dU[1], 0.0, 0.0, 0.0, 0.0)


@jit.jit(inline=True)
def _plus(A, B):
    """The sum of two gradient 9-tuples."""
    return (A[0] + B[0], A[1] + B[1], A[2] + B[2], A[3] + B[3], A[4] + B[4], A[5] + B[5], A[6] + B[6], A[7] + B[7],
            A[8] + B[8])


@jit.jit(inline=True)
def _drag_end(v, data, end, geometry, water, out, coef):
    """The drag on end ``a`` of element ``e`` (``end = (e, a)``; ``geometry = (ed, inv, wet)``:
    its direction, ``1 / |d|`` and wet part) in water moving at ``U`` with gradient ``G`` there
    (``water = (U, G)``, ``G`` a 9-tuple, ``dU_q / dx_m`` at ``3 q + m``): force into ``fe``,
    step-matrix share by ``coef = (kx, kv)`` into ``Ke`` (``out = (fe, Ke)``)."""
    e, a = end
    ed, inv, wet = geometry
    U, G = water
    fe, Ke = out
    kx, kv = coef
    dim = v.shape[1]
    node = data.conn[e, a]
    kn, kt = data.kn[e] * wet, data.kt[e] * wet
    u = (component(v, node, 0, dim) - U[0], component(v, node, 1, dim) - U[1], component(v, node, 2, dim) - U[2])
    s = u[0] * ed[0] + u[1] * ed[1] + u[2] * ed[2]
    un = (u[0] - s * ed[0], u[1] - s * ed[1], u[2] - s * ed[2])
    speed = np.sqrt(un[0] * un[0] + un[1] * un[1] + un[2] * un[2])
    t = kt * abs(s) * s
    for p in range(3):  # a constant trip count: unrolled, the tuples stay in registers
        if p < dim:
            fe[a, p] -= kn * speed * un[p] + t * ed[p]
    if kx == 0.0 and kv == 0.0:
        return
    over = 1.0 / speed if speed > 0.0 else 1.0
    # G = speed I + u_n u_n^T / speed and G e = speed e (u_n is normal to e), so that
    # d f / d e = kn (speed e u^T + s G) - kt (2 |s| e u^T + |s| s I),
    # (d f / d e) e = (2 kn speed s - 3 kt |s| s) e and d f / d x_1 = (d f / d e)(I - e e) / |d|;
    # C = -d f / d u = kn (G - speed e e^T) + 2 kt |s| e e^T.
    # Loops over dim with the invariants hoisted (measured 1.6-2x faster than constant trip
    # counts of 3 guarded by p < dim).
    sa = abs(s)
    along = 2.0 * kn * speed * s - 3.0 * kt * sa * s
    o = a * dim
    moving = False  # water whose velocity varies in space (a sheared current, waves)
    for m in range(9):
        moving = moving or G[m] != 0.0
    for p in range(dim):
        row = o + p
        ep, unp = ed[p], un[p]
        c0, c1, c2 = 0.0, 0.0, 0.0  # row p of C
        for q in range(dim):
            g = unp * un[q] * over
            b = kn * speed * ep * u[q] - 2.0 * kt * sa * ep * u[q] - along * ep * ed[q]
            if p == q:
                g += speed
                b -= kt * sa * s
            ee = ep * ed[q]
            b = (b + kn * s * g) * inv * kx  # -kx d f / d x_0 = +kx B
            cpq = kn * (g - speed * ee) + 2.0 * kt * sa * ee
            Ke[row, q] += b
            Ke[row, dim + q] -= b
            Ke[row, o + q] += kv * cpq
            if q == 0:
                c0 = cpq
            elif q == 1:
                c1 = cpq
            else:
                c2 = cpq
        for m in range(dim if moving else 0):  # d f_a / d x_a = C_a dU / dx
            Ke[row, o + m] -= kx * (c0 * G[m] + c1 * G[3 + m] + c2 * G[6 + m])


@jit.jit(inline=True)
def _direction(x, conn, e, dim):
    """Element ``e``'s unit direction as a 3-tuple, and ``1 / |d|``."""
    i0, i1 = conn[e, 0], conn[e, 1]
    dx = component(x, i1, 0, dim) - component(x, i0, 0, dim)
    dy = component(x, i1, 1, dim) - component(x, i0, 1, dim)
    dz = component(x, i1, 2, dim) - component(x, i0, 2, dim)
    length = np.sqrt(dx * dx + dy * dy + dz * dz)
    inv = 1.0 / length if length > 0.0 else 1.0
    return (dx * inv, dy * inv, dz * inv), inv


@jit.jit(inline=True)
def _drag_element(state, data, e, fe, Ke, coef, work):
    """:meth:`MorisonDrag.element_forces`, ``element_tangents`` and ``element_damping`` of
    element ``e`` in still water or a uniform current, compiled (see
    :func:`~cosserat_strings.framework.core.compiled.load_element`). Vectors are 3-tuples of
    scalars (a planar model's third is 0): small arrays indexed in loops, and a depth
    profile's lookup in the same loop, were each measured several times slower."""
    x, v, a, t = state
    kx, kv, ka = coef
    dim = x.shape[1]
    ed, inv = _direction(x, data.conn, e, dim)
    for end in range(2):
        _drag_end(v, data, (e, end), (ed, inv, 1.0), (data.uniform, NO_GRADIENT), (fe, Ke), (kx, kv))


@jit.jit(inline=True)
def _sheared_drag_element(state, data, e, fe, Ke, coef, work):
    """:func:`_drag_element` in a current with a depth profile."""
    x, v, a, t = state
    kx, kv, ka = coef
    dim = x.shape[1]
    ed, inv = _direction(x, data.conn, e, dim)
    for end in range(2):
        U, dU = _current_at(data.cz, data.cu, x[data.conn[e, end], dim - 1], dim)
        _drag_end(v, data, (e, end), (ed, inv, 1.0), (U, _height_column(dU, dim)), (fe, Ke), (kx, kv))


@jit.jit(inline=True)
def _wet_element(x, data, e, t):
    """Element ``e``'s direction, ``1 / |d|`` and wet part in the waves of ``data.sea``."""
    ed, inv = _direction(x, data.conn, e, x.shape[1])
    return ed, inv, sea_wet_fraction(data.sea, x, data.conn[e, 0], data.conn[e, 1], t)


@jit.jit(inline=True)
def _wave_drag_element(state, data, e, fe, Ke, coef, work):
    """:func:`_drag_element` in waves (and a current, uniform or with a depth profile): the
    water's velocity at each end is the current's plus the waves'."""
    x, v, a, t = state
    kx, kv, ka = coef
    dim = x.shape[1]
    ed, inv, wet = _wet_element(x, data, e, t)
    if wet == 0.0:
        return
    for end in range(2):
        node = data.conn[e, end]
        U, dU = _current_at(data.cz, data.cu, x[node, dim - 1], dim)
        uw, _, G, _ = sea_at_node(data.sea, x, node, t, kx != 0.0)
        _drag_end(v, data, (e, end), (ed, inv, wet),
                  ((U[0] + uw[0], U[1] + uw[1], U[2] + uw[2]), _plus(_height_column(dU, dim), G)), (fe, Ke), (kx, kv))


@jit.jit(inline=True)
def _along_line_end(acc, geometry, inertia, end, out, coef):
    """End ``end`` of :func:`_along_line` compiled, times ``sign``, into ``fe``: ``f = sign (mn acc +
    dm (acc . e) e)`` (``inertia = (mn, dm, sign)``) at the acceleration ``acc`` (a 3-tuple) on
    an element of direction ``ed`` and ``1 / |d| = inv`` (``geometry = (ed, inv)``), its ``-kx
    d f / d x`` (through ``e``) and, where ``acc`` is the node's own, ``ka (-d f / d a)`` into
    ``Ke`` (``out = (fe, Ke)``, ``coef = (kx, ka)``)."""
    ed, inv = geometry
    mn, dm, sign = inertia
    fe, Ke = out
    kx, ka = coef
    dim = fe.shape[1]
    s = acc[0] * ed[0] + acc[1] * ed[1] + acc[2] * ed[2]
    for p in range(3):  # a constant trip count: unrolled
        if p < dim:
            fe[end, p] += sign * (mn * acc[p] + dm * s * ed[p])
    if kx == 0.0 and ka == 0.0:
        return
    # d f / d e = sign dm (e a^T + s I); B = (d f / d e)(I - e e) / |d| = sign dm (e a^T + s I - 2 s e e^T) / |d|;
    # loops over dim with the invariants hoisted, as in :func:`_drag_end`
    g = sign * dm * inv * kx
    h = ka * sign
    o = end * dim
    for p in range(dim):
        row = o + p
        ep = ed[p]
        for q in range(dim):
            b = g * (ep * acc[q] - 2.0 * s * ep * ed[q])  # -kx d f / d x_0 = +kx B
            c = h * dm * ep * ed[q]  # -ka d f / d a
            if p == q:
                b += g * s
                c += h * mn
            Ke[row, q] += b
            Ke[row, dim + q] -= b
            Ke[row, o + q] -= c


@jit.jit(inline=True)
def _added_mass_element(state, data, e, fe, Ke, coef, work):
    """:meth:`AddedMass.element_forces`, ``element_tangents`` and ``element_inertia`` of element
    ``e``, compiled (see :func:`~cosserat_strings.framework.core.compiled.load_element`):
    ``f = -(mn a + dm (a . e) e)`` per end."""
    x, v, a, t = state
    kx, kv, ka = coef
    dim = x.shape[1]
    ed, inv = _direction(x, data.conn, e, dim)
    for end in range(2):
        node = data.conn[e, end]
        acc = (component(a, node, 0, dim), component(a, node, 1, dim), component(a, node, 2, dim))
        _along_line_end(acc, (ed, inv), (data.mn[e], data.dm[e], -1.0), end, (fe, Ke), (kx, ka))


@jit.jit(inline=True)
def _wave_inertia_element(state, data, e, fe, Ke, coef, work):
    """:meth:`WaveInertia.element_forces` and ``element_tangents`` of element ``e``, compiled:
    ``f = mn a_w + dm (a_w . e) e`` per end, at the water's acceleration there."""
    x, t, kx = state[0], state[3], coef[0]
    dim = x.shape[1]
    ed, inv, wet = _wet_element(x, data, e, t)
    if wet == 0.0:
        return
    mn, dm = data.mn[e] * wet, data.dm[e] * wet
    for end in range(2):
        _, aw, _, G = sea_at_node(data.sea, x, data.conn[e, end], t, kx != 0.0)
        _along_line_end(aw, (ed, inv), (mn, dm, 1.0), end, (fe, Ke), (kx, 0.0))
        if kx == 0.0:
            continue
        for p in range(3):  # through a_w(x_a): d f_a / d x_a = (mn I + dm e e^T) da_w / dx
            if p >= dim:
                continue
            for m in range(3):
                if m < dim:
                    dfm = mn * G[3 * p + m] + dm * ed[p] * (ed[0] * G[m] + ed[1] * G[3 + m] + ed[2] * G[6 + m])
                    Ke[end * dim + p, end * dim + m] -= kx * dfm


@jit.jit(inline=True)
def _emerged_element(state, data, e, fe, Ke, coef, work):
    """:meth:`EmergedBuoyancy.element_forces` of element ``e``, compiled."""
    x, t = state[0], state[3]
    dry = 1.0 - sea_wet_fraction(data.sea, x, data.conn[e, 0], data.conn[e, 1], t)
    z = x.shape[1] - 1
    fe[0, z] -= data.w[e] * dry
    fe[1, z] -= data.w[e] * dry


@jit.jit(inline=True)
def _point_wave_inertia_element(state, data, e, fe, Ke, coef, work):
    """:meth:`PointWaveInertia.element_forces` of point ``e``, compiled: ``(rho V + m_a) a_w``."""
    x, v, a, t = state
    kx = coef[0]
    dim = x.shape[1]
    _, aw, _, G = sea_at_node(data.sea, x, data.conn[e, 0], t, kx != 0.0)
    for p in range(3):
        if p < dim:
            fe[0, p] += data.m[e] * aw[p]
            for m in range(3):
                if m < dim:
                    Ke[p, m] -= kx * data.m[e] * G[3 * p + m]


@jit.jit(inline=True)
def _point_drag_element(state, data, e, fe, Ke, coef, work):
    """:meth:`PointDrag.element_forces`, ``element_tangents`` and ``element_damping`` of point
    ``e``, compiled: ``f = -k |u| u`` on ``u = v - U(z)``; ``C = -d f / d u = k (|u| I + u u^T / |u|)``
    into the step matrix by ``kv``, and a sheared current's ``d f / d z = C dU/dz`` by ``-kx``."""
    x, v, a, t = state
    kx, kv, ka = coef
    dim = x.shape[1]
    node = data.conn[e, 0]
    U, dU = _current_at(data.cz, data.cu, x[node, dim - 1], dim)
    _point_drag_at(v, data, node, (U, _height_column(dU, dim)), (fe, Ke), (kx, kv))


@jit.jit(inline=True)
def _wave_point_drag_element(state, data, e, fe, Ke, coef, work):
    """:func:`_point_drag_element` in waves: the water's velocity is the current's plus the waves'."""
    x, v, a, t = state
    kx, kv, ka = coef
    dim = x.shape[1]
    node = data.conn[e, 0]
    U, dU = _current_at(data.cz, data.cu, x[node, dim - 1], dim)
    uw, _, G, _ = sea_at_node(data.sea, x, node, t, kx != 0.0)
    _point_drag_at(v, data, node, ((U[0] + uw[0], U[1] + uw[1], U[2] + uw[2]), _plus(_height_column(dU, dim), G)),
                   (fe, Ke), (kx, kv))


@jit.jit(inline=True)
def _point_drag_at(v, data, node, water, out, coef):
    """The drag on a point at ``node`` in water moving at ``U`` (gradient ``G``; ``water = (U,
    G)``, ``out = (fe, Ke)`` and ``coef = (kx, kv)`` as :func:`_drag_end`'s)."""
    U, G = water
    fe, Ke = out
    kx, kv = coef
    dim = v.shape[1]
    u = (component(v, node, 0, dim) - U[0], component(v, node, 1, dim) - U[1], component(v, node, 2, dim) - U[2])
    speed = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    k = data.k
    for p in range(3):  # a constant trip count: unrolled
        if p < dim:
            fe[0, p] -= k * speed * u[p]
    if kx == 0.0 and kv == 0.0:
        return
    over = 1.0 / speed if speed > 0.0 else 1.0
    for p in range(3):
        if p >= dim:
            continue
        for q in range(3):
            if q >= dim:
                continue
            cpq = k * ((speed if p == q else 0.0) + u[p] * u[q] * over)
            Ke[p, q] += kv * cpq
            for m in range(3):  # d f / d x = C dU / dx
                if m < dim:
                    Ke[p, m] -= kx * cpq * G[3 * q + m]


if jit.available():
    from numba.extending import overload

    from ...framework.core.compiled import load_element, record_class

    @overload(load_element, inline="always")
    def _load_element_drag(state, data, e, fe, Ke, coef, work):
        kernel = {DragData: _drag_element, ShearedDragData: _sheared_drag_element, WaveDragData: _wave_drag_element,
                  AddedMassData: _added_mass_element, PointDragData: _point_drag_element,
                  WavePointDragData: _wave_point_drag_element, WaveInertiaData: _wave_inertia_element,
                  PointWaveInertiaData: _point_wave_inertia_element,
                  EmergedData: _emerged_element}.get(record_class(data))
        return None if kernel is None else kernel.py_func
