"""Compiled routes against their numpy references, and the cyclic banded solve."""
import numpy as np
import pytest
import scipy.sparse

from cosserat_strings.framework import create_integrator
from cosserat_strings.framework.core import jit
from cosserat_strings.framework.core.linalg import CyclicBanded, factorize, factorize_cyclic
from cosserat_strings.framework.solvers import critical_time_step
from cosserat_strings.framework.solvers.composition import (BlanesMoan4, Suzuki4, stability_interval, triple_jump,
                                                           verlet_splitting)
from cosserat_strings.problems import RotatingCircle, RotatingStraight

needs_numba = pytest.mark.skipif(not jit.available(), reason="numba is not installed: the numpy route runs alone")


@needs_numba
@pytest.mark.parametrize("integrator", ["yoshida-4", "suzuki-4", "blanes-moan-4", "yoshida-6"])
@pytest.mark.parametrize("material", ["quadratic", "linear", "slack-linear"])
def test_compiled_composition_matches_the_numpy_route(monkeypatch, integrator, material):
    p = RotatingCircle(n_points=9, alpha=2.0, material=material, stretch0=1.3, spin0=1.0, t_end=2.0,
                       integrator=integrator, record_every=3)
    compiled = p.solve()
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    reference = p.solve()
    np.testing.assert_array_equal(compiled.t, reference.t)
    np.testing.assert_allclose(compiled.x, reference.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(compiled.v, reference.v, rtol=0, atol=1e-11)
    assert compiled.counters.n_fev == reference.counters.n_fev


@needs_numba
def test_compiled_route_handles_supports_point_masses_and_gravity(monkeypatch):
    """A hanging chain with a tip mass: fixed nodes stay put, gravity is a constant load."""
    from cosserat_strings.elements import CosseratString, PointMass
    from cosserat_strings.framework import Fixed, Gravity, Model, chain_connectivity

    n = 12
    X = np.zeros((n, 3))
    X[:, 0] = np.linspace(0.0, 1.0, n)
    chain = CosseratString(chain_connectivity(n), P=50.0, rho0=1.0, alpha=2.0, material="linear")
    model = Model(X, [chain, PointMass([n - 1], m=0.3)], constraints=[Fixed([0])], loads=[Gravity([0, 0, -9.81])])
    dt = 0.5 * critical_time_step(model)
    run = create_integrator(model, "yoshida-4", dt=dt, t_end=0.3, record_every=5)
    compiled = run.solve()
    assert run._fast is not None
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    reference = create_integrator(model, "yoshida-4", dt=dt, t_end=0.3, record_every=5).solve()
    np.testing.assert_allclose(compiled.x, reference.x, atol=1e-12)
    np.testing.assert_array_equal(compiled.x[:, 0], np.broadcast_to(X[0], compiled.x[:, 0].shape))


@needs_numba
@pytest.mark.parametrize("integrator", ["average-acceleration", "hht-alpha", "linear-acceleration"])
@pytest.mark.parametrize("n_points, storage", [(7, "dense"), (90, "cyclic")])
def test_compiled_newmark_matches_the_numpy_route(monkeypatch, integrator, n_points, storage):
    """Implicit steps with modified Newton, compiled, against the numpy Newton: same states
    to Newton's tolerance, same counts (the kept tangent is reused the same way)."""
    p = RotatingCircle(n_points=n_points, alpha=1.5, material="logarithmic", stretch0=1.3, spin0=2.0, t_end=0.3,
                       dt=2e-3, integrator=integrator, record_every=7)
    model = p.build()
    run = create_integrator(model, integrator, dt=p.dt, t_end=p.t_end, record_every=p.record_every)
    compiled = run.solve()
    assert run._fast is not None and run.asm.storage == storage
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    reference = p.solve()
    np.testing.assert_array_equal(compiled.t, reference.t)
    np.testing.assert_allclose(compiled.x, reference.x, rtol=0, atol=1e-10)
    np.testing.assert_allclose(compiled.v, reference.v, rtol=0, atol=1e-8)
    assert compiled.counters == reference.counters


@needs_numba
def test_compiled_newmark_hands_hard_steps_to_the_numpy_route(monkeypatch):
    """A chain swinging down from the horizontal under gravity: large rotations make the
    kept tangent stale, and the compiled run hands those steps back for a fresh one."""
    from cosserat_strings.framework import Fixed, Gravity, Model, chain_connectivity
    from cosserat_strings.elements import CosseratString

    n = 10
    X = np.zeros((n, 2))
    X[:, 0] = np.linspace(0.0, 1.0, n)
    chain = CosseratString(chain_connectivity(n), P=200.0, rho0=1.0, alpha=1.0, material="quadratic")
    model = Model(X, [chain], constraints=[Fixed([0])], loads=[Gravity([0.0, -9.81])])
    run = create_integrator(model, "average-acceleration", dt=2e-3, t_end=0.6, record_every=10)
    compiled = run.solve()
    assert run._fast is not None and compiled.counters.n_factor > 1  # fresh tangents were formed
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    reference = create_integrator(model, "average-acceleration", dt=2e-3, t_end=0.6, record_every=10).solve()
    np.testing.assert_allclose(compiled.x, reference.x, rtol=0, atol=1e-8)
    assert compiled.x[-1, -1, 1] < -0.5  # it did swing down


@needs_numba
@pytest.mark.parametrize("storage", ["dense", "banded", "cyclic"])
def test_compiled_assembly_of_force_and_tangent_matches_the_numpy_route(monkeypatch, storage, rng):
    """The one-pass compiled assembly against element matrices scattered by numpy, with
    constrained dofs (a fixed node) and a point mass that carries no stiffness."""
    from cosserat_strings.elements import PointMass
    from cosserat_strings.framework import Assembler, Fixed, Model

    base = RotatingCircle(n_points=70, alpha=1.5, material="logarithmic").build()
    model = Model(base.X, [*base.groups, PointMass([3], m=0.2)], constraints=[Fixed([5, 30])])
    x = base.x0 * 1.02 + 1e-3 * rng.normal(size=base.x0.shape)
    asm = Assembler(model, storage)
    f, K, scale = asm.internal_force_and_stiffness(x)
    f, K = f.copy(), asm.csr(K.copy()).toarray()
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    ref = Assembler(model, storage)
    f_ref, K_ref, scale_ref = ref.internal_force_and_stiffness(x)
    np.testing.assert_allclose(f, f_ref, rtol=1e-14, atol=1e-14 * np.abs(f_ref).max())
    np.testing.assert_allclose(K, ref.csr(K_ref).toarray(), rtol=1e-14, atol=1e-14 * np.abs(K).max())
    assert scale == scale_ref


@needs_numba
def test_compiled_assembly_names_the_element_whose_director_vanished():
    from cosserat_strings.framework.core.errors import DomainError

    model = RotatingStraight(n_points=30).build()
    x = model.X.copy()
    x[8] = x[7]
    with pytest.raises(DomainError) as info:
        model.assembler().internal_force_and_stiffness(x)
    assert info.value.element == 7


@needs_numba
@pytest.mark.parametrize("w", [1, 2, 10, 24])
def test_compiled_band_cholesky_matches_lapack(w, rng):
    import scipy.linalg.lapack as lapack
    from cosserat_strings.framework.core.linalg import BandedMatrix, band_cholesky_factor

    n = 400
    off = [rng.normal(size=n - k) for k in range(1, w + 1)]
    A = 4 * (2 * w + 1) * np.eye(n) + sum(np.diag(d, k) + np.diag(d, -k) for k, d in enumerate(off, 1))
    ab = np.zeros((2 * w + 1, n))
    for k in range(-w, w + 1):
        ab[w - k, max(k, 0): n + min(k, 0)] = np.diag(A, k)
    before = ab.copy()
    cb, inv = np.empty((w + 1, n)), np.empty(n)
    first, lo, hi = band_cholesky_factor(ab, w, cb, inv, np.zeros((n, 0)))
    assert first == -1 and np.array_equal(ab, before)  # the matrix is left as it was
    ref, info = lapack.dpbtrf(ab[w:], lower=1)
    assert info == 0
    np.testing.assert_allclose(cb, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(inv, 1 / ref[0], rtol=1e-14)
    assert (lo, hi) == pytest.approx((np.min(ref[0] ** 2), np.max(ref[0] ** 2)), rel=1e-12)
    f = factorize(BandedMatrix(ab, w, symmetric=True))
    for columns in (1, 2, 3):  # three columns of a tridiagonal band take their own loop
        b = rng.normal(size=(n, columns))
        np.testing.assert_allclose(A @ f.solve(b), b, atol=1e-10)
    not_definite = ab.copy()
    not_definite[w, 17] = -1.0
    assert band_cholesky_factor(not_definite, w, cb, inv, np.zeros((n, 0)))[0] == 17


@needs_numba
@pytest.mark.parametrize("columns", [None, 1, 3])
def test_factorize_solve_substitutes_forward_while_it_factorises(columns, rng):
    """The Newton step's factor-and-solve against the dense solve, for a band given whole
    and by its lower half alone (the rows above hold garbage, never read), and the factor
    it returns solving a second right-hand side; a band that is not definite falls back
    to LU with the same answer."""
    from cosserat_strings.framework.core.linalg import BandedMatrix, factorize_solve

    n, w = 300, 5
    off = [rng.normal(size=n - k) for k in range(1, w + 1)]
    A = 4 * (2 * w + 1) * np.eye(n) + sum(np.diag(d, k) + np.diag(d, -k) for k, d in enumerate(off, 1))
    ab = np.zeros((2 * w + 1, n))
    for k in range(-w, w + 1):
        ab[w - k, max(k, 0): n + min(k, 0)] = np.diag(A, k)
    shape = (n,) if columns is None else (n, columns)
    b, b2 = rng.normal(size=shape), rng.normal(size=shape)
    garbage = ab.copy()
    garbage[:w] = np.nan
    for M in (BandedMatrix(ab, w, symmetric=True), BandedMatrix(garbage, w, symmetric=True, lower=True)):
        fac, y = factorize_solve(M, b)
        assert fac.kind == "banded-cholesky" and y.shape == b.shape
        np.testing.assert_allclose(y, np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fac.solve(b2), np.linalg.solve(A, b2), rtol=1e-12, atol=1e-12)
    indefinite = A.copy()
    indefinite[17, 17] = -3.0
    lower = ab.copy()
    lower[w, 17] = -3.0
    lower[:w] = np.nan
    fac, y = factorize_solve(BandedMatrix(lower, w, symmetric=True, lower=True), b)
    assert fac.kind == "banded-lu"
    np.testing.assert_allclose(y, np.linalg.solve(indefinite, b), rtol=1e-10, atol=1e-10)


def test_triple_jump_weights_and_stability():
    w = triple_jump(4)
    assert sum(w) == pytest.approx(1.0, abs=1e-15) and sum(x**3 for x in w) == pytest.approx(0.0, abs=1e-14)
    assert stability_interval((1.0,)) == pytest.approx(2.0, abs=1e-9)  # velocity Verlet: omega dt < 2
    assert stability_interval(w) == pytest.approx(1.5734, abs=1e-3)  # Yoshida's triple jump
    kicks, drifts = verlet_splitting(w)  # the same composition written as kicks and drifts
    assert stability_interval(kicks=kicks, drifts=drifts) == stability_interval(w)
    assert kicks == pytest.approx((w[0] / 2, (w[0] + w[1]) / 2, (w[1] + w[2]) / 2, w[2] / 2), abs=1e-15)


def _oscillator_phase_error(cls, z):
    """The step's rotation angle on x'' = -x at omega dt = z, minus the exact z."""
    T = np.eye(2)
    for b, a in zip(cls.kicks[:-1], cls.drifts):
        T = np.array([[1.0, a * z], [0.0, 1.0]]) @ np.array([[1.0, 0.0], [-b * z, 1.0]]) @ T
    T = np.array([[1.0, 0.0], [-cls.kicks[-1] * z, 1.0]]) @ T
    return np.arccos(np.trace(T) / 2) - z


def test_blanes_moan_splitting_is_fourth_order_with_a_small_error_constant():
    """On the harmonic oscillator (a hand-checkable map): the phase error falls by 2^5 per
    halving of the step (a fourth-order global error), and per force evaluation it is far
    below Suzuki's, the property the splitting was optimised for."""
    e = [_oscillator_phase_error(BlanesMoan4, z) for z in (0.4, 0.2)]
    assert np.log2(e[0] / e[1]) == pytest.approx(5.0, abs=0.05)
    z = 0.3  # the same work per unit time: 6 and 5 evaluations a step
    assert abs(_oscillator_phase_error(BlanesMoan4, 6 * z)) * 20 < abs(_oscillator_phase_error(Suzuki4, 5 * z))
    assert BlanesMoan4.stages == 6 and stability_interval(kicks=BlanesMoan4.kicks, drifts=BlanesMoan4.drifts) > 3.1


@pytest.mark.parametrize("alpha", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("n_points", [8, 50, 400])
def test_cyclic_banded_solves_ring_matrices(alpha, n_points, rng):
    p = RotatingCircle(n_points=n_points, alpha=alpha)
    model = p.build()
    asm = model.assembler()
    x = model.x0 * 1.05 + 1e-2 * p.length / n_points * rng.normal(size=model.x0.shape)  # every chord stretched
    A = asm.csr(400.0 * asm.mass() + asm.internal_force_and_stiffness(x).stiffness)
    b = rng.normal(size=A.shape[0])
    f = factorize_cyclic(A, symmetric=None)
    assert isinstance(f, CyclicBanded) and f.kind == "cyclic-banded-cholesky"
    np.testing.assert_allclose(A @ f.solve(b), b, atol=1e-10 * np.abs(b).max())
    if n_points > 100:  # the generic sparse factorisation takes the cyclic route for rings
        assert factorize(A).kind == "cyclic-banded-cholesky"


@needs_numba
@pytest.mark.parametrize("n_points", [8, 22, 60])
def test_dense_cyclic_factor_in_one_compiled_call_matches_the_general_route(n_points, rng):
    """A small ring's dense scalar mass is factorised as band plus corners in one compiled call;
    the same matrix given sparse takes the general route (numpy), the reference: the same
    band, corner columns and solve. A matrix without the pattern falls back as before."""
    p = RotatingCircle(n_points=n_points, alpha=2.0)
    asm = p.build().assembler()
    Ms = asm.csr(asm.mass()).toarray()[::3, ::3]
    b = rng.normal(size=(n_points, 3))
    fast, general = factorize_cyclic(Ms, symmetric=True), factorize_cyclic(scipy.sparse.csr_matrix(Ms), symmetric=True)
    assert fast.kind == general.kind == "cyclic-banded-cholesky"
    np.testing.assert_array_equal(fast.cols, general.cols)
    np.testing.assert_allclose(fast.band.cholesky_band, general.band.cholesky_band, rtol=1e-15, atol=0)
    np.testing.assert_allclose(fast.solve(b), np.linalg.solve(Ms, b), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(fast.solve(b), general.solve(b), rtol=1e-13, atol=1e-14)
    full = Ms + 0.1 * np.ones_like(Ms)  # no band structure: both routes decide alike
    kind = factorize_cyclic(scipy.sparse.csr_matrix(full), symmetric=True).kind
    assert factorize_cyclic(full, symmetric=True).kind == kind == ("dense-lu" if n_points > 8 else "cyclic-banded-cholesky")


def test_cyclic_banded_is_not_taken_without_band_structure(rng):
    A = scipy.sparse.random(300, 300, density=0.05, random_state=1) + 300 * scipy.sparse.identity(300)
    assert factorize_cyclic(A, fallback=False) is None
    assert factorize(scipy.sparse.csr_matrix(A)).kind == "sparse-lu"
    chain = RotatingStraight(n_points=120).build()
    asm = chain.assembler("sparse")
    K = asm.csr(asm.internal_force_and_stiffness(chain.X * 1.01).stiffness)
    f = factorize_cyclic(K, symmetric=None)
    assert f.cols.size == 0  # an open chain has no corners


@needs_numba
@pytest.mark.parametrize("material", ["quadratic", "linear", "logarithmic", "slack-quadratic", "slack-linear"])
def test_compiled_energy_of_many_states_matches_numpy(material, rng):
    """The strain energy of a batch of states (the recorded states of a run) is compiled; the
    numpy body, taken one state at a time, is the reference. Slack laws see stretches on both
    sides of 1; a vanished director names its element."""
    from cosserat_strings.framework.core.errors import DomainError

    p = RotatingStraight(n_points=30, material=material)
    g = p.build().groups[0]
    X = p.build().X
    xb = X * rng.uniform(0.9, 1.2, size=(12, 1, 1)) + 1e-3 * rng.normal(size=(12,) + X.shape)
    batch = g.energy(xb)
    one_by_one = np.stack([g.energy(x) for x in xb])
    assert batch.shape == (12, g.n_elems)
    # near a = 1 the closed forms cancel terms of size D P: that is their round-off
    np.testing.assert_allclose(batch, one_by_one, rtol=1e-13, atol=1e-15 * float(np.max(g.D * g.P)))
    if material.startswith("slack"):
        assert np.any(one_by_one == 0.0) and np.any(one_by_one > 0.0)
    xb[5, 8] = xb[5, 7]
    with pytest.raises(DomainError) as info:
        g.energy(xb)
    assert info.value.element == 7


@needs_numba
@pytest.mark.parametrize("material", ["quadratic", "linear", "logarithmic", "slack-quadratic"])
def test_compiled_tangent_kernel_matches_numpy(monkeypatch, material, rng):
    """Large groups take the compiled force and tangent; the numpy body is the reference."""
    from cosserat_strings.framework.core.errors import DomainError

    p = RotatingStraight(n_points=400, material=material)
    model = p.build()
    g = model.groups[0]
    x = model.X * 1.02 + 1e-4 * rng.normal(size=model.X.shape)
    buffers = (np.empty((g.n_elems, 2, 3)), np.empty((g.n_elems, 6, 6)))
    f, K = (a.copy() for a in g.force_and_stiffness(x, out=buffers))
    monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    f_ref, K_ref = g.force_and_stiffness(x, out=buffers)
    np.testing.assert_allclose(f, f_ref, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(K, K_ref, rtol=1e-12, atol=1e-12)
    monkeypatch.delenv("COSSERAT_NO_JIT")
    x[7] = x[8]  # a vanished director
    with pytest.raises(DomainError) as info:
        g.force_and_stiffness(x, out=buffers)
    assert info.value.element == 7


@pytest.mark.parametrize("no_jit", [False, True])
def test_a_vanished_director_is_named_by_both_routes(monkeypatch, no_jit):
    """The compiled assembled force checks the domain as the numpy one does (eqn 1c)."""
    from cosserat_strings.framework import Model
    from cosserat_strings.framework.core.errors import DomainError, SolverError

    if no_jit:
        monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    model = RotatingCircle(n_points=8, alpha=2.0).build()
    x0 = model.x0.copy()
    x0[3] = x0[2]  # element 2 has no length
    with pytest.raises(DomainError) as info:
        model.assembler().internal_force(x0)
    assert info.value.element == 2
    broken = Model(model.X, model.groups, x0=x0, v0=model.v0, xi=model.xi)
    with pytest.raises(SolverError) as info:
        create_integrator(broken, "yoshida-4", dt=1e-3, t_end=0.01).solve()
    assert info.value.element == 2  # refused when the integrator is built (its critical step)


def test_recycled_arrays_are_never_handed_out_while_held():
    from cosserat_strings.framework.core.linalg import Recycled

    pool = Recycled(keep=2, min_bytes=0)
    a = pool.empty((3, 4))
    a[:] = 1.0
    b = pool.empty((3, 4))
    assert not np.shares_memory(a, b)  # a is still held
    view = a[1]
    del a
    c = pool.empty((3, 4))
    assert not np.shares_memory(c, view)  # a view keeps its array in use
    del view, b
    d = pool.empty((3, 4))
    assert d.shape == (3, 4) and len(pool._arrays) <= 2
    e = pool.empty((2, 6))  # same size, other shape: a fresh view of an idle array
    assert e.shape == (2, 6) and not np.shares_memory(d, e)


@needs_numba
def test_a_band_matrix_by_its_nonzero_entries_multiplies_as_the_dense_one():
    from cosserat_strings.framework.solvers.compiled import matvec
    from cosserat_strings.framework.solvers.implicit import band_entries

    rng = np.random.default_rng(3)
    n, u = 17, 4
    A = np.where(rng.random((n, n)) < 0.5, rng.normal(size=(n, n)), 0.0)
    A[np.abs(np.subtract.outer(np.arange(n), np.arange(n))) > u] = 0.0
    ab = np.zeros((2 * u + 1, n))
    for i, j in zip(*np.nonzero(A)):
        ab[u + i - j, j] = A[i, j]
    form = band_entries(ab)
    assert form[4].size == np.count_nonzero(A) - np.count_nonzero(np.diag(A))  # the nonzeros alone
    x, y = rng.normal(size=n), np.empty(n)
    matvec(form, x, y)
    np.testing.assert_allclose(y, A @ x, rtol=0, atol=1e-13)
