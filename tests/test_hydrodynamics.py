"""Morison drag and the current: tangents against finite differences, terminal velocities
against the closed form, and the refusal of integrators that cannot see the velocity."""
import numpy as np
import pytest

from conftest import fd_derivative
from cosserat_strings.elements import CosseratString
from cosserat_strings.framework import (Fixed, Gravity, InputError, Model, NewtonOptions, chain_connectivity,
                                        create_integrator)
from cosserat_strings.problems.water import Current, MorisonDrag
from cosserat_strings.materials import Linear

RHO, DIAM = 1025.0, 0.1


def _line(n=6, rng=None, direction=(1.0, 0.0, 0.0), length=5.0, rho0=50.0, P=1e5, loads=(), supports=()):
    X = np.linspace(0.0, length, n)[:, None] * np.asarray(direction, dtype=float)
    if rng is not None:
        X = X + 0.1 * rng.normal(size=X.shape)
    group = CosseratString(chain_connectivity(n), P=P, rho0=rho0, alpha=3.0, material=Linear())
    return Model(X, [group], constraints=[Fixed(list(supports))] if supports else [], loads=list(loads))


@pytest.mark.parametrize("current", [None, Current([0.3, -0.2, 0.05]),
                                     Current(profile=[[-10.0, 0.1, 0.0, 0.0], [0.0, 0.6, 0.2, 0.0]])])
def test_drag_force_velocity_and_position_derivatives_match_finite_differences(rng, current):
    drag = MorisonDrag(DIAM, Cdn=1.1, Cdt=0.2, rho=RHO, current=current)
    model = _line(rng=rng, loads=[drag])
    model.X[:, 2] -= 5.0  # within the profile's depths
    group = model.groups[0]
    x = model.X + 0.05 * rng.normal(size=model.X.shape)
    v = rng.normal(size=x.shape)
    dim = 3

    def force_of_v(vv):
        return drag.element_forces(group, x, 0.0, v=vv.reshape(x.shape))

    def force_of_x(xx):
        return drag.element_forces(group, xx.reshape(x.shape), 0.0, v=v)

    # assemble the element blocks into global matrices and compare with the global FD Jacobian
    def global_matrix(blocks):
        K = np.zeros((x.size, x.size))
        for e, (i, j) in enumerate(group.conn):
            dofs = np.r_[i * dim:(i + 1) * dim, j * dim:(j + 1) * dim]
            K[np.ix_(dofs, dofs)] += blocks[e]
        return K

    def assembled(fun):
        def g(z):
            out = np.zeros(x.shape)
            np.add.at(out, group.conn, fun(z))
            return out.ravel()
        return g

    Jv = fd_derivative(assembled(force_of_v), v.ravel(), h=1e-6)
    Jx = fd_derivative(assembled(force_of_x), x.ravel(), h=1e-6)
    np.testing.assert_allclose(-global_matrix(drag.element_damping(group, x, 0.0, v=v)), Jv, atol=1e-6 * abs(Jv).max())
    np.testing.assert_allclose(global_matrix(drag.element_tangents(group, x, 0.0, v=v)), Jx, atol=1e-6 * abs(Jx).max())


def test_drag_by_hand_on_one_element():
    """One horizontal element moving obliquely in still water: the normal and tangential
    parts of the closed form, node by node."""
    drag = MorisonDrag(DIAM, Cdn=1.2, Cdt=0.5, rho=RHO)
    model = _line(n=2, length=2.0, loads=[drag])
    v = np.array([[1.0, 0.0, -2.0], [1.0, 0.0, -2.0]])  # 1 m/s along, 2 m/s down
    f = drag.element_forces(model.groups[0], model.X, 0.0, v=v)
    share = 0.5 * 2.0  # half the natural length per node
    normal = -0.5 * RHO * DIAM * 1.2 * 2.0 * np.array([0.0, 0.0, -2.0]) * share
    along = -0.5 * RHO * np.pi * DIAM * 0.5 * 1.0 * np.array([1.0, 0.0, 0.0]) * share
    np.testing.assert_allclose(f[0, 0], normal + along, rtol=1e-14)
    np.testing.assert_allclose(f[0, 1], normal + along, rtol=1e-14)


