"""Compiled loads (seabed, drag, axial damping) and the compiled Newmark route under them,
against their numpy references; the unpivoted band LU against LAPACK."""
import numpy as np
import pytest
import scipy.linalg

from cosserat_strings.framework import create_integrator
from cosserat_strings.framework.core import jit
from cosserat_strings.framework.core.compiled import add_step_system
from cosserat_strings.problems.water.hydrodynamics import AddedMass, Current, MorisonDrag
from cosserat_strings.problems.water.axial_damping import AxialDamping
from cosserat_strings.framework.core.linalg import BandedMatrix, band_lu_factor, band_lu_solve
from cosserat_strings.problems.water.seabed import Seabed
from cosserat_strings.problems.mooring_line import MooringLine

needs_numba = pytest.mark.skipif(not jit.available(), reason="numba is not installed: the numpy route runs alone")

LINE = dict(analysis="dynamic", mass_per_length=28.4, diameter=0.09, EA=5e7, BA=3e5)


def test_band_lu_solves_as_lapack_and_refuses_a_vanishing_pivot():
    rng = np.random.default_rng(1)
    n, u = 40, 4
    A = np.zeros((n, n))
    for k in range(-u, u + 1):
        A += np.diag(rng.normal(size=n - abs(k)), k)
    A += 4.0 * u * np.eye(n)  # no pivoting needed; not symmetric
    ab = BandedMatrix.from_matrix(A, u).ab
    lu = np.empty_like(ab)
    assert band_lu_factor(ab, u, lu, 1e-12) == -1
    b = rng.normal(size=n)
    y = b.copy()
    band_lu_solve(lu, u, y)
    np.testing.assert_allclose(y, scipy.linalg.solve(A, b), rtol=0, atol=1e-13 * np.abs(y).max())
    A[0, 0] = 0.0  # LAPACK would pivot; the unpivoted factor names the column instead
    assert band_lu_factor(BandedMatrix.from_matrix(A, u).ab, u, lu, 1e-12) == 0


CURRENTS = {"still": None, "uniform": Current([0.4, -0.3, 0.1]),
            "sheared": Current(profile=[[-250.0, 0.3, 0.1, 0.0], [-100.0, 0.8, -0.2, 0.05], [0.0, 1.0, 0.0, 0.0]])}


def _line_in_water(current):
    """A short line whose lower nodes sit in the seabed's penalty, moving, in a current."""
    p = MooringLine(n_points=10, x=400.0, z=200.0, surge_amplitude=2.0, **LINE)
    base = p.build()
    loads = [ld for ld in base.loads if not isinstance(ld, (MorisonDrag, Seabed))]
    seabed = next(ld for ld in base.loads if isinstance(ld, Seabed))
    loads = [ld for ld in loads if not isinstance(ld, AddedMass)]
    loads += [Seabed(z=seabed.z, stiffness=seabed.stiffness, smoothing=0.5, damping=2e4, sliding=0.7, sliding_speed=0.2),
              MorisonDrag(0.09, Cdn=1.2, Cdt=0.3, current=current), AddedMass(0.09, Can=1.1, Cat=0.4)]
    model = base.with_loads(loads)
    rng = np.random.default_rng(7)
    x = model.X + rng.normal(scale=0.3, size=model.X.shape)
    x[:4, -1] = seabed.z + rng.normal(scale=0.4, size=4)  # some ends in contact, some above
    v = rng.normal(scale=0.5, size=x.shape)
    a = rng.normal(scale=0.2, size=x.shape)
    return model, x, v, a


