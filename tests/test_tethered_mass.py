"""Tethered mass (elastic pendulum): the generic model with N = 1 against the pendulum ODE."""
import numpy as np
import pytest

from conftest import observed_order
from cosserat_strings.problems import TetheredMass


def test_newmark_converges_to_the_pendulum_ode_at_second_order():
    dts, errs = [2e-3, 1e-3, 5e-4], []
    for dt in dts:
        p = TetheredMass(dt=dt, t_end=1.0, record_every=round(0.01 / dt))
        traj = p.solve()
        exact, _ = p.references(traj)
        errs.append(p.errors(p.summary(traj), exact)["tip_position"])
    assert observed_order(dts, errs) == pytest.approx(2.0, abs=0.15)
    assert errs[-1] < 1e-5


def test_energy_momentum_keeps_the_energy_with_gravity():
    p = TetheredMass(integrator="energy-momentum", dt=2e-3, t_end=4.0, record_every=20)
    traj = p.solve()
    E = np.asarray(p.summary(traj)["total_energy"])
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-10


def test_planar_and_3d_models_agree():
    a = TetheredMass(t_end=0.3, dim=2)
    b = TetheredMass(t_end=0.3, dim=3)
    sa, sb = a.summary(a.solve()), b.summary(b.solve())
    np.testing.assert_allclose(sa["tip_x"], sb["tip_x"], atol=1e-12)
    np.testing.assert_allclose(sa["tip_z"], sb["tip_z"], atol=1e-12)


def test_many_points_have_no_ode_but_run():
    p = TetheredMass(n_points=6, t_end=0.2)
    assert p.exact() is None
    s = p.summary(p.solve())
    assert len(s["t"]) == 201 and np.all(np.isfinite(s["tip_z"]))
