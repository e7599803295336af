"""Line networks of any shape: fixed and free points joined by lines of their own types,
against the free points' balance of closed-form catenaries (independent of the finite
elements), against the bridle and spread-mooring problems built by hand, and against
MoorPy's quasi-static System."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from conftest import BRIDLE_LINES, BRIDLE_POINTS, cycle_energy_balance
from cosserat_strings.framework import InputError
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.problems import MooringBridle, MooringNetwork, SpreadMooring

#: A free point held by two raised anchors and pulled up to a fairlead, every line hanging
#: free: no symmetry, three line types.
POINTS = [{"position": [0.0, 0.0, 50.0], "fixed": True}, {"position": [300.0, 200.0, 80.0], "fixed": True},
          {"position": [250.0, -50.0, 200.0], "fixed": True}, {"position": [200.0, 50.0, 120.0], "weight": 2e3}]
LINES = [{"ends": [0, 3], "length": 225.0, "EA": 4e8, "w": 150.0},
         {"ends": [3, 1], "length": 190.0, "EA": 2e8, "w": 80.0},
         {"ends": [3, 2], "length": 145.0, "EA": 3e8, "w": 100.0}]


def test_an_asymmetric_network_converges_to_the_closed_form_at_second_order():
    net = MooringNetwork(points=POINTS, lines=LINES)
    exact = net.exact()
    errors = []
    for n in (20, 40, 80):
        p = net.with_settings(n_points=n)
        res = p.solve()
        assert not res.flags
        errors.append(p.errors(p.summary(res), exact, None))
    for key in ("positions", "end_tensions"):
        e = [row[key] for row in errors]
        assert np.log2(e[0] / e[1]) == pytest.approx(2.0, abs=0.05)  # measured 2.00, 2.00
        assert np.log2(e[1] / e[2]) == pytest.approx(2.0, abs=0.05)
    assert errors[-1]["positions"] < 1e-5  # measured 4.9e-6 of the longest line


def test_the_equilibrium_does_not_depend_on_the_start():
    """From the given starts (far off: Newton alone fails there and the static solver's
    fallbacks take over) the finite elements find the same equilibrium as from the
    catenaries' balance."""
    base = MooringNetwork(points=POINTS, lines=LINES, n_points=12)
    a = base.summary(base.solve())
    given = base.with_settings(start="given")
    node = base.layout()[0][3]
    assert np.array_equal(given.build().x0[node], POINTS[3]["position"])
    assert np.linalg.norm(base.build().x0[node] - POINTS[3]["position"]) > 10.0  # the catenaries' balance is far off
    b = given.summary(given.solve())
    assert np.max(np.abs(np.subtract(a["positions"], b["positions"]))) < 1e-8 * 225.0


def test_the_network_reproduces_the_bridle_built_by_hand():
    """The default network is the bridle with a clump: the same closed form to round-off,
    and the same finite-element equilibrium (other node numbers, the same equations)."""
    net, bridle = MooringNetwork(n_points=60), MooringBridle(bridle_weight=5e3, n_points=60)
    en, eb = net.exact(), bridle.exact()
    assert en["positions"][1][0] == pytest.approx(eb["bridle_x"], rel=1e-12)
    assert en["positions"][1][2] == pytest.approx(eb["bridle_z"], rel=1e-12)
    assert en["end_tensions"][1][1] == pytest.approx(eb["fairlead_tension"][0], rel=1e-10)
    assert en["LBot"][0] == pytest.approx(eb["LBot"], rel=1e-10)
    sn, sb = net.summary(net.solve()), bridle.summary(bridle.solve())
    assert abs(sn["positions"][1][0] - sb["bridle_x"]) < 1e-8 * bridle.length
    assert abs(sn["positions"][1][2] - sb["bridle_z"]) < 1e-8 * bridle.length
    assert sn["end_tensions"][1][1] == pytest.approx(sb["fairlead_tension"][0], rel=1e-8)


def test_the_network_reproduces_the_spread_mooring_in_still_water():
    """Three anchors at 120 degrees and a buoy (a negative net weight): the free point rises
    on the axis to the spread mooring's closed-form height."""
    sm = SpreadMooring(current=0.0)
    w = sm.wet_weight()
    points = [{"position": [0.0, 0.0, 150.0], "weight": -sm.net_buoyancy()}]
    lines = []
    for k, heading in enumerate((0.0, 120.0, 240.0)):
        a = math.radians(heading)
        points.append({"position": [sm.radius * math.cos(a), sm.radius * math.sin(a), 0.0], "fixed": True})
        lines.append({"ends": [k + 1, 0], "length": sm.length, "EA": sm.EA, "w": w})
    net = MooringNetwork(points=points, lines=lines, n_points=40)
    exact = net.exact()
    assert exact["positions"][0][2] == pytest.approx(sm.buoy_height_still(), rel=1e-9)
    assert np.hypot(*exact["positions"][0][:2]) < 1e-9 * sm.length
    e = net.errors(net.summary(net.solve()), exact, None)
    assert e["positions"] < 1e-4 and e["end_tensions"] < 1e-3  # the spread problem's own N = 40 level


