"""Lines that break: MoorDyn-F's failures at a time or a tension, the run going on past the
break, against the intact run before it, a hand-computed segment tension for the trigger,
and the broken network's closed-form balance once it has settled."""
import json

import numpy as np
import pytest

from conftest import BRIDLE_LINES as LINES, BRIDLE_POINTS as POINTS
from cosserat_strings.framework import InputError
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.services.output import VTUWriter
from cosserat_strings.problems import MooringNetwork
from cosserat_strings.problems.water.moordyn import read_input
from cosserat_strings.problems.water.network import closed_form_balance

#: Leg 1 breaks at the vessel.
AT_VESSEL = {"point": 2, "lines": [1]}


def bridle(failures=(), **settings):
    options = dict(points=POINTS, lines=LINES, analysis="dynamic", n_points=20, dt=0.1, t_end=12.0,
                   surge_amplitude=2.0, surge_period=10.0, integrator="average-acceleration")
    options.update(settings)
    return MooringNetwork(failures=list(failures), **options)


def end_segment_tension(p, traj, line, end):
    """The line's end-segment tension at each record, by hand: EA (|r_end - r_next| / D - 1),
    slack at 0 (the lines' tension-only law)."""
    nodes = p.rebuild([r["failure"] for r in traj.events], build=False)[1][line]
    ln = p.line_list()[line]
    a, b = (nodes[0], nodes[1]) if end == 0 else (nodes[-1], nodes[-2])
    length = np.linalg.norm(traj.x[:, a] - traj.x[:, b], axis=1)
    return np.maximum(ln["EA"] * (length / (ln["length"] / ln["n_elems"]) - 1.0), 0.0)


def test_failures_that_do_not_fit_the_network_are_refused():
    cases = [
        ({"point": 2, "lines": [0], "time": 5}, "lines that end at point 2"),
        ({"point": 2, "lines": [1], "time": 0}, "a time > 0 or a tension > 0"),
        ({"point": 1, "lines": [0, 1, 2], "time": 5}, "not every line of the free point 1"),
        ({"lines": [1], "time": 5}, "a mapping with a 'point'"),
        ({"point": 2, "time": 5}, "its point and its lines"),
        ({"point": 9, "lines": [1], "time": 5}, "a point of the 4 given"),
    ]
    for failure, expected in cases:
        with pytest.raises(InputError) as err:
            bridle([failure])
        assert expected in err.value.expected
    with pytest.raises(InputError) as err:
        bridle([{**AT_VESSEL, "time": 3}, {**AT_VESSEL, "tension": 1e5}])
    assert "released there twice" in err.value.expected
    with pytest.raises(InputError) as err:
        bridle([{**AT_VESSEL, "time": 3}], analysis="static")
    assert "analysis=dynamic" in err.value.expected


def test_the_run_is_the_intact_one_until_the_break_and_goes_on_past_it():
    intact = bridle().solve()
    broken = bridle([{**AT_VESSEL, "time": 6.05}]).solve()
    (event,) = broken.events
    assert event["t"] == pytest.approx(6.1) and event["cause"] == "time"  # the end of the first step past 6.05 s
    assert broken.t[-1] == pytest.approx(12.0) and len(broken.t) == len(intact.t)
    before = intact.t < event["t"] - 1e-9
    # the same nodes: a leg's end moves from a vessel point to a new free point, which the vessel point leaves
    p = bridle([{**AT_VESSEL, "time": 6.05}])
    old, new = p.layout()[1], p.rebuild([0], build=False)[1]
    for nodes_old, nodes_new in zip(old, new):
        assert np.allclose(broken.x[before][:, nodes_new], intact.x[before][:, nodes_old], rtol=0, atol=1e-9)
    T = np.array(p.summary(broken)["fairlead_tension"])  # (ends, records): leg 1 at point 2, leg 2 at point 3
    after = broken.t > event["t"] + 1.0
    assert np.abs(T[0, after]).max() < 1e-3 * T[0, before].mean()  # the released end carries nothing
    assert T[1, after].mean() > 1.5 * T[1, before].mean()  # the other leg takes the load
    assert event["tension"] == pytest.approx(end_segment_tension(p, broken, 1, 1)[np.flatnonzero(before)[-1] + 1],
                                             rel=1e-9)


def test_a_tension_breaks_the_line_at_the_first_step_it_reaches():
    intact = bridle(t_end=8.0)
    traj = intact.solve()
    T = end_segment_tension(intact, traj, 1, 1)
    threshold = T[0] + 0.6 * (T.max() - T[0])
    first = int(np.flatnonzero(T >= threshold)[0])
    p = bridle([{**AT_VESSEL, "tension": threshold}], t_end=8.0)
    (event,) = p.solve().events
    assert event["cause"] == "tension" and event["t"] == pytest.approx(traj.t[first], abs=1e-9)
    assert event["tension"] == pytest.approx(T[first], rel=1e-6) and event["tension"] >= threshold


