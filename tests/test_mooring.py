"""Mooring lines: the seabed load, the elastic catenary with seabed contact and friction, and
the mooring-line problem against it (and against MoorPy where it is installed)."""
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosserat_strings.elements.cosserat_string import CosseratString
from cosserat_strings.framework import InputError, chain_connectivity
from cosserat_strings.problems.water.seabed import Seabed
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.materials.laws import Linear
from cosserat_strings.problems.mooring_line import MooringLine
from cosserat_strings.problems.water.catenaries import elastic_catenary

CASES = {  # name: (XF, ZF, L, EA, w, CB)
    "touchdown": (400.0, 200.0, 500.0, 7.51e8, 200.0, 0.0),
    "friction": (400.0, 200.0, 500.0, 7.51e8, 200.0, 0.5),
    "friction-slack-at-anchor": (400.0, 200.0, 500.0, 7.51e8, 200.0, 5.0),
    "raised-anchor-suspended": (300.0, 250.0, 420.0, 5e7, 300.0, -20.0),
    "taut-suspended": (400.0, 200.0, 460.0, 7.51e8, 200.0, 0.0),
}


def _integrate(sol, XF, ZF, L, EA, w):
    """The line's shape by integrating dx/ds = (1 + T/EA) H/T, dz/ds = (1 + T/EA) V/T from the
    touchdown (or the anchor), with V = w (s - LB) (or VA + w s): a second route to the end."""
    s0 = sol.LB
    V0 = 0.0 if sol.LB > 0 else sol.VA
    x0 = sol.profile(np.array([s0]))[0][0]

    def rhs(s, y):
        V = V0 + w * (s - s0)
        T = math.hypot(sol.H, V)
        return [(1 + T / EA) * sol.H / T, (1 + T / EA) * V / T]

    out = solve_ivp(rhs, (s0, L), [x0, 0.0], rtol=1e-12, atol=1e-9 * L)
    return out.y[0, -1], out.y[1, -1]


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_closed_form_reaches_the_fairlead_by_a_second_route(name):
    XF, ZF, L, EA, w, CB = CASES[name]
    sol = elastic_catenary(XF, ZF, L, EA, w, CB)
    x_end, z_end = _integrate(sol, XF, ZF, L, EA, w)
    assert (x_end, z_end) == pytest.approx((XF, ZF), abs=1e-7 * L)
    assert sol.VF == pytest.approx(w * (L - sol.LB) + sol.VA, rel=1e-12)  # the weight is carried somewhere
    if sol.LB > 0:  # friction takes CB w per grounded length off the anchor, never below zero
        assert sol.HA == pytest.approx(max(sol.H - max(CB, 0.0) * w * sol.LB, 0.0), abs=1e-9 * sol.H)


@pytest.mark.parametrize("name", ["touchdown", "friction", "friction-slack-at-anchor", "raised-anchor-suspended"])
def test_mooring_line_converges_to_the_elastic_catenary(name):
    XF, ZF, L, EA, w, CB = CASES[name]
    errors, ns = [], [20, 40, 80, 160, 320]
    for n in ns:
        p = MooringLine(x=XF, z=ZF, length=L, EA=EA, w=w, CB=CB, n_points=n)
        s = p.summary(p.solve())
        errors.append(max(p.errors(s, p.exact(), None).values()))
    slope = -np.polyfit(np.log(ns), np.log(errors), 1)[0]
    assert slope > 1.8, (errors, slope)  # second order (the touchdown's place in its element makes it uneven)
    assert errors[-1] < 2e-5


def test_the_supports_and_the_seabed_carry_the_weight():
    p = MooringLine(CB=0.5, n_points=60)
    s = p.summary(p.solve())
    assert s["fAV"] - s["fBV"] + s["seabed_reaction"] == pytest.approx(p.w * p.length, rel=1e-10)
    ex = p.exact()
    assert s["LBot"] == pytest.approx(ex["LBot"], rel=1e-3) and s["seabed_penetration"] < 1e-9 * p.length


