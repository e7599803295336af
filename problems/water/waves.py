"""Waves: linear (Airy) wave kinematics in water of finite depth, regular or irregular.

A sea is a sum of components ``j`` of angular frequency ``omega_j``, amplitude ``A_j``, phase
``phi_j`` and direction ``beta_j`` (the way they travel, from +x towards +y). With the
horizontal distance ``d_j = (x - x0) cos beta_j + (y - y0) sin beta_j`` from the phase's
origin ``(x0, y0)`` and ``psi_j = omega_j t - k_j d_j + phi_j`` (MoorDyn's convention), the
surface rises

``zeta = sum_j A_j sin psi_j``

above the mean water level, and the water at a point ``s`` above it (``s < 0`` under water)
moves with

``u_h = sum_j omega_j A_j sin psi_j F_c(s) (cos beta_j, sin beta_j)``,
``u_z = sum_j omega_j A_j cos psi_j F_s(s)``,

``F_c = cosh k (s + h) / sinh k h``, ``F_s = sinh k (s + h) / sinh k h``; its (local)
acceleration is the time derivative, ``omega_j`` times the same with the phase advanced by a
quarter period. Each wave number solves the finite-depth dispersion relation
``omega^2 = g k tanh k h`` (:func:`wave_number`).

Above the mean level the linear field is continued by Wheeler stretching: a point at ``s``
in the water column ``[-h, zeta]`` takes the kinematics of ``s' = h (s + h) / (h + zeta) - h``
in ``[-h, 0]``; a point above the surface takes those at the surface (as MoorDyn does, for a
node that leaves the water for a moment).

:class:`Sea` builds a sea from a regular wave (height, period, direction), a JONSWAP spectrum
(``Hs``, ``Tp``, ``gamma``, a seed, a number of components) or explicit components (MoorDyn's
``WaveKin 7`` file ``wave_frequencies.txt``); :func:`sea_kinematics` is its compiled twin for
the loads' kernels.
"""
from __future__ import annotations

import collections
import math
from pathlib import Path

import numpy as np

from ...framework.core import jit
from ...framework.core.errors import InputError
from ...framework.core.validation import finite_array, integer, real


def wave_number(omega, depth: float, g: float = 9.80665) -> np.ndarray:
    """The wave numbers ``k >= 0`` (rad/m) of angular frequencies ``omega`` (rad/s) in water of
    ``depth``: the root of ``omega^2 = g k tanh(k h)`` by Newton's method from Eckart's
    approximation (quadratic from the start; ``k = 0`` at ``omega = 0``)."""
    w = np.abs(np.asarray(omega, dtype=float))
    h = float(depth)
    k0 = w * w / g
    k = np.where(w > 0, k0 / np.sqrt(np.tanh(np.maximum(k0 * h, 1e-300))), 0.0)
    for _ in range(50):
        kh = k * h
        th = np.tanh(kh)
        f = g * k * th - w * w
        df = g * (th + kh * (1.0 - th * th))
        step = np.where(df > 0, f / np.where(df > 0, df, 1.0), 0.0)
        k = k - step
        if np.all(np.abs(step) <= 1e-15 * np.maximum(k, 1e-300)):
            break
    return k


def depth_factors(k, s, depth):
    """``F_c = cosh k (s + h) / sinh k h`` and ``F_s = sinh k (s + h) / sinh k h`` for heights
    ``s <= 0`` below the mean level, in a form that does not overflow for deep water
    (``(e^{ks} +- e^{-k(s + 2h)}) / (1 - e^{-2kh})``); 0 where ``k = 0`` (such a component
    has ``omega = 0`` and moves no water)."""
    k = np.asarray(k, dtype=float)
    safe = np.where(k > 0, k, 1.0)
    den = -np.expm1(-2.0 * safe * depth)
    up, down = np.exp(safe * s), np.exp(-safe * (s + 2.0 * depth))
    return np.where(k > 0, (up + down) / den, 0.0), np.where(k > 0, (up - down) / den, 0.0)


#: The JONSWAP spectrum's width parameter below and above the peak frequency.
SIGMA = (0.07, 0.09)
#: The frequency band of a JONSWAP sea's components, in units of the peak frequency: the
#: spectrum's energy outside it is below 0.6 % of the whole.
JONSWAP_BAND = (0.5, 4.0)


