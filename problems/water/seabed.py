"""The seabed: a flat surface that a line rests on, by a one-sided penalty, with friction.

Statics: Coulomb friction fully mobilised, as MoorPy and FAST model it; dynamics: the
contact's damping and a regularised sliding friction, as MoorDyn's ``kBot``, ``cBot``.
"""
from __future__ import annotations

import collections
import math

import numpy as np

from ...framework.core import jit
from ...framework.core.compiled import component
from ...framework.core.errors import InputError
from ...framework.core.loads import LineLoad
from ...framework.core.validation import finite_array, real


def gradient(slope) -> np.ndarray:
    """A plane's rise per unit horizontal distance as (along x, along y): ``slope`` one number
    (along x) or two; None: flat."""
    g = np.zeros(2)
    if slope is not None:
        given = np.atleast_1d(np.asarray(slope, dtype=float))
        if given.ndim != 1 or given.size not in (1, 2) or not np.all(np.isfinite(given)):
            raise InputError("slope", slope, "the seabed's rise per unit horizontal distance along x (and y): "
                             "one or two finite numbers")
        g[:given.size] = given
    return g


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

    ground_label = "seabed"

    def __init__(self, z=0.0, stiffness=1e6, friction=0.0, direction=(1.0, 0.0, 0.0), smoothing=0.0, level=None,
                 damping=0.0, sliding=0.0, sliding_speed=0.01, slope=None, groups=None):
        self.select(groups)
        self.z = real("z", z)
        #: The plane's rise per unit horizontal distance along x (and y): the surface is at height
        #: ``z + slope . (x, y)``; its penetration and its force are along its normal.
        self.slope = gradient(slope)
        if np.any(self.slope) and (friction or sliding):
            raise InputError("friction", friction or sliding, "0 on a sloped seabed (friction on a slope is not "
                             "modelled: its tangent plane is not horizontal)")
        self.damping = real("damping", damping, low=0.0)
        self.sliding = real("sliding", sliding, low=0.0)
        self.sliding_speed = real("sliding_speed", sliding_speed, low=0.0, low_open=True)
        self.velocity_dependent = self.damping > 0.0 or self.sliding > 0.0
        #: Where plots draw the seabed (the penalty surface ``z`` may sit a resting depth above it);
        #: a sloped one is not drawn as a level.
        self.ground_level = None if np.any(self.slope) else self.z if level is None else real("level", level)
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

    def normal(self, dim: int) -> np.ndarray:
        """The surface's unit normal, up, in ``dim`` coordinates."""
        n = np.zeros(dim)
        n[:dim - 1] = -self.slope[:dim - 1]
        n[-1] = 1.0
        return n / np.linalg.norm(n)

    def _depth(self, x):
        """The depth below the surface along its normal, for positions ``x (..., dim)``."""
        dim = x.shape[-1]
        n = self.normal(dim)
        return n[-1] * self.z - x @ n

    def normal_z(self, x) -> np.ndarray:
        """The vertical component of the unit normal under each node of ``x (n, dim)``: one plane's."""
        x = np.asarray(x)
        return np.full(x.shape[0], self.normal(x.shape[-1])[-1])

    def penetration(self, x) -> float:
        """The largest depth of a node below the seabed, along its normal (0 if none): the penalty's error."""
        return float(max(0.0, float(np.max(self._depth(x)))))

    def _parts(self, group, x):
        D = self._lengths(group)
        depth = self._depth(x[group.conn])  # (n_elems, 2)
        if self._held is not None and len(self._held) == x.shape[0]:
            held = self._held[group.conn]
            depth = np.where(held, depth[:, ::-1], depth)  # a held end rests as its neighbour does
        p, dp = self._contact(depth)
        return D, depth, 0.5 * D[:, None] * p, 0.5 * D[:, None] * dp  # normal force per end, d/d depth

    def element_forces(self, group, x, t, v=None):
        if self._lengths(group) is None:
            return None
        D, depth, normal, dnormal = self._parts(group, x)
        n = self.normal(group.dim)
        f = normal[..., None] * n
        if self.damping > 0.0 and v is not None:
            f -= (self._damping_share(dnormal) * (v[group.conn] @ n))[..., None] * n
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
        nn = np.outer(self.normal(dim), self.normal(dim))
        out = np.zeros((group.n_elems, 2 * dim, 2 * dim))
        for a in range(2):
            out[:, a * dim:(a + 1) * dim, a * dim:(a + 1) * dim] = c[:, a, None, None] * nn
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
        n = self.normal(dim)
        nn = np.outer(n, n)
        K = np.zeros((group.n_elems, 2 * dim, 2 * dim))
        for a in range(2):  # d (normal n) / d x = -(d normal / d depth) n n^T
            K[:, a * dim:(a + 1) * dim, a * dim:(a + 1) * dim] = -dnormal[:, a, None, None] * nn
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
                K[:, a * dim:(a + 1) * dim, a * dim:(a + 1) * dim] += (dc[:, a] * (v[group.conn[:, a]] @ n))[:, None, None] \
                    * nn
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
        n = self.normal(group.dim)  # (nx, ny, nz); a planar model's (nx, nz)
        return SeabedData(conn, rests_on, D, self.z, self.stiffness, self.smoothing, self.damping, self.sliding,
                          self.sliding_speed, n[0], n[1] if group.dim == 3 else 0.0, n[-1])

    def point_data(self, model, x, t, v=None) -> dict:
        """``seabed_force``: the seabed's force on each node (normal, damping and friction), for ParaView."""
        return {"seabed_force": self.nodal_sum(model, x, t, v)}

    def in_plane(self, axis):
        return axis != len(self.direction) - 1 and self.direction[axis] == 0.0 and (axis > 1 or self.slope[axis] == 0.0)


