"""The generic assembler: tangents of the assembled system, mass, loads, constraints."""
import numpy as np
import pytest

from cosserat_strings import materials
from conftest import fd_derivative
from cosserat_strings.elements import CosseratString, PointMass
from cosserat_strings.framework import (Assembler, BodyForce, Fixed, Gravity, Model, NodalForce, RotatingFrame,
                                        StaticSolver, chain_connectivity)
from cosserat_strings.framework.core.errors import InputError


def chain_model(n=6, dim=3, closed=False, alpha=1.0, constraints=(), loads=(), extra=()):
    X = np.zeros((n, dim))
    X[:, 0] = np.linspace(0, 1, n)
    g = CosseratString(chain_connectivity(n, closed), P=2.0, rho0=0.5, alpha=alpha,
                       material=materials.Quadratic(), D=1.0 / (n - 1))
    return Model(X, [g, *extra], constraints=constraints, loads=loads)


def test_stiffness_is_derivative_of_assembled_force(rng):
    m = chain_model(constraints=[Fixed([0])], extra=[PointMass([3], m=0.2)])
    asm = Assembler(m)
    x = m.X * 1.1 + 0.03 * rng.normal(size=m.X.shape)
    K = asm.internal_force_and_stiffness(x).stiffness

    def f_free(q):
        return asm.internal_force(m.expand(q, x.reshape(-1)[m.fixed]))[m.free]

    np.testing.assert_allclose(asm.csr(K).toarray(), fd_derivative(f_free, m.free_part(x)),
                               rtol=1e-6, atol=1e-7)


def test_ring_assembly_closes(rng):
    m = chain_model(n=5, closed=True)
    asm = Assembler(m)
    x = m.X + 0.05 * rng.normal(size=m.X.shape)
    K = asm.internal_force_and_stiffness(x).stiffness
    np.testing.assert_allclose(asm.csr(K).toarray(), fd_derivative(lambda q: asm.internal_force(q.reshape(x.shape)),
                                                                  x.ravel()), rtol=1e-6, atol=1e-7)
    # a closed ring has as many elements as nodes, and the internal forces balance
    assert m.groups[0].n_elems == 5
    np.testing.assert_allclose(asm.internal_force(x).reshape(-1, 3).sum(0), 0.0, atol=1e-12)


def test_assembled_mass_by_hand():
    m = chain_model(n=3, dim=2, alpha=0.5)
    M = Assembler(m).csr(Assembler(m).mass()).toarray()
    me = 0.5 * 0.5 / 12  # m/12 with m = rho0 D
    s = np.array([[3.5, 2.5, 0], [2.5, 7.0, 2.5], [0, 2.5, 3.5]]) * me  # eqn (19)
    np.testing.assert_allclose(M, np.kron(s, np.eye(2)), rtol=1e-14)