def jonswap(omega, Hs: float, Tp: float, gamma: float = 3.3) -> np.ndarray:
    """The JONSWAP spectral density ``S(omega)`` (m^2 s / rad) of a sea of significant height
    ``Hs`` and peak period ``Tp``: the Pierson-Moskowitz spectrum
    ``5/16 Hs^2 wp^4 w^-5 exp(-5/4 (w/wp)^-4)`` times ``(1 - 0.287 ln gamma)
    gamma^exp(-(w - wp)^2 / (2 sigma^2 wp^2))`` (DNV-RP-C205, 3.5.5)."""
    w = np.asarray(omega, dtype=float)
    wp = 2.0 * math.pi / Tp
    safe = np.where(w > 0, w, 1.0)
    pm = 5.0 / 16.0 * Hs**2 * wp**4 * safe**-5 * np.exp(-1.25 * (safe / wp) ** -4)
    sigma = np.where(w <= wp, SIGMA[0], SIGMA[1])
    peak = gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma**2 * wp**2))
    return np.where(w > 0, (1.0 - 0.287 * math.log(gamma)) * pm * peak, 0.0)


#: What the compiled kinematics need (:meth:`Sea.compiled`): per component ``omega``, ``A``,
#: ``phi``, ``k``, ``cos beta``, ``sin beta`` and ``1 / (1 - e^{-2kh})`` (0 where ``k = 0``);
#: the depth, the mean level's height ``surface``, the phase origin ``x0, y0`` and ``reach``,
#: the sum of the amplitudes (no crest or trough reaches further from the mean level).
SeaData = collections.namedtuple("SeaData", ["omega", "A", "phi", "k", "cb", "sb", "inv", "depth", "surface", "x0",
                                             "y0", "reach"])


