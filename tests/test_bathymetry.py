"""A seabed of any shape: MoorDyn-C's seafloor grid, bilinear between its nodes, against
scipy's interpolation; its contact against the gradient of its energy and finite
differences of its force; a plane of it against the sloped seabed's own contact and the
closed-form catenary on a slope; a flat one against the flat seabed in a dynamic run."""
import math

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from cosserat_strings.elements.cosserat_string import CosseratString
from cosserat_strings.framework import InputError, Model
from cosserat_strings.materials.laws import Linear
from cosserat_strings.problems import MooringLine, MooringNetwork
from cosserat_strings.problems.water.bathymetry import Bathymetry, GridSeabed
from cosserat_strings.problems.water.moordyn import read_input


def write_grid(path, x, y, z):
    """MoorDyn-C's seafloor file: 'nx ny', the x values, the y values, rows 'x y z'."""
    rows = [f"{len(x)} {len(y)}", " ".join(str(float(v)) for v in x), " ".join(str(float(v)) for v in y)]
    rows += [f"{float(a)} {float(b)} {float(z[i, j])}" for i, a in enumerate(x) for j, b in enumerate(y)]
    path.write_text("\n".join(rows) + "\n")
    return str(path)


def rough_grid(rng):
    x, y = np.array([0.0, 10.0, 25.0, 40.0]), np.array([-10.0, 0.0, 12.0])
    return Bathymetry(x, y, rng.uniform(-3.0, 3.0, (4, 3)))


def line_over(b, rng, n=6, below=0.3):
    """A string of ``n`` elements whose nodes lie up to ``below`` under the grid's surface."""
    X = np.zeros((n + 1, 3))
    X[:, 0], X[:, 1] = np.linspace(2.0, 38.0, n + 1), np.linspace(-8.0, 10.0, n + 1)
    X[:, 2] = b.height(X[:, 0], X[:, 1]) - rng.uniform(0.01, below, n + 1)
    group = CosseratString(np.stack([np.arange(n), np.arange(1, n + 1)], axis=1), P=1e6, rho0=10.0, D=7.0,
                           material=Linear())
    return X, group


def test_the_seafloor_file_reads_as_moordyn_c_writes_it_and_is_bilinear(tmp_path, rng):
    x, y = np.linspace(-50.0, 50.0, 6), np.array([-2.0, 0.0, 3.0])
    z = rng.uniform(-45.0, -35.0, (6, 3))
    b = Bathymetry.from_file(write_grid(tmp_path / "floor.txt", x, y, z), shift=50.0)
    assert np.array_equal(b.z, z + 50.0)
    exact = RegularGridInterpolator((x, y), z + 50.0)  # bilinear, independently
    px, py = rng.uniform(-50.0, 50.0, 40), rng.uniform(-2.0, 3.0, 40)
    assert np.allclose(b.height(px, py), exact(np.stack([px, py], axis=1)), rtol=0, atol=1e-12)
    assert b.height(80.0, 10.0) == pytest.approx(z[-1, -1] + 50.0)  # the edge extends outwards
    bad = tmp_path / "bad.txt"
    bad.write_text("3 2\n0 1 2\n0 1\n0 0 -40\n1 0 forty\n")
    with pytest.raises(InputError) as err:
        Bathymetry.from_file(bad)
    assert f"{bad}, line 5, column 5" in err.value.value
    bad.write_text("3 2\n0 1\n0 1\n0 0 -40\n")
    with pytest.raises(InputError) as err:
        Bathymetry.from_file(bad)
    assert "line 2" in err.value.value and "x values (nx of them)" in err.value.expected


def test_the_contact_is_the_gradient_of_its_energy(rng):
    """Without smoothing the penalty's energy is ``D/2 k d^2 / 2`` per element end, ``d`` the depth
    along the normal: computed here from scipy's bilinear heights and a normal from their
    differences (no node lies within 1e-3 of a cell's edge), its gradient is the load's force."""
    b = rough_grid(rng)
    X, group = line_over(b, rng)
    load = GridSeabed(b, stiffness=1e4, lift=0.02)
    Model(X, [group], loads=[load])
    height = RegularGridInterpolator((b.x, b.y), b.z)

    lengths = np.asarray(group.D, dtype=float) * np.ones(group.n_elems)

    def energy(x):
        total = 0.0
        for e in range(group.n_elems):
            for node in group.conn[e]:
                px, py, pz = x[node]
                h = float(height([[px, py]])[0])
                # bilinear: linear along each axis within a cell, so these differences are exact
                hx = (height([[px + 1e-3, py]])[0] - height([[px - 1e-3, py]])[0]) / 2e-3
                hy = (height([[px, py + 1e-3]])[0] - height([[px, py - 1e-3]])[0]) / 2e-3
                d = (h - pz) / math.sqrt(1.0 + hx * hx + hy * hy) + 0.02
                total += 0.5 * lengths[e] * 1e4 * max(d, 0.0) ** 2 / 2.0
        return total

    F = load.nodal_sum(Model(X, [group], loads=[load]), X, 0.0)
    grad = np.zeros_like(X)
    for i in range(X.shape[0]):
        for q in range(3):
            up, down = X.copy(), X.copy()
            up[i, q] += 1e-6
            down[i, q] -= 1e-6
            grad[i, q] = (energy(up) - energy(down)) / 2e-6
    assert np.abs(F + grad).max() < 1e-5 * np.abs(F).max()


