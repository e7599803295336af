"""A seabed of any shape: heights on a grid, bilinear between its nodes, as MoorDyn-C's
``SeafloorFile``, and the line's contact with it.

The file (MoorDyn-C's 3-D seafloor): a first line ``nx ny``, then the ``nx`` x values, then
the ``ny`` y values (each increasing), then rows ``x y z``, each the seabed's height at one
node of the grid (a row names its node by the cell its ``x`` and ``y`` fall in, as MoorDyn
does; a node no row names is at 0). Outside the grid the edge's height extends outwards.

:class:`GridSeabed` is :class:`~cosserat_strings.problems.water.seabed.Seabed`'s contact on
such a surface: each node's depth ``d = n_z (h(x, y) - z) + lift`` below the surface along
its local normal ``n`` (``lift``: the height above the surface at which the penalty starts, a
line's resting depth, as the flat seabed's surface is raised by it), a penalty ``k p(d)`` per unit length (rounded over ``smoothing``), its
damping along ``n``, and a regularised Coulomb friction against the velocity in the local
tangent plane. The penalty's force is the gradient of its energy, ``-D/2 p(d) grad d``:
along the local normal up to the penetration times the surface's twist (``h_xy``), which
at a resting depth is round-off; so its tangent is symmetric and exact. One kernel per
element end (:func:`_grid_end`) gives the force, the tangent and the damping, for the
compiled steps and (run over every element by :func:`_grid_all`) for the numpy route alike.
"""
from __future__ import annotations

import collections
import contextlib
import functools
from pathlib import Path

import numpy as np

from ...framework.core import jit
from ...framework.core.errors import InputError
from ...framework.core.loads import LineLoad
from ...framework.core.validation import real
from .seabed import smooth_penalty


class Bathymetry:
    """The seabed's height ``z`` on a grid: ``x (nx,)`` and ``y (ny,)`` increasing, ``z (nx, ny)``."""

    def __init__(self, x, y, z, source: str = "bathymetry"):
        self.x, self.y = (np.ascontiguousarray(v, dtype=float) for v in (x, y))
        self.z = np.ascontiguousarray(z, dtype=float)
        self.source = source
        for name, ticks in (("x", self.x), ("y", self.y)):
            if ticks.ndim != 1 or ticks.size < 2 or not np.all(np.diff(ticks) > 0) or not np.all(np.isfinite(ticks)):
                raise InputError(source, f"{name} values {ticks.tolist()[:6]}", f"at least two increasing finite {name} "
                                 "values")
        if self.z.shape != (self.x.size, self.y.size) or not np.all(np.isfinite(self.z)):
            raise InputError(source, f"heights of shape {self.z.shape}", f"finite heights of shape ({self.x.size}, "
                             f"{self.y.size})")

    @classmethod
    def from_file(cls, path, shift: float = 0.0) -> "Bathymetry":
        """MoorDyn-C's seafloor file (see the module docstring), each height plus ``shift``
        (MoorDyn's heights are from the water surface, negative down: ``shift = WtrDpth`` puts
        them in a frame whose flat seabed would be at 0). A line that cannot be read is
        refused by file, line and column."""
        p = Path(path)
        if not p.is_file():
            raise InputError("bathymetry", str(path), "a seafloor file (MoorDyn-C's: 'nx ny', the x values, the y "
                             "values, rows 'x y z')")
        lines = [(k, line) for k, line in enumerate(p.read_text(encoding="utf-8", errors="replace").splitlines())
                 if line.strip()]

        def numbers(k, line, count=None, what="numbers"):
            out = []
            col = 0
            for field in line.split():
                col = line.index(field, col)
                try:
                    out.append(float(field))
                except ValueError:
                    raise InputError("bathymetry", f"{p}, line {k + 1}, column {col + 1}: {line.strip()!r}",
                                     what) from None
                col += len(field)
            if count is not None and len(out) != count:
                raise InputError("bathymetry", f"{p}, line {k + 1}, column 1: {line.strip()!r}", f"{count} {what}")
            return np.array(out)

        if len(lines) < 4:
            raise InputError("bathymetry", f"{p}: {len(lines)} lines", "a seafloor file of at least 4 lines ('nx ny', "
                             "the x values, the y values, rows 'x y z')")
        nx, ny = numbers(*lines[0], 2, "two whole numbers nx ny")
        if nx != int(nx) or ny != int(ny) or nx < 2 or ny < 2:
            raise InputError("bathymetry", f"{p}, line {lines[0][0] + 1}, column 1: {lines[0][1].strip()!r}",
                             "two whole numbers nx ny, each at least 2")
        x = numbers(*lines[1], int(nx), "x values (nx of them)")
        y = numbers(*lines[2], int(ny), "y values (ny of them)")
        z = np.zeros((int(nx), int(ny)))
        for k, line in lines[3:]:
            px, py, pz = numbers(k, line, 3, "numbers x y z")
            z[_cell(x, px), _cell(y, py)] = pz + shift
        return cls(x, y, z, source=str(p))

    @contextlib.contextmanager
    def shaped(self, s: float):
        """Within it, the heights are ``s`` times their own (0: flat at 0), in place, for every
        load that holds this grid; a static solve on a bumpy grid goes from the flat seabed to
        the grid's shape by such steps (:func:`solve_by_shape`)."""
        full = self.z.copy()
        self.z[:] = s * full
        try:
            yield self
        finally:
            self.z[:] = full

    def surface(self, px, py) -> tuple[np.ndarray, np.ndarray]:
        """The seabed's height and its unit normal's z at horizontal positions ``(px, py)`` (any shape)."""
        px, py = np.broadcast_arrays(np.asarray(px, dtype=float), np.asarray(py, dtype=float))
        h, nz = np.empty(px.size), np.empty(px.size)
        _surface_many(self.x, self.y, self.z, np.ascontiguousarray(px.ravel()), np.ascontiguousarray(py.ravel()), h, nz)
        return h.reshape(px.shape), nz.reshape(px.shape)

    def height(self, px, py) -> np.ndarray:
        """The seabed's height at horizontal positions ``(px, py)`` (any shape)."""
        return self.surface(px, py)[0]