class Sea:
    """Linear waves: components ``omega`` (rad/s), amplitudes ``A`` (m), phases ``phi`` (rad) and
    directions ``beta`` (rad) in water of ``depth`` whose mean level is at height ``surface``
    (the last coordinate is up), with the phase's origin at ``origin`` (x, y) and gravity
    ``g``. See the module's text for the field; build one with :meth:`regular`,
    :meth:`jonswap_sea` or :meth:`from_file`."""

    def __init__(self, omega, A, phi, beta=None, *, depth, surface=0.0, origin=(0.0, 0.0), g=9.80665):
        self.omega = finite_array("omega", omega, ndim=1)
        n = self.omega.size
        self.A = finite_array("A", A, ndim=1)
        self.phi = finite_array("phi", phi, ndim=1)
        self.beta = np.zeros(n) if beta is None else finite_array("beta", beta, ndim=1)
        if n == 0 or {self.A.size, self.phi.size, self.beta.size} != {n}:
            raise InputError("waves", f"{n} frequencies, {self.A.size} amplitudes, {self.phi.size} phases, "
                             f"{self.beta.size} directions", "one amplitude, phase and direction per frequency")
        if np.any(self.omega < 0) or np.any(self.A < 0):
            raise InputError("waves", "a negative frequency or amplitude", "omega >= 0 and A >= 0")
        self.depth = real("depth", depth, low=0.0, low_open=True)
        self.surface = real("surface", surface)
        self.origin = tuple(float(c) for c in finite_array("origin", origin, ndim=1))
        if len(self.origin) != 2:
            raise InputError("origin", self.origin, "the phase's origin (x, y)")
        self.g = real("g", g, low=0.0, low_open=True)
        self.k = wave_number(self.omega, self.depth, self.g)

    # -- builders ---------------------------------------------------------------------------
    @classmethod
    def regular(cls, height, period, direction=0.0, **where):
        """A regular Airy wave of ``height`` (crest to trough, m) and ``period`` (s) travelling at
        ``direction`` (degrees from +x towards +y), its crest at the origin at ``t = 0``."""
        H = real("wave_height", height, low=0.0, low_open=True)
        T = real("wave_period", period, low=0.0, low_open=True)
        beta = math.radians(real("wave_direction", direction))
        return cls([2.0 * math.pi / T], [0.5 * H], [0.5 * math.pi], [beta], **where)

    @classmethod
    def jonswap_sea(cls, Hs, Tp, gamma=3.3, seed=1, n_components=100, direction=0.0, **where):
        """An irregular long-crested sea: ``n_components`` equally spaced frequencies over
        :data:`JONSWAP_BAND` times the peak frequency, amplitudes ``sqrt(2 S dw)`` of the
        :func:`jonswap` spectrum scaled so that the components' variance is ``Hs^2 / 16``
        exactly, and phases uniform in ``[0, 2 pi)`` drawn from ``seed``."""
        Hs = real("Hs", Hs, low=0.0, low_open=True)
        Tp = real("Tp", Tp, low=0.0, low_open=True)
        gamma = real("gamma", gamma, low=1.0, high=20.0)
        n = integer("n_components", n_components, low=2, high=100000)
        seed = integer("seed", seed, low=0)
        wp = 2.0 * math.pi / Tp
        omega = np.linspace(JONSWAP_BAND[0] * wp, JONSWAP_BAND[1] * wp, n)
        dw = omega[1] - omega[0]
        A = np.sqrt(2.0 * jonswap(omega, Hs, Tp, gamma) * dw)
        A *= Hs / (4.0 * math.sqrt(0.5 * float(A @ A)))
        phi = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, n)
        beta = np.full(n, math.radians(real("wave_direction", direction)))
        return cls(omega, A, phi, beta, **where)

    @classmethod
    def from_file(cls, path, **where):
        """MoorDyn's ``WaveKin 7`` components: rows ``omega re im [beta]`` (rad/s, the complex
        amplitude's parts in m, the direction in radians), the amplitude ``|re + i im|`` and the
        phase ``atan2(im, re)``; the first row's frequency is 0, as MoorDyn requires."""
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as err:
            raise InputError("waves", str(p), f"a readable wave components file ({err.strerror})") from None
        rows = []
        for k, line in enumerate(text.splitlines(), start=1):
            fields = line.split()
            if not fields:
                continue
            col = line.index(fields[0]) + 1
            if len(fields) not in (3, 4):
                raise InputError("waves", f"{p}, line {k}, column {col}: {line.strip()!r}",
                                 "a row 'omega re im' or 'omega re im beta' (3 or 4 numbers)")
            try:
                row = [float(f) for f in fields]
            except ValueError:
                raise InputError("waves", f"{p}, line {k}, column {col}: {line.strip()!r}",
                                 "numbers: omega (rad/s), the amplitude's real and imaginary parts (m), "
                                 "and optionally the direction (rad)") from None
            if not all(math.isfinite(v) for v in row) or row[0] < 0 or (len(row) == 4 and abs(row[3]) > 2 * math.pi):
                raise InputError("waves", f"{p}, line {k}, column {col}: {line.strip()!r}",
                                 "finite numbers, omega >= 0 and a direction within [-2 pi, 2 pi] rad")
            rows.append(row + [0.0] * (4 - len(row)))
        if len(rows) < 2 or rows[0][0] != 0.0:
            raise InputError("waves", f"{p}: {len(rows)} rows" + (f", the first at omega = {rows[0][0]}" if rows else ""),
                             "at least two components, the first at omega = 0 (MoorDyn's format)")
        table = np.array(rows)
        return cls(table[:, 0], np.hypot(table[:, 1], table[:, 2]), np.arctan2(table[:, 2], table[:, 1]),
                   table[:, 3], **where)

    # -- the field --------------------------------------------------------------------------
    def _phases(self, x, y, t):
        d = np.multiply.outer(x - self.origin[0], np.cos(self.beta)) + np.multiply.outer(y - self.origin[1],
                                                                                         np.sin(self.beta))
        return self.omega * t - self.k * d + self.phi

    def elevation(self, x, y, t) -> np.ndarray:
        """The surface's rise ``zeta`` (m) above the mean level at horizontal points ``x, y``."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return np.sin(self._phases(x, y, t)) @ self.A

    def kinematics(self, points, t, gradient=False):
        """The water's velocity and local acceleration at ``points (..., dim)`` (dim 2: x and z; 3:
        x, y, z) at time ``t``, each of shape (..., dim), Wheeler-stretched; with ``gradient``,
        also their gradients in space ``d u_p / d x_q`` (..., dim, dim), through the phases, the
        depth factors and the stretch (whose height follows the surface): the loads' tangents."""
        points = np.asarray(points, dtype=float)
        dim = points.shape[-1]
        x, z = points[..., 0], points[..., -1]
        y = points[..., 1] if dim == 3 else np.zeros_like(x)
        psi = self._phases(x, y, t)
        S, C = np.sin(psi), np.cos(psi)
        cb, sb, k, w = np.cos(self.beta), np.sin(self.beta), self.k, self.omega
        zeta = S @ self.A
        h = self.depth
        height = z - self.surface + h
        raw = h * height / (h + zeta) - h
        s = np.minimum(raw, 0.0)
        Fc, Fs = depth_factors(k, s[..., None], h)
        wA = w * self.A
        # per component: the horizontal and vertical velocity and acceleration, their derivatives
        # in the phase (d/dpsi) and in the stretched height (d/ds')
        fields = ((wA * S * Fc, wA * C * Fs, wA * C * Fc, -wA * S * Fs, wA * k * S * Fs, wA * k * C * Fc),
                  (wA * w * C * Fc, -wA * w * S * Fs, -wA * w * S * Fc, -wA * w * C * Fs, wA * w * k * C * Fs,
                   -wA * w * k * S * Fc))
        keep = [0, 1, 2] if dim == 3 else [0, 2]
        out = []
        for Hh, Vv, dH, dV, sH, sV in fields:
            out.append(np.stack([Hh @ cb, Hh @ sb, Vv.sum(axis=-1)], axis=-1)[..., keep])
        if not gradient:
            return out[0], out[1]
        inside = raw < 0.0  # above the surface the field is the surface's, constant in the height
        dzeta = [-(C * k * cb) @ self.A, -(C * k * sb) @ self.A]
        lift = np.where(inside, -h * height / (h + zeta) ** 2, 0.0)
        ds = np.stack([lift * dzeta[0], lift * dzeta[1], np.where(inside, h / (h + zeta), 0.0)], axis=-1)
        dpsi = (-k * cb, -k * sb)
        for Hh, Vv, dH, dV, sH, sV in fields:
            G = np.zeros(points.shape[:-1] + (3, 3))
            for q in range(2):
                G[..., 0, q] = (dH * cb * dpsi[q]).sum(axis=-1)
                G[..., 1, q] = (dH * sb * dpsi[q]).sum(axis=-1)
                G[..., 2, q] = (dV * dpsi[q]).sum(axis=-1)
            B = np.stack([sH @ cb, sH @ sb, sV.sum(axis=-1)], axis=-1)
            G += B[..., :, None] * ds[..., None, :]
            out.append(G[..., keep, :][..., :, keep])
        return tuple(out)

    def wet_fraction(self, x0, x1, t) -> np.ndarray:
        """The part of each chord ``x0 -> x1`` (points (n, dim)) under the surface, as MoorDyn's
        line takes it: the surface at the mean of its heights above the two ends, the chord's
        part below it (0 above, 1 under; MoorDyn rounds the chord by its radius besides)."""
        x0, x1 = np.asarray(x0, dtype=float), np.asarray(x1, dtype=float)
        dim = x0.shape[-1]
        y0 = x0[..., 1] if dim == 3 else np.zeros(x0.shape[:-1])
        y1 = x1[..., 1] if dim == 3 else np.zeros(x1.shape[:-1])
        level = self.surface + 0.5 * (self.elevation(x0[..., 0], y0, t) + self.elevation(x1[..., 0], y1, t))
        a, b = x0[..., -1] - level, x1[..., -1] - level
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        span = np.where(hi > lo, hi - lo, 1.0)
        return np.where(hi <= 0.0, 1.0, np.where(lo >= 0.0, 0.0, -lo / span))

    def in_plane(self, axis: int) -> bool:
        """Whether the waves keep a 3-D scene in the plane normal to coordinate ``axis``: no
        component moves the water along it (the x z plane: every component travels along +-x)."""
        if axis not in (0, 1):
            return False  # waves move the water up and down
        along = np.cos(self.beta) if axis == 0 else np.sin(self.beta)
        return bool(np.all(np.abs(along * self.A) <= 1e-12 * max(float(self.A.max()), 1e-300)))

    def compiled(self) -> SeaData:
        """The record of :func:`sea_kinematics`."""
        k = self.k
        inv = np.where(k > 0, 1.0 / -np.expm1(-2.0 * np.where(k > 0, k, 1.0) * self.depth), 0.0)
        return SeaData(self.omega.copy(), self.A.copy(), self.phi.copy(), k.copy(), np.cos(self.beta),
                       np.sin(self.beta), inv, self.depth, self.surface, self.origin[0], self.origin[1],
                       float(self.A.sum()))

    @property
    def significant_height(self) -> float:
        """``4 sqrt(m0)``: four times the standard deviation of the elevation (m)."""
        return 4.0 * math.sqrt(0.5 * float(self.A @ self.A))

    def describe(self) -> str:
        n = self.omega.size
        if n == 1:
            return (f"a regular wave: height {2 * self.A[0]:g} m, period {2 * math.pi / self.omega[0]:g} s, "
                    f"wave length {2 * math.pi / self.k[0]:.4g} m in {self.depth:g} m of water")
        return f"an irregular sea of {n} components, Hs {self.significant_height:.4g} m, in {self.depth:g} m of water"


