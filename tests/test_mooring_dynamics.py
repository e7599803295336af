"""The mooring line in water (analysis=dynamic): its static start against the elastic
catenary, the energy balance of fairlead work and dissipation, and MoorDyn as a peer."""
import json
import math

import numpy as np
import pytest

from conftest import cycle_energy_balance
from cosserat_strings.framework import InputError
from cosserat_strings.problems.water import AddedMass, MorisonDrag
from cosserat_strings.problems.water.axial_damping import AxialDamping
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.problems.mooring_line import MooringLine
from cosserat_strings.problems.water.catenaries import elastic_catenary

LINE = dict(analysis="dynamic", mass_per_length=28.4, diameter=0.09, EA=5e7, BA=3e5)


def test_dynamic_line_starts_in_the_elastic_catenary_and_stays_there_without_motion():
    """No fairlead motion: the run starts in the static equilibrium (the closed-form elastic
    catenary with the wet weight from mass and diameter) and stays at rest in it."""
    p = MooringLine(n_points=40, surge_amplitude=0.0, dt=0.1, t_end=2.0, **LINE)
    w = (28.4 - 1025.0 * np.pi * 0.09**2 / 4) * 9.81
    assert p.wet_weight() == pytest.approx(w, rel=1e-14)
    traj = p.solve()
    exact = elastic_catenary(p.x, p.z, p.length, p.EA, w, 0.0)
    fair = np.asarray(p.summary(traj)["fairlead_tension"])
    # the fairlead's reaction carries the end element's half weight as well: the catenary's at the end
    assert fair[0] == pytest.approx(np.hypot(exact.H, exact.VF), rel=2e-3)  # discretisation, N = 40
    assert np.ptp(fair) < 1e-6 * fair[0] and np.abs(traj.v).max() < 1e-6


def test_fairlead_work_equals_dissipation_plus_energy_change():
    """A suspended line (the anchor 20 above the seabed) under surge: over the last cycle the
    fairlead's work equals the energy dissipated by drag and axial damping, plus the work
    done on the water's added mass, plus the change of the line's mechanical energy, each
    computed from the recorded states; and the cycle is nearly steady (work ~ dissipation)."""
    p = MooringLine(x=400.0, z=180.0, CB=-20.0, length=420.0, n_points=20, dt=0.05, t_end=20.0,
                    surge_amplitude=3.0, surge_period=10.0, **LINE)
    traj = p.solve()
    model = traj.model
    lossy = [ld for ld in model.loads if isinstance(ld, (MorisonDrag, AxialDamping))]
    water = [ld for ld in model.loads if isinstance(ld, AddedMass)]
    assert len(lossy) == 2 and len(water) == 1 and traj.x[..., -1].min() > -20.0  # never on the seabed
    W, D, A, dE = cycle_energy_balance(traj, [len(model.X) - 1], lossy, water, 10.0)
    assert D > 0 and abs(W - D - A - dE) < 2e-4 * W
    assert abs(W - D) < 0.01 * W


def test_dynamic_inputs_are_checked():
    with pytest.raises(InputError, match="mass_per_length"):
        MooringLine(analysis="dynamic", mass_per_length=1.0, diameter=0.09)  # lighter than the water it displaces
    with pytest.raises(InputError, match="analysis"):
        MooringLine(analysis="quasi-static")


def test_dynamic_line_runs_from_the_command_line(capsys, tmp_path):
    code = main(["run", "mooring-line", "--set", "analysis=dynamic", "--set", "n_points=12", "--set", "t_end=4",
                 "--set", "surge_period=4", "--set", "EA=5e7", "--set", "dt=0.1", "--json", "--vtu", "--plot",
                 "--out", str(tmp_path)])
    rec = json.loads(capsys.readouterr().out)
    assert code == 0
    s = rec["result"]
    assert s["fairlead_tension_max"] >= s["fairlead_tension_min"] > 0 and len(s["t"]) == 41
    import meshio

    last = sorted(tmp_path.glob("*.vtu"))[-1]
    mesh = meshio.read(last)
    assert {"drag_force", "seabed_force"} <= set(mesh.point_data)
    assert np.all(np.isfinite(mesh.point_data["drag_force"]))
    assert (tmp_path / "mooring-line_histories.png").is_file()  # fairlead and anchor tension against time