def test_centrifugal_tangent_matches_finite_differences(rng):
    m = chain_model(constraints=[Fixed([0])], loads=[RotatingFrame(3.0, axis=(0.2, 0.1, 1.0))])
    asm = Assembler(m)
    x = m.X + 0.1 * rng.normal(size=m.X.shape)
    Kext = asm.csr(asm.external_tangent(x, 0.0)).toarray()

    def f_free(q):
        return asm.external_force(m.expand(q, x.reshape(-1)[m.fixed]), 0.0)[m.free]

    np.testing.assert_allclose(Kext, fd_derivative(f_free, m.free_part(x)), rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("dim", [2, 3])
def test_centrifugal_force_is_the_full_mass_times_the_distance_from_the_axis(rng, dim):
    """The frame's per-element kernel, and a point mass on the chain, against ``omega^2 M x_perp``
    with ``M`` the mass over all dofs and ``x_perp`` by hand (a second route)."""
    axis, origin = ((0.2, 0.1, 1.0), (0.3, -0.2, 0.5)) if dim == 3 else ((0.0, 0.0, 1.0), (0.3, -0.2))
    m = chain_model(dim=dim, alpha=1.7, extra=[PointMass([3], m=0.2)], loads=[RotatingFrame(3.0, axis=axis, origin=origin)])
    asm = Assembler(m)
    x = m.X + 0.1 * rng.normal(size=m.X.shape)
    e = np.asarray(axis) / np.linalg.norm(axis)
    r = x - np.asarray(origin)
    perp = r if dim == 2 else r - np.outer(r @ e, e)
    M = asm.full_mass()
    M = M.toarray() if hasattr(M, "toarray") else M
    np.testing.assert_allclose(asm.external_force(x, 0.0), 9.0 * M @ perp.reshape(-1), rtol=1e-13, atol=1e-15)


def test_the_support_force_of_a_hanging_chain_is_its_weight_and_the_end_load():
    """At rest in equilibrium, the support at the top carries the chain's weight and the load
    hung at its end (a hand calculation): the support forces at the held node, nodal load
    included among the loads."""
    g, F = np.array([0.0, 0.0, -9.81]), np.array([0.3, 0.0, -1.5])
    n = 6
    X = np.zeros((n, 3))
    X[:, 2] = -np.linspace(0.0, 1.0, n)  # hanging from node 0, started stretched (in tension)
    group = CosseratString(chain_connectivity(n), P=2.0, rho0=0.5, alpha=1.0, material=materials.Quadratic())
    m = Model(X, [group], constraints=[Fixed([0])], loads=[Gravity(g), NodalForce([-1], F)])
    x = StaticSolver(m.with_state(x0=1.05 * X)).solve().x
    pull = Assembler(m).support_forces([0], [0.0], x[None], np.zeros_like(x)[None], np.zeros_like(x)[None])
    weight = 0.5 * 1.0 * g  # rho0 = 0.5 over the natural length 1
    np.testing.assert_allclose(pull[0, 0], -(weight + F), rtol=1e-9, atol=1e-12)


def test_gravity_equals_body_force_per_unit_length():
    g = np.array([0.0, 0.0, -9.81])
    m1 = chain_model(alpha=2.0, loads=[Gravity(g)])
    m2 = chain_model(alpha=2.0, loads=[BodyForce(0.5 * g)])  # rho0 g per unit reference length
    f1 = Assembler(m1).external_force(m1.X, 0.0)
    f2 = Assembler(m2).external_force(m2.X, 0.0)
    np.testing.assert_allclose(f1, f2, rtol=1e-14)
    assert f1.reshape(-1, 3)[:, 2].sum() == pytest.approx(-9.81 * 0.5)  # total weight


def test_nodal_force_and_constraints():
    m = chain_model(constraints=[Fixed([0]), Fixed([-1], components=[1, 2])],
                    loads=[NodalForce([-1], [1.0, 2.0, 3.0], scale=lambda t: 2 * t)])
    assert m.n_free == m.n_dofs - 3 - 2
    f = Assembler(m).external_force(m.X, 0.5).reshape(-1, 3)
    np.testing.assert_allclose(f[-1], [1.0, 2.0, 3.0])
    with pytest.raises(InputError):
        chain_model(constraints=[Fixed([0]), Fixed([0], components=[1])])


def test_momenta_match_the_cosserat_point_formulas(rng):
    """Angular momentum sum x_I x (M v)_I equals sum m (rbar x vbar + y11 d x w) (eqn 5)."""
    alpha = 1.3
    m = chain_model(n=5, alpha=alpha)
    asm = Assembler(m)
    x = m.X + 0.1 * rng.normal(size=m.X.shape)
    v = rng.normal(size=m.X.shape)
    g = m.groups[0]
    c = g.conn
    rbar, vbar = 0.5 * (x[c[:, 0]] + x[c[:, 1]]), 0.5 * (v[c[:, 0]] + v[c[:, 1]])
    d, w = x[c[:, 1]] - x[c[:, 0]], v[c[:, 1]] - v[c[:, 0]]
    H = (g.m[:, None] * (np.cross(rbar, vbar) + alpha / 12 * np.cross(d, w))).sum(0)
    np.testing.assert_allclose(asm.angular_momentum(x, v), H, rtol=1e-12)
    np.testing.assert_allclose(asm.linear_momentum(v), (g.m[:, None] * vbar).sum(0), rtol=1e-12)


def test_model_refuses_orphan_nodes_and_bad_shapes():
    X = np.zeros((4, 3))
    X[:, 0] = np.arange(4)
    g = CosseratString([[0, 1], [1, 2]], P=1.0, rho0=1.0, material=materials.Linear())
    with pytest.raises(InputError, match="node 3"):
        Model(X, [g])
    with pytest.raises(InputError):
        Model(np.zeros((3, 4)), [g])


@pytest.mark.parametrize("nodes, force", [([16], [1.0, 0.0, 0.0]), ([-12], [1.0, 0.0, 0.0]),
                                          ([1, 2], [[1.0, 0.0]])])
def test_nodal_force_out_of_range_or_misshapen_is_refused(nodes, force):
    """Node 16 of an 11-node chain used to load node 5 (numbers wrapped modulo the count)."""
    X = np.zeros((11, 3))
    X[:, 0] = np.linspace(0.0, 1.0, 11)
    rope = CosseratString(chain_connectivity(11), P=1.0, rho0=1.0, material=materials.Linear())
    with pytest.raises(InputError):
        Model(X, [rope], constraints=[Fixed([0])], loads=[NodalForce(nodes, force)])


def test_an_unloaded_stress_free_string_is_its_own_equilibrium():
    X = np.zeros((11, 3))
    X[:, 0] = np.linspace(0.0, 1.0, 11)
    rope = CosseratString(chain_connectivity(11), P=1.0, rho0=1.0, material=materials.Linear())
    result = StaticSolver(Model(X, [rope], constraints=[Fixed([0, -1])])).solve()
    np.testing.assert_array_equal(result.x, X)
    assert result.counters.newton_iterations == 0


@pytest.mark.parametrize("storage", ["dense", "banded", "cyclic", "sparse"])
@pytest.mark.parametrize("dim", [2, 3])
def test_scalar_mass_is_the_isotropic_part_of_the_free_dof_mass(storage, dim):
    """``M = M_s (x) I_dim`` over whole free nodes, in every storage; the factor of ``M_s``
    solves with ``M_s``."""
    from cosserat_strings.framework.core.linalg import factorize_cyclic

    closed = storage == "cyclic"
    m = chain_model(n=40, dim=dim, closed=closed, alpha=2.0, constraints=[] if closed else [Fixed([0, 39])],
                    extra=[PointMass([7, 20], m=[0.3, 0.1])])
    asm = Assembler(m, storage)
    Ms = asm.scalar_mass()
    Ms_dense = Ms.toarray() if hasattr(Ms, "toarray") else np.asarray(Ms)
    assert Ms_dense.shape == (m.n_free // dim,) * 2
    np.testing.assert_array_equal(np.kron(Ms_dense, np.eye(dim)), asm.csr(asm.mass()).toarray())
    b = np.random.default_rng(3).normal(size=(Ms_dense.shape[0], 3))
    np.testing.assert_allclose(Ms_dense @ factorize_cyclic(Ms).solve(b), b, atol=1e-12)


def test_scalar_mass_needs_whole_free_nodes():
    m = chain_model(constraints=[Fixed([0], components=[1])])
    assert Assembler(m).scalar_mass() is None