@jit.jit(inline=True)
def _phase(sea, j, px, py, t):
    """Component ``j``'s phase ``psi_j`` at ``(px, py)`` and time ``t``."""
    return sea.omega[j] * t - sea.k[j] * ((px - sea.x0) * sea.cb[j] + (py - sea.y0) * sea.sb[j]) + sea.phi[j]


@jit.jit(inline=True)
def _phase_gradient(dH, dV, cb, sb, dpx, dpy):
    """One component's share of a field's gradient in x and y at a fixed stretched height: its
    horizontal part ``dH`` and vertical part ``dV`` (derivatives in the phase) times the phase's
    slopes ``dpx, dpy``, as rows x, y, z by columns x, y."""
    return dH * cb * dpx, dH * cb * dpy, dH * sb * dpx, dH * sb * dpy, dV * dpx, dV * dpy


@jit.jit
def sea_kinematics(sea, px, py, pz, t, gradient):
    """:meth:`Sea.kinematics` at one point ``(px, py, pz)`` (``py = 0`` in a plane): the water's
    velocity and local acceleration as 3-tuples (x, y, z) and, where ``gradient``, their
    gradients as 9-tuples (row-major ``d u_p / d x_q``; zeros otherwise), compiled. Two passes
    over the components: the elevation and its slope (for Wheeler's stretch), then the field.
    (Each pass takes the phases' sines afresh: kept in an array of the record between the
    passes, they were read back stale inside the loops that run the kernels without reference
    counts.)"""
    zeta, zx, zy = 0.0, 0.0, 0.0
    for j in range(sea.omega.size):
        psi = _phase(sea, j, px, py, t)
        zeta += sea.A[j] * np.sin(psi)
        if gradient:
            c = sea.A[j] * sea.k[j] * np.cos(psi)
            zx -= c * sea.cb[j]
            zy -= c * sea.sb[j]
    h = sea.depth
    height = pz - sea.surface + h
    raw = h * height / (h + zeta) - h
    s = min(raw, 0.0)
    lift = -h * height / ((h + zeta) * (h + zeta)) if raw < 0.0 else 0.0
    dsx, dsy, dsz = lift * zx, lift * zy, (h / (h + zeta) if raw < 0.0 else 0.0)
    u0, u1, u2, a0, a1, a2 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # the fixed-height parts of the gradients (u: g0-g5, a: g6-g11; rows x, y, z; columns x, y)
    g0, g1, g2, g3, g4, g5, g6, g7, g8, g9, g10, g11 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    b0, b1, b2, c0, c1, c2 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0  # d u / d s', d a / d s'
    for j in range(sea.omega.size):
        k = sea.k[j]  # 0 where omega = 0: inv is 0 there, and the component moves no water
        up, down = np.exp(k * s), np.exp(-k * (s + 2.0 * h))
        fc, fs = (up + down) * sea.inv[j], (up - down) * sea.inv[j]
        wA = sea.omega[j] * sea.A[j]
        w = sea.omega[j]
        psi = _phase(sea, j, px, py, t)
        sn, cs = np.sin(psi), np.cos(psi)
        cb, sb = sea.cb[j], sea.sb[j]
        uh, ah = wA * sn * fc, wA * w * cs * fc
        u0 += uh * cb
        u1 += uh * sb
        u2 += wA * cs * fs
        a0 += ah * cb
        a1 += ah * sb
        a2 -= wA * w * sn * fs
        if gradient:
            dpx, dpy = -k * cb, -k * sb
            dH, dV = wA * cs * fc, -wA * sn * fs  # d/dpsi of u's parts
            dHa, dVa = -wA * w * sn * fc, -wA * w * cs * fs  # d/dpsi of a's
            q = _phase_gradient(dH, dV, cb, sb, dpx, dpy)
            g0, g1, g2, g3, g4, g5 = g0 + q[0], g1 + q[1], g2 + q[2], g3 + q[3], g4 + q[4], g5 + q[5]
            q = _phase_gradient(dHa, dVa, cb, sb, dpx, dpy)
            g6, g7, g8, g9, g10, g11 = g6 + q[0], g7 + q[1], g8 + q[2], g9 + q[3], g10 + q[4], g11 + q[5]
            sH, sV = wA * k * sn * fs, wA * k * cs * fc
            b0 += sH * cb
            b1 += sH * sb
            b2 += sV
            sHa, sVa = wA * w * k * cs * fs, -wA * w * k * sn * fc
            c0 += sHa * cb
            c1 += sHa * sb
            c2 += sVa
    if not gradient:
        zero = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return (u0, u1, u2), (a0, a1, a2), zero, zero
    Gu = (g0 + b0 * dsx, g1 + b0 * dsy, b0 * dsz, g2 + b1 * dsx, g3 + b1 * dsy, b1 * dsz,
          g4 + b2 * dsx, g5 + b2 * dsy, b2 * dsz)
    Ga = (g6 + c0 * dsx, g7 + c0 * dsy, c0 * dsz, g8 + c1 * dsx, g9 + c1 * dsy, c1 * dsz,
          g10 + c2 * dsx, g11 + c2 * dsy, c2 * dsz)
    return (u0, u1, u2), (a0, a1, a2), Gu, Ga


