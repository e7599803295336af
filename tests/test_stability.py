"""Where methods fail: the critical step, detection during a run, the energy-momentum scheme."""
import math

import numpy as np
import pytest
import scipy.linalg

from cosserat_strings.framework import Assembler, CentralDifference, create_integrator
from cosserat_strings.framework.core.errors import ConvergenceError, InputError, StabilityError
from cosserat_strings.framework.solvers import EnergyMomentum
from cosserat_strings.framework.solvers import critical_time_step
from cosserat_strings.problems import RotatingCircle


def exact_critical_step(model):
    """2 / omega_max from the dense generalised eigenproblem K v = omega^2 M v (independent route)."""
    asm = Assembler(model, storage="dense")
    K = asm.as_matrix(asm.internal_force_and_stiffness(model.x0)[1]).copy()
    M = asm.as_matrix(asm.mass())
    return 2.0 / math.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True).max())


@pytest.mark.parametrize("alpha", [1.0, 2.0, 3.0])
def test_element_bound_is_safe_and_close(alpha):
    model = RotatingCircle(n_points=12, alpha=alpha).build()
    bound, exact = critical_time_step(model), exact_critical_step(model)
    assert bound <= exact and bound > 0.8 * exact


@pytest.mark.parametrize("material, alpha, dim", [("quadratic", 1.0, 3), ("logarithmic", 2.5, 3), ("linear", 0.5, 2)])
def test_string_frequency_bound_closed_form_matches_the_element_eigenproblems(material, alpha, dim):
    """The string's closed form against the general route (every element's eigenproblem),
    at a perturbed state with stretched and compressed elements."""
    from cosserat_strings.framework.core.element_group import ElementGroup

    model = RotatingCircle(n_points=12, alpha=alpha, material=material, dim=dim).build()
    ring = model.groups[0]
    x = model.X * np.linspace(0.9, 1.2, 12)[:, None] + 0.02 * np.random.default_rng(3).normal(size=model.X.shape)
    assert np.ptp(np.sign(ring.tension(x))) == 2  # both signs present
    assert ring.frequency_bound(x) == pytest.approx(ElementGroup.frequency_bound(ring, x), rel=1e-12)


def test_consistent_mass_lowers_the_limit_by_about_sqrt3():
    lumped = critical_time_step(RotatingCircle(n_points=12, alpha=3.0).build())
    consistent = critical_time_step(RotatingCircle(n_points=12, alpha=1.0).build())
    assert lumped / consistent == pytest.approx(math.sqrt(3.0), rel=1e-12)


def test_central_difference_above_the_limit_fails_within_the_run():
    model = RotatingCircle(n_points=8, alpha=3.0).build()
    dt = 1.5 * exact_critical_step(model)
    with pytest.raises(StabilityError) as info:
        CentralDifference(model, dt=dt, t_end=200 * dt, force=True).solve()
    assert info.value.time is not None and info.value.step is not None and info.value.time < 200 * dt


def test_central_difference_below_the_limit_stays_bounded():
    model = RotatingCircle(n_points=8, alpha=3.0).build()
    dt = 0.8 * exact_critical_step(model)
    traj = CentralDifference(model, dt=dt, t_end=10_000 * dt, record_every=100).solve()
    E = traj.total_energy
    assert traj.counters.n_steps == 10_000
    assert np.max(np.abs(E - E[0])) / E[0] < 0.05


def test_explicit_step_above_the_limit_is_refused_and_the_default_is_stable():
    model = RotatingCircle(n_points=8, alpha=1.0).build()
    with pytest.raises(InputError, match="dt_crit"):
        CentralDifference(model, dt=1.0, t_end=10.0)
    solver = CentralDifference(model, dt=None, t_end=1.0)
    assert solver.dt == pytest.approx(0.9 * solver.dt_crit)


def test_average_acceleration_energy_blow_up_is_detected_where_energy_momentum_holds():
    """Large-amplitude ring at a large step: average acceleration's energy grows (detected and
    named); the energy-momentum scheme keeps energy and angular momentum to round-off."""
    base = RotatingCircle(n_points=8, stretch0=2.0, spin0=2.0, dt=0.1, t_end=10.0)
    with pytest.raises(StabilityError, match="energy grew"):
        base.solve()
    traj = RotatingCircle(n_points=8, stretch0=2.0, spin0=2.0, dt=0.1, t_end=10.0,
                          integrator="energy-momentum").solve()
    E, L = traj.total_energy, traj.angular_momentum[:, 2]
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-10
    assert np.max(np.abs(L - L[0])) / abs(L[0]) < 1e-10


