"""Rotating straight string (Appendix C): generic static solve vs closed forms, the
paper's algebraic system solved independently, and the exact solution."""
import math

import attrs
import numpy as np
import pytest
from scipy.optimize import brentq

from cosserat_strings import materials
from conftest import observed_order
from cosserat_strings.problems import RotatingStraight
from cosserat_strings.problems.rotating_straight import exact_by_quadrature, exact_by_shooting


@pytest.mark.parametrize("gamma, tol", [(0.1, 1e-10), (1.0, 1e-10), (10.0, 1e-10), (25.0, 1e-9)])
def test_two_exact_routes_agree(gamma, tol):
    s = np.linspace(0.0, 1.0, 21)
    a0s, rs, as_ = exact_by_shooting(gamma, materials.Quadratic(), s)
    a0q, rq, aq = exact_by_quadrature(gamma, s)
    assert a0s == pytest.approx(a0q, rel=tol)
    np.testing.assert_allclose(rs, rq, rtol=tol, atol=1e-12)
    np.testing.assert_allclose(as_, aq, rtol=tol)
    assert aq[-1] == pytest.approx(1.0, abs=1e-12)  # free end carries no tension


def test_small_gamma_limit():
    """Linearised: u(L) = gamma^2 L / 3 and T(0) = P gamma^2 / 2 as gamma -> 0."""
    gamma = 1e-3
    a0, r, _ = exact_by_quadrature(gamma, [1.0])
    assert (r[0] - 1.0) / gamma**2 == pytest.approx(1 / 3, rel=1e-5)
    assert 0.5 * (a0**2 - 1) / gamma**2 == pytest.approx(0.5, rel=1e-5)


@pytest.mark.parametrize("gamma", [0.1, 1.0, 10.0])
@pytest.mark.parametrize("alpha", [0.0, 1.0, 2.0])
def test_one_point_matches_closed_forms_45cd(gamma, alpha):
    p = RotatingStraight(n_points=1, gamma=gamma, alpha=alpha)
    s = p.summary(p.solve())
    c = (3 + alpha) * gamma**2 / 12
    a1 = c + math.sqrt(c * c + 1)  # (45c)
    assert s["tip_displacement"] == pytest.approx(a1 - 1.0, rel=1e-12)
    assert s["root_tension"] == pytest.approx(0.5 * gamma**2 * a1, rel=1e-12)  # (45d)
    assert s["tension"][-1] == pytest.approx(0.0, abs=1e-9 * s["root_tension"])  # (45e)


def paper_algebraic_solve(N, gamma, alpha, L=1.0):
    """The paper's own procedure (text after 45e): guess a_1, march (39b), (41a, b), and
    iterate a_1 until the free-end condition (43b) holds. Independent of the assembler."""
    c = (3 - alpha) * gamma**2 / (12 * N**2)

    def march(a1):
        r = [0.0, L / N * a1]
        a = [a1]
        for I in range(2, N + 1):  # paper's I = 2..N; r[I-1] is r_I
            b = a[-1] ** 2 - gamma**2 / (6 * L * N) * ((3 - alpha) * r[I - 2] + (9 + alpha) * r[I - 1])
            if c * c + b < 0:
                return None, None
            a.append(-c + math.sqrt(c * c + b))
            r.append(r[-1] + L / N * a[-1])
        return np.array(a), np.array(r)

    def end_condition(a1):  # (43b)
        a, r = march(a1)
        if a is None or np.any(a <= 0):
            return -1.0
        aN = a[-1]
        return aN**2 - 2 * (3 + alpha) * gamma**2 / (12 * N**2) * aN - (1 + gamma**2 / (N * L) * r[-2])

    lo, hi = 1.0, 2.0
    while end_condition(hi) < 0:
        lo, hi = hi, 2 * hi
    a1 = brentq(end_condition, lo, hi, xtol=1e-15, rtol=1e-15)
    a, r = march(a1)
    n11 = 0.5 * (a[0] ** 2 - 1) + gamma**2 / (12 * L * N) * (3 - alpha) * r[1]  # NOTES root force
    return r, n11


@pytest.mark.parametrize("gamma", [0.1, 1.0, 10.0])
@pytest.mark.parametrize("alpha", [0.0, 1.0])
@pytest.mark.parametrize("N", [2, 5, 17, 40])
def test_generic_solve_matches_the_papers_algebraic_system(N, gamma, alpha):
    p = RotatingStraight(n_points=N, gamma=gamma, alpha=alpha)
    res = p.solve()
    s = p.summary(res)
    r, n11 = paper_algebraic_solve(N, gamma, alpha)
    np.testing.assert_allclose(res.x[:, 0], r, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res.x[:, 1:], 0.0, atol=1e-12)
    assert s["root_tension"] == pytest.approx(n11, rel=1e-9)