def test_its_tangent_and_damping_are_the_derivatives_of_its_force(rng):
    b = rough_grid(rng)
    X, group = line_over(b, rng)
    load = GridSeabed(b, stiffness=1e4, smoothing=0.05, lift=0.02, damping=300.0, sliding=0.4, sliding_speed=0.05)
    Model(X, [group], loads=[load])
    v = rng.normal(size=X.shape)
    K, D = load.element_tangents(group, X, 0.0, v), load.element_damping(group, X, 0.0, v)
    K_fd, D_fd = np.zeros_like(K), np.zeros_like(D)
    for e in range(group.n_elems):
        for end in range(2):
            node = group.conn[e, end]
            for q in range(3):
                for which, out, sign in ((0, K_fd, 1.0), (1, D_fd, -1.0)):
                    state = [X, v]
                    up, down = state[which].copy(), state[which].copy()
                    up[node, q] += 1e-6
                    down[node, q] -= 1e-6
                    args_up, args_down = list(state), list(state)
                    args_up[which], args_down[which] = up, down
                    df = load.element_forces(group, args_up[0], 0.0, args_up[1])[e] - \
                        load.element_forces(group, args_down[0], 0.0, args_down[1])[e]
                    out[e, :, end * 3 + q] = sign * df.ravel() / 2e-6
    assert np.abs(K - K_fd).max() < 1e-8 * np.abs(K).max()  # d f / d x (measured 4e-10)
    assert np.abs(D - D_fd).max() < 1e-8 * np.abs(D).max()  # -d f / d v


def plane_grid(tmp_path, degrees, depth, reach):
    """A plane through the origin rising at ``degrees`` along +x, as a seafloor file in MoorDyn's
    frame (z from the surface at ``depth``)."""
    x, y = np.linspace(-50.0, reach + 50.0, 12), np.array([-50.0, 50.0])
    z = np.tan(np.radians(degrees)) * x[:, None] - depth + 0.0 * y[None, :]
    return write_grid(tmp_path / "plane.txt", x, y, z)


def test_a_plane_of_the_grid_is_the_sloped_seabed(tmp_path):
    """A line over a grid that is a plane rising 5 degrees: the same equilibrium as the mooring
    line on its sloped seabed (its own contact, a second route) to round-off, and the
    closed-form catenary on the slope to the discretisation error."""
    line = MooringLine(seabed_slope=5.0, CB=0.0, n_points=100)
    net = MooringNetwork(points=[{"position": [0.0, 0.0, 0.0], "fixed": True},
                                 {"position": [line.x, 0.0, line.z], "fixed": True}],
                         lines=[{"ends": [0, 1], "length": line.length, "EA": line.EA, "w": line.w, "n_points": 100}],
                         bathymetry=plane_grid(tmp_path, 5.0, line.z, line.x))
    pull = np.array(net.summary(net.solve())["fixed_forces"][1])
    own = line.summary(line.solve())
    assert pull[[0, 2]] == pytest.approx([-own["fBH"], -own["fBV"]], rel=1e-7)  # measured 5e-9
    exact = line.exact()
    # the 1e-3 (asked at N = 200; met at N = 100, measured 4e-4 horizontal, 1.6e-4 vertical)
    assert pull[[0, 2]] == pytest.approx([-exact["fBH"], -exact["fBV"]], rel=1e-3)


def test_on_a_flat_grid_a_dynamic_network_runs_as_on_the_flat_seabed(tmp_path):
    """The bridle's anchor line lies on the seabed; under surge, on a grid at the seabed's
    height everywhere, the compiled steps give the flat seabed's answer to round-off."""
    settings = dict(analysis="dynamic", n_points=20, dt=0.1, t_end=10.0, surge_amplitude=3.0, surge_period=8.0)
    flat = MooringNetwork(**settings)
    floor = write_grid(tmp_path / "flat.txt", [-100.0, 500.0], [-100.0, 100.0], np.full((2, 2), -200.0))
    grid = MooringNetwork(bathymetry=floor, **settings)
    a, b = flat.solve(), grid.solve()
    assert a.x[:, :, 2].min() < 0.01  # the anchor line is on the seabed
    assert np.abs(b.x - a.x).max() < 1e-7 * np.abs(a.x).max()
    Ta, Tb = (np.array(p.summary(r)["fairlead_tension"]) for p, r in ((flat, a), (grid, b)))
    assert np.abs(Tb - Ta).max() < 1e-7 * Ta.max()


