"""A bridle (a line network): the main line and two legs meeting at a free bridle point,
against the bridle point's balance of closed-form elastic catenaries (independent of the
finite elements), with the reactions balancing the weight and the symmetry kept."""
import json

import numpy as np
import pytest

from cosserat_strings.framework import InputError
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.problems import MooringBridle
from cosserat_strings.problems.water.catenaries import elastic_catenary

SIZES = (30, 60, 120)  # the legs get 4, 8, 16 points: refined in proportion


def _errors(p):
    exact = p.exact()
    out = []
    for n in SIZES:
        q = p.with_settings(n_points=n)
        res = q.solve()
        assert not res.flags
        out.append(q.errors(q.summary(res), exact, None))
    return out


def test_a_suspended_bridle_converges_to_the_closed_form_at_second_order():
    """Main line and legs all hanging free (the anchor pulled up): every quantity converges
    at the theoretical second order in N."""
    errors = _errors(MooringBridle(x=470.0, CB=1.0))
    for key in ("bridle_x", "bridle_z", "fairlead_tension", "fAH", "fAV"):
        e = [row[key] for row in errors]
        assert np.log2(e[0] / e[1]) == pytest.approx(2.0, abs=0.05)  # measured 2.00
        assert np.log2(e[1] / e[2]) == pytest.approx(2.0, abs=0.05)
    assert errors[-1]["fairlead_tension"] < 1e-7  # measured 6.3e-8


@pytest.mark.parametrize("settings", [{}, {"bridle_weight": 5e3}, {"bridle_weight": -8e3, "CB": 0.5}],
                         ids=["plain", "clump", "buoy-and-friction"])
def test_a_grounded_bridle_converges_to_the_closed_form(settings):
    """The main line partly on the seabed (with friction, and a clump or a buoy at the bridle
    point): the touchdown falls within an element, so the convergence is uneven, but the
    errors fall by more than 8x over two halvings of the elements (measured 13x to 300x)."""
    errors = _errors(MooringBridle(**settings))
    for key in ("bridle_x", "bridle_z", "fairlead_tension", "LBot"):
        e = [row[key] for row in errors]
        assert e[0] / e[2] > 8.0
        assert e[2] < 1e-4  # measured at most 3.9e-5


def test_the_reactions_carry_the_weight_and_the_bridle_stays_on_its_plane_of_symmetry():
    p = MooringBridle(bridle_weight=5e3, CB=0.5, n_points=40)
    res = p.solve()
    s = p.summary(res)
    weight = p.w * p.length + 2 * p.leg_w * p.leg_length + p.bridle_weight
    anchor_up = -s["fAV"]  # fAV: the line's pull on the anchor (MoorPy's sign)
    lift = anchor_up + sum(f[2] for f in s["fairlead_force"]) + s["seabed_reaction"]
    assert lift == pytest.approx(weight, rel=1e-9)
    assert abs(s["bridle_y"]) < 1e-9 * p.length
    assert s["fairlead_tension"][0] == pytest.approx(s["fairlead_tension"][1], rel=1e-9)
    # the three lines at the free bridle point: balanced with its weight by the assembly itself
    x = res.x
    asm = res.model.assembler()
    residual = (asm.external_force(x, 0.0) - asm.internal_force(x)).reshape(x.shape)[p.bridle]
    assert np.abs(residual).max() < 1e-8 * weight


def test_the_closed_form_balance_holds_at_its_root():
    """The exact answer's own check: the legs' and the main line's pulls at the bridle point
    cancel with its weight (each line the closed-form catenary through the root)."""
    p = MooringBridle(bridle_weight=5e3)
    ex = p.exact()
    xp, zp = ex["bridle_x"], ex["bridle_z"]
    main = elastic_catenary(xp, zp, p.length, p.EA, p.w, p.CB)
    h = np.hypot(p.x - xp, 0.5 * p.spread)
    leg = elastic_catenary(h, p.z - zp, p.leg_length, p.leg_EA, p.leg_w, -zp)
    assert 2 * leg.H * (p.x - xp) / h == pytest.approx(main.H, rel=1e-9)
    assert 2 * leg.VA == pytest.approx(main.VF + p.bridle_weight, rel=1e-9)
    assert main.LB > 0 and ex["LBot"] == main.LB


