"""Taut string: modal frequencies against the continuum, and exact discrete vibration."""
import math

import numpy as np
import pytest

from conftest import observed_order
from cosserat_strings.framework import AverageAcceleration
from cosserat_strings.framework.solvers import critical_time_step
from cosserat_strings.problems import TautString


@pytest.mark.parametrize("mode", ["transverse", "longitudinal"])
@pytest.mark.parametrize("alpha, order", [(1.0, 2.0), (2.0, 4.0), (3.0, 2.0)])
def test_frequencies_converge_with_the_predicted_order(mode, alpha, order):
    Ns, errs = [8, 16, 32], []
    for N in Ns:
        p = TautString(n_points=N, alpha=alpha, mode=mode)
        errs.append(abs(p.frequencies(1)[0] - p.exact_frequencies(1)[0]) / p.exact_frequencies(1)[0])
    assert -observed_order(Ns, errs) == pytest.approx(order, abs=0.1)


def test_higher_modes_and_the_quadratic_law():
    p = TautString(n_points=64, alpha=2.0, material="quadratic", stretch0=1.1)
    f, fe = p.frequencies(3), p.exact_frequencies([1, 2, 3])
    np.testing.assert_allclose(f, fe, rtol=1e-4)
    assert p.tension0 == pytest.approx(0.5 * (1.1**2 - 1))


def test_first_mode_vibration_is_the_discrete_cosine():
    """sin(pi xi / L0) at the nodes is an exact eigenvector; average acceleration then gives
    u_n = A cos(n Omega dt) with tan(Omega dt / 2) = omega_h dt / 2, omega_h the discrete frequency."""
    p = TautString(n_points=12, mode="longitudinal", t_end=3.0, dt=0.01, record_every=10)
    traj = p.solve()
    omega_h = p.frequencies(1)[0]
    Omega = 2.0 / p.dt * math.atan(omega_h * p.dt / 2.0)
    u = np.asarray(p.summary(traj)["midpoint_displacement"])
    np.testing.assert_allclose(u, p.amplitude * np.cos(Omega * traj.t), atol=1e-9 * p.amplitude)


def test_average_acceleration_at_ten_times_the_critical_step_conserves_energy():
    """The linear (longitudinal, linear-law) string: unconditionally stable and energy-exact."""
    p = TautString(n_points=16, mode="longitudinal")
    dt = 10.0 * critical_time_step(p.build())
    traj = AverageAcceleration(p.build(), dt=dt, t_end=400 * dt).solve()
    E = traj.total_energy
    assert traj.counters.n_steps == 400
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-10


def test_plucked_string_approaches_the_modal_series():
    """Small-amplitude pluck against the continuum's standing-wave series (400 terms)."""
    errs = []
    for N in (16, 64):
        p = TautString(n_points=N, shape="pluck", alpha=2.0, amplitude=1e-4, t_end=2.0, dt=5e-4, record_every=20)
        traj = p.solve()
        u = np.asarray(p.summary(traj)["midpoint_displacement"])
        ref = np.asarray(p.exact(t=traj.t)["midpoint_displacement"])
        errs.append(np.max(np.abs(u - ref)) / p.amplitude)
    assert errs[1] < 0.5 * errs[0] and errs[1] < 0.015


def test_modal_series_reproduces_the_initial_pluck():
    p = TautString(shape="pluck", pluck_at=0.25, amplitude=0.01)
    s = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(p.modal_series(s, 0.0, terms=4000)[0], p._profile(s), atol=2e-6)


def test_longitudinal_frequencies_in_3d_are_all_found():
    """In 3-D the transverse pairs crowd the spectrum: k longitudinal modes are still returned."""
    p = TautString(mode="longitudinal", stretch0=1.02, n_points=40)
    f = p.frequencies(k=4)
    assert len(f) == 4
    np.testing.assert_allclose(f, p.exact_frequencies(np.arange(1, 5)), rtol=1e-2)