@pytest.mark.parametrize("direction, coefficient", [((1.0, 0.0, 0.0), "normal"), ((0.0, 0.0, 1.0), "tangential")])
def test_free_line_falls_at_the_drag_terminal_velocity(direction, coefficient):
    """A free line sinking under its wet weight w per length reaches the speed where drag
    carries the weight: sqrt(2 w / (rho d Cdn)) broadside on, sqrt(2 w / (rho pi d Cdt)) end on."""
    rho0, g, Cdn, Cdt = 20.0, 9.81, 1.2, 0.5
    drag = MorisonDrag(DIAM, Cdn=Cdn, Cdt=Cdt, rho=RHO)
    model = _line(n=5, direction=direction, length=4.0, rho0=rho0, loads=[Gravity([0.0, 0.0, -g]), drag])
    run = create_integrator(model, "average-acceleration", dt=0.02, t_end=8.0, record_every=50)
    traj = run.solve()
    w = rho0 * g
    area = DIAM * Cdn if coefficient == "normal" else np.pi * DIAM * Cdt
    exact = np.sqrt(2.0 * w / (RHO * area))
    np.testing.assert_allclose(-traj.v[-1][:, 2], exact, rtol=1e-6)
    assert abs(traj.v[-1][:, :2]).max() < 1e-9 * exact  # no sideways drift


def test_implicit_steps_with_drag_converge_quadratically():
    """Full Newton on a step with drag, with the consistent tangent (velocity and direction
    terms): at most 4 iterations a step to rtol 1e-10, where a tangent without the drag
    terms would converge linearly."""
    drag = MorisonDrag(DIAM, Cdn=1.2, Cdt=0.5, rho=RHO, current=Current([0.5, 0.3, 0.0]))
    model = _line(n=9, length=8.0, loads=[Gravity([0.0, 0.0, -9.81]), drag], supports=[0, 8])
    run = create_integrator(model, "average-acceleration", dt=0.05, t_end=2.0,
                            newton=NewtonOptions(reuse_jacobian=False))
    traj = run.solve()
    assert traj.counters.newton_iterations <= 4 * traj.counters.n_steps
    # the line drifts downstream: the current's drag displaces its middle along +x and +y
    mid = traj.x[-1][4] - model.X[4]
    assert mid[1] > 0 and mid[2] < 0


@pytest.mark.parametrize("integrator", ["central-difference", "yoshida-4", "energy-momentum"])
def test_integrators_that_cannot_see_the_velocity_refuse_drag(integrator):
    model = _line(loads=[MorisonDrag(DIAM)])
    with pytest.raises(InputError, match="depend on the velocity"):
        create_integrator(model, integrator, dt=1e-4, t_end=0.01)