def _moorpy(mp, points, lines, depth=100.0):
    ms = mp.System(depth=depth)
    for k, line in enumerate(lines):
        d = 1e-6  # a vanishing diameter: the wet weight is the weight given
        ms.setLineType(name=f"t{k}", lineType=dict(name=f"t{k}", d_vol=d, w=line["w"], EA=line["EA"], material=None,
                                                   m=line["w"] / ms.g + ms.rho * np.pi / 4 * d * d, d_nom=d, MBL=0,
                                                   cost=0))
    for p in points:
        ms.addPoint(1 if p.get("fixed") else 0, np.array(p["position"]) - [0.0, 0.0, depth],
                    fExt=np.array([0.0, 0.0, -p.get("weight", 0.0)]))
    for k, line in enumerate(lines):
        ms.addLine(line["length"], f"t{k}", pointA=line["ends"][0] + 1, pointB=line["ends"][1] + 1)
    ms.initialize()
    ms.solveEquilibrium(tol=1e-9, maxIter=5000)
    return ms


def test_an_asymmetric_network_against_moorpy():
    mp = pytest.importorskip("moorpy", reason="moorpy is not installed (pip install '.[peers]')")
    ms = _moorpy(mp, POINTS, LINES)
    net = MooringNetwork(points=POINTS, lines=LINES, n_points=80)
    exact = net.exact()
    peer = ms.pointList[3].r + [0.0, 0.0, 100.0]
    assert np.max(np.abs(peer - exact["positions"][3])) < 1e-9 * 225.0  # measured 1.6e-11 m
    for line, T in zip(ms.lineList, exact["end_tensions"]):
        assert line.TA == pytest.approx(T[0], rel=1e-9) and line.TB == pytest.approx(T[1], rel=1e-9)
    s = net.summary(net.solve())
    assert np.max(np.abs(peer - s["positions"][3])) < 1e-5 * 225.0  # the discretisation error at N = 80


def test_network_inputs_are_checked():
    with pytest.raises(InputError, match=r"lines\[0\].ends"):
        MooringNetwork(points=POINTS, lines=[{"ends": [0, 7], "length": 100.0, "EA": 1e8, "w": 10.0}])
    with pytest.raises(InputError, match=r"lines\[0\]"):
        MooringNetwork(points=POINTS, lines=[{"ends": [0, 3], "length": 100.0, "w": 10.0}])  # no EA
    with pytest.raises(InputError, match=r"points\[1\]"):
        MooringNetwork(points=POINTS, lines=LINES[:1] + LINES[2:])  # point 1 holds no line
    with pytest.raises(InputError, match="fixed point"):
        MooringNetwork(points=[{"position": [0, 0, 0]}, {"position": [1, 0, 1]}],
                       lines=[{"ends": [0, 1], "length": 2.0, "EA": 1e6, "w": 1.0}])
    with pytest.raises(InputError, match="weight"):
        MooringNetwork(points=[dict(POINTS[0], weight=1.0)] + POINTS[1:], lines=LINES)
    with pytest.raises(InputError, match="position"):
        MooringNetwork(points=[{"position": [0, 0, -5.0], "fixed": True}] + POINTS[1:], lines=LINES)  # below the seabed
    with pytest.raises(InputError, match="start"):
        MooringNetwork(start="nowhere")