@needs_numba
@pytest.mark.parametrize("current", sorted(CURRENTS))
def test_compiled_loads_match_their_numpy_forces_tangents_and_damping(current):
    model, x, v, a = _line_in_water(CURRENTS[current])
    asm = model.assembler(storage="banded")
    group = model.groups[0]
    varying = [ld for ld in model.loads if not ld.constant_force]
    assert {type(ld) for ld in varying} == {Seabed, MorisonDrag, AxialDamping, AddedMass}
    records = tuple(ld.compiled(group) for ld in varying)
    w, kv, ka = 0.9, 37.0, 410.0
    layout = (1, model.n_free, asm.bandwidth, np.zeros(0, dtype=np.int64))
    f_int, f_ext, K = np.zeros(model.n_dofs), asm.constant_external_force(), np.zeros(asm.size + 1)
    assert add_step_system((x, v, a, 0.0), group.compiled_force(), records, (group.conn, model.eq, layout),
                           (w, kv, ka), (f_int, f_ext), K) == -1
    np.testing.assert_allclose(f_int, asm.internal_force(x), rtol=0, atol=1e-12 * np.abs(f_int).max())
    reference = asm.external_force(x, 0.0, v, a)
    np.testing.assert_allclose(f_ext, reference, rtol=0, atol=1e-12 * np.abs(reference).max())
    share = w * (asm.internal_force_and_stiffness(x).stiffness - asm.external_tangent(x, 0.0, v, a)) \
        + kv * asm.external_damping(x, 0.0, v) + ka * asm.external_inertia(x, 0.0)
    np.testing.assert_allclose(K[:asm.size], share, rtol=0, atol=1e-12 * np.abs(share).max())
    # the force alone (no matrix asked for) is the same
    f_int2, f_ext2 = np.zeros(model.n_dofs), asm.constant_external_force()
    add_step_system((x, v, a, 0.0), group.compiled_force(), records, (group.conn, model.eq, layout), (w, kv, ka),
                    (f_int2, f_ext2), np.zeros(0))
    np.testing.assert_array_equal(f_ext2, f_ext)
    np.testing.assert_allclose(f_int2, f_int, rtol=0, atol=1e-12 * np.abs(f_int).max())


@needs_numba
@pytest.mark.parametrize("integrator", ["average-acceleration", "hht-alpha"])
def test_compiled_newmark_under_drag_seabed_and_a_moving_fairlead_matches_the_numpy_route(monkeypatch, integrator):
    """The dynamic mooring line (drag, damped seabed, axial damping, added mass, surging
    fairlead): the compiled full-Newton steps and the numpy steps reach the same states, to
    Newton's tolerance."""
    p = MooringLine(n_points=16, dt=0.1, t_end=6.0, surge_amplitude=2.0, surge_period=8.0, ramp=2.0, Can=1.0,
                    Cat=0.5, integrator=integrator, **LINE)
    start = p.static_start(p.build())
    run = create_integrator(start, integrator, dt=p.dt, t_end=p.t_end, record_every=5)
    compiled = run.solve()
    assert run._loaded is not None and run.counters.n_jev <= 2  # compiled: a numpy tangent for the last step at most
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    reference = create_integrator(start, integrator, dt=p.dt, t_end=p.t_end, record_every=5).solve()
    np.testing.assert_array_equal(compiled.t, reference.t)
    assert np.ptp(reference.x[:, -1, 0]) > 3.5  # the fairlead moved
    np.testing.assert_allclose(compiled.x, reference.x, rtol=0, atol=1e-7)
    np.testing.assert_allclose(compiled.v, reference.v, rtol=0, atol=1e-6)


def test_a_motion_tabulated_at_many_times_is_the_motion_at_each():
    """``Prescribed.following`` tabulates a ramped surge and heave in one vectorised call; the
    generic route calls the same motion's position, velocity and acceleration time by time."""
    from cosserat_strings.framework import Prescribed
    from cosserat_strings.framework.core.motion import Motion

    p = MooringLine(n_points=6, surge_amplitude=2.0, surge_period=7.0, heave_amplitude=1.0, heave_period=5.0,
                    ramp=3.0, **LINE)
    model = p.build()
    motion = next(c.motion for c in model.constraints if isinstance(c, Prescribed))
    assert isinstance(motion, Motion)
    times = np.linspace(0.0, 9.0, 37)
    loop = Prescribed([6], motion.position, motion.velocity, motion.acceleration)
    tabulated = model.prescribed_many(times)
    generic = [np.concatenate([np.broadcast_to(model.X[0], (times.size, 3)), part], axis=1)
               for part in loop.values_many(model, times)]
    generic[1][:, :3] = generic[2][:, :3] = 0.0  # the fixed anchor
    for a, b in zip(tabulated, generic):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    for k, t in enumerate(times):
        for a, b in zip(tabulated, model.prescribed(t)):
            np.testing.assert_allclose(a[k], b, rtol=0, atol=1e-12)
    # the ramp starts from rest, and the velocity is the position's derivative
    assert np.all(tabulated[1][0] == 0.0) and np.all(tabulated[2][0] == 0.0)
    h = 1e-5
    x_plus, x_minus = model.prescribed_many(times[1:-1] + h)[0], model.prescribed_many(times[1:-1] - h)[0]
    np.testing.assert_allclose((x_plus - x_minus) / (2 * h), tabulated[1][1:-1], rtol=0, atol=1e-6)