def test_energy_momentum_conserves_to_round_off_over_ten_thousand_steps():
    # in tension throughout (stretch 1.28 to 2): at stretch0 = 2.5, spin0 = 1 the compressed ring
    # loses its symmetry and an element passes through zero length near t = 16 (a run failure)
    p = RotatingCircle(n_points=8, stretch0=2.0, spin0=3.0, dt=2e-3, t_end=20.0, record_every=50,
                       integrator="energy-momentum")
    traj = p.solve()
    assert traj.counters.n_steps == 10_000
    E, L = traj.total_energy, traj.angular_momentum[:, 2]
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-10
    assert np.max(np.abs(L - L[0])) / abs(L[0]) < 1e-10


@pytest.mark.parametrize("n_points, storage", [(8, "dense"), (80, "cyclic")])
def test_compiled_energy_momentum_steps_are_the_numpy_steps(monkeypatch, n_points, storage):
    """The compiled loop takes the steps (one numpy step forms the tangent it keeps: a dense LU,
    or for the banded ring, whose exact tangent is a band LU, the symmetric ``2/dt^2 M + K/2``)
    and reaches the numpy route's states to round-off, conserving energy and angular momentum
    as that does."""
    from cosserat_strings.framework.core import jit

    if not jit.available():
        pytest.skip("numba is not installed: the numpy route runs alone")
    from cosserat_strings.framework import create_integrator

    model = RotatingCircle(n_points=n_points, stretch0=2.0, spin0=3.0).build()
    assert model.assembler().storage == storage

    def run():
        return create_integrator(model, "energy-momentum", dt=2e-3, t_end=1.0, record_every=25)

    solver = run()
    compiled = solver.solve()
    assert solver.checks_records and compiled.counters.n_jev == 1  # compiled steps after the first one's tangent
    assert (solver._symmetric is not None) == (storage == "cyclic")
    E, L = compiled.total_energy, compiled.angular_momentum[:, 2]
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-10 and np.max(np.abs(L - L[0])) / abs(L[0]) < 1e-10
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    solver = run()
    reference = solver.solve()
    assert not solver.checks_records  # the numpy route, step by step
    np.testing.assert_array_equal(compiled.t, reference.t)
    scale = np.abs(reference.x).max()
    np.testing.assert_allclose(compiled.x, reference.x, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(compiled.v, reference.v, rtol=0, atol=1e-10 * np.abs(reference.v).max())
    np.testing.assert_allclose(compiled.acc, reference.acc, rtol=0, atol=1e-9 * np.abs(reference.acc).max())


def test_energy_momentum_is_second_order_and_matches_the_reduced_ode():
    errs = []
    for dt in (4e-3, 2e-3):
        p = RotatingCircle(n_points=8, alpha=1.0, t_end=0.4, dt=dt, record_every=round(0.02 / dt),
                           integrator="energy-momentum")
        a = np.asarray(p.summary(p.solve())["stretch"])
        ref = np.asarray(p.reduced()["stretch"])
        errs.append(np.max(np.abs(a - ref) / ref))
    assert math.log2(errs[0] / errs[1]) == pytest.approx(2.0, abs=0.2)


def test_energy_momentum_keeps_the_discrete_energy_identity(rng):
    """Each element's algorithmic force does work equal to its energy change, exactly."""
    ring = RotatingCircle(n_points=7).build().groups[0]
    x0 = RotatingCircle(n_points=7).build().x0
    x1 = x0 * 1.3 + 0.05 * rng.normal(size=x0.shape)
    f = ring.algorithmic_force(x0, x1)
    work = np.einsum("ead,ead->", f, (x1 - x0)[ring.conn])
    assert work == pytest.approx(ring.energy(x1).sum() - ring.energy(x0).sum(), rel=1e-13)


def test_solver_failure_reports_time_and_step():
    p = RotatingCircle(n_points=8, alpha=1.0, integrator="central-difference", dt=0.09, force=True, t_end=50.0)
    with pytest.raises(StabilityError) as info:
        p.solve()
    msg = str(info.value)
    assert "t=" in msg and "step" in msg and "dt_crit" in msg
    assert isinstance(EnergyMomentum, type)


def test_adaptive_steps_reject_grow_and_land_on_t_end():
    p = RotatingCircle(n_points=8, dt=0.05, t_end=2.0, adaptive=True, rtol=1e-5)
    traj = p.solve()
    assert traj.rejected and traj.rejected[0][1] == 0.05  # the first try was too large
    assert traj.t[-1] == pytest.approx(2.0, abs=1e-12)
    assert traj.accepted_dt.sum() == pytest.approx(2.0, rel=1e-12)
    assert traj.accepted_dt.max() > 1.3 * traj.accepted_dt.min()  # the step follows the motion
    assert traj.counters.n_rejected == len(traj.rejected)
    solver = create_integrator(p.build(), "average-acceleration", adaptive=True, dt=0.05, t_end=2.0, rtol=1e-5)
    first, again = solver.solve(), solver.solve()  # again from the first try, not the last run's step
    assert np.array_equal(first.x, again.x) and np.array_equal(first.accepted_dt, again.accepted_dt)
    assert first.rejected and again.rejected == first.rejected


def test_adaptive_steps_that_cannot_meet_the_tolerance_fail_at_dt_min_instead_of_crawling():
    """A mooring line at rest, its fairlead ramped in smoothly: the first steps barely move it,
    and the error estimate relative to the step's displacement does not fall with the step.
    Accepted at dt_min, the run went on at 1e-7 s a step (2e7 steps for 2 s); it stops there,
    located, and names what to change."""
    from cosserat_strings.problems import MooringLine

    p = MooringLine(analysis="dynamic", n_points=8, t_end=2.0, dt=0.05)
    start = p.static_start(p.build())
    with pytest.raises(ConvergenceError, match="dt_min") as info:
        create_integrator(start, "average-acceleration", adaptive=True, dt=0.1, t_end=p.t_end).solve()
    assert info.value.time == 0.0 and "rtol" in str(info.value)


def test_adaptive_error_follows_the_tolerance():
    errs = []
    for rtol in (1e-4, 1e-6):
        p = RotatingCircle(n_points=8, dt=0.01, t_end=1.0, adaptive=True, rtol=rtol)
        traj = p.solve()
        exact, reduced = p.references(traj)
        errs.append(p.errors(p.summary(traj), exact, reduced)["stretch_vs_reduced"])
    assert errs[1] < errs[0] / 10


def test_adaptive_run_succeeds_where_the_fixed_step_blew_up():
    p = RotatingCircle(n_points=8, stretch0=2.0, spin0=2.0, dt=0.1, t_end=10.0, adaptive=True, rtol=1e-4)
    traj = p.solve()
    E = traj.total_energy
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-2


def test_algorithmic_tangent_matches_finite_differences(rng):
    from conftest import fd_derivative

    ring = RotatingCircle(n_points=5).build().groups[0]
    x0 = RotatingCircle(n_points=5).build().x0
    x1 = x0 * 1.2 + 0.05 * rng.normal(size=x0.shape)
    K = ring.algorithmic_tangent(x0, x1)
    for e in range(ring.n_elems):
        nodes = ring.conn[e]

        def f_e(xe):
            y = x1.copy()
            y[nodes] = xe.reshape(2, 3)
            return ring.algorithmic_force(x0, y)[e]

        np.testing.assert_allclose(K[e], fd_derivative(f_e, x1[nodes].ravel()), rtol=1e-6, atol=1e-7)


def test_stability_study_pieces():
    from cosserat_strings.framework.meta.studies.stability_map import exact_critical_step, largest_stable_step

    base = RotatingCircle(n_points=8, alpha=3.0, t_end=10.0, record_every=10**6, force=True)
    crit = exact_critical_step(base.build())
    dt_max, capped = largest_stable_step(base.with_settings(integrator="central-difference"), 0.25 * crit, 20 * crit)
    assert not capped and 0.95 < dt_max / crit < 1.15  # central difference fails just past 2/omega_max
    dt_max, capped = largest_stable_step(base.with_settings(integrator="energy-momentum"), 0.25 * crit, 20 * crit)
    assert capped  # stable up to the largest step tried


def test_stability_study_needs_a_dynamic_problem(capsys, tmp_path):
    from cosserat_strings.framework.meta.cli import main

    assert main(["study", "stability", "rotating-straight", "--out", str(tmp_path)]) == 2
    assert "dynamic" in capsys.readouterr().err


@pytest.mark.parametrize("integrator", ["average-acceleration", "yoshida-4", "energy-momentum"])
@pytest.mark.parametrize("jit_off", [False, True])
def test_a_ring_driven_through_zero_stretch_is_a_reported_failure(integrator, jit_off, monkeypatch, capsys):
    """Collapsing through its centre, every chord passes through zero length within a step:
    the run stops (status 3) naming it, instead of carrying on through stretch 0.002."""
    from cosserat_strings.framework.meta.cli import main

    if jit_off:
        monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    args = ["run", "rotating-circle", "--set", "stretch0=1.0", "--set", "stretch_rate0=-50", "--set", "spin0=0",
            "--set", "t_end=0.5", "--set", f"integrator={integrator}"]
    assert main(args) == 3
    err = capsys.readouterr().err
    assert "reversed" in err and "stretch a = 0" in err
    # a ring spinning by a large angle in one long step is not flagged: its chords keep their length
    p = RotatingCircle(n_points=8, spin0=3.0, integrator="energy-momentum", dt=0.5, t_end=2.0)
    assert p.solve().counters.n_steps == 4
