"""External loads: end forces, body forces per unit reference length, rotating frame.

A load contributes element-level forces (distributed loads, assembled like
internal forces), nodal forces (concentrated), and, when it depends on the
configuration, element-level tangents ``d f_ext / d x``. A load that describes a
moving frame of reference is *fictitious*: it enters the equations but not the
contact forces, which use the inertial acceleration it reports instead.
"""
from __future__ import annotations

import collections
import math
import weakref
from typing import Callable

import numpy as np

from . import jit
from .compiled import component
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
        return getattr(group, "D", None) is not None and group.n_nodes_e == 2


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


class Seabed(LineLoad):
    """A flat seabed at height ``z`` (the last coordinate is up): one-sided contact by a penalty,
    and, for statics, Coulomb friction fully mobilised, as MoorPy and FAST model it.

    Contact: a node below the seabed is pushed up by ``stiffness`` x its penetration per unit
    natural length of the elements around it (each element lends half its length to each
    end), like MoorDyn's ``kBot``; its tangent enters Newton. The penalty's error is the
    penetration, ``w / stiffness`` under a weight ``w`` per length: :meth:`penetration`
    reports it. ``smoothing`` (a length) rounds the kink of the penalty at the surface.

    Friction (``friction`` = CB > 0): each element end on the seabed is pulled back towards
    the anchor (against ``direction``, anchor towards fairlead) by ``CB`` times its normal
    force, but never by more than the element's tension ``T >= 0``: on the grounded line the
    tension falls by ``CB w`` per unit length towards the anchor, to zero, and stays there.
    This is the static, fully mobilised law (the path to the state is not modelled); its
    tangent is not symmetric.

    Damping (``damping`` > 0, per unit length, MoorDyn's ``cBot`` times the diameter): a node
    in contact feels ``-damping v_z`` per unit natural length of its elements as well, for
    dynamics.

    It acts on the two-node groups with natural lengths, or on those in ``groups``.

    Sliding friction (``sliding`` = mu > 0), for dynamics: each element end in contact feels
    a regularised Coulomb force against its horizontal velocity ``u``,
    ``-mu N u / sqrt(|u|^2 + c^2)``, with ``N`` its normal force and ``c`` the
    ``sliding_speed`` below which the force fades linearly to zero (so that it has a tangent,
    and a line at rest feels none).
    """

    def __init__(self, z=0.0, stiffness=1e6, friction=0.0, direction=(1.0, 0.0, 0.0), smoothing=0.0, level=None,
                 damping=0.0, sliding=0.0, sliding_speed=0.01, groups=None):
        self.select(groups)
        self.z = real("z", z)
        self.damping = real("damping", damping, low=0.0)
        self.sliding = real("sliding", sliding, low=0.0)
        self.sliding_speed = real("sliding_speed", sliding_speed, low=0.0, low_open=True)
        self.velocity_dependent = self.damping > 0.0 or self.sliding > 0.0
        #: Where plots draw the seabed (the penalty surface ``z`` may sit a resting depth above it).
        self.seabed_level = self.z if level is None else real("level", level)
        self.stiffness = real("stiffness", stiffness, low=0.0, low_open=True)
        self.smoothing = real("smoothing", smoothing, low=0.0)
        self.friction = real("friction", friction, low=0.0)
        d = finite_array("direction", direction, ndim=1)
        norm = float(np.linalg.norm(d))
        if norm == 0:
            raise InputError("direction", d.tolist(), "a non-zero horizontal vector (anchor towards fairlead)")
        self.direction = d / norm
        self.symmetric_tangent = self.friction == 0.0 and self.sliding == 0.0
        self._held = None

    def bind(self, model):
        """Remember the nodes whose height is held (supports): such a node rests on the seabed
        as far as its free neighbour does. An anchor on the seabed is held whether or not the
        line lies on the seabed next to it; its share of the seabed's support is real where
        the line is grounded there, and none where the line leaves the anchor upwards."""
        super().bind(model)
        self._held = model.eq.reshape(model.n_nodes, model.dim)[:, -1] < 0

    def _lengths(self, group):
        if not self._on(group):
            return None
        return np.asarray(group.D, dtype=float) * np.ones(group.n_elems)

    def _horizontal(self, dim):
        d = self.direction[:dim].copy()
        d[dim - 1] = 0.0
        n = np.linalg.norm(d)
        return d / n if n > 0 else d

    def _contact(self, depth):
        """Penalty force per unit length and its derivative in the depth: ``k max(d, 0)``, or with
        ``smoothing`` e its smooth version ``k e log(1 + exp(d / e))`` (Newton then sees no kink
        at the touchdown; it differs from the kinked one by at most ``k e log 2``)."""
        k, e = self.stiffness, self.smoothing
        if e == 0.0:
            return k * np.maximum(depth, 0.0), np.where(depth > 0.0, k, 0.0)
        r = depth / e
        return k * e * np.logaddexp(0.0, r), k * 0.5 * (1.0 + np.tanh(0.5 * r))

    @staticmethod
    def resting_depth(stiffness: float, smoothing: float, load_per_length: float) -> float:
        """The depth at which a penalty ``stiffness`` with ``smoothing`` carries ``load_per_length``
        (a line's weight)."""
        k, e = stiffness, smoothing
        if e == 0.0:
            return load_per_length / k
        r = load_per_length / (k * e)
        return e * (r + math.log(-math.expm1(-r)))  # e log(exp(r) - 1), without overflow

    def penetration(self, x) -> float:
        """The largest depth of a node below the seabed (0 if none): the penalty's error."""
        return float(max(0.0, self.z - float(np.min(x[:, -1]))))

    def _parts(self, group, x):
        D = self._lengths(group)
        depth = self.z - x[group.conn, -1]  # (n_elems, 2)
        if self._held is not None and len(self._held) == x.shape[0]:
            held = self._held[group.conn]
            depth = np.where(held, depth[:, ::-1], depth)  # a held end rests as its neighbour does
        p, dp = self._contact(depth)
        return D, depth, 0.5 * D[:, None] * p, 0.5 * D[:, None] * dp  # normal force per end, d/d depth

    def element_forces(self, group, x, t, v=None):
        if self._lengths(group) is None:
            return None
        D, depth, normal, dnormal = self._parts(group, x)
        f = np.zeros((group.n_elems, 2, group.dim))
        f[:, :, -1] = normal
        if self.damping > 0.0 and v is not None:
            f[:, :, -1] -= self._damping_share(dnormal) * v[group.conn, -1]
        if self.sliding > 0.0 and v is not None:
            u, root = self._sliding_parts(group, v)
            f[:, :, :-1] -= (self.sliding * normal / root)[..., None] * u
        if self.friction > 0.0:
            T = np.maximum(group.tension(x), 0.0)
            F = np.minimum(self.friction * normal, T[:, None])  # (n_elems, 2)
            f -= F[:, :, None] * self._horizontal(group.dim)
        return f

    def _sliding_parts(self, group, v):
        """Each end's horizontal velocity ``u`` (n_elems, 2, dim - 1) and ``sqrt(|u|^2 + c^2)``."""
        u = v[group.conn, :-1]
        return u, np.sqrt(np.einsum("eaj,eaj->ea", u, u) + self.sliding_speed**2)

    def _damping_share(self, dnormal):
        """Each end's damping coefficient: ``damping`` x half the element's length, in contact,
        switched on as the penalty's stiffness is (``dnormal``, its share of ``d normal / d
        depth``, over the stiffness): with ``smoothing``, smoothly, so that the force stays
        continuous as a node reaches the seabed moving."""
        return (self.damping / self.stiffness) * dnormal

    def element_damping(self, group, x, t, v=None):
        if self._lengths(group) is None or (self.damping == 0.0 and self.sliding == 0.0):
            return None
        _, _, normal, dnormal = self._parts(group, x)
        c = self._damping_share(dnormal)
        dim = group.dim
        out = np.zeros((group.n_elems, 2 * dim, 2 * dim))
        for a in range(2):
            out[:, a * dim + dim - 1, a * dim + dim - 1] = c[:, a]
        if self.sliding > 0.0 and v is not None:  # -d f / d u = mu N (I / r - u u^T / r^3)
            u, root = self._sliding_parts(group, v)
            h = dim - 1
            block = (np.eye(h) / root[..., None, None] - np.einsum("eai,eaj->eaij", u, u) / root[..., None, None]**3)
            for a in range(2):
                out[:, a * dim:a * dim + h, a * dim:a * dim + h] += (self.sliding * normal[:, a])[:, None, None] \
                    * block[:, a]
        return out

    def element_tangents(self, group, x, t, v=None):
        if self._lengths(group) is None:
            return None
        dim = group.dim
        D, depth, normal, dnormal = self._parts(group, x)
        K = np.zeros((group.n_elems, 2 * dim, 2 * dim))
        for a in range(2):  # d normal / d z = -d normal / d depth
            K[:, a * dim + dim - 1, a * dim + dim - 1] = -dnormal[:, a]
        if self.sliding > 0.0 and v is not None:  # through N: d f_u / d z = mu (d N / d depth) u / r
            u, root = self._sliding_parts(group, v)
            for a in range(2):
                K[:, a * dim:a * dim + dim - 1, a * dim + dim - 1] += (self.sliding * dnormal[:, a] / root[:, a])[:, None] \
                    * u[:, a]
        if self.damping > 0.0 and v is not None and self.smoothing > 0.0:
            # f_z = -c(depth) v_z with c switched on smoothly: d f_z / d z = c'(depth) v_z
            r = 0.5 * depth / self.smoothing
            dc = 0.5 * self.damping * D[:, None] * 0.25 * (1.0 - np.tanh(r) ** 2) / self.smoothing
            for a in range(2):
                K[:, a * dim + dim - 1, a * dim + dim - 1] += dc[:, a] * v[group.conn[:, a], -1]
        if self.friction > 0.0:
            h = self._horizontal(dim)
            T = group.tension(x)
            full = self.friction * normal <= np.maximum(T, 0.0)[:, None]  # F = CB normal, else F = T (or 0)
            a_ = group.stretch(x)
            dT = group.P * group.material.response(a_)[1] / D
            e = group.director(x) / (a_ * D)[:, None]
            block = np.einsum("i,ej->eij", h, dT[:, None] * e)
            for end in range(2):
                rows = slice(end * dim, (end + 1) * dim)
                # full: f_end = -CB normal h, d/dz_end = +CB dnormal h
                K[:, rows, end * dim + dim - 1] += np.where(full[:, end, None], self.friction * dnormal[:, end, None]
                                                            * h, 0.0)
                capped = (~full[:, end] & (T > 0.0))[:, None, None]  # f_end = -T h
                K[:, rows, :dim] += np.where(capped, block, 0.0)
                K[:, rows, dim:] -= np.where(capped, block, 0.0)
        return K

    def compiled(self, group):
        """The penalty with its damping, compiled (:func:`_seabed_element`); none with friction
        (a static law)."""
        D = self._lengths(group)
        if D is None or self.friction > 0.0:
            return None
        conn = np.ascontiguousarray(group.conn)
        rests_on = conn.copy()
        if self._held is not None:
            held = self._held[conn]
            rests_on = np.ascontiguousarray(np.where(held, conn[:, ::-1], conn))  # as in _parts
        return SeabedData(conn, rests_on, D, self.z, self.stiffness, self.smoothing, self.damping, self.sliding,
                          self.sliding_speed)

    def point_data(self, model, x, t, v=None) -> dict:
        """``seabed_force``: the seabed's force on each node (normal, damping and friction), for ParaView."""
        return {"seabed_force": self.nodal_sum(model, x, t, v)}

    def in_plane(self, axis):
        return axis != len(self.direction) - 1 and self.direction[axis] == 0.0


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


