"""The three matrix storages (dense, banded, sparse) give the same matrices and answers."""
import numpy as np
import pytest

from cosserat_strings.framework import Assembler, AverageAcceleration, StaticSolver
from cosserat_strings.problems import RotatingCircle, RotatingStraight

STORAGES = ["dense", "banded", "sparse"]


def test_automatic_choice():
    assert Assembler(RotatingStraight(n_points=10).build()).storage == "dense"
    assert Assembler(RotatingStraight(n_points=100).build()).storage == "banded"
    assert Assembler(RotatingCircle(n_points=100).build()).storage == "sparse"  # the ring wraps around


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
def test_same_dynamic_answer(storage):
    p = RotatingCircle(n_points=70, t_end=0.01, dt=1e-3)
    model = p.build()
    ref = AverageAcceleration(model, dt=p.dt, t_end=p.t_end, storage="dense").solve()
    run = AverageAcceleration(model, dt=p.dt, t_end=p.t_end, storage=storage).solve()
    np.testing.assert_allclose(run.x, ref.x, rtol=1e-12, atol=1e-14)