def test_bridle_inputs_are_checked():
    with pytest.raises(InputError, match="spread"):
        MooringBridle(spread=130.0)  # the legs cannot reach both fairleads
    with pytest.raises(InputError, match="leg_points"):
        MooringBridle(leg_points=0)
    with pytest.raises(InputError, match="CB"):
        MooringBridle(CB=-1.0)
    with pytest.raises(InputError, match="bridle_weight"):
        MooringBridle(bridle_weight=-1e6)  # more buoyant than the lines can hold down


def test_bridle_runs_from_the_command_line(capsys):
    assert main(["run", "mooring-bridle", "--set", "n_points=20", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["error"]["bridle_z"] < 1e-3 and out["result"]["fairlead_tension"][0] > 0


def _moorpy_bridle(mp, p):
    """The same bridle as a MoorPy System: three lines joined at a free point (frictionless
    seabed: MoorPy's System zeroes the friction of a line anchored on the seabed)."""
    ms = mp.System(depth=p.z + 100.0)
    for name, w, EA in (("main", p.w, p.EA), ("leg", p.leg_w, p.leg_EA)):
        d = 1e-6  # a vanishing diameter: the wet weight is the weight given
        ms.setLineType(name=name, lineType=dict(name=name, d_vol=d, w=w, m=w / ms.g + ms.rho * np.pi / 4 * d * d,
                                                EA=EA, material=None, d_nom=d, MBL=0, cost=0))
    floor = -ms.depth
    ms.addPoint(1, [0.0, 0.0, floor])
    ms.addPoint(0, [p.x - 30.0, 0.0, floor + p.z - 50.0], m=0.0, v=0.0, fExt=np.array([0.0, 0.0, -p.bridle_weight]))
    ms.addPoint(1, [p.x, 0.5 * p.spread, floor + p.z])
    ms.addPoint(1, [p.x, -0.5 * p.spread, floor + p.z])
    ms.addLine(p.length, "main", pointA=1, pointB=2)
    ms.addLine(p.leg_length, "leg", pointA=2, pointB=3)
    ms.addLine(p.leg_length, "leg", pointA=2, pointB=4)
    ms.initialize()
    ms.solveEquilibrium(tol=1e-9, maxIter=5000)
    r = ms.pointList[1].r
    return {"bridle_x": r[0], "bridle_z": r[2] - floor, "fairlead_tension": ms.lineList[1].TB,
            "LBot": ms.lineList[0].LBot}


@pytest.mark.parametrize("weight", [0.0, 5e3, -8e3], ids=["plain", "clump", "buoy"])
def test_bridle_against_moorpy(weight):
    """MoorPy's quasi-static System on the same network agrees with the closed-form balance to
    round-off (1e-9: two independent solutions of the same equations) and with the finite
    elements at the level of their discretisation error."""
    mp = pytest.importorskip("moorpy", reason="moorpy is not installed (pip install '.[peers]')")
    p = MooringBridle(bridle_weight=weight, n_points=120)
    peer, exact = _moorpy_bridle(mp, p), p.exact()
    s = p.summary(p.solve())
    for key in ("bridle_x", "bridle_z", "LBot"):
        assert abs(peer[key] - exact[key]) < 1e-9 * p.length
        assert abs(s[key] - peer[key]) < 1e-4 * p.length
    assert peer["fairlead_tension"] == pytest.approx(exact["fairlead_tension"][0], rel=1e-9)
    assert s["fairlead_tension"][0] == pytest.approx(peer["fairlead_tension"], rel=1e-4)