#: What the compiled seabed needs (:meth:`Seabed.compiled`): the group's connectivity, the node
#: whose depth each element end takes (its own, or a held end's neighbour), the natural
#: lengths, the surface, the penalty and its smoothing, the damping, the sliding friction.
SeabedData = collections.namedtuple("SeabedData", ["conn", "rests_on", "D", "z", "k", "smoothing", "damping",
                                                 "sliding", "sliding_speed", "nx", "ny", "nz"])


@jit.jit(inline=True)
def smooth_penalty(s, k, eps):
    """The smooth penalty ``k eps log(1 + exp(s))`` at ``s = depth / eps`` (:meth:`Seabed._contact`'s,
    compiled) and its switch ``sig``, the logistic of ``s`` (``d p / d depth = k sig``), from one
    exponential: the flat and the gridded seabed's kernels both take it."""
    E = np.exp(-abs(s))
    sig = 1.0 / (1.0 + E) if s >= 0.0 else E / (1.0 + E)
    return k * eps * (max(s, 0.0) + np.log1p(E)), sig


@jit.jit(inline=True)
def _seabed_element(state, data, e, fe, Ke, coef, work):
    """:meth:`Seabed.element_forces`, ``element_tangents`` and ``element_damping`` of element
    ``e``, compiled (see :func:`~cosserat_strings.framework.core.compiled.load_element`).
    An end more than 36 smoothing lengths above the surface feels nothing: the smooth
    penalty there is below ``3e-16`` of its value at the surface, round-off."""
    x, v, a, t = state
    kx, kv, ka = coef
    dim = x.shape[1]
    z = dim - 1
    k, eps = data.k, data.smoothing
    half = 0.5 * data.D[e]
    tangent = kx != 0.0 or kv != 0.0
    n = (data.nx, data.ny, data.nz) if dim == 3 else (data.nx, data.nz, 0.0)  # the normal, hoisted
    for end in range(2):
        rest = data.rests_on[e, end]
        d = data.z * data.nz
        for q in range(dim):
            d -= n[q] * x[rest, q]
        sig = 1.0  # the smooth penalty's switch, d p / d depth over k: the logistic of d / eps
        if eps == 0.0:
            if not d > 0.0:
                continue
            p, dp = k * d, k
        else:
            r = d / eps
            if r < -36.0:
                continue
            p, sig = smooth_penalty(r, k, eps)
            dp = k * sig
        node = data.conn[e, end]
        c = (data.damping / k) * half * dp
        vn = 0.0
        for q in range(dim):
            vn += n[q] * v[node, q]
        for q in range(dim):
            fe[end, q] += (half * p - c * vn) * n[q]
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
        g = kx * half * dp + kv * c  # -kx d f / d x + kv (-d f / d v), along n n^T
        if data.damping > 0.0 and eps > 0.0:  # the switch's slope: sig (1 - sig) / eps
            g -= kx * 0.5 * data.damping * data.D[e] * sig * (1.0 - sig) / eps * vn
        for q in range(dim):
            for m in range(dim):
                Ke[end * dim + q, end * dim + m] += g * n[q] * n[m]


if jit.available():
    from numba.extending import overload

    from ...framework.core.compiled import load_element, record_class

    @overload(load_element, inline="always")
    def _load_element_seabed(state, data, e, fe, Ke, coef, work):
        kernel = {SeabedData: _seabed_element}.get(record_class(data))
        return None if kernel is None else kernel.py_func