def test_against_moordyn_under_fairlead_surge():
    """The same line, N = 40 segments, in MoorDyn (lumped mass, RK2 at 5e-4 s, coupled every
    0.01 s) and here (consistent mass, average acceleration at 0.1 s): the fairlead and anchor
    tensions after the ramp agree in mean and amplitude (first harmonic) within 0.5 % and in
    phase within 2 deg (measured: 0.1 %, 0.1 %, 0.3 deg at the fairlead), with the added mass
    (Can = 1) in both."""
    pytest.importorskip("moordyn", reason="moordyn is not installed (pip install '.[peers]')")
    from cosserat_strings.problems.reports.moordyn_peer import FINE_COUPLING, run_moordyn

    p = MooringLine(n_points=40, dt=0.1, t_end=30.0, surge_amplitude=5.0, surge_period=10.0, **LINE)
    t_md, fair_md, anchor_md, _ = run_moordyn(p, dt=5e-4, record_dt=FINE_COUPLING)
    traj = p.solve()
    segments = np.array([traj.model.groups[0].tension(x) for x in traj.x])  # MoorDyn reports segment tensions

    def harmonic(t, y):
        keep = t >= 10.0 - 1e-9
        A = np.stack([np.ones(keep.sum()), np.cos(2 * np.pi * t[keep] / 10.0), np.sin(2 * np.pi * t[keep] / 10.0)], 1)
        c = np.linalg.lstsq(A, y[keep], rcond=None)[0]
        return c[0], np.hypot(c[1], c[2]), np.arctan2(c[2], c[1])

    for ours, theirs in ((segments[:, -1], fair_md), (segments[:, 0], anchor_md)):
        m1, a1, p1 = harmonic(traj.t, ours)
        m2, a2, p2 = harmonic(t_md, theirs)
        assert m1 == pytest.approx(m2, rel=0.005) and a1 == pytest.approx(a2, rel=0.005)
        assert abs(np.degrees(p1 - p2)) < 2.0


def test_a_negative_BA_is_a_damping_ratio_as_moordyn_reads_it():
    """BA < 0: -BA is the damping ratio of a segment's axial mode, BA = zeta (L / N) sqrt(EA m)
    (MoorDyn's rule, which the peer receives as the same negative number)."""
    p = MooringLine(n_points=40, **{**LINE, "BA": -0.8})
    expected = 0.8 * 500.0 / 40 * np.sqrt(5e7 * 28.4)  # 376.8 kN s
    assert p.internal_damping() == pytest.approx(expected, rel=1e-14)
    damping = [ld for ld in p.build().loads if isinstance(ld, AxialDamping)]
    assert len(damping) == 1 and damping[0].BA == pytest.approx(expected, rel=1e-14)
    assert MooringLine(**{**LINE, "BA": 3e5}).internal_damping() == 3e5


def test_seabed_friction_in_dynamics_holds_the_grounded_line_back():
    """CB > 0 in dynamics is a regularised Coulomb friction on the grounded line: under the
    same surge the grounded nodes slide less than on a frictionless seabed, and the line at
    rest (the static start) feels none."""
    runs = {}
    for CB in (0.0, 1.0):
        p = MooringLine(n_points=20, dt=0.1, t_end=20.0, surge_amplitude=5.0, surge_period=10.0, CB=CB, **LINE)
        runs[CB] = p.solve()
    x0 = runs[0.0].x[0]
    np.testing.assert_allclose(runs[1.0].x[0], x0, atol=1e-9 * p.length)  # the same start
    grounded = np.flatnonzero(x0[:, -1] < 0.5)[1:]  # the anchor left out
    assert grounded.size >= 3
    slide = {CB: np.ptp(r.x[:, grounded, 0], axis=0).max() for CB, r in runs.items()}
    assert slide[1.0] < 0.5 * slide[0.0]