def test_a_moordyn_file_s_seafloor_file_lays_the_line_on_the_grid(tmp_path):
    """MoorDyn's SeafloorFile beside the input: the anchor line rests on a bumpy seabed, on its
    surface (read in the right frame: a wrong one is metres off), sunk in by MoorDyn's w / k."""
    x, y = np.linspace(-50.0, 450.0, 11), np.linspace(-60.0, 60.0, 4)
    bumps = -200.0 + 4.0 * np.sin(x[:, None] / 40.0) * np.cos(y[None, :] / 50.0)
    write_grid(tmp_path / "bumps.txt", x, y, bumps)
    text = MooringNetwork().moordyn_input(depth=200.0)
    text = text.replace("0.0  FrictionCoefficient", "0.0  FrictionCoefficient\nbumps.txt  SeafloorFile")
    (tmp_path / "bridle.txt").write_text(text)
    assert read_input(tmp_path / "bridle.txt").options["seafloor"] == str(tmp_path / "bumps.txt")
    net = MooringNetwork(moordyn=str(tmp_path / "bridle.txt"), analysis="dynamic", t_end=2.0, dt=0.1)
    result = net.solve()  # from rest in the static equilibrium on MoorDyn's seabed, the vessel still
    (seabed,) = [ld for ld in result.model.loads if isinstance(ld, GridSeabed)][:1]
    x_nodes = result.x[-1][net.layout()[1][0]]
    surface = seabed.bathymetry.height(x_nodes[:, 0], x_nodes[:, 1])
    grounded = x_nodes[:, 2] < surface + 0.05
    assert 5 < grounded.sum() < len(x_nodes) - 5  # part of it rests on the bumps
    depth = (surface - x_nodes[:, 2]) * seabed.normal_z(x_nodes)
    inner = np.flatnonzero(grounded)[1:-2]  # away from the anchor and the touchdown
    # at MoorDyn's penetration under the line's weight, w / k, where the surface is smooth; a
    # string across a cell's edge (a kink of the bilinear surface) presses into it or spans it
    w_over_k = net.line_list()[0]["w"] / seabed.stiffness
    assert np.median(depth[inner]) == pytest.approx(w_over_k, rel=0.05)
    assert np.abs(depth[inner]).max() < 0.02  # on the bumps, not metres off
    assert np.abs(result.x[-1] - result.x[0]).max() < 1e-6  # and stays at rest
    static = MooringNetwork(moordyn=str(tmp_path / "bridle.txt"))  # by steps from the flat seabed to the bumps
    x_static = static.solve().x[static.layout()[1][0]]
    on = x_static[:, 2] < seabed.bathymetry.height(x_static[:, 0], x_static[:, 1]) + 0.05
    assert 5 < on.sum() < len(x_static) - 5
    gap = seabed.bathymetry.height(x_static[on, 0], x_static[on, 1]) - x_static[on, 2]
    assert np.abs(gap).max() < 0.02 and abs(np.median(gap)) < 1e-3  # on the surface: the static penalty is stiff
    with pytest.raises(InputError) as err:
        (tmp_path / "bridle2.txt").write_text(text.replace("bumps.txt  SeafloorFile", "nothing.txt  SeafloorFile"))
        read_input(tmp_path / "bridle2.txt")
    assert "a seafloor file that exists" in err.value.expected


def test_a_mooring_line_takes_the_grid_as_the_network_does(tmp_path):
    """``mooring-line --set bathymetry=FILE``: on a plane of the grid, the line's own sloped
    seabed's equilibrium; in water on a flat grid under surge, the flat seabed's run."""
    sloped = MooringLine(seabed_slope=5.0, CB=0.0, n_points=60)
    on_grid = sloped.with_settings(seabed_slope=0.0, bathymetry=plane_grid(tmp_path, 5.0, sloped.z, sloped.x))
    a, b = sloped.summary(sloped.solve()), on_grid.summary(on_grid.solve())
    assert [b["fBH"], b["fBV"]] == pytest.approx([a["fBH"], a["fBV"]], rel=1e-7)
    assert b["seabed_penetration"] < 1e-3 and on_grid.exact() is None
    motion = dict(analysis="dynamic", n_points=20, dt=0.1, t_end=8.0, surge_amplitude=3.0, surge_period=8.0, CB=0.5)
    flat = MooringLine(**motion)
    floor = write_grid(tmp_path / "flat.txt", [-100.0, 500.0], [-100.0, 100.0], np.full((2, 2), -flat.z))
    Ta = np.array(flat.summary(flat.solve())["fairlead_tension"])
    Tb = np.array(MooringLine(bathymetry=floor, **motion).summary(MooringLine(bathymetry=floor, **motion).solve())[
        "fairlead_tension"])
    assert np.abs(Tb - Ta).max() < 1e-7 * Ta.max()  # the sliding friction (CB) in the tangent plane: horizontal
    with pytest.raises(InputError) as err:
        MooringLine(bathymetry=floor, seabed_slope=3.0)
    assert "without seabed_slope" in err.value.expected