#: What the compiled seabed needs (:meth:`Seabed.compiled`): the group's connectivity, the node
#: whose depth each element end takes (its own, or a held end's neighbour), the natural
#: lengths, the surface, the penalty and its smoothing, the damping, the sliding friction.
SeabedData = collections.namedtuple("SeabedData", ["conn", "rests_on", "D", "z", "k", "smoothing", "damping",
                                                 "sliding", "sliding_speed"])


@jit.jit(inline=True)
def _seabed_element(x, v, a, data, e, fe, Ke, kx, kv, ka, work):
    """:meth:`Seabed.element_forces`, ``element_tangents`` and ``element_damping`` of element
    ``e``, compiled (see :func:`~cosserat_strings.framework.core.compiled.load_element`).
    An end more than 36 smoothing lengths above the surface feels nothing: the smooth
    penalty there is below ``3e-16`` of its value at the surface, round-off."""
    dim = x.shape[1]
    z = dim - 1
    k, eps = data.k, data.smoothing
    half = 0.5 * data.D[e]
    tangent = kx != 0.0 or kv != 0.0
    for end in range(2):
        d = data.z - x[data.rests_on[e, end], z]
        if eps == 0.0:
            if not d > 0.0:
                continue
            p, dp = k * d, k
        else:
            r = d / eps
            if r < -36.0:
                continue
            p = k * eps * (max(r, 0.0) + np.log1p(np.exp(-abs(r))))
            dp = k * 0.5 * (1.0 + np.tanh(0.5 * r))
        node = data.conn[e, end]
        c = (data.damping / k) * half * dp
        vz = v[node, z]
        fe[end, z] += half * p - c * vz
        i = end * dim + z
        if data.sliding > 0.0:  # -mu N u / r on the horizontal velocity u, r = sqrt(|u|^2 + c^2)
            u = (v[node, 0], component(v, node, 1, z))  # the horizontal components (one in a plane)
            r = np.sqrt(u[0] * u[0] + u[1] * u[1] + data.sliding_speed**2)
            mu_n = data.sliding * half * p
            for q in range(2):
                if q < z:
                    fe[end, q] -= mu_n * u[q] / r
            if tangent:
                for q in range(2):
                    if q >= z:
                        continue
                    row = end * dim + q
                    Ke[row, i] -= kx * data.sliding * half * dp * u[q] / r  # -kx d f_u / d z
                    for m in range(2):
                        if m < z:
                            Ke[row, end * dim + m] += kv * mu_n * ((1.0 if q == m else 0.0) / r
                                                                   - u[q] * u[m] / (r * r * r))
        if not tangent:
            continue
        Ke[i, i] += kx * half * dp + kv * c  # -kx d f_z / d z + kv (-d f_z / d v_z)
        if data.damping > 0.0 and eps > 0.0:
            th = np.tanh(0.5 * d / eps)
            Ke[i, i] -= kx * 0.5 * data.damping * data.D[e] * 0.25 * (1.0 - th * th) / eps * vz


if jit.available():
    from numba.extending import overload

    from .compiled import load_element, record_class

    @overload(load_element, inline="always")
    def _load_element_seabed(x, v, a, data, e, fe, Ke, kx, kv, ka, work):
        kernel = {SeabedData: _seabed_element}.get(record_class(data))
        return None if kernel is None else kernel.py_func