def test_a_broken_bridle_settles_where_its_closed_form_balances():
    """Leg 1 breaks at the vessel; still vessel, 200 s later the network rests where the anchor
    line and leg 2 balance the body's net weight plus leg 1's, which hangs from it (a hanging
    line pulls its top down by its whole wet weight): the closed form is independent of the
    finite elements. HHT's numerical damping stills the slack leg's snapping, which average
    acceleration leaves ringing (measured: its top segment's tension still between 0 and
    36 kN after 200 s, against 9.7 kN at rest)."""
    p = bridle([{**AT_VESSEL, "time": 1.0}], surge_amplitude=0.0, t_end=200.0, n_points=40,
               integrator="hht-alpha:-0.3")
    traj = p.solve()
    s = p.summary(traj)
    points, lines = p.point_list(), p.line_list()
    body = dict(points[1], weight=points[1]["weight"] + lines[1]["w"] * lines[1]["length"])
    body["position"] = np.asarray(s["paths"][0][-1])  # the root does not depend on where Newton starts
    exact = closed_form_balance([points[0], body, points[3]], [lines[0], dict(lines[2], ends=(1, 2))])
    assert np.linalg.norm(np.subtract(s["paths"][0][-1], exact["positions"][1])) < 1e-4 * lines[0]["length"]
    assert s["fairlead_tension"][1][-1] == pytest.approx(exact["end_tensions"][1][1], rel=1e-3)  # measured 1e-4
    assert np.abs(traj.v[-1]).max() < 0.05  # at rest (measured 0.015 m/s)
    hanging = p.rebuild([0], build=False)[1][1]
    top, free_end = traj.x[-1, hanging[0]], traj.x[-1, hanging[-1]]
    assert np.hypot(*(free_end - top)[:2]) < 0.01 * lines[1]["length"]  # straight down
    assert top[2] - free_end[2] == pytest.approx(lines[1]["length"], rel=1e-3)


def test_moordyn_s_failure_section_is_read_and_the_out_records_the_break(tmp_path, capsys):
    text = MooringNetwork(points=POINTS, lines=LINES).moordyn_input(depth=250.0)
    end = text.index("------------------------- need this line")
    text = (text[:end] + "---------------------- FAILURE ----------------------\n"
            "FailureID  Point  Line(s)  FailTime  FailTen\n()  ()  (,)  (s)  (N)\n1  3  2  6.05  0\n"
            "---------------------- OUTPUTS ----------------------\nFairTen2\nFairTen3\nEND\n" + text[end:])
    path = tmp_path / "bridle.txt"
    path.write_text(text)
    spec = read_input(path)
    assert spec.failures == ({"point": 2, "lines": (1,), "time": 6.05, "tension": 0.0},)
    out = tmp_path / "out"
    code = main(["run", "mooring-network", "--set", f"moordyn={path}", "--set", "analysis=dynamic", "--set",
                 "t_end=8", "--set", "dt=0.1", "--set", "surge_amplitude=2", "--set", "n_points=20", "--json",
                 "--out", str(out)])
    record = json.loads(capsys.readouterr().out)
    assert code == 0
    (failure,) = record["result"]["failures"]
    assert failure["t"] == pytest.approx(6.1) and failure["lines"] == [1] and failure["tension"] > 0
    rows = (out / "bridle.out").read_text().splitlines()
    names = rows[0].split()
    column = names.index("FAIL1")
    values = np.array([[float(v) for v in row.split()] for row in rows[2:]])
    assert np.all(values[values[:, 0] < 6.05, column] == 0.0)
    assert values[values[:, 0] > 6.05, column] == pytest.approx(failure["tension"], rel=1e-6)
    bad = tmp_path / "bad.txt"
    bad.write_text(text.replace("1  3  2  6.05  0", "1  R1a  2  6.05  0"))
    with pytest.raises(InputError) as err:
        read_input(bad)
    assert "rod ends are not modelled" in err.value.expected and "column 4" in err.value.value


def test_nothing_written_before_the_break_is_lost(tmp_path):
    p = bridle([{**AT_VESSEL, "time": 5.95}], t_end=8.0)
    writer = VTUWriter(tmp_path, "bridle", every=10)
    traj = p.solve(callbacks=[writer])
    assert traj.events[0]["t"] == pytest.approx(6.0)  # on a frame's step: the state there is written once
    frames = [t for t, _ in writer.entries]
    assert frames == pytest.approx(np.arange(9.0))  # every 10 steps of 0.1 s, across the break
    assert (tmp_path / "bridle.pvd").read_text().count("<DataSet") == len(frames)
