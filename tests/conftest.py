"""Shared helpers for the tests: finite differences and random rotations."""
import numpy as np
import pytest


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