def test_friction_leaves_the_line_slack_at_the_anchor_where_it_suffices():
    p = MooringLine(CB=5.0, n_points=80)
    res = p.solve()
    s, ex = p.summary(res), p.exact()
    assert ex["fAH"] == 0.0 and abs(s["fAH"]) < 1e-9 * abs(ex["fBH"])
    T = res.model.groups[0].tension(res.x)
    slack_to = ex["LBot"] - abs(ex["fBH"]) / (p.CB * p.w)  # tension zero from the anchor to here
    mid = (np.arange(p.n_points) + 0.5) * p.length / p.n_points
    assert np.all(np.abs(T[mid < slack_to - p.length / p.n_points]) < 1e-6 * abs(ex["fBH"]))


def test_a_nearly_inextensible_line_solves_from_the_default_start():
    p = MooringLine(EA=1e8 * 200.0 * 500.0, n_points=100, CB=0.5)  # EA / (w L) = 1e8
    res = p.solve()
    assert "stiffness continuation" in res.strategy and not res.flags
    assert max(p.errors(p.summary(res), p.exact(), None).values()) < 2e-4


def test_seabed_tangent_matches_its_force():
    rng = np.random.default_rng(3)
    n = 12
    X = np.zeros((n + 1, 2))
    X[:, 0] = np.linspace(0.0, 10.0, n + 1)
    g = CosseratString(chain_connectivity(n + 1), P=500.0, rho0=1.0, material=Linear(), D=10.0 / n)
    g.setup(X)
    x = X * 1.02
    x[:, 1] = 0.05 * rng.normal(size=n + 1)  # some nodes below the seabed, some above
    bed = Seabed(z=0.0, stiffness=400.0, friction=0.7, direction=(1.0, 0.0), smoothing=0.02)
    K = bed.element_tangents(g, x, 0.0)
    h = 1e-7
    for e in range(n):
        for i, (node, k) in enumerate([(a, c) for a in range(2) for c in range(2)]):
            xp, xm = x.copy(), x.copy()
            xp[g.conn[e, node], k] += h
            xm[g.conn[e, node], k] -= h
            col = (bed.element_forces(g, xp, 0.0)[e] - bed.element_forces(g, xm, 0.0)[e]).ravel() / (2 * h)
            np.testing.assert_allclose(K[e][:, i], col, rtol=1e-5, atol=1e-6 * np.abs(K).max())


def test_mooring_line_from_the_command_line(capsys):
    code = main(["run", "mooring-line", "--set", "CB=0.5", "--set", "n_points=30", "--json"])
    rec = json.loads(capsys.readouterr().out)
    assert code == 0 and set(rec["result"]) >= {"fAH", "fAV", "fBH", "fBV", "LBot", "tension"}
    assert rec["result"]["fBH"] < 0 < rec["result"]["fAH"] and rec["error"]["fBH"] < 1e-3
    code = main(["run", "mooring-line", "--set", "z=-5"])
    assert code == 2 and "seabed" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["touchdown", "friction", "friction-slack-at-anchor", "raised-anchor-suspended",
                                  "taut-suspended"])
def test_against_moorpy(name):
    moorpy = pytest.importorskip("moorpy.Catenary", reason="moorpy is not installed (pip install '.[peers]')")
    XF, ZF, L, EA, w, CB = CASES[name]
    fAH, fAV, fBH, fBV, info = moorpy.catenary(XF, ZF, L, EA, w, CB=CB, Tol=1e-10, MaxIter=200)
    sol = elastic_catenary(XF, ZF, L, EA, w, CB)
    scale = math.hypot(fBH, fBV)
    ours_exact = (sol.HA, sol.VA, -sol.H, -sol.VF)
    assert np.allclose(ours_exact, (fAH, fAV, fBH, fBV), rtol=0, atol=1e-6 * scale)
    assert sol.LB == pytest.approx(info["LBot"], abs=1e-6 * L)
    p = MooringLine(x=XF, z=ZF, length=L, EA=EA, w=w, CB=CB, n_points=200)
    s = p.summary(p.solve())
    fe = (s["fAH"], s["fAV"], s["fBH"], s["fBV"])
    assert np.allclose(fe, (fAH, fAV, fBH, fBV), rtol=0, atol=1e-4 * scale)  # the discretisation error at N = 200
    assert s["LBot"] == pytest.approx(info["LBot"], abs=1e-4 * L)