@needs_numba
def test_compiled_steps_of_a_line_of_segments_match_the_numpy_route(monkeypatch):
    """Chain, wire, chain in water, each segment a group with its own loads: the compiled
    route takes every group (one signature: the same kinds of loads on each) and reaches the
    numpy route's states."""
    segs = [{"length": 100.0, "EA": 5e8, "mass_per_length": 110.0, "diameter": 0.15},
            {"length": 300.0, "EA": 4e7, "mass_per_length": 8.0, "diameter": 0.05},
            {"length": 100.0, "EA": 5e8, "mass_per_length": 110.0, "diameter": 0.15}]
    p = MooringLine(analysis="dynamic", segments=segs, n_points=25, surge_amplitude=3.0, surge_period=10.0,
                    ramp=3.0, dt=0.1, t_end=6.0)
    start = p.static_start(p.build())
    run = create_integrator(start, p.integrator, dt=p.dt, t_end=p.t_end, record_every=5)
    compiled = run.solve()
    assert len(start.groups) == 3 and len(run._loaded["system"][0]) == 3 and run.counters.n_jev <= 2
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    reference = create_integrator(start, p.integrator, dt=p.dt, t_end=p.t_end, record_every=5).solve()
    assert np.ptp(reference.x[:, -1, 0]) > 2.0
    np.testing.assert_allclose(compiled.x, reference.x, rtol=0, atol=1e-7)


@needs_numba
@pytest.mark.parametrize("current", sorted(CURRENTS))
def test_compiled_point_drag_matches_its_numpy_force_tangent_and_damping(current):
    """A point group's compiled pass (no internal force: the :data:`NoForce` record) with the
    drag on it gives the numpy route's force, position tangent and velocity damping."""
    from cosserat_strings.elements import PointMass
    from cosserat_strings.framework import Fixed, Model
    from cosserat_strings.framework.core.compiled import NoForce
    from cosserat_strings.problems.water.hydrodynamics import PointDrag

    rng = np.random.default_rng(11)
    X = np.array([[0.0, 0.0, -120.0], [5.0, 1.0, -180.0], [9.0, -2.0, -40.0], [1.0, 1.0, -250.0]])
    group = PointMass([0, 1, 2, 3], m=[10.0, 20.0, 5.0, 8.0])
    drag = PointDrag(3.5, current=CURRENTS[current])
    model = Model(X, [group], constraints=[Fixed([3])], loads=[drag])
    asm = model.assembler(storage="banded")
    x, v, a = X + rng.normal(scale=2.0, size=X.shape), rng.normal(scale=0.7, size=X.shape), np.zeros_like(X)
    w, kv = 0.9, 37.0
    layout = (1, model.n_free, asm.bandwidth, np.zeros(0, dtype=np.int64))
    f_int, f_ext, K = np.zeros(model.n_dofs), np.zeros(model.n_dofs), np.zeros(asm.size + 1)
    assert add_step_system((x, v, a, 0.0), NoForce(group.n_elems), (drag.compiled(group),),
                           (group.conn, model.eq, layout), (w, kv, 0.0), (f_int, f_ext), K) == -1
    assert not f_int.any()
    reference = asm.external_force(x, 0.0, v)
    np.testing.assert_allclose(f_ext, reference, rtol=0, atol=1e-12 * np.abs(reference).max())
    share = -w * asm.external_tangent(x, 0.0, v) + kv * asm.external_damping(x, 0.0, v)
    np.testing.assert_allclose(K[:asm.size], share, rtol=0, atol=1e-12 * np.abs(share).max())
    if current == "sheared":
        assert np.abs(asm.external_tangent(x, 0.0, v)).max() > 0  # the current's slope reaches the matrix


@needs_numba
def test_compiled_steps_of_a_spread_mooring_with_a_dragged_buoy_match_the_numpy_route(monkeypatch):
    """Three lines and a buoy with drag and added mass: the buoy's group (its own kind of load)
    takes the compiled route with the lines and reaches the numpy route's states."""
    from cosserat_strings.problems import SpreadMooring

    p = SpreadMooring(analysis="dynamic", current=0.3, n_points=8, t_end=8.0, dt=0.2, buoy_cda=8.0, buoy_ca=0.5)
    start = p.dynamic_start(p.build())
    run = create_integrator(start, p.integrator, dt=p.dt, t_end=p.t_end, record_every=5)
    compiled = run.solve()
    assert run._loaded is not None and len(run._loaded["system"][0]) == 2 and run.counters.n_jev <= 2
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    reference = create_integrator(start, p.integrator, dt=p.dt, t_end=p.t_end, record_every=5).solve()
    assert np.ptp(reference.x[:, p.buoy, 0]) > 0.1  # the current pushed the buoy
    np.testing.assert_allclose(compiled.x, reference.x, rtol=0, atol=1e-7)
    np.testing.assert_allclose(compiled.v, reference.v, rtol=0, atol=1e-6)


