"""Waves: the dispersion relation, the Airy field against its textbook closed form, the
conditions linear theory must meet, Wheeler stretching, JONSWAP seas, MoorDyn's
components file, and the wave loads (compiled against numpy, tangents against finite
differences, a fluid particle's orbit, the mooring problems' keys)."""
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from cosserat_strings.elements.point_mass import PointMass
from cosserat_strings.framework import InputError, Model, create_integrator
from cosserat_strings.framework.core import jit
from cosserat_strings.framework.core.compiled import NoForce, add_step_system
from cosserat_strings.problems.mooring_line import MooringLine
from cosserat_strings.problems.mooring_network import MooringNetwork
from cosserat_strings.problems.water.hydrodynamics import (AddedMass, Current, EmergedBuoyancy, MorisonDrag,
                                                           PointDrag, PointWaveInertia, WaveInertia)
from cosserat_strings.problems.water.seabed import Seabed
from cosserat_strings.problems.water.waves import Sea, jonswap, sea_kinematics, wave_number

G = 9.81
needs_numba = pytest.mark.skipif(not jit.available(), reason="numba is not installed: the numpy route runs alone")


def test_wave_number_solves_the_dispersion_relation_and_meets_its_limits():
    omega = np.array([0.05, 0.3, 0.9, 2.0, 6.0])
    for h in (0.5, 30.0, 5000.0):
        k = wave_number(omega, h, G)
        np.testing.assert_allclose(G * k * np.tanh(k * h), omega**2, rtol=1e-13)
        root = [scipy.optimize.brentq(lambda q: G * q * math.tanh(q * h) - w * w, 1e-12, 1e3, xtol=1e-300, rtol=1e-15) for w in omega]
        np.testing.assert_allclose(k, root, rtol=1e-11)
    np.testing.assert_allclose(wave_number(omega[2:], 5000.0, G), omega[2:] ** 2 / G, rtol=1e-12)  # deep water
    shallow = wave_number(np.array([0.01]), 0.5, G)[0]  # kh ~ 2e-3: k = w / sqrt(g h) (1 + (kh)^2 / 6)
    assert shallow == pytest.approx(0.01 / math.sqrt(G * 0.5), rel=1e-5)
    assert wave_number(np.array([0.0]), 30.0, G)[0] == 0.0


def _airy(H, T, h, x, z, t):
    """The textbook Airy wave (Dean and Dalrymple), eta = H/2 cos(kx - wt), z up from the mean level."""
    w = 2 * math.pi / T
    k = wave_number(np.array([w]), h, G)[0]
    th = k * x - w * t
    c, s = math.cosh(k * (z + h)) / math.sinh(k * h), math.sinh(k * (z + h)) / math.sinh(k * h)
    return (H / 2 * math.cos(th), np.array([math.pi * H / T * c * math.cos(th), math.pi * H / T * s * math.sin(th)]),
            np.array([2 * math.pi**2 * H / T**2 * c * math.sin(th), -2 * math.pi**2 * H / T**2 * s * math.cos(th)]))