def test_network_runs_from_the_command_line(capsys):
    assert main(["run", "mooring-network", "--set", "n_points=20", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["error"]["positions"] < 1e-3 and len(out["result"]["end_tensions"]) == 3


def test_the_shape_plot_marks_each_lines_touchdown_along_the_line(monkeypatch, tmp_path):
    """Nodes renumbered across lines: the touchdown is found along each line's own elements
    (where it last leaves the seabed, about LBot from the anchor), and the seabed drawn once."""
    from cosserat_strings.framework.services import plotting

    figures = []
    monkeypatch.setattr(plotting, "save_figure", lambda fig, path, dpi=110: figures.append(fig) or path)
    net = MooringNetwork(n_points=40)
    res = net.solve()
    plotting.plot_shapes(tmp_path / "shape.png", res.model, [res.x], [1.0], "network")
    ax = figures[0].axes[0]
    labels = ax.get_legend_handles_labels()[1]
    assert labels.count("seabed") == 1
    marks = [line for line in ax.get_lines() if line.get_marker() == "v"]
    assert len(marks) == 1  # only the main line rests on the seabed
    x_td = marks[0].get_xdata()[0]
    assert abs(x_td - net.summary(res)["LBot"][0]) < 450.0 / 40  # within an element of the grounded length


def test_a_single_line_network_in_water_is_the_mooring_line():
    """One line from an anchor to a vessel point under surge: the network's generic build in
    water (MoorDyn's line model, the tension-only law, the static start) reproduces the
    hand-built dynamic mooring line's fairlead tension history to round-off."""
    from cosserat_strings.problems import MooringLine

    motion = dict(surge_amplitude=5.0, surge_period=12.0, t_end=24.0, dt=0.1)
    line = dict(length=500.0, EA=7.51e8, mass_per_length=100.0, diameter=0.09, BA=1e5)
    ml = MooringLine(analysis="dynamic", n_points=20, x=400.0, z=200.0, **line, **motion)
    net = MooringNetwork(points=[{"position": [0, 0, 0], "fixed": True}, {"position": [400.0, 0, 200.0], "vessel": True}],
                         lines=[{"ends": [0, 1], "n_points": 20, **line}], analysis="dynamic", **motion)
    T_line = np.array(ml.summary(ml.solve())["fairlead_tension"])
    s = net.summary(net.solve())
    assert s["fairlead_ends"] == [[0, 1]]
    T_net = np.array(s["fairlead_tension"][0])
    assert np.ptp(T_line) > 0.1 * T_line.mean()  # the surge works the line (measured 11 % of the mean)
    assert np.max(np.abs(T_net - T_line)) < 1e-9 * T_line.max()  # measured 1.1e-11



def test_a_surging_bridle_in_water_balances_the_vessels_work_with_what_it_dissipates():
    """Over the last surge cycle the work of the two vessel points equals the energy the drag
    (lines and bridle body) and the axial damping dissipate, plus the work on the lines'
    added mass, plus the change of mechanical energy, each computed from the recorded states."""
    from cosserat_strings.problems.water.hydrodynamics import AddedMass, MorisonDrag, PointDrag
    from cosserat_strings.problems.water.axial_damping import AxialDamping

    p = MooringNetwork(points=BRIDLE_POINTS, lines=BRIDLE_LINES, analysis="dynamic", n_points=20, dt=0.05, t_end=20.0,
                       surge_amplitude=3.0, surge_period=10.0)
    traj = p.solve()
    model = traj.model
    assert [type(g).__name__ for g in model.groups] == ["CosseratString"] * 3 + ["PointMass"]
    assert traj.x[..., 2].min() > 0.0  # never on the seabed
    vessel = [n for n, q in zip(p.layout()[0], p.point_list()) if q["vessel"]]
    lossy = [ld for ld in model.loads if isinstance(ld, (MorisonDrag, AxialDamping, PointDrag))]
    water = [ld for ld in model.loads if isinstance(ld, AddedMass)]
    W, D, A, dE = cycle_energy_balance(traj, vessel, lossy, water, 10.0)
    assert D > 0 and abs(W - D - A - dE) < 2e-4 * W  # measured 8e-5
    assert abs(W - D) < 0.03 * W  # nearly a steady cycle (measured 1 %)
    s = p.summary(traj)
    assert s["fairlead_tension_max"][0] == pytest.approx(s["fairlead_tension_max"][1], rel=1e-9)  # symmetric legs


def test_a_network_in_a_current_starts_at_rest_in_its_equilibrium():
    """Still vessel, a current: the dynamic run starts in the static equilibrium under the
    current's drag on the lines and the buoy at rest, and stays there."""
    points = [dict(p) for p in BRIDLE_POINTS]
    points[1] = {"position": [370.0, 0.0, 150.0], "mass": 1000.0, "volume": 3.0, "CdA": 2.0}  # a buoy
    p = MooringNetwork(points=points, lines=BRIDLE_LINES, analysis="dynamic", n_points=12, dt=0.2, t_end=20.0,
                       current=0.8)
    traj = p.solve()
    node = p.layout()[0][1]
    still = p.with_settings(current=0.0).static_start(p.with_settings(current=0.0).build())
    assert traj.x[0, node, 0] - still.x0[node, 0] > 0.05  # pushed downstream at the start
    assert np.abs(traj.v).max() < 1e-6 and np.ptp(traj.x[:, node], axis=0).max() < 1e-6


def test_a_dynamic_network_runs_from_the_command_line(capsys):
    lines = json.dumps(BRIDLE_LINES)
    points = json.dumps(BRIDLE_POINTS)
    assert main(["run", "mooring-network", "--set", "analysis=dynamic", "--set", f"points={points}",
                 "--set", f"lines={lines}", "--set", "n_points=10", "--set", "t_end=4", "--set", "dt=0.2",
                 "--set", "surge_amplitude=2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["result"]["fairlead_tension"]) == 2 and out["result"]["fairlead_tension_max"][0] > 0


def _first_harmonic(t, T, period, after):
    """Mean, amplitude and phase (degrees) of ``T`` at the surge frequency, fitted over ``t >= after``."""
    keep = t >= after
    w = 2 * np.pi / period
    basis = np.vstack([np.ones(keep.sum()), np.cos(w * t[keep]), np.sin(w * t[keep])]).T
    c = np.linalg.lstsq(basis, T[keep], rcond=None)[0]
    return c[0], np.hypot(c[1], c[2]), np.degrees(np.arctan2(c[2], c[1]))


def test_a_surging_bridle_against_moordyn():
    """The suspended bridle under 3 m of surge, MoorDyn on the same network (its segments ours,
    RK2 at 2e-4 s, started from our static start without its own relaxation): the vessel-end
    tension's mean, first-harmonic amplitude and phase after the ramp agree to within MoorDyn's
    lumped-mass discretisation error (its mean closes on ours at first order: 1.1, 0.56, 0.31 %
    at N = 20, 40, 80, while ours moves by 1e-4)."""
    pytest.importorskip("moordyn", reason="moordyn is not installed (pip install '.[peers]')")
    from cosserat_strings.problems.reports.moordyn_peer import run_moordyn_network

    p = MooringNetwork(points=BRIDLE_POINTS, lines=BRIDLE_LINES, analysis="dynamic", n_points=40, dt=0.05, t_end=40.0,
                       surge_amplitude=3.0, surge_period=10.0)
    s = p.summary(p.solve())
    t_md, T_md, _ = run_moordyn_network(p, dt=2e-4, record_dt=0.01)
    ours = _first_harmonic(np.array(s["t"]), np.array(s["fairlead_tension"][0]), 10.0, 20.0)
    peer = _first_harmonic(t_md, T_md[:, 0], 10.0, 20.0)
    assert abs(peer[0] / ours[0] - 1) < 0.01  # measured 0.56 %
    assert abs(peer[1] / ours[1] - 1) < 0.03  # measured 1.9 %
    assert abs(peer[2] - ours[2]) < 2.0  # measured 1.2 degrees


def test_the_closed_form_says_what_it_does_not_cover():
    """A free joint that would rest on the seabed is outside the closed-form balance: it says
    so, rather than returning a wrong answer."""
    from cosserat_strings.framework.core.errors import SolverError

    points = [{"position": [0.0, 0.0, 0.0], "fixed": True}, {"position": [100.0, 0.0, 0.0]},
              {"position": [400.0, 0.0, 200.0], "fixed": True}]
    lines = [{"ends": [0, 1], "length": 100.0, "EA": 5e8, "w": 1000.0},
             {"ends": [1, 2], "length": 400.0, "EA": 4e7, "w": 50.0}]
    with pytest.raises(SolverError, match="resting on the seabed"):
        MooringNetwork(points=points, lines=lines).exact()


def test_a_long_network_run_keeps_its_stack(tmp_path):
    """3000 compiled steps of the surging bridle in one process: the compiled loop's stack grows
    with the steps of one call (about 0.9 kB a step a group), and one call of all 3000 overflowed
    the default 8 MB stack (a segmentation fault after about 2250 steps); the loaded route now
    takes them in bounded batches. Run in a subprocess, so that a crash fails this test alone."""
    import subprocess
    import sys

    script = tmp_path / "long_run.py"
    script.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from conftest import BRIDLE_LINES, BRIDLE_POINTS\n"
        "from cosserat_strings.problems.mooring_network import MooringNetwork\n"
        "p = MooringNetwork(points=BRIDLE_POINTS, lines=BRIDLE_LINES, analysis='dynamic', n_points=20, dt=0.05,\n"
        "                   t_end=150.0, surge_amplitude=3.0, surge_period=10.0)\n"
        "print(len(p.solve().t))\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split()[-1] == "3001"
