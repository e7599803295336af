"""Element kernels: tangents by finite differences, hand-built states, objectivity."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cosserat_strings import materials
from conftest import fd_derivative, random_rotation
from cosserat_strings.elements import CosseratString, PointMass
from cosserat_strings.framework import chain_connectivity, registry
from cosserat_strings.framework.core.errors import DomainError, InputError

LAWS = [materials.Quadratic(), materials.Linear(), materials.Logarithmic(),
        materials.from_callable(lambda a: np.sinh(a - 1.0))]


def string(n_nodes, dim=3, law=materials.Quadratic(), alpha=1.0, closed=False, P=2.5, rho0=0.7):
    X = np.zeros((n_nodes, dim))
    X[:, 0] = np.linspace(0.0, 1.0, n_nodes)
    g = CosseratString(chain_connectivity(n_nodes, closed), P=P, rho0=rho0, alpha=alpha, material=law,
                       D=1.0 / (n_nodes - 1))
    g.setup(X)
    return g, X


@pytest.mark.parametrize("law", LAWS, ids=lambda m: type(m).__name__)
@pytest.mark.parametrize("dim", [2, 3])
def test_string_tangent_matches_finite_differences(law, dim, rng):
    g, X = string(4, dim, law)
    x = X + 0.05 * rng.normal(size=X.shape)
    K = g.stiffness(x)
    for e in range(g.n_elems):
        nodes = g.conn[e]

        def f_e(xe):
            y = x.copy()
            y[nodes] = xe.reshape(2, dim)
            return g.internal_force(y)[e]

        np.testing.assert_allclose(K[e], fd_derivative(f_e, x[nodes].ravel()), rtol=1e-6, atol=1e-7)


def test_force_is_energy_gradient(rng):
    g, X = string(5)
    x = X * 1.3 + 0.05 * rng.normal(size=X.shape)
    grad = fd_derivative(lambda y: g.energy(y.reshape(X.shape)).sum(), x.ravel()).reshape(X.shape)
    f = np.zeros_like(x)
    np.add.at(f, g.conn, g.internal_force(x))
    np.testing.assert_allclose(f, grad, rtol=1e-6, atol=1e-8)


def test_uniform_stretch_hand_built():
    """A uniformly stretched chain: zero interior force, -/+ P g*(a) at the ends (eqn 24)."""
    g, X = string(6, P=3.0)
    a = 1.4
    f = np.zeros_like(X)
    np.add.at(f, g.conn, g.internal_force(a * X))
    T = 3.0 * (a**2 - 1) / 2
    np.testing.assert_allclose(f[1:-1], 0.0, atol=1e-12)
    np.testing.assert_allclose(f[0], [-T, 0, 0], rtol=1e-14)
    np.testing.assert_allclose(f[-1], [T, 0, 0], rtol=1e-14)
    np.testing.assert_allclose(g.stretch(a * X), a, rtol=1e-14)


@pytest.mark.parametrize("alpha", [0.0, 1.0, 2.0, 3.0, 0.37])
def test_mass_eigenvalues(alpha):
    """Each element mass has eigenvalues m/2 (translation) and m alpha/6 (director), NOTES."""
    g, _ = string(3, dim=3, alpha=alpha, rho0=0.7)
    m = 0.7 * 0.5
    ev = np.sort(np.linalg.eigvalsh(g.mass()[0]))
    expected = np.sort([m / 2] * 3 + [m * alpha / 6] * 3)
    np.testing.assert_allclose(ev, expected, atol=1e-14)


def test_lumped_mass_at_alpha_3():
    g, _ = string(3, alpha=3.0)
    M = g.mass()[0]
    np.testing.assert_allclose(M - np.diag(np.diag(M)), 0.0, atol=1e-15)


def test_kinetic_energy_matches_eqn_10(rng):
    """1/2 v^T M v equals 1/2 m (vbar.vbar + y11 w.w) with y11 = alpha/12 (eqn 10)."""
    alpha = 1.7
    g, X = string(5, alpha=alpha)
    v = rng.normal(size=X.shape)
    ve = v[g.conn].reshape(g.n_elems, -1)
    ke_matrix = 0.5 * np.einsum("ei,eij,ej->", ve, g.mass(), ve)
    vbar = 0.5 * (v[g.conn[:, 0]] + v[g.conn[:, 1]])
    w = v[g.conn[:, 1]] - v[g.conn[:, 0]]
    ke_eqn10 = 0.5 * np.sum(g.m * (np.sum(vbar**2, 1) + alpha / 12 * np.sum(w**2, 1)))
    assert ke_matrix == pytest.approx(ke_eqn10, rel=1e-13)


def test_distributed_load_halves():
    g, X = string(3)
    f = g.distributed_load(np.array([0.0, 0.0, -2.0]))
    np.testing.assert_allclose(f[..., 2], -2.0 * 0.5 / 2)


def test_vanishing_director_names_the_element():
    g, X = string(4)
    x = X.copy()
    x[2] = x[1]
    with pytest.raises(DomainError) as info:
        g.internal_force(x)
    assert info.value.element == 1


@pytest.mark.parametrize("kwargs, param", [
    (dict(P=-1.0), "P"), (dict(rho0=0.0), "rho0"), (dict(alpha=-0.5), "alpha"),
    (dict(P=np.nan), "P"), (dict(material="steel"), "material"), (dict(material=3.0), "material"),
])
def test_bad_parameters_are_refused(kwargs, param):
    base = dict(P=1.0, rho0=1.0, alpha=1.0, material=materials.Quadratic())
    base.update(kwargs)
    with pytest.raises(InputError) as info:
        CosseratString(chain_connectivity(3), **base)
    assert info.value.param == param


def test_material_by_registered_name():
    g = CosseratString(chain_connectivity(3), P=1.0, rho0=1.0, material="linear")
    assert isinstance(g.material, materials.Linear)


def test_point_mass_is_inertia_only():
    pm = PointMass([0, 2], m=[2.0, 3.0])
    pm.setup(np.zeros((3, 3)))
    np.testing.assert_allclose(pm.mass()[1], 3.0 * np.eye(3))
    assert np.all(pm.internal_force(np.ones((3, 3))) == 0)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dim=st.sampled_from([2, 3]), law=st.sampled_from(LAWS))
def test_objectivity(seed, dim, law):
    """Under x -> Q x + c: f -> Q f, K -> Q K Q^T, energy unchanged; translation alone: f unchanged."""
    rng = np.random.default_rng(seed)
    g, X = string(5, dim, law)
    x = X * 1.2 + 0.1 * rng.normal(size=X.shape)
    Q = random_rotation(rng, dim)
    c = rng.normal(size=dim)
    y = x @ Q.T + c
    f, K = g.force_and_stiffness(x)
    fy, Ky = g.force_and_stiffness(y)
    np.testing.assert_allclose(fy, f @ Q.T, rtol=1e-10, atol=1e-12)
    big = np.kron(np.eye(2), Q)
    np.testing.assert_allclose(Ky, big @ K @ big.T, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(g.energy(y), g.energy(x), rtol=1e-12, atol=1e-15)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_rigid_translation_of_reference_gives_zero_force(seed):
    rng = np.random.default_rng(seed)
    g, X = string(6)
    f = g.internal_force(X + rng.normal(size=3))
    np.testing.assert_allclose(f, 0.0, atol=1e-12)


def make_group(name):
    """A small instance of every registered element type, for the contract sweep."""
    if name == "cosserat-string":
        return CosseratString(chain_connectivity(4), P=1.5, rho0=0.4, alpha=1.2, material=materials.Quadratic(),
                              D=0.3)
    if name == "point-mass":
        return PointMass([0, 2], m=[0.5, 1.5])
    raise AssertionError(f"no factory for the registered element {name!r}: add one")


@pytest.mark.parametrize("name", registry.elements.names())
def test_every_registered_element_honours_the_contract(name, rng):
    g = make_group(name)
    X = np.zeros((4, 3))
    X[:, 0] = np.linspace(0, 1, 4)
    g.setup(X)
    x = X * 1.2 + 0.05 * rng.normal(size=X.shape)
    f, K = g.force_and_stiffness(x)
    assert f.shape == (g.n_elems, g.n_nodes_e, 3) and K.shape == (g.n_elems, g.n_dofs_e, g.n_dofs_e)
    M = g.mass()
    assert M.shape == K.shape and np.all(np.linalg.eigvalsh(M) >= 0)
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2))
    assert g.energy(x).shape == (g.n_elems,)

    def total(y):
        out = np.zeros_like(x)
        np.add.at(out, g.conn, g.internal_force(y.reshape(x.shape)))
        return out

    full = np.zeros((x.size, x.size))
    dofs = (g.conn[:, :, None] * 3 + np.arange(3)).reshape(g.n_elems, -1)
    for e in range(g.n_elems):
        full[np.ix_(dofs[e], dofs[e])] += K[e]
    np.testing.assert_allclose(full, fd_derivative(total, x.ravel()), rtol=1e-6, atol=1e-7)
