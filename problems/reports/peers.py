"""The simplest peers the bench races: what a user would write in forty lines of numpy.

They share no code with the framework (that is the point): each is a baseline timed in
the same run as the project's own route, never a part of the product.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp


def ring_initial_state(n_points, stretch0, spin0, length):
    """Nodes of a closed ring of ``n_points`` equal chords on a circle, stretched and spinning."""
    D = length / n_points
    beta = 2.0 * math.pi / n_points
    radius = stretch0 * D / (2.0 * math.sin(beta / 2.0))
    phi = beta * np.arange(n_points)
    er = np.stack([np.cos(phi), np.sin(phi), 0.0 * phi], axis=1)
    et = np.stack([-np.sin(phi), np.cos(phi), 0.0 * phi], axis=1)
    return radius * er, radius * spin0 * et, D


def verlet_ring(n_points, t_end=20.0, stretch0=1.2, spin0=1.0, length=2.0 * math.pi, P=1.0, rho0=1.0):
    """A lumped-mass ring of Hookean chords, ``T = P (a - 1)``, by velocity Verlet at its largest
    stable step ``0.99 D / c``; returns the step times and the mean chord stretch at each."""
    x, v, D = ring_initial_state(n_points, stretch0, spin0, length)
    m = rho0 * D
    n = math.ceil(t_end / (0.99 * D / math.sqrt(P / rho0)))
    dt = t_end / n

    def acceleration(x):
        d = np.roll(x, -1, axis=0) - x
        chord = np.sqrt((d * d).sum(axis=1))
        f = (P * (chord / D - 1.0) / chord)[:, None] * d
        return (f - np.roll(f, 1, axis=0)) / m, chord.mean() / D

    a, s0 = acceleration(x)
    stretch = np.empty(n + 1)
    stretch[0] = s0
    for k in range(n):
        v += 0.5 * dt * a
        x += dt * v
        a, stretch[k + 1] = acceleration(x)
        v += 0.5 * dt * a
    return dt * np.arange(n + 1), stretch


def breathing_exact(t_end=20.0, stretch0=1.2, spin0=1.0, length=2.0 * math.pi, P=1.0, rho0=1.0):
    """The continuum ring (B2a) for the linear law, as a dense solution ``a(t)``."""
    b3 = stretch0**2 * spin0
    w2 = 4.0 * math.pi**2 * P / (rho0 * length**2)
    sol = solve_ivp(lambda t, y: [y[1], b3**2 / y[0] ** 3 - w2 * (y[0] - 1.0)], (0.0, t_end), [stretch0, 0.0],
                    method="DOP853", rtol=1e-13, atol=1e-15, dense_output=True)
    return lambda t: sol.sol(t)[0]


def catenary_newton(span, length, P, w, n_points, tol=1e-10):
    """A minimal banded Newton for a Hookean chain hanging between level supports, from a
    tensioned parabola (the slack start of a user who knows the trick). 2-D, consistent load
    ``w D / 2`` per element end. Returns the node positions (n_points + 1, 2)."""
    N, D = n_points, length / n_points
    t = np.linspace(0.0, 1.0, 4001)
    f = 0.0
    for _ in range(60):  # the parabola's sag so that its length is 1.001 L
        z = -4.0 * f * t * (1.0 - t)
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(span * t), np.diff(z)))])
        f += (1.001 * length - arc[-1]) / (2.0 * length)
    s = np.linspace(0.0, arc[-1], N + 1)
    x = np.stack([np.interp(s, arc, span * t), np.interp(s, arc, z)], axis=1)
    load = np.zeros((N + 1, 2))
    load[:-1, 1] -= 0.5 * w * D
    load[1:, 1] -= 0.5 * w * D
    for _ in range(50):
        d = np.diff(x, axis=0)
        chord = np.hypot(d[:, 0], d[:, 1])
        e = d / chord[:, None]
        T = P * (chord / D - 1.0)
        k = T[:, None] * e
        r = load.copy()
        r[:-1] += k
        r[1:] -= k
        r = r[1:-1].ravel()
        if np.abs(r).max() <= tol * P:
            return x
        Kd = (P / D - T / chord)[:, None, None] * e[:, :, None] * e[:, None, :] + (T / chord)[:, None, None] * np.eye(2)
        n = 2 * (N - 1)
        ab = np.zeros((4, n))  # lower band storage, half-bandwidth 3
        for i in range(2):
            for j in range(2):
                if i >= j:  # the diagonal blocks: both elements at each free node
                    ab[i - j, j::2] = Kd[:-1, i, j] + Kd[1:, i, j]
                rows, cols = 2 * np.arange(N - 2) + 2 + i, 2 * np.arange(N - 2) + j
                ab[rows - cols, cols] = -Kd[1:-1, i, j]  # the element between neighbours
        x[1:-1] += scipy.linalg.solveh_banded(ab, r, lower=True).reshape(-1, 2)
    raise RuntimeError("the minimal Newton did not converge")