@functools.lru_cache(maxsize=16)
def grid_of(path: str, shift: float) -> Bathymetry:
    """:meth:`Bathymetry.from_file`, read once per file and shift: one grid object that every
    model built from it holds (so that :meth:`Bathymetry.shaped` reaches all their loads)."""
    return Bathymetry.from_file(path, shift=shift)


def solve_by_shape(solve, model, grid, steps=4, min_step=1.0 / 64):
    """The static equilibrium of ``model`` on ``grid``, by continuation in the seabed's shape:
    ``solve(model)`` on the flat seabed first, then each ``1 / steps`` more of the grid's
    heights by Newton from the last equilibrium, and by ``solve`` (its whole strategy) from
    there where Newton alone fails (a step that fails both ways is halved, to ``min_step``).
    From a start laid on a flat seabed, Newton on a bumpy grid directly often finds no way:
    the start's grounded part lies metres off the surface, where the stiff penalty dwarfs the
    weight."""
    from ...framework.core.errors import SolverError
    from ...framework.solvers import StaticSolver

    def step(x):
        start = model.with_state(x0=lifted(x))
        try:
            trial = StaticSolver(start, strategy="shape continuation").solve()
            if not trial.flags:
                return trial
        except SolverError:
            pass
        return solve(start)

    def lifted(x):  # the nodes below the new surface onto it: no start deep in the penalty
        x = np.array(x, dtype=float)
        h = grid.height(x[:, 0], x[:, 1])
        x[:, -1] = np.maximum(x[:, -1], h)
        return x

    with grid.shaped(0.0):
        res = solve(model)
    s, ds = 0.0, 1.0 / steps
    while s < 1.0:
        to = min(1.0, s + ds)
        try:
            with grid.shaped(to):
                trial = step(res.x)
            if trial.flags:
                raise SolverError("; ".join(trial.flags))
        except SolverError:
            if ds / 2.0 < min_step:
                raise
            ds /= 2.0
            continue
        res, s = trial, to
    return res


def seafloor_file(name, value):
    """a seafloor file in MoorDyn-C's format (read now: one that cannot be read is refused, by line and column)"""
    if not isinstance(value, str):
        raise InputError(name, value, "the path of a seafloor file ('nx ny', the x values, the y values, rows 'x y z')")
    Bathymetry.from_file(value)
    return value


def _cell(ticks, value) -> int:
    """MoorDyn-C's node of a grid row: the last tick at or below ``value``."""
    return max(int(np.searchsorted(ticks, value, side="right")) - 1, 0)