def test_paraview_shows_the_seabed_force(tmp_path, capsys):
    import meshio

    code = main(["run", "mooring-line", "--set", "CB=0.5", "--set", "n_points=30", "--vtu", "--out", str(tmp_path),
                 "--quiet"])
    assert code == 0
    mesh = meshio.read(tmp_path / "mooring-line_000001.vtu")
    f = mesh.point_data["seabed_force"]
    p = MooringLine(CB=0.5, n_points=30)
    s = p.summary(p.solve())
    # solved in the x-z plane as 2-D and written padded: the vertical is the second coordinate
    assert f[:, 1].sum() == pytest.approx(s["seabed_reaction"], rel=1e-9)  # the vertical part is the reaction
    assert np.all(f[:, 0] <= 1e-12)  # friction pulls towards the anchor, never away


CHAIN_WIRE_CHAIN = [{"length": 100.0, "EA": 5e8, "w": 1000.0}, {"length": 300.0, "EA": 4e7, "w": 50.0},
                    {"length": 100.0, "EA": 5e8, "w": 1000.0}]


@pytest.mark.parametrize("case", ["touchdown", "suspended"])
def test_a_line_of_segments_converges_to_the_segmented_elastic_catenary(case):
    """Chain, wire, chain, each its own group and line type: the end forces converge at second
    order to the segmented elastic catenary (closed form per segment, computed independently),
    touching down on the bottom chain's seabed or hanging from a raised anchor."""
    if case == "touchdown":
        kw = dict(x=400.0, z=200.0, CB=0.0, segments=CHAIN_WIRE_CHAIN)
        sizes = (50, 100, 200)
    else:
        segs = [{"length": 50.0, "EA": 5e8, "w": 500.0}, {"length": 380.0, "EA": 4e7, "w": 50.0},
                {"length": 50.0, "EA": 5e8, "w": 500.0}]
        kw = dict(x=400.0, z=200.0, CB=-30.0, segments=segs)
        sizes = (48, 96, 192)
    errors = []
    for n in sizes:
        p = MooringLine(n_points=n, **kw)
        result = p.solve()
        assert len(result.model.groups) == 3 and p.length == pytest.approx(500.0 if case == "touchdown" else 480.0)
        e = p.errors(p.summary(result), p.exact(), None)
        errors.append(max(e["fAH"], e["fAV"], e["fBH"], e["fBV"]))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 2e-5 and orders.min() > 1.8  # measured: 1.2e-5, 2.05, 1.99 / 8.4e-6, 2.0, 2.0
    if case == "touchdown":
        assert p.exact()["LBot"] == pytest.approx(p.summary(result)["LBot"], abs=0.05)  # on the wire: 129.6 m


def test_one_segment_is_the_line_itself():
    plain = MooringLine(x=400.0, z=200.0, n_points=30)
    one = plain.with_settings(segments=[{"length": 500.0}])
    a, b = plain.summary(plain.solve()), one.summary(one.solve())
    for key in ("fAH", "fAV", "fBH", "fBV", "LBot"):
        assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-9 * abs(a["fBH"]))