def test_drag_inputs_are_checked():
    with pytest.raises(InputError, match="diameter"):
        MorisonDrag(0.0)
    with pytest.raises(InputError, match="profile"):
        Current(profile=[[0.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    with pytest.raises(InputError, match="groups"):
        _line(loads=[MorisonDrag(DIAM, groups=[3])])


def _global(group, blocks, n, dim=3):
    K = np.zeros((n * dim, n * dim))
    for e, (i, j) in enumerate(group.conn):
        dofs = np.r_[i * dim:(i + 1) * dim, j * dim:(j + 1) * dim]
        K[np.ix_(dofs, dofs)] += blocks[e]
    return K


def _assembled(group, forces, shape):
    def g(z):
        out = np.zeros(shape)
        np.add.at(out, group.conn, forces(z.reshape(shape)))
        return out.ravel()
    return g


@pytest.mark.parametrize("load", ["axial", "seabed", "sliding"])
def test_damping_loads_derivatives_match_finite_differences(rng, load):
    """Axial damping BA, the damped seabed and its sliding friction: d f / d v and d f / d x
    against central differences."""
    from cosserat_strings.problems.water.seabed import Seabed
    from cosserat_strings.problems.water.axial_damping import AxialDamping

    ld = (AxialDamping(2.5e3) if load == "axial" else
          Seabed(z=0.0, stiffness=1e4, damping=3e3, smoothing=0.05, sliding=0.6 if load == "sliding" else 0.0,
                 sliding_speed=0.3))
    model = _line(rng=rng, loads=[ld])
    if load != "axial":
        model.X[:, 2] = 0.04 * rng.normal(size=len(model.X))  # nodes about the seabed's surface
    group, x = model.groups[0], model.X.copy()
    v = rng.normal(size=x.shape)
    Jv = fd_derivative(_assembled(group, lambda vv: ld.element_forces(group, x, 0.0, v=vv), x.shape), v.ravel())
    Jx = fd_derivative(_assembled(group, lambda xx: ld.element_forces(group, xx, 0.0, v=v), x.shape), x.ravel(),
                       h=1e-7)
    np.testing.assert_allclose(-_global(group, ld.element_damping(group, x, 0.0, v=v), len(x)), Jv,
                               atol=1e-7 * abs(Jv).max())
    np.testing.assert_allclose(_global(group, ld.element_tangents(group, x, 0.0, v=v), len(x)), Jx,
                               atol=1e-5 * abs(Jx).max())


def test_axial_damping_dissipates_the_power_of_its_forces(rng):
    """BA (strain rate)^2 D per element equals -sum f . v of its forces, and is >= 0."""
    from cosserat_strings.problems.water.axial_damping import AxialDamping

    ld = AxialDamping(1.7e3)
    model = _line(rng=rng, loads=[ld])
    group, x, v = model.groups[0], model.X, rng.normal(size=model.X.shape)
    f = ld.element_forces(group, x, 0.0, v=v)
    power = -np.einsum("eaj,eaj->e", f, v[group.conn])
    np.testing.assert_allclose(ld.dissipation(group, x, v), power, rtol=1e-12)
    assert np.all(power >= 0)


def test_motion_is_ramped_in_smoothly_and_its_derivatives_are_exact():
    from cosserat_strings.framework.core.motion import Motion

    m = Motion([1.0, 0.0, -2.0], harmonics=[(0, 3.0, 7.0), (2, 0.5, 4.0)], ramp=5.0)
    x0, v0, a0 = m.state(0.0)
    np.testing.assert_array_equal(x0, [1.0, 0.0, -2.0])
    assert not np.any(v0) and not np.any(a0)  # from rest: no jump in velocity or acceleration
    for t in (1.3, 4.9, 5.0, 8.2):  # across the ramp's end too
        h = 1e-5
        xp, xm = m.state(t + h)[0], m.state(t - h)[0]
        np.testing.assert_allclose(m.state(t)[1], (xp - xm) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(m.state(t)[2], (xp - 2 * m.state(t)[0] + xm) / h**2, atol=1e-4)
    np.testing.assert_allclose(m.state(9.0)[0], [1.0 + 3.0 * np.sin(2 * np.pi * 9 / 7), 0.0,
                                                 -2.0 + 0.5 * np.sin(2 * np.pi * 9 / 4)], rtol=1e-14)


def test_motion_from_csv_follows_the_table(tmp_path):
    from cosserat_strings.framework.core.motion import Motion

    t = np.linspace(0.0, 10.0, 101)
    path = tmp_path / "motion.csv"
    rows = "\n".join(f"{a},{np.sin(a)},0,{0.1 * a}" for a in t)
    path.write_text("t,x,y,z\n" + rows + "\n")
    m = Motion.from_csv(path, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(m.state(3.05)[0], [np.sin(3.05), 0.0, 0.305], atol=1e-5)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,1\n1,2\n")
    with pytest.raises(InputError, match="columns"):
        Motion.from_csv(bad, [0.0, 0.0, 0.0])


def test_added_mass_derivatives_match_finite_differences(rng):
    """Added mass (Can, Cat): -d f / d a and d f / d x (through the direction) against central differences."""
    from cosserat_strings.problems.water import AddedMass

    ld = AddedMass(DIAM, Can=1.0, Cat=0.3, rho=RHO)
    model = _line(rng=rng, loads=[ld])
    group, x = model.groups[0], model.X.copy()
    a = rng.normal(size=x.shape)
    Ja = fd_derivative(_assembled(group, lambda aa: ld.element_forces(group, x, 0.0, a=aa), x.shape), a.ravel())
    Jx = fd_derivative(_assembled(group, lambda xx: ld.element_forces(group, xx, 0.0, a=a), x.shape), x.ravel(),
                       h=1e-7)
    np.testing.assert_allclose(-_global(group, ld.element_inertia(group, x, 0.0), len(x)), Ja,
                               atol=1e-7 * abs(Ja).max())
    np.testing.assert_allclose(_global(group, ld.element_tangents(group, x, 0.0, a=a), len(x)), Jx,
                               atol=1e-5 * abs(Jx).max())


@pytest.mark.parametrize("no_jit", [False, True])
@pytest.mark.parametrize("direction, coefficient", [((1.0, 0.0, 0.0), "normal"), ((0.0, 0.0, 1.0), "tangential")])
def test_a_released_line_sinks_with_its_mass_plus_the_added_mass(monkeypatch, no_jit, direction, coefficient):
    """A free straight line released at rest in still water, no drag: it sinks at the constant
    acceleration w / (m + Ca rho pi d^2 / 4), with Can broadside on and Cat end on; average
    acceleration integrates a constant acceleration exactly (compiled and numpy routes)."""
    from cosserat_strings.framework import BodyForce
    from cosserat_strings.problems.water import AddedMass

    if no_jit:
        monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    rho0, w, Can, Cat = 20.0, 60.0, 1.0, 0.3
    model = _line(n=5, direction=direction, length=4.0, rho0=rho0,
                  loads=[BodyForce([0.0, 0.0, -w]), AddedMass(DIAM, Can=Can, Cat=Cat, rho=RHO)])
    run = create_integrator(model, "average-acceleration", dt=0.05, t_end=1.0, record_every=5)
    traj = run.solve()
    added = (Can if coefficient == "normal" else Cat) * RHO * np.pi * DIAM**2 / 4
    a = -w / (rho0 + added)
    np.testing.assert_allclose(traj.acc[:, :, 2], a, rtol=1e-9)
    np.testing.assert_allclose(traj.v[-1][:, 2], a * traj.t[-1], rtol=1e-9)
    assert abs(traj.acc[..., :2]).max() < 1e-9 * abs(a)
    assert (run._loaded is not None) == (not no_jit)


@pytest.mark.parametrize("no_jit", [False, True])
def test_a_line_sliding_on_the_seabed_stops_as_coulomb_friction_says(monkeypatch, no_jit):
    """A straight line lying on the seabed, pushed along its length at v0: the regularised
    Coulomb friction mu N decelerates it at mu w / m (N = w per length at rest on the
    penalty), so it stops after v0^2 / (2 mu w / m) (to within the regularisation speed's
    share, here below 1e-3 of the distance)."""
    from cosserat_strings.framework import BodyForce
    from cosserat_strings.problems.water.seabed import Seabed

    if no_jit:
        monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    rho0, w, mu, v0 = 20.0, 150.0, 0.5, 1.0
    k = 1e5
    seabed = Seabed(z=Seabed.resting_depth(k, 0.0, w), stiffness=k, sliding=mu, sliding_speed=1e-3)
    model = _line(n=6, direction=(1.0, 0.0, 0.0), length=5.0, rho0=rho0, loads=[BodyForce([0.0, 0.0, -w]), seabed])
    v = np.zeros_like(model.X)
    v[:, 0] = v0
    run = create_integrator(model.with_state(v0=v), "average-acceleration", dt=0.005, t_end=0.6, record_every=10)
    traj = run.solve()
    a = mu * w / rho0
    stop = v0 / a  # 0.544 s
    travel = traj.x[-1][:, 0] - model.X[:, 0]
    np.testing.assert_allclose(travel, v0**2 / (2 * a), rtol=1e-3)
    moving = traj.t < 0.8 * stop
    expected = np.broadcast_to((v0 - a * traj.t[moving])[:, None], traj.v[moving][:, :, 0].shape)
    np.testing.assert_allclose(traj.v[moving][:, :, 0], expected, rtol=1e-3)
    assert abs(traj.v[-1]).max() < 1e-2 * v0
    assert (run._loaded is not None) == (not no_jit)


def test_loads_restricted_to_groups_act_on_those_alone(rng):
    """BodyForce, the seabed and axial damping with ``groups``: a line of two groups (two line
    types joined at a node) feels each only on the groups named."""
    from cosserat_strings.framework import BodyForce
    from cosserat_strings.problems.water.seabed import Seabed
    from cosserat_strings.problems.water.axial_damping import AxialDamping

    X = np.linspace(0.0, 4.0, 5)[:, None] * np.array([1.0, 0.0, 0.0])
    X[:, 2] = -0.01  # every node a little in the seabed
    a = CosseratString(np.array([[0, 1], [1, 2]]), P=1e4, rho0=2.0, alpha=2.0, material=Linear())
    b = CosseratString(np.array([[2, 3], [3, 4]]), P=1e4, rho0=5.0, alpha=2.0, material=Linear())
    loads = [BodyForce([0.0, 0.0, -3.0], groups=[1]), Seabed(z=0.0, stiffness=1e3, groups=[0]),
             AxialDamping(10.0, groups=[1])]
    model = Model(X, [a, b], loads=loads)
    weight, seabed, damping = loads
    assert weight.element_forces(a, X, 0.0) is None and weight.element_forces(b, X, 0.0) is not None
    assert seabed.element_forces(b, X, 0.0) is None and seabed.element_forces(a, X, 0.0)[..., -1].min() > 0
    v = rng.normal(size=X.shape)
    assert damping.element_forces(a, X, 0.0, v=v) is None and damping.element_forces(b, X, 0.0, v=v) is not None
    f = model.assembler().external_force(X, 0.0).reshape(X.shape)
    np.testing.assert_allclose(f[3, 2], -3.0 * 1.0, rtol=1e-12)  # node 3: in group 1 only, no seabed
    with pytest.raises(InputError, match="groups"):
        Model(X, [a, b], loads=[BodyForce([0.0, 0.0, -3.0], groups=[2])])


def test_a_buoy_rises_at_its_point_drag_terminal_velocity():
    """A free buoy (a point mass with a net buoyancy B) rises until its drag carries it:
    sqrt(2 B / (rho CdA)); with a current it also drifts with the water."""
    from cosserat_strings.elements import PointMass
    from cosserat_strings.framework import NodalForce
    from cosserat_strings.problems.water import PointDrag

    m, B, CdA = 50.0, 400.0, 0.8
    for current in (None, Current([0.3, 0.0, 0.0])):
        model = Model(np.zeros((1, 3)), [PointMass([0], m=m)],
                      loads=[NodalForce([0], [0.0, 0.0, B]), PointDrag(CdA, rho=RHO, current=current)])
        traj = create_integrator(model, "average-acceleration", dt=0.05, t_end=20.0, record_every=100).solve()
        np.testing.assert_allclose(traj.v[-1][0, 2], np.sqrt(2.0 * B / (RHO * CdA)), rtol=1e-6)
        np.testing.assert_allclose(traj.v[-1][0, 0], 0.0 if current is None else 0.3, atol=1e-6)


def test_point_drag_derivatives_match_finite_differences(rng):
    from cosserat_strings.elements import PointMass
    from cosserat_strings.problems.water import PointDrag

    drag = PointDrag(1.3, rho=RHO, current=Current(profile=[[-10.0, 0.1, 0.0, 0.0], [0.0, 0.6, 0.2, 0.0]]))
    group = PointMass([0, 1, 2], m=1.0)
    Model(np.zeros((3, 3)), [group], loads=[drag])
    x = rng.normal(size=(3, 3)) - np.array([0.0, 0.0, 5.0])
    v = rng.normal(size=x.shape)

    def assembled(f):
        return lambda z: f(z.reshape(x.shape))[:, 0].ravel()

    Jv = fd_derivative(assembled(lambda vv: drag.element_forces(group, x, 0.0, v=vv)), v.ravel())
    Jx = fd_derivative(assembled(lambda xx: drag.element_forces(group, xx, 0.0, v=v)), x.ravel(), h=1e-7)
    np.testing.assert_allclose(-_global_points(drag.element_damping(group, x, 0.0, v=v)), Jv, atol=1e-7 * abs(Jv).max())
    np.testing.assert_allclose(_global_points(drag.element_tangents(group, x, 0.0, v=v)), Jx, atol=1e-6 * abs(Jx).max())


def _global_points(blocks):
    n, dim = blocks.shape[0], blocks.shape[1]
    K = np.zeros((n * dim, n * dim))
    for e in range(n):
        K[e * dim:(e + 1) * dim, e * dim:(e + 1) * dim] = blocks[e]
    return K


def test_a_released_point_body_rises_at_its_net_buoyancy_over_its_whole_inertia():
    """A buoy (a point mass with a volume and added mass) let go in still water: gravity weighs
    its mass alone, buoyancy pushes up rho V g, and it accelerates at (rho V - m) g / (m + m_a),
    by hand; a clump (no volume) falls at g. Newmark is exact for constant acceleration."""
    from cosserat_strings.elements.point_mass import PointMass
    from cosserat_strings.framework import create_integrator
    from cosserat_strings.problems.water import Buoyancy

    rho, g, m, V, ma = 1025.0, 9.81, 800.0, 2.0, 300.0
    X = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]])
    bodies = PointMass([0, 1], m=m, volume=[V, 0.0], added_mass=[ma, 0.0])
    down = [0.0, 0.0, -g]
    model = Model(X, [bodies], loads=[Gravity(down), Buoyancy(rho, down)])
    traj = create_integrator(model, "average-acceleration", dt=0.1, t_end=1.0).solve()
    rise = (rho * V - m) * g / (m + ma)
    assert traj.x[-1, 0, 2] == pytest.approx(0.5 * rise * 1.0**2, rel=1e-10)
    assert traj.x[-1, 1, 2] == pytest.approx(-0.5 * g, rel=1e-10)


def test_gravity_and_buoyancy_take_groups_and_check_their_inputs():
    from cosserat_strings.elements.point_mass import PointMass
    from cosserat_strings.problems.water import Buoyancy

    X = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    line = CosseratString([[0, 1]], P=1.0, rho0=2.0, material=Linear())
    buoy = PointMass([1], m=1.0, volume=3.0)
    model = Model(X, [line, buoy], loads=[Gravity([0.0, 0.0, -1.0], groups=[1]), Buoyancy(1.0, [0.0, 0.0, -1.0])])
    f = model.assembler().external_force(X, 0.0).reshape(X.shape)
    assert f[:, 2] == pytest.approx([0.0, -1.0 + 3.0])  # the line is not weighed; only the buoy displaces water
    with pytest.raises(InputError, match="volume"):
        PointMass([0], m=1.0, volume=-1.0)
    with pytest.raises(InputError, match="added_mass"):
        PointMass([0], m=1.0, added_mass=float("nan"))
    with pytest.raises(InputError, match="rho"):
        Buoyancy(0.0)
    with pytest.raises(InputError, match="groups"):
        Model(X, [line, buoy], loads=[Buoyancy(1.0, [0.0, 0.0, -1.0], groups=[0])])  # the line has no volume