@jit.jit(inline=True)
def _axis(ticks, p):
    """The cell of ``p`` along one axis: its index, the fraction across it, and 1/width where
    ``p`` is inside the grid (0 outside: the edge's height extends outwards, flat)."""
    n = ticks.size
    i = np.searchsorted(ticks, p, side="right") - 1
    i = min(max(i, 0), n - 2)
    w = ticks[i + 1] - ticks[i]
    f = (p - ticks[i]) / w
    if f < 0.0:
        return i, 0.0, 0.0
    if f > 1.0:
        return i, 1.0, 0.0
    return i, f, 1.0 / w


@jit.jit(inline=True)
def _bilinear(xt, yt, z, px, py):
    """``(h, h_x, h_y, h_xy)`` of the grid's bilinear surface at ``(px, py)``."""
    i, fx, gx = _axis(xt, px)
    j, fy, gy = _axis(yt, py)
    a, b, c, d = z[i, j], z[i + 1, j], z[i, j + 1], z[i + 1, j + 1]
    h = (1.0 - fx) * (1.0 - fy) * a + fx * (1.0 - fy) * b + (1.0 - fx) * fy * c + fx * fy * d
    hx = gx * ((1.0 - fy) * (b - a) + fy * (d - c))
    hy = gy * ((1.0 - fx) * (c - a) + fx * (d - b))
    return h, hx, hy, gx * gy * (a - b - c + d)


@jit.jit
def _surface_many(xt, yt, z, px, py, h, nz):
    """:func:`_bilinear`'s height and the normal's z at each point, into ``h`` and ``nz``."""
    for i in range(px.size):
        hi, hx, hy, _ = _bilinear(xt, yt, z, px[i], py[i])
        h[i] = hi
        nz[i] = 1.0 / np.sqrt(1.0 + hx * hx + hy * hy)


#: What the contact needs (:meth:`GridSeabed.compiled`): the group's connectivity, the node
#: whose place each element end's contact takes (its own, or a held end's neighbour), the
#: natural lengths, the grid, the lift, the penalty and its smoothing, the damping, the sliding friction.
GridSeabedData = collections.namedtuple("GridSeabedData", ["conn", "rests_on", "D", "xt", "yt", "zt", "lift", "k",
                                                         "smoothing", "damping", "sliding", "sliding_speed"])