def test_a_line_of_segments_in_water_starts_at_rest_in_its_equilibrium():
    """analysis=dynamic with segments: each segment's mass, diameter and loads on its own group;
    without motion the line stays at rest in its static start."""
    segs = [{"length": 100.0, "EA": 5e8, "mass_per_length": 110.0, "diameter": 0.15},
            {"length": 300.0, "EA": 4e7, "mass_per_length": 8.0, "diameter": 0.05},
            {"length": 100.0, "EA": 5e8, "mass_per_length": 110.0, "diameter": 0.15}]
    p = MooringLine(analysis="dynamic", segments=segs, n_points=25, surge_amplitude=0.0, dt=0.2, t_end=2.0)
    traj = p.solve()
    assert len(traj.model.groups) == 3
    assert np.abs(traj.v).max() < 1e-6 and np.ptp(p.summary(traj)["fairlead_tension"]) < 1e-6 * p.summary(traj)[
        "fairlead_tension"][0]


def test_segments_are_checked():
    with pytest.raises(InputError, match="segments"):
        MooringLine(segments=[{"EA": 1e8}])  # no length
    with pytest.raises(InputError, match="segments"):
        MooringLine(segments=[{"length": 100.0, "colour": "red"}])
    with pytest.raises(InputError, match="segments"):
        MooringLine(segments=[{"length": -1.0}])


@pytest.mark.parametrize("junctions", [[None, {"mass": 2000.0, "volume": 0.2}], [None, {"mass": 1000.0, "volume": 3.0}],
                                       [{"mass": 3000.0}, None]], ids=["clump", "buoy", "clump-on-the-seabed"])
def test_points_at_the_joints_converge_to_the_segmented_catenary_with_point_loads(junctions):
    """A clump weight or a buoy where two segments join (a point mass with a volume, weighed by
    gravity and pushed up by buoyancy): the end forces converge at second order to the segmented
    catenary whose vertical force jumps by the point's net weight there (the clump on the seabed
    is carried by it). Measured: 7.8e-6 (orders 2.5, 2.0), 5.4e-5 (2.0, 2.1), 1.2e-5 (2.1, 2.0)."""
    errors = []
    for n in (50, 100, 200):
        p = MooringLine(x=400.0, z=200.0, segments=CHAIN_WIRE_CHAIN, junctions=junctions, n_points=n)
        result = p.solve()
        assert len(result.model.groups) == 4
        e = p.errors(p.summary(result), p.exact(), None)
        errors.append(max(e["fAH"], e["fAV"], e["fBH"], e["fBV"]))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-4 and orders.min() > 1.8
    assert e["LBot"] < 5e-4


def test_a_point_load_at_a_joint_is_a_short_heavy_segment():
    """The closed form's jump at a joint, against a second route: the same load spread over a
    segment 1e-7 long (its weight per length 1e11 times larger)."""
    from cosserat_strings.problems.water.catenaries import segmented_catenary

    segs = [(100.0, 5e8, 1000.0), (300.0, 4e7, 50.0), (100.0, 5e8, 1000.0)]
    for P in (1e4, -4e4):
        a = segmented_catenary(400.0, 200.0, segs, joints=(0.0, P))
        b = segmented_catenary(400.0, 200.0, segs[:2] + [(1e-7, 5e8, P / 1e-7)] + segs[2:])
        assert a[0] == pytest.approx(b[0], rel=1e-6) and a[1] == pytest.approx(b[1], rel=1e-6)
        assert a[3] == pytest.approx(b[3], rel=1e-6)
    lifted = segmented_catenary(400.0, 200.0, segs, joints=(-2e5, 0.0))  # a buoy on the bottom chain's top
    assert lifted[3] < 100.0  # lifts it off the seabed: it is never left on the grounded part


def test_junctions_are_checked():
    with pytest.raises(InputError, match="junctions"):
        MooringLine(segments=CHAIN_WIRE_CHAIN, junctions=[{"mass": 1.0}])  # two joints
    with pytest.raises(InputError, match=r"junctions\[1\]"):
        MooringLine(segments=CHAIN_WIRE_CHAIN, junctions=[None, {"volume": 1.0}])  # no mass
    with pytest.raises(InputError, match=r"junctions\[0\].mass"):
        MooringLine(segments=CHAIN_WIRE_CHAIN, junctions=[{"mass": -5.0}, None])
    with pytest.raises(InputError, match=r"junctions\[0\]"):
        MooringLine(segments=CHAIN_WIRE_CHAIN, junctions=[{"mass": 5.0, "colour": 1}, None])
    with pytest.raises(InputError, match="junctions"):
        MooringLine(junctions=[None])  # no segments


