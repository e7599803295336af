"""Shared helpers for the tests: finite differences and random rotations."""
import numpy as np
import pytest


#: A suspended bridle in water: a raised anchor, a free bridle point with a body (mass, volume,
#: drag, added mass), two legs to the vessel's two points, which surge.
BRIDLE_POINTS = [{"position": [0.0, 0.0, 30.0], "fixed": True},
                 {"position": [370.0, 0.0, 150.0], "mass": 2000.0, "volume": 0.5, "CdA": 1.0, "Ca": 0.5},
                 {"position": [400.0, 20.0, 200.0], "vessel": True}, {"position": [400.0, -20.0, 200.0], "vessel": True}]
BRIDLE_LINES = [{"ends": [0, 1], "length": 420.0, "EA": 5e8, "mass_per_length": 60.0, "diameter": 0.1, "BA": 1e5},
                {"ends": [1, 2], "length": 60.0, "EA": 2e8, "mass_per_length": 20.0, "diameter": 0.05, "BA": 5e4},
                {"ends": [1, 3], "length": 60.0, "EA": 2e8, "mass_per_length": 20.0, "diameter": 0.05, "BA": 5e4}]


def fd_derivative(fun, x, h=1e-6):
    """Central-difference Jacobian of ``fun`` at ``x`` (any shapes), as (fun.size, x.size)."""
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(fun(x))
    J = np.empty((f0.size, x.size))
    for k in range(x.size):
        dx = np.zeros(x.size)
        dx[k] = h
        J[:, k] = (np.asarray(fun(x + dx.reshape(x.shape))).ravel()
                   - np.asarray(fun(x - dx.reshape(x.shape))).ravel()) / (2 * h)
    return J


def random_rotation(rng, dim=3):
    """A random proper rotation matrix (QR of a Gaussian matrix, sign-fixed)."""
    q, r = np.linalg.qr(rng.normal(size=(dim, dim)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def observed_order(h, err):
    """Least-squares slope of log(err) against log(h)."""
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def cycle_energy_balance(traj, driven, lossy, water, t_from):
    """Over the records from ``t_from`` on: the work ``W`` of the reactions at the ``driven``
    nodes, the energy ``D`` the ``lossy`` loads dissipate, the work ``A`` done on the ``water``
    loads (added mass) and the change ``dE`` of the mechanical energy, each integrated from
    the recorded states (trapezoids); ``W = D + A + dE`` to the quadrature's error."""
    asm = traj.model.assembler()
    power_in, power_lost, power_water = [], [], []
    for k, t in enumerate(traj.t):
        x, v, a = traj.x[k], traj.v[k], traj.acc[k]
        reaction = (asm.mass_times(a) + asm.internal_force(x) - asm.external_force(x, t, v, a)).reshape(x.shape)
        power_in.append(sum(reaction[n] @ v[n] for n in driven))
        for loads, out in ((lossy, power_lost), (water, power_water)):
            f = asm.vector(asm.element_external_forces(x, t, loads=loads, v=v, a=a)).reshape(x.shape)
            out.append(-(f * v).sum())
    cycle = traj.t >= t_from - 1e-9
    W, D, A = (np.trapezoid(np.array(P)[cycle], traj.t[cycle]) for P in (power_in, power_lost, power_water))
    return W, D, A, traj.total_energy[-1] - traj.total_energy[cycle][0]