@jit.jit(inline=True)
def _planar(G):
    """A 3-D gradient's x z block in a planar model's order (x, z), padded to a 9-tuple."""
    return (G[0], G[2], 0.0, G[6], G[8], 0.0, 0.0, 0.0, 0.0)


@jit.jit
def sea_at_node(sea, x, node, t, gradient):
    """:func:`sea_kinematics` at node ``node`` of the positions ``x (n_nodes, dim)``, as tuples
    in the model's own order of components (a planar model's are x, z and a 0)."""
    dim = x.shape[1]
    if dim == 3:
        return sea_kinematics(sea, x[node, 0], x[node, 1], x[node, 2], t, gradient)
    u, a, Gu, Ga = sea_kinematics(sea, x[node, 0], 0.0, x[node, dim - 1], t, gradient)
    return (u[0], u[2], 0.0), (a[0], a[2], 0.0), _planar(Gu), _planar(Ga)


@jit.jit(inline=True)
def _elevation(sea, px, py, t):
    zeta = 0.0
    for j in range(sea.omega.size):
        zeta += sea.A[j] * np.sin(_phase(sea, j, px, py, t))
    return zeta


@jit.jit
def sea_wet_fraction(sea, x, i0, i1, t):
    """:meth:`Sea.wet_fraction` of the chord from node ``i0`` to ``i1`` of ``x``, compiled (1 at
    once where both ends lie deeper than any trough)."""
    dim = x.shape[1]
    z0, z1 = x[i0, dim - 1], x[i1, dim - 1]
    if max(z0, z1) <= sea.surface - sea.reach:
        return 1.0
    y0 = x[i0, 1] if dim == 3 else 0.0
    y1 = x[i1, 1] if dim == 3 else 0.0
    level = sea.surface + 0.5 * (_elevation(sea, x[i0, 0], y0, t) + _elevation(sea, x[i1, 0], y1, t))
    a, b = z0 - level, z1 - level
    lo, hi = min(a, b), max(a, b)
    if hi <= 0.0:
        return 1.0
    if lo >= 0.0:
        return 0.0
    return -lo / (hi - lo)