def test_a_buoy_at_a_joint_in_water_starts_at_rest_in_its_equilibrium():
    """analysis=dynamic with a buoy (mass, volume, drag area, added mass) where the wire meets the
    top chain: the static start balances its net buoyancy, so without motion the line stays at
    rest; its node carries the point mass and the added mass in its inertia."""
    segs = [{"length": 100.0, "EA": 5e8, "mass_per_length": 110.0, "diameter": 0.15, "n_points": 10},
            {"length": 300.0, "EA": 4e7, "mass_per_length": 8.0, "diameter": 0.05, "n_points": 30},
            {"length": 100.0, "EA": 5e8, "mass_per_length": 110.0, "diameter": 0.15, "n_points": 10}]
    junctions = [None, {"mass": 1000.0, "volume": 3.0, "CdA": 2.0, "Ca": 1.0}]
    p = MooringLine(analysis="dynamic", segments=segs, junctions=junctions, surge_amplitude=0.0, dt=0.2, t_end=2.0)
    traj = p.solve()
    buoy = traj.model.groups[3]
    assert buoy.conn.ravel().tolist() == [40] and buoy.mass()[0, 0, 0] == pytest.approx(1000.0 + 1025.0 * 3.0)
    T = np.asarray(p.summary(traj)["fairlead_tension"])
    assert np.abs(traj.v).max() < 1e-6 and np.ptp(T) < 1e-6 * T[0]


@pytest.mark.parametrize("slope", [5.0, -5.0])
def test_the_closed_form_on_a_slope_is_moorpys(slope):
    """The elastic catenary on a plane seabed (grounded straight along it, leaving it tangentially),
    written here independently, against MoorPy's catenary(alpha=...)."""
    from cosserat_strings.problems.water.catenaries import sloped_catenary

    mp = pytest.importorskip("moorpy.Catenary", reason="MoorPy is a peer (pip install -e '.[peers]')")
    ours = sloped_catenary(400.0, 200.0, 500.0, 7.51e8, 200.0, slope)
    fAH, fAV, fBH, fBV, info = mp.catenary(400.0, 200.0, 500.0, 7.51e8, 200.0, CB=0.0, alpha=slope)
    theirs = {"fAH": fAH, "fAV": fAV, "fBH": fBH, "fBV": fBV, "LBot": info["LBot"]}
    for key, value in theirs.items():
        assert ours[key] == pytest.approx(value, rel=1e-9, abs=1e-9 * abs(fBV))


@pytest.mark.parametrize("slope", [5.0, -5.0])
def test_a_line_on_a_sloped_seabed_converges_to_the_closed_form(slope):
    """The seabed as a plane through the anchor rising (falling) 5 degrees towards the fairlead:
    the Cosserat line's end forces and grounded length close on the closed form at second
    order, within 1e-3 at N = 200 (the issue's target)."""
    errors = []
    for n in (50, 100, 200):
        p = MooringLine(seabed_slope=slope, n_points=n, CB=0.0)
        result = p.solve()
        assert not result.flags
        errors.append(max(p.errors(p.summary(result), p.exact(), None).values()))
    assert errors[-1] < 1e-3
    assert errors[0] / errors[1] > 3.0 and errors[1] / errors[2] > 3.0


def test_a_sloped_seabed_refuses_what_it_does_not_model():
    with pytest.raises(InputError) as err:
        MooringLine(seabed_slope=5.0, CB=0.5)
    assert err.value.param == "seabed_slope" and "friction" in err.value.expected
    with pytest.raises(InputError) as err:
        MooringLine(seabed_slope=10.0)  # the grounded line would lie slack from the anchor
    assert "slack" in err.value.expected
    with pytest.raises(InputError):
        MooringLine(seabed_slope=45.0)
