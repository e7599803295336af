"""The three matrix storages (dense, banded, sparse) give the same matrices and answers."""
import numpy as np
import pytest

from cosserat_strings.elements import CosseratString
from cosserat_strings.framework import Assembler, AverageAcceleration, Fixed, Model, StaticSolver, chain_connectivity
from cosserat_strings.problems import RotatingCircle, RotatingStraight

STORAGES = ["dense", "banded", "sparse"]


def test_automatic_choice():
    assert Assembler(RotatingStraight(n_points=10).build()).storage == "dense"
    assert Assembler(RotatingStraight(n_points=100).build()).storage == "banded"
    assert Assembler(RotatingCircle(n_points=100).build()).storage == "cyclic"  # the ring wraps around


@pytest.mark.parametrize("storage", STORAGES)
def test_same_matrices(storage, rng):
    model = RotatingStraight(n_points=30).build()
    ref, asm = Assembler(model, "dense"), Assembler(model, storage)
    x = model.X * 1.2 + 0.01 * rng.normal(size=model.X.shape)
    for a in (ref, asm):
        a.K = a.internal_force_and_stiffness(x)[1]
    np.testing.assert_allclose(asm.csr(asm.K).toarray(), ref.csr(ref.K).toarray(), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(asm.csr(asm.mass()).toarray(), ref.csr(ref.mass()).toarray(), rtol=1e-14)
    np.testing.assert_allclose(asm.csr(asm.external_tangent(x, 0.0)).toarray(),
                               ref.csr(ref.external_tangent(x, 0.0)).toarray(), rtol=1e-14)
    assert asm.as_matrix(asm.K).shape == (model.n_free, model.n_free)


@pytest.mark.parametrize("storage", STORAGES)
def test_same_static_answer(storage):
    p = RotatingStraight(n_points=80, gamma=3.0)
    model = p.build()
    x_ref = StaticSolver(model, load_steps=5, storage="dense").solve().x
    x = StaticSolver(model, load_steps=5, storage=storage).solve().x
    np.testing.assert_allclose(x, x_ref, rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("storage", STORAGES)
def test_same_ring_matrices_and_solves(storage, rng):
    """A closed ring in every storage, and in band storage with corners ("cyclic")."""
    from cosserat_strings.framework.core.linalg import factorize

    model = RotatingCircle(n_points=80, alpha=2.0).build()
    ref, asm = Assembler(model, "dense"), Assembler(model, "cyclic")
    x = model.x0 * 1.03 + 1e-4 * rng.normal(size=model.x0.shape)
    K = asm.internal_force_and_stiffness(x).stiffness.copy()
    K_ref = ref.internal_force_and_stiffness(x).stiffness.copy()
    np.testing.assert_allclose(asm.csr(K).toarray(), ref.csr(K_ref).toarray(), rtol=1e-14, atol=1e-14)
    A = asm.as_matrix(1e3 * asm.mass() + K)
    b = rng.normal(size=model.n_free)
    np.testing.assert_allclose(A @ b, ref.csr(1e3 * ref.mass() + K_ref) @ b, rtol=1e-13)
    f = factorize(A)
    assert f.kind == "cyclic-banded-cholesky"
    np.testing.assert_allclose(ref.csr(1e3 * ref.mass() + K_ref) @ f.solve(b), b, atol=1e-10)


@pytest.mark.parametrize("storage", [*STORAGES, "cyclic"])
def test_same_dynamic_answer(storage):
    p = RotatingCircle(n_points=70, t_end=0.01, dt=1e-3)
    model = p.build()
    ref = AverageAcceleration(model, dt=p.dt, t_end=p.t_end, storage="dense").solve()
    run = AverageAcceleration(model, dt=p.dt, t_end=p.t_end, storage=storage).solve()
    np.testing.assert_allclose(run.x, ref.x, rtol=1e-12, atol=1e-14)


def test_the_lower_half_of_a_symmetric_band_gives_the_whole_tangent():
    """``internal_force_and_stiffness(x, lower=True)`` forms only the diagonal and the rows
    below it in band storage; as a matrix it is the whole tangent (the rows above, filled
    with garbage here, are never read but rebuilt when needed), and a Newton step through
    it is the dense solve of the whole tangent."""
    from cosserat_strings.framework.core.linalg import factorize_solve

    n = 120
    X = np.zeros((n + 1, 3))
    X[:, 0] = np.linspace(0.0, 1.0, n + 1)
    group = CosseratString(chain_connectivity(n + 1), P=1.0, rho0=1.0, alpha=1.0, material="quadratic")
    model = Model(X, [group], constraints=[Fixed([0])])
    asm = model.assembler()
    assert asm.storage == "banded"
    s = np.linspace(0.0, 1.0, n + 1)
    x = 1.1 * X + 0.01 * np.stack([np.zeros_like(s), np.sin(3 * s), np.cos(2 * s)], axis=1)
    whole = asm.csr(asm.internal_force_and_stiffness(x).stiffness.copy()).toarray()
    K = asm.internal_force_and_stiffness(x, lower=True).stiffness
    K[:asm.bandwidth * model.n_free] = np.nan
    A = asm.as_matrix(K, lower=True)
    r = np.sin(np.arange(model.n_free))
    _, y = factorize_solve(A, r)
    np.testing.assert_allclose(y, np.linalg.solve(whole, r), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(A.toarray(), whole)  # the upper half rebuilt from the lower