def test_the_dynamic_line_takes_every_run_setting():
    """The mooring line runs the one dynamic template: a damping the integrator cannot take is
    refused (it reaches the integrator, where the old copy of the solve dropped it), and the
    run settings come back as one record."""
    p = MooringLine(**{**LINE, "analysis": "dynamic", "n_points": 10, "t_end": 1.0, "integrator": "yoshida-4",
                       "damping": 0.1})
    assert p.run_settings().damping == 0.1 and p.run_settings().integrator == "yoshida-4"
    with pytest.raises(InputError) as err:
        p.solve()
    assert err.value.param == "damping"


@pytest.mark.parametrize("kbot, cbot", [(1e5, 1e4), (3e6, 3e5)])
def test_the_seabed_holds_the_line_where_moordyn_s_does(kbot, cbot):
    """A heavy chain on MoorDyn's soft seabed and on its usual one: at rest it sinks in by the
    penalty's w / k (MoorDyn's linear penalty, not the rounding's lift), the penetration reported
    is that, and the fairlead tension of the dynamic start is the closed-form catenary's on a
    rigid seabed within 1 % (MoorPy's catenary is the same closed form)."""
    p = MooringLine(analysis="dynamic", x=400.0, z=50.0, length=410.0, EA=1.674e9, diameter=0.252,
                    mass_per_length=390.0, kbot=kbot, cbot=cbot, n_points=82, surge_amplitude=0.0, dt=0.05,
                    t_end=0.05, CB=0.0)
    s = p.summary(p.solve())
    sol = elastic_catenary(400.0, 50.0, 410.0, 1.674e9, p.wet_weight(), 0.0)
    assert s["fairlead_tension_static"] == pytest.approx(math.hypot(sol.H, sol.VF), rel=0.01)
    assert s["seabed_penetration"] == pytest.approx(p.wet_weight() / (kbot * 0.252), rel=0.02)


@pytest.mark.parametrize("slope", [5.0, -5.0])
def test_the_line_in_water_rests_on_a_sloped_seabed(slope):
    """In water, on a plane seabed, the dynamic start is the closed-form catenary on the slope
    (within 0.5 %) and a surge runs."""
    p = MooringLine(**{**LINE, "BA": 0.0}, seabed_slope=slope, n_points=40, CB=0.0, surge_amplitude=5.0,
                    surge_period=10.0, t_end=5.0, dt=0.1)
    s = p.summary(p.solve())
    exact = MooringLine(seabed_slope=slope, n_points=40, CB=0.0, EA=p.EA, w=p.wet_weight()).exact()
    assert s["fairlead_tension_static"] == pytest.approx(math.hypot(exact["fBH"], exact["fBV"]), rel=5e-3)
    assert s["fairlead_tension_max"] > s["fairlead_tension_static"]


@pytest.mark.parametrize("compiled", [True, False])
def test_the_end_tensions_are_the_end_elements_contact_forces(monkeypatch, compiled):
    """The summary's end tensions, through the support forces at the end nodes (one compiled
    pass a record), equal the end elements' contact forces (the per-element balance, a second
    route), on a line of two segments with a clump at the joint, in a current, surging."""
    if not compiled:
        monkeypatch.setenv("COSSERAT_NO_JIT", "1")
    p = MooringLine(analysis="dynamic", t_end=3.0, dt=0.1, surge_amplitude=2.0, current=0.5,
                    segments=[{"length": 250.0, "EA": 5e8, "mass_per_length": 100.0, "diameter": 0.1, "n_points": 10},
                              {"length": 250.0, "EA": 2e8, "mass_per_length": 20.0, "diameter": 0.08, "n_points": 10}],
                    junctions=[{"mass": 2000.0, "volume": 0.5}])
    result = p.solve()
    fair, anchor = p.end_tensions(result)
    asm = result.model.assembler()
    cf = [asm.contact_forces(x, a, t, v) for x, v, a, t in zip(result.x, result.v, result.acc, result.t)]
    np.testing.assert_allclose(fair, [np.linalg.norm(c[1][-1, 1]) for c in cf], rtol=1e-12)
    np.testing.assert_allclose(anchor, [np.linalg.norm(c[0][0, 0]) for c in cf], rtol=1e-12)
    assert np.ptp(fair) > 0.01 * fair.max()  # the surge moved it