@pytest.mark.parametrize("alpha", [0.0, 1.0, 2.0])
def test_converges_to_exact_at_second_order(alpha):
    gamma, Ns = 1.0, [4, 8, 16, 32]
    ex = RotatingStraight(gamma=gamma).exact()
    e_tip, e_root = [], []
    for N in Ns:
        p = RotatingStraight(n_points=N, gamma=gamma, alpha=alpha)
        err = p.errors(p.summary(p.solve()), ex)
        e_tip.append(err["tip_displacement"])
        e_root.append(err["root_tension"])
    assert -observed_order(Ns, e_tip) == pytest.approx(2.0, abs=0.1)
    assert -observed_order(Ns, e_root) == pytest.approx(2.0, abs=0.1)


def test_large_gamma_converges():
    ex = RotatingStraight(gamma=10.0).exact()
    errs = [RotatingStraight(n_points=N).errors(RotatingStraight(n_points=N).summary(
        RotatingStraight(n_points=N).solve()), ex)["root_tension"] for N in (5, 10, 20, 40)]
    assert all(b < a for a, b in zip(errs, errs[1:]))
    assert errs[-1] < 2e-4


def test_newton_converges_quadratically():
    p = RotatingStraight(n_points=20, gamma=1.0, load_steps=1)
    res = p.solve().newton_results[-1]
    norms = np.array(res.residual_norms)
    assert res.converged and res.iterations <= 8
    # the last ratios log(r_k+1 / r_k) / log(r_k / r_k-1) before round-off approach 2
    r = norms[norms > 1e-11 * norms[0]]  # above the round-off floor
    rates = np.log(r[2:] / r[1:-1]) / np.log(r[1:-1] / r[:-2])
    assert rates[-1] > 1.8


@pytest.mark.parametrize("dim", [2, 3])
def test_planar_model_gives_the_same_answer(dim):
    p = RotatingStraight(n_points=6, gamma=3.0, dim=dim)
    s3 = RotatingStraight(n_points=6, gamma=3.0).summary(RotatingStraight(n_points=6, gamma=3.0).solve())
    s = p.summary(p.solve())
    assert s["tip_displacement"] == pytest.approx(s3["tip_displacement"], rel=1e-11)


def test_linear_law_against_its_closed_form():
    """For g* = a - 1 the BVP is a'' = -gamma^2 a: a = cos(gamma s)/cos(gamma), r = sin(gamma s)/(gamma cos gamma)."""
    gamma = 1.0
    ex = RotatingStraight(gamma=gamma, material="linear").exact()
    assert ex["tip_displacement"] == pytest.approx(math.tan(gamma) / gamma - 1.0, rel=1e-11)
    assert ex["root_tension"] == pytest.approx(1.0 / math.cos(gamma) - 1.0, rel=1e-11)
    errs = []
    for N in (8, 16, 32):
        p = RotatingStraight(n_points=N, gamma=gamma, material="linear")
        errs.append(p.errors(p.summary(p.solve()), ex)["tip_displacement"])
    assert -observed_order([8, 16, 32], errs) == pytest.approx(2.0, abs=0.15)


def test_too_soft_a_law_has_no_steady_state():
    from cosserat_strings.framework.core.errors import SolverError

    with pytest.raises(SolverError, match="no steady state"):
        RotatingStraight(gamma=1.0, material="logarithmic").exact()
    with pytest.raises(SolverError):
        RotatingStraight(n_points=4, gamma=1.0, material="logarithmic").solve()


def test_energy_and_momentum_of_the_steady_spin():
    p = RotatingStraight(n_points=4, gamma=2.0)
    res = p.solve()
    omega = p.omega
    M = res.model.groups[0].mass()
    x = res.x
    xe = x[res.model.groups[0].conn].reshape(4, -1)
    ke = 0.5 * omega**2 * np.einsum("ei,eij,ej->", xe, M, xe)  # velocities omega e3 x r, all in-plane
    assert res.kinetic_energy == pytest.approx(ke, rel=1e-12)
    assert res.angular_momentum[2] == pytest.approx(2 * ke / omega, rel=1e-12)
    assert attrs.evolve(p, gamma=0.0).solve().strain_energy == 0.0