@jit.jit(inline=True)
def _grid_end(data, r, u, half, coef, f, K):
    """One element end's contact (see the module docstring) at position ``r`` and velocity ``u``
    (3-tuples), its share ``half`` of the element's length: its force added to ``f (3,)`` and
    ``-kx d f / d x + kv (-d f / d v)`` to ``K (3, 3)``, ``coef = (kx, kv)``. False where it
    is clear of the surface (more than 36 smoothing lengths above it: nothing, to round-off)."""
    kx, kv = coef
    h, hx, hy, hxy = _bilinear(data.xt, data.yt, data.zt, r[0], r[1])
    m0, m1 = -hx, -hy  # m = (-h_x, -h_y, 1), n = m n_z
    nz = 1.0 / np.sqrt(1.0 + m0 * m0 + m1 * m1)
    g = h - r[2]
    d = nz * g + data.lift
    k, eps = data.k, data.smoothing
    if eps == 0.0:
        if not d > 0.0:
            return False
        p, dp, ddp = k * d, k, 0.0
    else:
        s = d / eps
        if s < -36.0:
            return False
        p, sig = smooth_penalty(s, k, eps)
        dp = k * sig
        ddp = k * sig * (1.0 - sig) / eps
    # G = d m / d r = -h_xy S, S = [[0, 1, 0], [1, 0, 0], [0, 0, 0]]; Gm = h_xy (h_y, h_x, 0)
    Gm = (hxy * hy, hxy * hx, 0.0)
    n3 = nz * nz * nz
    dnz = (-n3 * Gm[0], -n3 * Gm[1], 0.0)  # grad n_z = -n_z^3 G m
    m = (m0, m1, 1.0)
    n = (m0 * nz, m1 * nz, nz)
    grad = (-n[0] + g * dnz[0], -n[1] + g * dnz[1], -n[2])  # grad d = -n + g grad n_z
    for q in range(3):
        f[q] -= half * p * grad[q]  # -D/2 p grad d: the gradient of the energy
    vn = u[0] * n[0] + u[1] * n[1] + u[2] * n[2]
    c = (data.damping / k) * half * dp  # the damping switched on as the penalty is
    for q in range(3):
        f[q] -= c * vn * n[q]
    # the tangent plane's velocity w = u - (u.n) n, and the sliding friction -mu N w / sqrt(|w|^2 + s^2)
    w = (u[0] - vn * n[0], u[1] - vn * n[1], u[2] - vn * n[2])
    mu_n = data.sliding * half * p
    root = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + data.sliding_speed * data.sliding_speed)
    if data.sliding > 0.0:
        for q in range(3):
            f[q] -= mu_n * w[q] / root
    if kx == 0.0 and kv == 0.0:
        return True
    for q in range(3):
        for j in range(3):
            S = hxy if (q + j == 1) else 0.0  # -G = h_xy S
            # grad grad d = -(grad n_z m^T + m grad n_z^T) - n_z G + g (3 n_z^5 Gm Gm^T - n_z^3 G^2)
            G2 = hxy * hxy if (q == j and q < 2) else 0.0
            hess = -(dnz[q] * m[j] + m[q] * dnz[j]) + nz * S + g * (3.0 * n3 * nz * nz * Gm[q] * Gm[j] - n3 * G2)
            N_qj = m[q] * dnz[j] - nz * S  # d n_q / d r_j = m_q (grad n_z)_j + n_z G_qj
            dfx = -half * (dp * grad[j] * grad[q] + p * hess)  # d f_q / d r_j, the penalty
            # the damping -c(d) (u.n) n
            dvn = u[0] * (m[0] * dnz[j] - nz * (hxy if j == 1 else 0.0)) \
                + u[1] * (m[1] * dnz[j] - nz * (hxy if j == 0 else 0.0)) + u[2] * m[2] * dnz[j]
            dfx -= (data.damping / k) * half * ddp * grad[j] * vn * n[q] + c * (dvn * n[q] + vn * N_qj)
            dfv = -c * n[q] * n[j]
            if data.sliding > 0.0:
                dw_j = (-(m[0] * dnz[j] - nz * (hxy if j == 1 else 0.0)) * vn - n[0] * dvn,
                        -(m[1] * dnz[j] - nz * (hxy if j == 0 else 0.0)) * vn - n[1] * dvn,
                        -(m[2] * dnz[j]) * vn - n[2] * dvn)
                wdw = w[0] * dw_j[0] + w[1] * dw_j[1] + w[2] * dw_j[2]
                dfx -= data.sliding * half * dp * grad[j] * w[q] / root \
                    + mu_n * (dw_j[q] / root - w[q] * wdw / (root * root * root))
                # d w / d u = I - n n^T
                P_qj = (1.0 if q == j else 0.0) - n[q] * n[j]
                wP = w[j] - (w[0] * n[0] + w[1] * n[1] + w[2] * n[2]) * n[j]
                dfv -= mu_n * (P_qj / root - w[q] * wP / (root * root * root))
            K[q, j] += -kx * dfx - kv * dfv
    return True


@jit.jit(inline=True)
def _grid_element(state, data, e, fe, Ke, coef, work):
    """The contact of element ``e``'s two ends (:func:`_grid_end`) into ``fe`` and ``Ke``
    (see :func:`~cosserat_strings.framework.core.compiled.load_element`)."""
    x, v, a, t = state
    kx, kv, ka = coef
    f, K = work[0, 0], work[1]
    for end in range(2):
        rest = data.rests_on[e, end]
        node = data.conn[e, end]
        for q in range(3):
            f[q] = 0.0
            for j in range(3):
                K[q, j] = 0.0
        if not _grid_end(data, (x[rest, 0], x[rest, 1], x[rest, 2]), (v[node, 0], v[node, 1], v[node, 2]),
                         0.5 * data.D[e], (kx, kv), f, K):
            continue
        for q in range(3):
            fe[end, q] += f[q]
            for j in range(3):
                Ke[end * 3 + q, end * 3 + j] += K[q, j]


@jit.jit
def _grid_all(data, x, v, coef, F, K):
    """Every element's contact: forces into ``F (n_elems, 2, 3)``, and with ``coef = (kx, kv)``
    the blocks into ``K (n_elems, 6, 6)`` (the numpy route's, from the same kernel)."""
    f = np.zeros(3)
    B = np.zeros((3, 3))
    for e in range(data.conn.shape[0]):
        for end in range(2):
            rest = data.rests_on[e, end]
            node = data.conn[e, end]
            f[:] = 0.0
            B[:, :] = 0.0
            if _grid_end(data, (x[rest, 0], x[rest, 1], x[rest, 2]), (v[node, 0], v[node, 1], v[node, 2]),
                         0.5 * data.D[e], coef, f, B):
                F[e, end] += f
                K[e, end * 3:end * 3 + 3, end * 3:end * 3 + 3] += B


