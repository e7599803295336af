"""Newmark family against discrete closed forms: the linear oscillator and free fall."""
import math

import numpy as np
import pytest

from cosserat_strings import materials
from conftest import observed_order
from cosserat_strings.elements import CosseratString, PointMass
from cosserat_strings.framework import (AverageAcceleration, Fixed, Gravity, Model, Newmark, Prescribed,
                                        chain_connectivity, create_integrator)
from cosserat_strings.framework.core.errors import InputError, StabilityError
from cosserat_strings.framework.solvers import NewmarkScheme


def oscillator(U=0.01, m_tip=2.0, alpha=1.0):
    """A fixed node, a linear-law string element and a point mass: an axial linear oscillator."""
    X = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    string = CosseratString([[0, 1]], P=4.0, rho0=0.3, alpha=alpha, material=materials.Linear())
    x0 = X.copy()
    x0[1, 0] += U
    model = Model(X, [string, PointMass([1], m=m_tip)], constraints=[Fixed([0])], x0=x0)
    m_eff = m_tip + 0.3 * (3 + alpha) / 12  # the point mass plus the string's own share
    return model, math.sqrt(4.0 / m_eff)


@pytest.mark.parametrize("name, beta", [("average-acceleration", 0.25), ("linear-acceleration", 1 / 6),
                                        ("central-difference", 0.0)])
def test_linear_oscillator_matches_discrete_solution(name, beta):
    """With gamma = 1/2 the Newmark recurrence gives u_n = U cos(n Omega dt), with
    cos(Omega dt) = (1 - (1/2 - beta) w^2 dt^2) / (1 + beta w^2 dt^2)."""
    U, dt = 0.01, 0.05
    model, w = oscillator(U)
    traj = create_integrator(model, name, dt=dt, t_end=5.0).solve()
    Omega = math.acos((1 - (0.5 - beta) * (w * dt) ** 2) / (1 + beta * (w * dt) ** 2)) / dt
    u = traj.x[:, 1, 0] - 1.0
    np.testing.assert_allclose(u, U * np.cos(Omega * traj.t), atol=1e-12 * U + 1e-14)
    np.testing.assert_allclose(traj.x[:, 1, 1:], 0.0, atol=1e-15)


def test_average_acceleration_conserves_linear_oscillator_energy():
    model, _ = oscillator()
    traj = AverageAcceleration(model, dt=0.1, t_end=20.0).solve()
    E = traj.total_energy
    np.testing.assert_allclose(E, E[0], rtol=1e-10)


def test_hht_dissipates_and_converges_at_second_order():
    U = 0.01
    errors, dts = [], [0.02, 0.01, 0.005]
    for dt in dts:
        model, w = oscillator(U)
        traj = create_integrator(model, "hht-alpha:-0.2", dt=dt, t_end=2.0).solve()
        errors.append(np.max(np.abs(traj.x[:, 1, 0] - 1.0 - U * np.cos(w * traj.t))))
    assert observed_order(dts, errors) == pytest.approx(2.0, abs=0.15)
    model, _ = oscillator(U)
    E = Newmark(model, dt=1.0, t_end=60.0, scheme=NewmarkScheme.hht(-0.3)).solve().total_energy
    E_aa = AverageAcceleration(oscillator(U)[0], dt=1.0, t_end=60.0).solve().total_energy
    assert E[-1] < 0.5 * E[0]
    assert E_aa[-1] == pytest.approx(E_aa[0], rel=1e-10)


@pytest.mark.parametrize("scheme", ["average-acceleration", "linear-acceleration", "central-difference",
                                    "hht-alpha"])
def test_free_fall_is_exact_and_starts_from_consistent_acceleration(scheme):
    """M a0 = f_ext - f_int: a free string under gravity starts with a = g, and every
    member of the family integrates constant acceleration exactly."""
    n, g = 5, np.array([0.0, -9.81, 0.0])
    X = np.zeros((n, 3))
    X[:, 0] = np.linspace(0, 1, n)
    v0 = np.tile([0.3, 1.0, -0.2], (n, 1))
    string = CosseratString(chain_connectivity(n), P=5.0, rho0=0.2, alpha=1.0, material=materials.Quadratic())
    traj = create_integrator(Model(X, [string], loads=[Gravity(g)], v0=v0), scheme, dt=0.01, t_end=0.5).solve()
    np.testing.assert_allclose(traj.acc[0], np.tile(g, (n, 1)), atol=1e-12)
    expected = X + v0 * traj.t[-1] + 0.5 * g * traj.t[-1] ** 2
    np.testing.assert_allclose(traj.x[-1], expected, atol=1e-10)


def test_prescribed_end_drags_a_rigid_free_fall():
    """One end prescribed on the free-fall path; the mass coupling (3 - alpha) to the
    prescribed node must be honoured for the rest to follow exactly."""
    n, g = 4, np.array([0.0, 0.0, -9.81])
    X = np.zeros((n, 3))
    X[:, 0] = np.linspace(0, 1, n)
    string = CosseratString(chain_connectivity(n), P=5.0, rho0=0.2, alpha=0.5, material=materials.Quadratic())
    path = Prescribed([0], lambda t: (X[[0]] + 0.5 * g * t**2), velocity=lambda t: (g * t)[None, :],
                      acceleration=lambda t: g[None, :])
    traj = AverageAcceleration(Model(X, [string], constraints=[path], loads=[Gravity(g)]), dt=0.02, t_end=0.4).solve()
    np.testing.assert_allclose(traj.x[-1], X + 0.5 * g * 0.4**2, atol=1e-10)


def test_time_grid_lands_on_t_end_and_records_every_k():
    model, _ = oscillator()
    traj = AverageAcceleration(model, dt=0.03, t_end=1.0, record_every=4).solve()
    assert traj.t[-1] == 1.0
    np.testing.assert_allclose(traj.t[:-1], 0.12 * np.arange(len(traj.t) - 1), atol=1e-14)


def test_singular_mass_is_explained():
    n = 4
    X = np.zeros((n, 3))
    X[:, 0] = np.arange(n)
    string = CosseratString(chain_connectivity(n), P=1.0, rho0=1.0, alpha=0.0, material=materials.Linear())
    with pytest.raises(StabilityError, match="alpha = 0"):
        AverageAcceleration(Model(X, [string]), dt=0.1, t_end=1.0).solve()


@pytest.mark.parametrize("spec, kwargs", [("average-acceleration", dict(dt=0.0)),
                                          ("average-acceleration", dict(dt=-1.0)),
                                          ("average-acceleration", dict(t_end=np.inf)), ("rk4", {}),
                                          ("hht-alpha:-0.9", {}), ("average-acceleration", dict(record_every=0)),
                                          ("average-acceleration", dict(scheme=NewmarkScheme.hht(-0.1))),
                                          ("energy-momentum", dict(damping=0.1))])
def test_bad_options_are_refused(spec, kwargs):
    model, _ = oscillator()
    opts = dict(dt=0.1, t_end=1.0)
    opts.update(kwargs)
    with pytest.raises(InputError):
        create_integrator(model, spec, **opts)
