"""Rotating circle (Appendix B): the generic 3-D Newmark run against (35a) and (B2a)."""
import math

import numpy as np
import pytest

from conftest import observed_order
from cosserat_strings.framework import Assembler
from cosserat_strings.problems import RotatingCircle
from cosserat_strings.problems.rotating_circle import f_factor, h_factor


def stretch_error(p, ref):
    a = np.asarray(p.summary(p.solve())["stretch"])
    a_ref = np.asarray(ref["stretch"])
    return np.max(np.abs(a - a_ref) / a_ref)


def test_f_and_h_series():
    """f = 1 + (2 - alpha) beta^2/12 + O(beta^4), h = 1 + (3 - 2 alpha) beta^2/24 + O(beta^4)."""
    N = 200
    beta = 2 * math.pi / N
    for alpha in (0.0, 1.0, 2.0):
        assert (f_factor(N, alpha) - 1) / beta**2 == pytest.approx((2 - alpha) / 12, abs=2e-3)
        assert (h_factor(N, alpha) - 1) / beta**2 == pytest.approx((3 - 2 * alpha) / 24, abs=2e-3)


@pytest.mark.parametrize("alpha, N", [(0.0, 3), (0.0, 9), (0.0, 17), (1.0, 3), (1.0, 8), (1.0, 16),
                                      (2.0, 3), (2.0, 8), (2.0, 16)])
def test_3d_run_reproduces_reduced_ode_35a(alpha, N):
    """The 3-D run equals (35a) with f(beta_N, alpha) up to the time error, which is O(dt^2)."""
    errs = []
    for dt in (4e-3, 2e-3):
        p = RotatingCircle(n_points=N, alpha=alpha, t_end=0.4, dt=dt, record_every=round(0.02 / dt))
        errs.append(stretch_error(p, p.reduced()))
    assert errs[1] < 5e-5
    assert math.log2(errs[0] / errs[1]) == pytest.approx(2.0, abs=0.2)


@pytest.mark.parametrize("alpha, order", [(1.0, 2.0), (2.0, 4.0)])
def test_approaches_exact_B2a_with_the_predicted_order(alpha, order):
    """Time error removed by Richardson extrapolation (dt, dt/2), the 3-D run converges
    to (B2a) at order 2 for alpha = 1 and order 4 for alpha = 2."""
    Ns, errs = [6, 8, 12, 16], []
    for N in Ns:
        runs = []
        for dt in (4e-3, 2e-3):
            p = RotatingCircle(n_points=N, alpha=alpha, t_end=0.4, dt=dt, record_every=round(0.02 / dt))
            runs.append(np.asarray(p.summary(p.solve())["stretch"]))
        a = (4 * runs[1] - runs[0]) / 3
        a_exact = np.asarray(p.exact()["stretch"])
        errs.append(np.max(np.abs(a - a_exact) / a_exact))
    assert -observed_order(Ns[1:], errs[1:]) == pytest.approx(order, abs=0.15)


def test_angular_momentum_is_kept_to_second_order_in_dt():
    drifts = []
    dts = (8e-3, 4e-3, 2e-3)
    for dt in dts:
        p = RotatingCircle(n_points=8, t_end=1.0, dt=dt, record_every=round(0.04 / dt))
        s = p.summary(p.solve())
        L = np.asarray(s["angular_momentum"])
        drifts.append(np.max(np.abs(L - L[0])) / abs(L[0]))
    assert observed_order(dts, drifts) == pytest.approx(2.0, abs=0.2)
    # and the recorded value is the Cosserat points' angular momentum (eqn 5), computed here by hand
    p = RotatingCircle(n_points=8, alpha=1.5)
    model = p.build()
    x, v, ring = model.x0, model.v0, model.groups[0]
    c = ring.conn
    rbar, vbar = 0.5 * (x[c[:, 0]] + x[c[:, 1]]), 0.5 * (v[c[:, 0]] + v[c[:, 1]])
    d, w = x[c[:, 1]] - x[c[:, 0]], v[c[:, 1]] - v[c[:, 0]]
    H = np.sum(ring.m * (np.cross(rbar, vbar) + 1.5 / 12 * np.cross(d, w))[:, 2])
    p = RotatingCircle(n_points=8, alpha=1.5, t_end=0.01)
    assert p.summary(p.solve())["angular_momentum"][0] == pytest.approx(H, rel=1e-13)


def test_symmetry_and_conservation():
    p = RotatingCircle(n_points=7, alpha=1.0, t_end=0.5, dt=2e-3)
    res = p.solve()
    s = p.summary(res)
    assert s["stretch_spread"] < 1e-10  # every chord keeps the same stretch
    np.testing.assert_allclose(res.linear_momentum, 0.0, atol=1e-12)
    np.testing.assert_allclose(res.x[:, :, 2], 0.0, atol=1e-14)
    E = res.total_energy
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-4
    np.testing.assert_allclose(res.t, p.record_times(), atol=1e-15)


def test_initial_state_matches_the_paper_kinematics():
    p = RotatingCircle(n_points=5, stretch0=1.3, stretch_rate0=0.4, spin0=2.0)
    m = p.build()
    ring = m.groups[0]
    np.testing.assert_allclose(ring.stretch(m.x0), 1.3, rtol=1e-14)
    np.testing.assert_allclose(ring.stretch(m.X), 1.0, rtol=1e-14)  # the reference circle is stress-free
    r = np.linalg.norm(m.x0, axis=1)
    vr = np.sum(m.v0 * m.x0, axis=1) / r
    np.testing.assert_allclose(vr / r, 0.4 / 1.3, rtol=1e-13)  # a'/a = r'/r


@pytest.mark.parametrize("alpha", [0.0, 1.0, 2.0])
def test_contact_forces_are_tangential_with_factor_h(alpha):
    """Eqn (32): n_I1 = -P g*(a) h(beta_N, alpha) e_theta(phi_I) at every time of the 3-D run,
    with the contact forces recovered by eqn (18) from the run's own accelerations."""
    N = 7
    p = RotatingCircle(n_points=N, alpha=alpha, t_end=0.2, dt=2e-3, record_every=20)
    res = p.solve()
    asm = Assembler(res.model)
    ring = res.model.groups[0]
    for x, acc in zip(res.x, res.acc):
        n = asm.contact_forces(x, acc, 0.0)[0]
        a = ring.stretch(x)
        expected = p.P * 0.5 * (a**2 - 1) * h_factor(N, alpha)
        np.testing.assert_allclose(np.linalg.norm(n[:, 0], axis=1), expected, rtol=1e-7)
        phi = np.arctan2(x[:, 1], x[:, 0])
        e_theta = np.stack([-np.sin(phi), np.cos(phi), 0 * phi], axis=1)
        np.testing.assert_allclose(n[:, 0], -expected[:, None] * e_theta, rtol=1e-7, atol=1e-8)
        # eqn (17) holds to the Newton tolerance of the step (rtol 1e-10 of a force scale ~ 100)
        np.testing.assert_allclose(n[:, 0] + np.roll(n[:, 1], 1, axis=0), 0.0, atol=1e-8)