class GridSeabed(LineLoad):
    """A seabed on a grid (:class:`Bathymetry`), in 3-D: the contact of the module docstring,
    with MoorDyn's ``kBot`` (``stiffness`` per unit length), ``cBot`` (``damping``) and a
    sliding friction ``sliding`` in the local tangent plane (below ``sliding_speed`` it fades
    linearly). ``lift``: the height above the surface (along the normal) at which the penalty
    starts, so that a line resting on it sinks in as far as MoorDyn's does. A held end (an
    anchor) rests as its free neighbour does, as on the flat seabed."""

    ground_label = "seabed"
    ground_level = None  # not a level: plots do not draw it

    def __init__(self, bathymetry: Bathymetry, stiffness=1e6, smoothing=0.0, lift=0.0, damping=0.0, sliding=0.0,
                 sliding_speed=0.01, groups=None):
        self.select(groups)
        self.bathymetry = bathymetry
        self.stiffness = real("stiffness", stiffness, low=0.0, low_open=True)
        self.smoothing = real("smoothing", smoothing, low=0.0)
        self.lift = real("lift", lift)
        self.damping = real("damping", damping, low=0.0)
        self.sliding = real("sliding", sliding, low=0.0)
        self.sliding_speed = real("sliding_speed", sliding_speed, low=0.0, low_open=True)
        self.velocity_dependent = self.damping > 0.0 or self.sliding > 0.0
        self.symmetric_tangent = self.sliding == 0.0 and self.damping == 0.0
        self._held = None
        self._records = {}

    def bind(self, model):
        super().bind(model)
        if model.dim != 3:
            raise InputError("bathymetry", self.bathymetry.source, "a 3-D model (a seabed on a grid of x and y)")
        self._held = model.eq.reshape(model.n_nodes, model.dim)[:, -1] < 0
        self._records = {}

    def compiled(self, group):
        if not self._on(group):
            return None
        key = id(group)
        if key not in self._records:
            conn = np.ascontiguousarray(group.conn)
            rests_on = conn.copy()
            if self._held is not None:
                rests_on = np.ascontiguousarray(np.where(self._held[conn], conn[:, ::-1], conn))
            b = self.bathymetry
            D = np.asarray(group.D, dtype=float) * np.ones(group.n_elems)
            self._records[key] = GridSeabedData(conn, rests_on, D, b.x, b.y, b.z, self.lift, self.stiffness,
                                                self.smoothing, self.damping, self.sliding, self.sliding_speed)
        return self._records[key]

    def _run(self, group, x, v, coef):
        data = self.compiled(group)
        if data is None:
            return None, None
        F = np.zeros((group.n_elems, 2, 3))
        K = np.zeros((group.n_elems, 6, 6))
        _grid_all(data, np.ascontiguousarray(x, dtype=float),
                  np.ascontiguousarray(np.zeros_like(x) if v is None else v, dtype=float), coef, F, K)
        return F, K

    def element_forces(self, group, x, t, v=None):
        return self._run(group, x, v, (0.0, 0.0))[0]

    def element_tangents(self, group, x, t, v=None):
        return self._run(group, x, v, (-1.0, 0.0))[1]  # d f / d x

    def element_damping(self, group, x, t, v=None):
        if not self.velocity_dependent:
            return None
        return self._run(group, x, v, (0.0, 1.0))[1]  # -d f / d v

    def penetration(self, x) -> float:
        """The largest depth of a node (of ``x (..., 3)``) below the surface, vertically times the
        normal's z (0 if none): the penalty's error."""
        x = np.asarray(x, dtype=float).reshape(-1, 3)
        h, nz = self.bathymetry.surface(x[:, 0], x[:, 1])
        return float(max(0.0, float(np.max((h - x[:, 2]) * nz))))

    def normal_z(self, x) -> np.ndarray:
        """The vertical component of the surface's unit normal under each node of ``x (n, 3)``."""
        x = np.asarray(x, dtype=float).reshape(-1, 3)
        return self.bathymetry.surface(x[:, 0], x[:, 1])[1]

    def point_data(self, model, x, t, v=None) -> dict:
        return {"seabed_force": self.nodal_sum(model, x, t, v)}

    def in_plane(self, axis):
        return False


if jit.available():
    from numba.extending import overload

    from ...framework.core.compiled import load_element, record_class

    @overload(load_element, inline="always")
    def _load_element_grid(state, data, e, fe, Ke, coef, work):
        return _grid_element.py_func if record_class(data) is GridSeabedData else None