@needs_numba
def test_the_compiled_steps_keep_their_factor_as_newton_does_and_reach_full_newtons_states():
    """With ``reuse_jacobian`` (Newmark's default) the compiled steps under varying loads keep
    the band LU while it contracts the residual: far fewer factorisations than iterations,
    and the states of full Newton (a fresh factor every iteration) to Newton's tolerance."""
    from cosserat_strings.framework.solvers.newton import NewtonOptions
    from cosserat_strings.problems import SpreadMooring

    p = SpreadMooring(analysis="dynamic", current=0.0, buoy_offset=10.0, n_points=8, t_end=20.0, dt=0.25)
    start = p.dynamic_start(p.build())
    kept = create_integrator(start, p.integrator, dt=p.dt, t_end=p.t_end).solve()
    full = create_integrator(start, p.integrator, dt=p.dt, t_end=p.t_end,
                             newton=NewtonOptions(reuse_jacobian=False)).solve()
    assert np.ptp(full.x[:, p.buoy, 0]) > 1.0  # the buoy swings
    assert full.counters.n_factor >= full.counters.newton_iterations  # one factor an iteration
    assert kept.counters.n_factor < 0.25 * kept.counters.newton_iterations
    np.testing.assert_allclose(kept.x, full.x, rtol=0, atol=1e-7)


@needs_numba
def test_a_step_that_kept_factors_fail_is_taken_by_full_newton_in_the_compiled_loop():
    """The bench's single line at dt = 0.25 s: on two steps Newton with kept factors finds no
    decrease within its backtracks (these steps went to the numpy route, 11 numpy tangents).
    The compiled loop takes each once more by full Newton from its predictor: no numpy
    tangent, and full Newton's states over the run, to Newton's tolerance."""
    from cosserat_strings.framework.solvers.newton import NewtonOptions

    p = MooringLine(analysis="dynamic", n_points=40, t_end=30.0, dt=0.25, mass_per_length=28.4, EA=5e7, BA=3e5,
                    surge_amplitude=5.0, surge_period=10.0)
    start = p.static_start(p.build())
    kept = create_integrator(start, p.integrator, dt=p.dt, t_end=p.t_end).solve()
    full = create_integrator(start, p.integrator, dt=p.dt, t_end=p.t_end,
                             newton=NewtonOptions(reuse_jacobian=False)).solve()
    assert kept.counters.n_jev == 0 and full.counters.n_jev == 0  # every step compiled
    assert kept.counters.n_factor < 0.5 * kept.counters.newton_iterations
    # full Newton's trials form the step matrix it factorises next: about one pass an iteration
    # (two before: the trial's residual, then the matrix at the accepted trial)
    c = full.counters
    assert c.n_fev <= 1.1 * (c.n_steps + c.newton_iterations + c.n_backtracks), c
    assert np.ptp(full.x[:, -1, 0]) > 9.0  # the fairlead surged 5 m each way
    np.testing.assert_allclose(kept.x, full.x, rtol=0, atol=1e-7)


