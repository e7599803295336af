"""Three lines meeting at a free buoy: the still-water equilibrium against the closed-form
catenaries (independent of the finite elements), the balance at the shared node, the
current's offset, and the dynamic release settling to the static equilibrium."""
import json

import numpy as np
import pytest

from cosserat_strings.framework import InputError
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.problems import SpreadMooring
from cosserat_strings.problems.water.catenaries import elastic_catenary


def test_still_water_buoy_height_and_tensions_converge_to_the_closed_form():
    """By symmetry the buoy rises on the axis to where 3 V_F(z) of the elastic catenary carries
    its net buoyancy; the finite elements converge to it at second order in N (the touchdown,
    within an element, makes the coarsest level uneven)."""
    errors = []
    for n in (20, 40, 80):
        p = SpreadMooring(current=0.0, n_points=n)
        summary = p.summary(p.solve())
        e = p.errors(summary, p.exact(), None)
        assert e["buoy_offset"] < 1e-12
        errors.append((e["buoy_z"], e["buoy_tension"]))
    (z20, t20), (z40, t40), (z80, t80) = errors
    assert t80 < 2e-5 and z80 < 1e-4  # measured 1.0e-5 and 5.5e-5
    assert np.log2(t40 / t80) > 1.8 and np.log2(z40 / z80) > 1.6  # measured 1.99 and 1.74
    # the closed form itself: the vertical pulls carry the net buoyancy
    p = SpreadMooring(current=0.0)
    z = p.buoy_height_still()
    sol = elastic_catenary(p.radius, z, p.length, p.EA, p.wet_weight(), 0.0)
    assert 3 * sol.VF == pytest.approx(p.net_buoyancy(), rel=1e-9)


def test_the_buoy_node_balances_three_lines_and_its_buoyancy_and_drifts_with_the_current():
    """In a current along +x the buoy moves downstream and stays on the symmetry plane y = 0;
    the two lines symmetric about it pull equally; the three line forces on the shared node
    and its net buoyancy sum to zero."""
    p = SpreadMooring(current=0.5)
    res = p.solve()
    s = p.summary(res)
    assert s["buoy_x"] > 1.0 and abs(s["buoy_y"]) < 1e-9 * p.depth
    assert s["buoy_tension"][1] == pytest.approx(s["buoy_tension"][2], rel=1e-9)
    assert s["buoy_tension"][0] < s["buoy_tension"][1]  # the upstream line slackens
    cf = res.model.assembler().contact_forces(res.x, np.zeros_like(res.x), 0.0)[0]
    N = p.n_points
    pull = sum(cf[(k + 1) * N - 1, 1] for k in range(3))  # what the buoy exerts on each line's end
    np.testing.assert_allclose(pull, [0.0, 0.0, p.net_buoyancy()], atol=1e-8 * p.net_buoyancy())


def test_released_into_the_current_the_buoy_settles_to_the_static_equilibrium():
    """Dynamics from the still-water equilibrium with the current switched on: drag damps the
    swing, and the buoy comes to rest where the static solve in the current puts it."""
    dynamic = SpreadMooring(analysis="dynamic", current=0.5, t_end=300.0, dt=0.2)
    s = dynamic.summary(dynamic.solve())
    static = SpreadMooring(current=0.5)
    target = static.summary(static.solve())
    assert max(s["buoy_x"]) > 1.0  # it moved
    assert s["buoy_x_final"] == pytest.approx(target["buoy_x"], rel=1e-4)
    assert s["buoy_z_final"] == pytest.approx(target["buoy_z"], rel=1e-6)
    assert s["buoy_speed_final"] < 1e-5


def test_spread_mooring_runs_from_the_command_line(capsys):
    assert main(["run", "spread-mooring", "--set", "n_points=8", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["result"]["buoy_x"] > 0 and len(out["result"]["buoy_tension"]) == 3


def test_spread_mooring_inputs_are_checked():
    with pytest.raises(InputError, match="buoy_volume"):
        SpreadMooring(buoy_volume=5.0)  # heavier than the water it displaces
    with pytest.raises(InputError, match="buoy_volume"):
        SpreadMooring(buoy_volume=1e3)  # more buoyant than the lines can hold
    with pytest.raises(InputError, match="length"):
        SpreadMooring(length=300.0)


@pytest.mark.parametrize("buoy_cda, buoy_ca", [(0.0, 0.0), (4.0, 0.8)])
def test_released_buoy_against_moordyn(buoy_cda, buoy_ca):
    """The buoy held 10 m downstream of its still-water equilibrium and let go, in MoorDyn
    (lumped mass, RK2 at 5e-4 s, its lines started on their catenaries through the held buoy)
    and here (average acceleration at 0.1 s), both N = 20 segments a line: the buoy's
    horizontal path agrees within 0.5 % of the offset (RMS; measured 0.03 %) over two minutes
    of decaying swing, and after the first 20 s its height within 2 cm (measured 0.9 cm). Both
    start from the buoy held at the closed-form still-water height; the first seconds differ
    by up to 0.1 m in height, where each line of N = 20 settles to its own discrete equilibrium.
    With the buoy's own drag (CdA) and added mass (Ca), which slow the swing, the same holds
    (measured 0.08 %): MoorDyn's conventions for points."""
    pytest.importorskip("moordyn", reason="moordyn is not installed (pip install '.[peers]')")
    from cosserat_strings.problems.reports.moordyn_peer import run_moordyn_spread

    p = SpreadMooring(analysis="dynamic", current=0.0, buoy_offset=10.0, t_end=120.0, dt=0.1, record_every=1,
                      buoy_cda=buoy_cda, buoy_ca=buoy_ca)
    s = p.summary(p.solve())
    t_md, pos_md, _ = run_moordyn_spread(p, dt=5e-4, record_dt=0.1)
    np.testing.assert_allclose(s["t"], t_md, atol=1e-9)
    x, z = np.asarray(s["buoy_x"]), np.asarray(s["buoy_z"])
    assert np.sqrt(np.mean((x - pos_md[:, 0]) ** 2)) < 0.005 * p.buoy_offset
    assert abs(pos_md[:, 1]).max() < 1e-6 and abs(np.asarray(s["buoy_y"])).max() < 1e-6
    late = np.asarray(s["t"]) > 20.0
    assert np.abs(z - pos_md[:, 2])[late].max() < 0.02