def test_regular_wave_is_the_textbook_airy_wave_where_the_surface_is_at_its_mean():
    H, T, h, surface = 2.0, 8.0, 30.0, 30.0
    sea = Sea.regular(H, T, depth=h, surface=surface, g=G)
    w, k = 2 * math.pi / T, sea.k[0]
    for z in (-25.0, -10.0, -1.0, 0.0):
        for t in (0.0, 1.3, 5.9):
            x = (w * t + math.pi / 2) / k  # a zero crossing: Wheeler's stretch is the identity there
            eta, u, a = _airy(H, T, h, x, z, t)
            assert sea.elevation(x, 0.0, t) == pytest.approx(eta, abs=1e-12)
            got_u, got_a = sea.kinematics(np.array([[x, z + surface]]), t)
            np.testing.assert_allclose(got_u[0], u, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(got_a[0], a, rtol=1e-12, atol=1e-12)
    # in 3-D, a wave at 30 degrees: the horizontal velocity along its direction
    sea3 = Sea.regular(H, T, 30.0, depth=h, surface=surface, g=G)
    p = np.array([[3.0, -4.0, 20.0]])
    u3, _ = sea3.kinematics(p, 2.0)
    assert u3[0, 1] / u3[0, 0] == pytest.approx(math.tan(math.radians(30.0)), rel=1e-12)


def test_small_waves_are_incompressible_irrotational_and_move_the_surface():
    sea = Sea.jonswap_sea(1e-4, 7.0, n_components=16, direction=25.0, depth=40.0, surface=40.0, g=G)
    rng = np.random.default_rng(3)
    d = 1e-4
    for p in rng.uniform([-50.0, -50.0, 2.0], [50.0, 50.0, 38.0], size=(5, 3)):
        t = float(rng.uniform(0, 30))
        grad = np.empty((3, 3))
        for q in range(3):
            step = np.zeros(3)
            step[q] = d
            grad[:, q] = (sea.kinematics((p + step)[None], t)[0][0] - sea.kinematics((p - step)[None], t)[0][0]) / (2 * d)
        scale = np.abs(grad).max()
        assert abs(np.trace(grad)) <= 1e-4 * scale  # div u = 0 (to the stretch's O(kA))
        np.testing.assert_allclose(grad - grad.T, 0.0, atol=1e-4 * scale)  # curl u = 0
        dudt = (sea.kinematics(p[None], t + 1e-4)[0] - sea.kinematics(p[None], t - 1e-4)[0]) / 2e-4
        np.testing.assert_allclose(sea.kinematics(p[None], t)[1], dudt, rtol=0, atol=1e-4 * np.abs(dudt).max())
    x, y, t = 12.0, -7.0, 4.0  # the kinematic surface condition: d eta / dt = u_z at the mean level
    deta = (sea.elevation(x, y, t + 1e-4) - sea.elevation(x, y, t - 1e-4)) / 2e-4
    assert sea.kinematics(np.array([[x, y, 40.0]]), t)[0][0, 2] == pytest.approx(deta, rel=1e-4)


def test_wheeler_stretching_carries_the_mean_level_to_the_crest_and_holds_above():
    sea = Sea.regular(4.0, 9.0, depth=25.0, surface=0.0, g=G)
    w, k = 2 * math.pi / 9.0, sea.k[0]
    crest = sea.kinematics(np.array([[0.0, 2.0]]), 0.0)[0][0]  # the crest at x = 0, t = 0: 2 m up
    assert crest[0] == pytest.approx(w * 2.0 / math.tanh(k * 25.0), rel=1e-12)  # the mean level's speed
    above = sea.kinematics(np.array([[0.0, 3.5]]), 0.0)[0][0]
    np.testing.assert_allclose(above, crest, rtol=1e-12)
    bottom = sea.kinematics(np.array([[1.0, -25.0], [7.0, -25.0]]), 3.0)[0]
    np.testing.assert_allclose(bottom[:, 1], 0.0, atol=1e-14)  # no flow through the seabed


@pytest.mark.parametrize("dim", [2, 3])
def test_kinematic_gradients_match_finite_differences_and_the_compiled_field(dim):
    sea = Sea.jonswap_sea(5.0, 9.0, n_components=12, direction=20.0 if dim == 3 else 0.0, depth=60.0,
                          surface=60.0, origin=(10.0, 0.0), g=G)
    P = np.array([[5.0, 3.0, 58.0], [-30.0, -8.0, 20.0], [12.0, 1.0, 61.0]])[:, [0, 1, 2] if dim == 3 else [0, 2]]
    t = 7.3
    u, a, Gu, Ga = sea.kinematics(P, t, gradient=True)
    h = 1e-5
    for i in range(len(P)):
        for q in range(dim):
            step = np.zeros(dim)
            step[q] = h
            (up, ap), (um, am) = sea.kinematics(P[i] + step, t), sea.kinematics(P[i] - step, t)
            np.testing.assert_allclose(Gu[i][:, q], (up - um) / (2 * h), rtol=0, atol=1e-7 * np.abs(Gu[i]).max())
            np.testing.assert_allclose(Ga[i][:, q], (ap - am) / (2 * h), rtol=0, atol=1e-7 * np.abs(Ga[i]).max())
    if jit.available():
        rec = sea.compiled()
        for i, p in enumerate(P):
            cu, ca, cg, cga = sea_kinematics(rec, p[0], p[1] if dim == 3 else 0.0, p[-1], t, True)
            keep = [0, 1, 2] if dim == 3 else [0, 2]
            np.testing.assert_allclose(np.array(cu)[keep], u[i], rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(np.array(ca)[keep], a[i], rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(np.array(cg).reshape(3, 3)[np.ix_(keep, keep)], Gu[i], rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(np.array(cga).reshape(3, 3)[np.ix_(keep, keep)], Ga[i], rtol=1e-12,
                                       atol=1e-15)


def test_jonswap_sea_has_its_height_its_peak_and_its_seed():
    Hs, Tp, gamma = 3.0, 10.0, 3.3
    wp = 2 * math.pi / Tp
    m0, _ = scipy.integrate.quad(lambda w: float(jonswap(np.array([w]), Hs, Tp, gamma)[0]), 0.0, 50 * wp, limit=400)
    assert 4 * math.sqrt(m0) == pytest.approx(Hs, rel=0.02)  # DNV's normalisation of the peak factor
    grid = np.linspace(0.5 * wp, 3 * wp, 20001)
    assert grid[np.argmax(jonswap(grid, Hs, Tp, gamma))] == pytest.approx(wp, rel=1e-3)
    sea = Sea.jonswap_sea(Hs, Tp, gamma, seed=4, n_components=200, depth=80.0, surface=0.0, g=G)
    assert sea.significant_height == pytest.approx(Hs, rel=1e-12)
    t = np.arange(0.0, 3000.0, 0.5)  # the record's variance is the spectrum's (one repeat period)
    eta = np.array([sea.elevation(0.0, 0.0, ti) for ti in t])
    assert 4 * eta.std() == pytest.approx(Hs, rel=0.05)
    again = Sea.jonswap_sea(Hs, Tp, gamma, seed=4, n_components=200, depth=80.0, surface=0.0, g=G)
    other = Sea.jonswap_sea(Hs, Tp, gamma, seed=5, n_components=200, depth=80.0, surface=0.0, g=G)
    np.testing.assert_array_equal(again.phi, sea.phi)
    assert not np.allclose(other.phi, sea.phi)
    with pytest.raises(InputError, match="gamma"):
        Sea.jonswap_sea(Hs, Tp, 0.5, depth=80.0)


def test_components_file_is_read_as_moordyn_reads_it_and_bad_rows_are_named(tmp_path):
    f = tmp_path / "wave_frequencies.txt"
    f.write_text("0.0 0.0 0.0\n0.5 0.3 0.4\n1.0 -0.2 0.0 0.5\n")
    sea = Sea.from_file(f, depth=50.0, g=G)
    np.testing.assert_allclose(sea.A, [0.0, 0.5, 0.2])
    np.testing.assert_allclose(sea.phi, [0.0, math.atan2(0.4, 0.3), math.pi])
    np.testing.assert_allclose(sea.beta, [0.0, 0.0, 0.5])
    zeta = sea.elevation(0.0, 0.0, 2.0)
    assert zeta == pytest.approx(0.5 * math.sin(1.0 + math.atan2(0.4, 0.3)) + 0.2 * math.sin(2.0 + math.pi))
    f.write_text("0.0 0.0 0.0\n0.5 0.3 x\n")
    with pytest.raises(InputError, match=r"line 2, column 1"):
        Sea.from_file(f, depth=50.0)
    f.write_text("0.3 0.0 0.0\n0.5 0.3 0.1\n")
    with pytest.raises(InputError, match="omega = 0"):
        Sea.from_file(f, depth=50.0)


def test_a_neutrally_buoyant_point_without_drag_follows_the_waters_orbit():
    """A point of mass rho V (and added mass Ca rho V) pushed by (1 + Ca) rho V a_w moves with the
    water: released with the water's velocity, it traces linear theory's ellipse, semi-axes
    A cosh k(z + h) / sinh kh and A sinh k(z + h) / sinh kh, closing after a period."""
    rho, V, Ca, H, T, h = 1025.0, 0.2, 0.8, 0.1, 6.0, 20.0
    sea = Sea.regular(H, T, depth=h, surface=h, g=G)
    k, w = sea.k[0], 2 * math.pi / T
    x0 = np.array([[0.0, 12.0]])  # 8 m down
    u0, _ = sea.kinematics(x0, 0.0)
    group = PointMass([0], m=rho * V, volume=V, added_mass=Ca * rho * V)
    model = Model(x0, [group], loads=[PointWaveInertia(sea, rho=rho)], v0=u0)
    run = create_integrator(model, "average-acceleration", dt=T / 400, t_end=T).solve()
    path = np.asarray(run.x)[:, 0] - x0[0]
    ah = H / 2 * math.cosh(k * (x0[0, 1] - h + h)) / math.sinh(k * h)
    av = H / 2 * math.sinh(k * (x0[0, 1] - h + h)) / math.sinh(k * h)
    t = np.asarray(run.t)
    # the orbit about its centre (x0 + A_h at t = 0 is the crest's phase: xi = A_h sin(wt) ... )
    expect = np.stack([ah * np.sin(w * t), av * (np.cos(w * t) - 1.0)], axis=1)
    np.testing.assert_allclose(path, expect, rtol=0, atol=0.02 * ah)  # linear theory's O(kA) and the step's
    assert np.linalg.norm(path[-1]) <= 0.02 * ah  # closed after a period


def _wave_line(dim, waves_on):
    """A short line in waves with the wave loads ``waves_on`` (names) on it, at a state off its rest."""
    p = MooringLine(n_points=10, x=400.0, z=200.0, surge_amplitude=2.0, dim=dim, analysis="dynamic",
                    mass_per_length=28.4, diameter=0.09, EA=5e7, BA=3e5)
    base = p.build()
    sea = Sea.jonswap_sea(6.0, 9.0, n_components=12, direction=20.0 if dim == 3 else 0.0, depth=200.0,
                          surface=200.0, origin=(400.0, 0.0), g=G)
    keep = [ld for ld in base.loads if not isinstance(ld, (MorisonDrag, Seabed, AddedMass)) and ld.constant_force]
    current = Current(profile=[[0.0, 0.3, 0.1, 0.0], [150.0, 0.8, -0.2, 0.05], [200.0, 1.0, 0.0, 0.0]])
    loads = {"drag": MorisonDrag(0.09, Cdn=1.2, Cdt=0.3, waves=sea),
             "drag in a current": MorisonDrag(0.09, Cdn=1.7, Cdt=0.1, waves=sea, current=current),
             "push": WaveInertia(0.09, sea, Can=1.1, Cat=0.4), "emerged": EmergedBuoyancy(0.09, sea)}
    model = base.with_loads(keep + [loads[name] for name in waves_on])
    rng = np.random.default_rng(7)
    x = model.X + rng.normal(scale=0.3, size=model.X.shape)
    return model, x, rng.normal(scale=0.5, size=x.shape), rng.normal(scale=0.2, size=x.shape)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("load", ["drag", "drag in a current", "push"])
def test_wave_load_tangents_are_the_finite_differences_of_their_forces(dim, load):
    """On a line wholly under water (the wet part's own change with the positions is left out of
    the tangents; the lost buoyancy has none): through the direction and the water's gradient."""
    model, x, v, a = _wave_line(dim, [load])
    asm = model.assembler(storage="banded")
    t, fr, h = 7.3, model.free, 1e-4  # central differences: truncation 1e-8 of the largest entry, round-off below
    x[:, -1] -= 12.0
    fd = np.zeros((fr.size, fr.size))
    for j in range(fr.size):
        xp, xm = x.reshape(-1).copy(), x.reshape(-1).copy()
        xp[fr[j]] += h
        xm[fr[j]] -= h
        fd[:, j] = ((asm.external_force(xp.reshape(x.shape), t, v, a)
                     - asm.external_force(xm.reshape(x.shape), t, v, a)) / (2 * h))[fr]
    K = asm.as_matrix(asm.external_tangent(x, t, v, a))
    K = K.toarray() if hasattr(K, "toarray") else np.asarray(K)
    np.testing.assert_allclose(K, fd, rtol=0, atol=1e-7 * np.abs(fd).max())


@needs_numba
@pytest.mark.parametrize("dim", [2, 3])
def test_wave_loads_compiled_equal_numpy_where_the_line_leaves_the_water(dim):
    """Every wave load on one line (one compiled pass), its top elements partly out of the water."""
    model, x, v, a = _wave_line(dim, ["drag", "drag in a current", "push", "emerged"])
    asm = model.assembler(storage="banded")
    t = 7.3
    x[-3:, -1] = 199.0 + np.array([-0.8, 0.5, 1.7])
    wet = model.loads[-1].waves.wet_fraction(x[-4:-1], x[-3:], t)
    assert np.any((wet > 0.0) & (wet < 1.0))
    group = model.groups[0]
    records = tuple(ld.compiled(group) for ld in model.loads if not ld.constant_force)
    layout = (1, model.n_free, asm.bandwidth, np.zeros(0, dtype=np.int64))
    w, kv = 0.9, 37.0
    f_int, f_ext, K = np.zeros(model.n_dofs), asm.constant_external_force(), np.zeros(asm.size + 1)
    add_step_system((x, v, a, t), group.compiled_force(), records, (group.conn, model.eq, layout), (w, kv, 0.0),
                    (f_int, f_ext), K)
    reference = asm.external_force(x, t, v, a)
    np.testing.assert_allclose(f_ext, reference, rtol=0, atol=1e-12 * np.abs(reference).max())
    share = w * (asm.internal_force_and_stiffness(x).stiffness - asm.external_tangent(x, t, v, a)) \
        + kv * asm.external_damping(x, t, v)
    np.testing.assert_allclose(K[:asm.size], share, rtol=0, atol=1e-12 * np.abs(share).max())


@needs_numba
def test_point_loads_in_waves_compiled_equal_numpy():
    sea = Sea.regular(3.0, 8.0, 40.0, depth=60.0, surface=60.0, g=G)
    X = np.array([[0.0, 0.0, 50.0], [10.0, 5.0, 40.0], [20.0, -3.0, 58.0]])
    group = PointMass([0, 1, 2], m=[10.0, 20.0, 5.0], volume=[0.01, 0.02, 0.005], added_mass=[5.0, 8.0, 2.0])
    loads = [PointDrag(3.5, current=Current([0.3, 0.1, 0.0]), waves=sea), PointWaveInertia(sea)]
    model = Model(X, [group], loads=loads)
    asm = model.assembler(storage="banded")
    v = np.random.default_rng(2).normal(scale=0.7, size=X.shape)
    layout = (1, model.n_free, asm.bandwidth, np.zeros(0, dtype=np.int64))
    f_int, f_ext, K = np.zeros(model.n_dofs), np.zeros(model.n_dofs), np.zeros(asm.size + 1)
    add_step_system((X, v, np.zeros_like(X), 3.1), NoForce(group.n_elems), tuple(ld.compiled(group) for ld in loads),
                    (group.conn, model.eq, layout), (0.9, 37.0, 0.0), (f_int, f_ext), K)
    reference = asm.external_force(X, 3.1, v)
    np.testing.assert_allclose(f_ext, reference, rtol=0, atol=1e-12 * np.abs(reference).max())
    share = -0.9 * asm.external_tangent(X, 3.1, v) + 37.0 * asm.external_damping(X, 3.1, v)
    np.testing.assert_allclose(K[:asm.size], share, rtol=0, atol=1e-12 * np.abs(share).max())


def test_a_mooring_line_in_a_regular_wave_pulls_at_the_wave_period():
    T = 8.0
    p = MooringLine(analysis="dynamic", surge_amplitude=0.0, wave_height=4.0, wave_period=T, n_points=20,
                    t_end=64.0, dt=0.1, integrator="hht-alpha:-0.1", ramp=8.0)
    result = p.solve()
    s = p.summary(result)
    t = np.asarray(s["t"])
    sea = p.sea_here()
    np.testing.assert_allclose(s["wave_elevation"], [sea.elevation(p.x, 0.0, ti) for ti in t], rtol=1e-12)
    assert max(s["wave_elevation"]) == pytest.approx(2.0, rel=1e-3)
    after = t >= 24.0
    tension = np.asarray(s["fairlead_tension"])[after]
    spectrum = np.abs(np.fft.rfft(tension - tension.mean()))
    freq = np.fft.rfftfreq(tension.size, 0.1)
    assert freq[np.argmax(spectrum)] == pytest.approx(1.0 / T, abs=1.0 / (t[after][-1] - t[after][0]))
    assert tension.max() - tension.min() > 1e-3 * tension.mean()  # the waves move the line
    still = MooringLine(analysis="dynamic", surge_amplitude=0.0, n_points=20, t_end=8.0, dt=0.1)
    assert "wave_elevation" not in still.summary(still.solve())


def test_wave_keys_build_their_seas_and_a_moordyn_file_reads_its_components(tmp_path):
    p = MooringLine(analysis="dynamic", waves="jonswap", Hs=3.0, Tp=11.0, n_components=40, seed=2)
    sea = p.sea_here()
    assert sea.omega.size == 40 and sea.significant_height == pytest.approx(3.0)
    assert sea.surface == p.z and sea.depth == p.z
    with pytest.raises(InputError, match="wave_height"):
        MooringLine(analysis="dynamic", waves="regular").sea_here()
    with pytest.raises(InputError, match="waves"):
        MooringLine(waves="nowhere.txt")
    text = (tmp_path / "case.txt")
    body = """--------------------- MoorDyn Input File ------------------------------------
a chain in waves
----------------------- LINE TYPES ------------------------------------------
TypeName   Diam    Mass/m     EA         BA/-zeta    EI         Cd     Ca     CdAx    CaAx
(name)     (m)     (kg/m)     (N)        (N-s/-)     (N-m^2)    (-)    (-)    (-)     (-)
chain      0.252   70        1.674e9    -1.0        0          1.37   1.0    0.64    0.0
---------------------- POINTS --------------------------------
ID    Type      X       Y       Z       Mass   Volume  CdA    Ca
(#)   (-)       (m)     (m)     (m)     (kg)   (mˆ3)   (m^2)  (-)
1     Fixed     -400    0.0     -50.0    0      0       0      0
2     Vessel    0.0     0.0     0.0     0      0       0      0
---------------------- LINES ----------------------------------------
ID   LineType   AttachA  AttachB  UnstrLen  NumSegs  LineOutputs
(#)   (name)     (#)      (#)       (m)       (-)     (-)
1     chain      1        2         410       20      -
---------------------- OPTIONS -----------------------------------------
50            WtrDpth              water depth (m)
7             WaveKin              the wave kinematics
------------------------- need this line --------------------------------------
"""
    text.write_text(body)
    with pytest.raises(InputError, match="wave_frequencies.txt"):
        MooringNetwork(moordyn=str(text))
    (tmp_path / "wave_frequencies.txt").write_text("0 0 0\n0.6283 0.5 0.0\n")
    net = MooringNetwork(moordyn=str(text), analysis="dynamic")
    sea = net.sea_here()
    assert sea.A[1] == pytest.approx(0.5) and sea.surface == 50.0 and sea.depth == 50.0
    text.write_text(body.replace("7             WaveKin", "3             WaveKin"))
    with pytest.raises(InputError, match="WaveKin 0"):
        MooringNetwork(moordyn=str(text))


def test_spread_mooring_in_waves_has_the_wave_loads_and_its_sea():
    from cosserat_strings.problems.spread_mooring import SpreadMooring

    p = SpreadMooring(analysis="dynamic", wave_height=3.0, wave_period=9.0, wave_direction=30.0)
    sea = p.sea_here()
    assert sea.surface == p.depth and sea.depth == p.depth and sea.beta[0] == pytest.approx(math.radians(30.0))
    kinds = {type(ld) for ld in p.build().loads}
    assert {WaveInertia, EmergedBuoyancy, PointWaveInertia} <= kinds
    assert all(ld.waves is not None for ld in p.build().loads if isinstance(ld, (MorisonDrag, PointDrag)))
    assert not {WaveInertia, EmergedBuoyancy} & {type(ld) for ld in SpreadMooring(analysis="dynamic").build().loads}


def test_the_wavekin_7_example_is_the_bench_case(tmp_path):
    from pathlib import Path

    from cosserat_strings.problems.reports.bench.waves import write_wavekin_7

    path = write_wavekin_7(tmp_path)
    example = Path(__file__).resolve().parents[1] / "examples" / "wavekin-7"
    assert path.read_text() == (example / "wavekin-7.txt").read_text()
    assert (tmp_path / "wave_frequencies.txt").read_text() == (example / "wave_frequencies.txt").read_text()


def test_a_network_in_waves_exports_its_components_and_reads_back_the_same_sea(tmp_path):
    src = Path(__file__).resolve().parents[1] / "examples" / "oc3-hywind.txt"
    net = MooringNetwork(moordyn=str(src), analysis="dynamic", waves="jonswap", Hs=4.0, Tp=9.0, n_components=20,
                         reference=(3.0, -2.0, 320.0))
    out = tmp_path / "exported.txt"
    net.export(out)
    assert "WaveKin" in out.read_text()
    back = MooringNetwork(moordyn=str(out), analysis="dynamic")
    a, b = net.sea_here(), back.sea_here()
    for x, y, t in ((0.0, 0.0, 3.0), (-500.0, 200.0, 17.0)):  # the same surface, wherever and whenever
        assert b.elevation(x, y, t) == pytest.approx(a.elevation(x, y, t), abs=1e-12)


@needs_numba
def test_the_compiled_field_meets_the_textbook_wave_and_its_own_finite_differences():
    """The compiled kinematics held to oracles of their own, not only to the numpy field: the
    textbook Airy wave at its zero crossings, and its gradient against finite differences of itself."""
    H, T, h, surface = 2.0, 8.0, 30.0, 30.0
    sea = Sea.regular(H, T, depth=h, surface=surface, g=G)
    rec = sea.compiled()
    w, k = 2 * math.pi / T, sea.k[0]
    for z, t in ((-25.0, 0.0), (-1.0, 5.9)):
        x = (w * t + math.pi / 2) / k
        _, u, a = _airy(H, T, h, x, z, t)
        cu, ca, _, _ = sea_kinematics(rec, x, 0.0, z + surface, t, False)
        np.testing.assert_allclose([cu[0], cu[2]], u, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose([ca[0], ca[2]], a, rtol=1e-12, atol=1e-12)
    irregular = Sea.jonswap_sea(5.0, 9.0, n_components=12, direction=20.0, depth=60.0, surface=60.0, g=G).compiled()
    p, t, d = np.array([5.0, 3.0, 58.0]), 7.3, 1e-5
    _, _, Gu, Ga = sea_kinematics(irregular, *p, t, True)
    for q in range(3):
        step = np.zeros(3)
        step[q] = d
        up, ap, _, _ = sea_kinematics(irregular, *(p + step), t, False)
        um, am, _, _ = sea_kinematics(irregular, *(p - step), t, False)
        np.testing.assert_allclose(np.array(Gu).reshape(3, 3)[:, q], (np.array(up) - np.array(um)) / (2 * d),
                                   rtol=0, atol=1e-7 * np.abs(Gu).max())
        np.testing.assert_allclose(np.array(Ga).reshape(3, 3)[:, q], (np.array(ap) - np.array(am)) / (2 * d),
                                   rtol=0, atol=1e-7 * np.abs(Ga).max())