@pytest.mark.parametrize("compiled", [False, True])
def test_a_sloped_seabed_pushes_along_its_normal(compiled):
    """A plane seabed rising 0.2 along x and 0.1 along y: its force on each end is along the
    plane's normal, its tangent and damping are the central differences of its force, and the
    compiled kernel gives the numpy route's force, tangent and damping to round-off."""
    model, x, v, a = _line_in_water(None)
    flat = next(ld for ld in model.loads if isinstance(ld, Seabed))
    x[:4, -1] = flat.z + 0.2 * x[:4, 0] + 0.1 * x[:4, 1] + np.array([-0.3, 0.1, -0.2, 0.4])
    slope = Seabed(z=flat.z, stiffness=flat.stiffness, smoothing=0.5, damping=2e4, slope=(0.2, 0.1))
    model = model.with_loads([ld for ld in model.loads if not isinstance(ld, Seabed)] + [slope])
    group = model.groups[0]
    f = slope.forces(group, x, 0.0, v)
    n = np.array([-0.2, -0.1, 1.0]) / np.linalg.norm([-0.2, -0.1, 1.0])
    pushed = np.linalg.norm(f, axis=-1) > 0
    assert pushed.any() and np.allclose(np.cross(f[pushed], n), 0.0, atol=1e-9 * np.abs(f).max())
    K, C = slope.tangents(group, x, 0.0, v), slope.element_damping(group, x, 0.0, v)
    h = 1e-6
    for node in range(1, 5):  # free nodes (a held end, the anchor, rests as its neighbour does)
        for q in range(3):
            dx = np.zeros_like(x)
            dx[node, q] = h
            dK = (slope.forces(group, x + dx, 0.0, v) - slope.forces(group, x - dx, 0.0, v)) / (2 * h)
            dC = -(slope.forces(group, x, 0.0, v + dx) - slope.forces(group, x, 0.0, v - dx)) / (2 * h)
            for e, end in zip(*np.nonzero(group.conn == node)):
                col = end * 3 + q
                rows = [r for r in range(2) if group.conn[e, r] != 0]  # not the held anchor's rows
                for r in rows:
                    np.testing.assert_allclose(K[e, 3 * r:3 * r + 3, col], dK[e, r], rtol=1e-5,
                                               atol=1e-6 * np.abs(K).max())
                    np.testing.assert_allclose(C[e, 3 * r:3 * r + 3, col], dC[e, r], rtol=1e-5,
                                               atol=1e-6 * np.abs(C).max())
    if not compiled:
        return
    if not jit.available():
        pytest.skip("numba is not installed")
    asm = model.assembler(storage="banded")
    varying = [ld for ld in model.loads if not ld.constant_force]
    records = tuple(ld.compiled(group) for ld in varying)
    w, kv, ka = 0.9, 37.0, 410.0
    layout = (1, model.n_free, asm.bandwidth, np.zeros(0, dtype=np.int64))
    f_int, f_ext, Kc = np.zeros(model.n_dofs), asm.constant_external_force(), np.zeros(asm.size + 1)
    add_step_system((x, v, a, 0.0), group.compiled_force(), records, (group.conn, model.eq, layout), (w, kv, ka),
                    (f_int, f_ext), Kc)
    reference = asm.external_force(x, 0.0, v, a)
    np.testing.assert_allclose(f_ext, reference, rtol=0, atol=1e-12 * np.abs(reference).max())
    share = w * (asm.internal_force_and_stiffness(x).stiffness - asm.external_tangent(x, 0.0, v, a)) \
        + kv * asm.external_damping(x, 0.0, v) + ka * asm.external_inertia(x, 0.0)
    np.testing.assert_allclose(Kc[:asm.size], share, rtol=0, atol=1e-12 * np.abs(share).max())


@needs_numba
def test_the_rotating_frames_compiled_record_gives_its_force_and_tangent_in_the_step_system():
    """The centrifugal load through :func:`add_step_system` (the compiled implicit steps' pass)
    against the assembler's numpy route, and its tangent against finite differences."""
    from cosserat_strings.elements import CosseratString
    from cosserat_strings.framework import Fixed, Model, RotatingFrame, chain_connectivity
    from cosserat_strings.materials import Quadratic
    from conftest import fd_derivative

    n = 7
    X = np.zeros((n, 3))
    X[:, 0] = np.linspace(0.0, 1.0, n)
    group = CosseratString(chain_connectivity(n), P=2.0, rho0=0.5, alpha=1.3, material=Quadratic())
    frame = RotatingFrame(2.5, axis=(0.1, -0.3, 1.0), origin=(0.2, 0.1, -0.4))
    model = Model(X, [group], constraints=[Fixed([0])], loads=[frame])
    asm = model.assembler(storage="banded")
    rng = np.random.default_rng(3)
    x = X * 1.1 + 0.05 * rng.normal(size=X.shape)
    zero = np.zeros_like(x)
    w = 0.7
    layout = (1, model.n_free, asm.bandwidth, np.zeros(0, dtype=np.int64))
    f_int, f_ext, K = np.zeros(model.n_dofs), np.zeros(model.n_dofs), np.zeros(asm.size + 1)
    assert add_step_system((x, zero, zero, 0.0), group.compiled_force(), (frame.compiled(group),),
                           (group.conn, model.eq, layout), (w, 0.0, 0.0), (f_int, f_ext), K) == -1
    reference = asm.external_force(x, 0.0)
    np.testing.assert_allclose(f_ext, reference, rtol=0, atol=1e-13 * np.abs(reference).max())

    def f_free(q):
        return asm.external_force(model.expand(q, x.reshape(-1)[model.fixed]), 0.0)[model.free]

    Kext = fd_derivative(f_free, model.free_part(x))
    share = w * (asm.csr(asm.internal_force_and_stiffness(x).stiffness).toarray() - Kext)
    np.testing.assert_allclose(asm.csr(K[:asm.size]).toarray(), share, rtol=1e-6, atol=1e-7)
