"""A mooring engineer's own case: MoorDyn v2 files in, MoorDyn's .out out, the vessel as one
rigid body, and the vessel's mooring stiffness; each checked against an independent answer
(published values, the closed-form catenary, finite differences of the static solve, scipy's
rotations, MoorPy and MoorDyn on the same file)."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cosserat_strings.framework import InputError
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.problems.mooring_network import MooringNetwork
from cosserat_strings.problems.water.moordyn import read_input
from cosserat_strings.problems.water.system_files import network_of
from cosserat_strings.problems.water.vessel import RigidMotion

OC3 = Path(__file__).resolve().parents[1] / "examples" / "oc3-hywind.txt"


@pytest.fixture(scope="module")
def oc3():
    p = MooringNetwork(moordyn=str(OC3), stiffness=True)
    result = p.solve()
    return p, result, p.summary(result)


def test_the_oc3_file_reads_as_the_report_gives_it():
    spec = read_input(OC3)
    assert spec.depth == 320.0 and len(spec.points) == 6 and len(spec.lines) == 3
    p = MooringNetwork(moordyn=str(OC3))
    line = p.line_list()[0]
    # the report's equivalent weight in water, 698.094 N/m, from the mass and the displaced water
    assert line["w"] == pytest.approx(698.094, rel=1e-5)
    assert line["n_elems"] == 40 and line["EA"] == 384.243e6
    assert p.point_list()[3]["vessel"] and p.point_list()[3]["position"][2] == pytest.approx(250.0)


def test_oc3_statics_agree_with_the_closed_form_catenary(oc3):
    p, result, s = oc3
    errors = p.errors(s, p.exact(), None)
    assert not result.flags
    assert errors["end_tensions"] < 1e-3 and errors["LBot"] < 1e-3


def test_oc3_stiffness_matches_the_published_matrix(oc3):
    """Jonkman (2010), OC3-Hywind, eq. (5-3): the mooring's linearised restoring about the
    platform's origin at the water line (the additional yaw spring of the delta excluded)."""
    _, _, s = oc3
    K = np.array(s["vessel_stiffness"])
    published = {(0, 0): 41_180.0, (1, 1): 41_180.0, (0, 4): -2_821_000.0, (1, 3): 2_821_000.0,
                 (4, 0): -2_821_000.0, (3, 1): 2_821_000.0, (2, 2): 11_940.0, (3, 3): 311_700_000.0,
                 (4, 4): 311_700_000.0, (5, 5): 11_560_000.0}
    for (i, j), value in published.items():
        assert K[i, j] == pytest.approx(value, rel=0.01), (i, j, K[i, j])
    off = np.ones((6, 6), dtype=bool)
    for (i, j) in published:
        off[i, j] = False
    assert np.abs(K[off]).max() < 1e-6 * np.abs(K).max()  # the rest vanishes by the symmetry of the spread


def _small_spread():
    """The OC3 system with 12 segments a line, as network fields (no file)."""
    fields = network_of(read_input(OC3))
    lines = [dict(ln) for ln in fields["lines"]]
    for ln in lines:
        ln["n_points"] = 12
    return dict(points=[dict(pt) for pt in fields["points"]], lines=lines, rho_water=fields["rho_water"],
                g=fields["g"], reference=(0.0, 0.0, 320.0))


def _body_force(fields, q):
    """The lines' force and moment on the vessel (about its moved reference point) with the
    vessel moved rigidly by q = (x, y, z, roll, pitch, yaw) (radians), from a full static solve."""
    from scipy.spatial.transform import Rotation

    ref = np.array(fields["reference"])
    R = Rotation.from_euler("XYZ", q[3:]).as_matrix()
    points = []
    for pt in fields["points"]:
        pt = dict(pt)
        if pt.get("vessel"):
            pt["position"] = list(ref + q[:3] + R @ (np.asarray(pt["position"]) - ref))
        points.append(pt)
    p = MooringNetwork(**{**fields, "points": points, "reference": tuple(ref + q[:3])})
    s = p.summary(p.solve())
    F, M = np.zeros(3), np.zeros(3)
    for pos, force, pt in zip(s["positions"], s["fixed_forces"], p.point_list()):
        if pt["vessel"]:
            f = -np.asarray(force)  # the lines' pull on the vessel's point
            F += f
            M += np.cross(np.asarray(pos) - (ref + q[:3]), f)
    return np.concatenate([F, M])


def test_the_condensed_stiffness_is_the_derivative_of_the_static_solve():
    """The Schur complement of the converged tangent, mapped onto the body, against central
    differences of full static solves with the vessel moved by 0.01 m or 1e-4 rad."""
    fields = _small_spread()
    p = MooringNetwork(**fields, stiffness=True)
    K = np.array(p.summary(p.solve())["vessel_stiffness"])
    fd = np.empty((6, 6))
    for j, h in enumerate((0.01, 0.01, 0.01, 1e-4, 1e-4, 1e-4)):
        dq = np.zeros(6)
        dq[j] = h
        fd[:, j] = -(_body_force(fields, dq) - _body_force(fields, -dq)) / (2 * h)
    scale = np.abs(K).max(axis=1, keepdims=True)
    assert np.abs(K - fd).max() / scale.max() < 1e-4
    for i, j in ((0, 0), (2, 2), (0, 4), (4, 4), (5, 5)):
        assert K[i, j] == pytest.approx(fd[i, j], rel=2e-3), (i, j)


def test_the_vessel_moves_as_one_body_as_scipy_rotates_it():
    """Every vessel point follows reference + translation + Rx(roll) Ry(pitch) Rz(yaw) p, the
    rotations checked against scipy's intrinsic XYZ Euler angles, the rates against central
    differences."""
    from scipy.spatial.transform import Rotation

    ref = np.array([1.0, -2.0, 250.0])
    body = RigidMotion(ref, harmonics=[(0, 3.0, 10.0), (2, 1.0, 7.0), (3, 4.0, 9.0), (4, 6.0, 11.0), (5, 10.0, 13.0)],
                       ramp=0.0)
    point = body.point([6.2, 0.5, 180.0])
    t = np.array([0.7, 2.9, 5.3])
    x, v, a = point.states(t)
    q = np.stack([3.0 * np.sin(2 * np.pi * t / 10.0), 0.0 * t, np.sin(2 * np.pi * t / 7.0),
                  np.radians(4.0) * np.sin(2 * np.pi * t / 9.0), np.radians(6.0) * np.sin(2 * np.pi * t / 11.0),
                  np.radians(10.0) * np.sin(2 * np.pi * t / 13.0)], axis=1)
    expected = [ref + qk[:3] + Rotation.from_euler("XYZ", qk[3:]).as_matrix() @ np.array([5.2, 2.5, -70.0])
                for qk in q]
    assert np.abs(x - np.array(expected)).max() < 1e-12
    h = 1e-5
    (xp, vp, _), (xm, vm, _) = point.states(t + h), point.states(t - h)
    assert np.abs((xp - xm) / (2 * h) - v).max() < 1e-7 and np.abs((vp - vm) / (2 * h) - a).max() < 1e-7


def test_a_pitching_vessel_carries_its_fairleads_in_a_run(tmp_path):
    """In a dynamic run of the file, every fairlead node is where the rigid body puts it."""
    from scipy.spatial.transform import Rotation

    lines = OC3.read_text().replace("902.2     40", "902.2     8")
    path = tmp_path / "oc3-coarse.txt"
    path.write_text(lines)
    p = MooringNetwork(moordyn=str(path), analysis="dynamic", t_end=1.0, dt=0.1, pitch_amplitude=5.0,
                       pitch_period=4.0, yaw_amplitude=3.0, yaw_period=5.0, ramp=0.0)
    traj = p.solve()
    nodes, _ = p.layout()
    k = len(traj.t) - 1
    t = traj.t[k]
    angles = [0.0, math.radians(5.0) * math.sin(2 * math.pi * t / 4.0), math.radians(3.0) * math.sin(2 * math.pi * t / 5.0)]
    R = Rotation.from_euler("XYZ", angles).as_matrix()
    ref = np.array([0.0, 0.0, 320.0])
    for i, pt in enumerate(p.point_list()):
        if pt["vessel"]:
            assert np.abs(traj.x[k][nodes[i]] - (ref + R @ (pt["position"] - ref))).max() < 1e-9


def test_the_out_file_has_moordyns_layout(tmp_path, oc3):
    p, result, s = oc3
    (path,) = p.output_files(result, tmp_path)
    rows = path.read_text().splitlines()
    assert path.name == "oc3-hywind.out" and len(rows) == 3  # names, units, one static row at t = 0
    assert rows[0].split() == ["Time", "FairTen1", "FairTen2", "FairTen3", "AnchTen1", "Point4FX", "Point4FZ"]
    assert rows[1].split() == ["(s)", "N", "N", "N", "N", "N", "N"]
    assert rows[2][:10] == "    0.0000" and len(rows[2]) == 10 + 20 * 6
    values = [float(v) for v in rows[2].split()[1:]]
    tensions = s["end_tensions"]
    assert values[:3] == pytest.approx([tensions[k][1] for k in range(3)], rel=1e-7)
    assert values[3] == pytest.approx(tensions[0][0], rel=1e-7)
    assert math.hypot(values[4], values[5]) == pytest.approx(tensions[0][1], rel=1e-6)  # the pull at the fairlead
    assert values[5] < 0.0  # the line pulls the vessel down


def test_a_file_written_and_read_back_runs_to_the_same_answer(tmp_path, oc3):
    p, _, s = oc3
    path = tmp_path / "again.txt"
    path.write_text(p.moordyn_input())
    q = MooringNetwork(moordyn=str(path))
    assert q.line_list() == p.line_list() and q.g == p.g and q.rho_water == p.rho_water
    again = q.summary(q.solve())
    assert np.allclose(again["end_tensions"], s["end_tensions"], rtol=1e-9)


def test_a_network_without_a_file_is_written_as_one(tmp_path):
    p = MooringNetwork()  # the bridle: a free point given by its net weight, lines by their wet weight
    path = tmp_path / "bridle.txt"
    path.write_text(p.moordyn_input(depth=250.0))
    q = MooringNetwork(moordyn=str(path))
    assert q.g == p.g
    assert [pt["weight"] for pt in q.point_list()] == pytest.approx([pt["weight"] for pt in p.point_list()])
    assert [ln["w"] for ln in q.line_list()] == pytest.approx([ln["w"] for ln in p.line_list()], rel=1e-12)
    assert np.allclose(q.exact()["end_tensions"], p.exact()["end_tensions"], rtol=1e-9)


BAD = [
    ("---- RODS ----\nID RodType\n(#) (-)\n1 r1 0 0 0\n", "rods", 4),
    ("4 Body1 5.2 0 -70 0 0 0 0\n", "6-DOF bodies", None),
    ("chain 0.09 77.7 384.2e6 -0.8 1e4 1.6 1.0 0.1 0.0\n", "EI = 0", None),
    ("1 WaveKin\n", "WaveKin 0 (still water) or 7", None),
    ("3 Fancy\n", "an option MoorDyn v2 documents", None),
    ("1 chain 1 4 nine 40 -\n", "a number for UnstrLen", None),
    ("Point9FX\n", "the ID of a point", None),
]


def _with(row, where):
    """The OC3 file with ``row`` added to the section ``where``."""
    text = OC3.read_text()
    marker = {"types": "chain      0.09", "points": "6     Vessel", "lines": "3    chain", "options": "320           WtrDpth",
              "outputs": "Point4FX"}[where]
    k = text.index(marker)
    end = text.index("\n", k) + 1
    return text[:end] + row + text[end:]


@pytest.mark.parametrize("row, where, expected", [
    (BAD[1][0], "points", "6-DOF bodies"), (BAD[2][0], "types", "EI = 0"),
    (BAD[3][0], "options", "WaveKin 0 (still water) or 7"),
    (BAD[4][0], "options", "an option MoorDyn v2 documents"), (BAD[5][0], "lines", "a number for UnstrLen"),
    (BAD[6][0], "outputs", "the ID of a point"),
])
def test_what_cannot_be_read_is_refused_naming_file_line_and_column(tmp_path, row, where, expected):
    path = tmp_path / "case.txt"
    text = _with(row, where)
    path.write_text(text)
    line = text[:text.index(row)].count("\n") + 1
    with pytest.raises(InputError) as err:
        read_input(path)
    assert expected in err.value.expected
    assert f"{path}, line {line}, column " in err.value.value


def test_a_rods_section_and_a_v1_file_are_refused(tmp_path):
    path = tmp_path / "rods.txt"
    path.write_text(OC3.read_text().replace("---------------------- OPTIONS", BAD[0][0] + "---------------------- OPTIONS"))
    with pytest.raises(InputError) as err:
        read_input(path)
    assert "rods" in err.value.expected and "line " in err.value.value
    v1 = tmp_path / "v1.txt"
    v1.write_text(OC3.read_text().replace("TypeName   Diam    Mass/m     EA         BA/-zeta    EI    Cd     Ca     CdAx",
                                          "LineType   Diam    MassDenInAir EA       BA/-zeta    Can   Cat    Cdn    Cdt"))
    with pytest.raises(InputError) as err:
        read_input(v1)
    assert "MoorDyn v1" in err.value.expected and "MassDenInAir" in err.value.expected


def test_the_command_line_runs_the_file_and_writes_the_out(tmp_path, capsys):
    code = main(["run", "mooring-network", "--set", f"moordyn={OC3}", "--set", "stiffness=True", "--json",
                 "--out", str(tmp_path)])
    record = json.loads(capsys.readouterr().out)
    assert code == 0 and (tmp_path / "oc3-hywind.out").is_file()
    assert np.array(record["result"]["vessel_stiffness"]).shape == (6, 6)
    bad = tmp_path / "bad.txt"
    bad.write_text(_with(BAD[2][0], "types"))
    code = main(["run", "mooring-network", "--set", f"moordyn={bad}", "--json"])
    error = json.loads(capsys.readouterr().out)["error"]
    assert code == 2 and error["parameter"] == "moordyn" and "EI = 0" in error["message"] and "line 7, column" in error["message"]


def test_moorpy_and_moordyn_agree_on_the_same_file(oc3):
    """The same file in MoorPy (quasi-static catenaries) and MoorDyn (its dynamic relaxation):
    the end tensions, and MoorDyn's own .out at t = 0 against ours, column by column. Its API's
    GetLineNodeTen reports a segment's tension at its end node: with 40
    segments its last is half a segment (11 m) below the fairlead, where the tension is lower
    by about w dz, 0.5 %."""
    mp = pytest.importorskip("moorpy", reason="MoorPy is a peer (pip install -e '.[peers]')")
    p, result, s = oc3
    ms = mp.System(file=str(OC3))
    ms.initialize()
    ms.solveEquilibrium()
    for k, line in enumerate(ms.lineList):
        assert s["end_tensions"][k][1] == pytest.approx(line.TB, rel=1e-3)
        assert s["end_tensions"][k][0] == pytest.approx(line.TA, rel=1e-3)
    moordyn = pytest.importorskip("moordyn", reason="MoorDyn is a peer (pip install -e '.[peers]')")
    import shutil
    import tempfile

    with tempfile.TemporaryDirectory() as folder:  # MoorDyn writes its own files beside its input
        copy = Path(folder) / OC3.name
        shutil.copy(OC3, copy)
        system = moordyn.Create(str(copy))
        coupled = [c for pt in read_input(OC3).points if pt["attachment"] == "vessel" for c in pt["position"]]
        moordyn.Init(system, coupled, [0.0] * len(coupled))
        for k in range(3):
            handle = moordyn.GetLine(system, k + 1)
            top = np.linalg.norm(moordyn.GetLineNodeTen(handle, moordyn.GetLineN(handle)))
            assert top == pytest.approx(s["end_tensions"][k][1], rel=0.01)
        moordyn.Close(system)
        theirs = (Path(folder) / "oc3-hywind.out").read_text().splitlines()
        mine_folder = Path(folder) / "ours"
        mine_folder.mkdir()
        ours = p.output_files(result, mine_folder)[0].read_text().splitlines()
    assert theirs[:2] == ours[:2]  # the same names and units, in the same columns
    mine, md = (np.array([float(v) for v in rows[2].split()]) for rows in (ours, theirs))
    assert np.allclose(mine, md, rtol=1e-3, atol=0.0)  # its .out at t = 0 (after its relaxation) against ours


def test_the_oc4_semisubmersible_agrees_with_the_closed_form_and_moorpy():
    """The second shipped system, OC4-DeepCwind: statics against the closed-form catenaries and
    (where installed) MoorPy on the same file; its stiffness has the spread's symmetry."""
    path = OC3.with_name("oc4-deepcwind.txt")
    p = MooringNetwork(moordyn=str(path), stiffness=True)
    result = p.solve()
    s = p.summary(result)
    assert not result.flags and p.errors(s, p.exact(), None)["end_tensions"] < 1e-3
    K = np.array(s["vessel_stiffness"])
    assert K[0, 0] == pytest.approx(K[1, 1], rel=1e-4) and K[3, 3] == pytest.approx(K[4, 4], rel=1e-4)
    assert K[0, 4] == pytest.approx(-K[1, 3], rel=1e-3) and np.all(np.diag(K) > 0.0)
    mp = pytest.importorskip("moorpy", reason="MoorPy is a peer (pip install -e '.[peers]')")
    ms = mp.System(file=str(path))
    ms.initialize()
    ms.solveEquilibrium()
    for k, line in enumerate(ms.lineList):
        assert s["end_tensions"][k][1] == pytest.approx(line.TB, rel=1e-3)


def test_export_writes_the_network_as_a_moordyn_file(tmp_path, capsys):
    path = tmp_path / "bridle.txt"
    assert main(["run", "mooring-network", "--export", str(path), "--quiet"]) == 0
    assert read_input(path).depth == pytest.approx(200.0) and len(read_input(path).lines) == 3
    assert main(["run", "catenary", "--export", str(tmp_path / "c.txt"), "--quiet"]) == 2
    assert "has none" in capsys.readouterr().err


OC3_YAML = """
water_depth: 320
rho: 1025
line_types:
  - {name: chain, diameter: 0.09, mass_density: 77.7066, stiffness: 384.243e6, transverse_drag: 1.6,
     tangential_drag: 0.1, transverse_added_mass: 1.0, tangential_added_mass: 0.0}
points:
  - {name: anchor1, type: fixed, location: [853.87, 0.0, -320.0]}
  - {name: anchor2, type: fixed, location: [-426.935, 739.4732, -320.0]}
  - {name: anchor3, type: fixed, location: [-426.935, -739.4732, -320.0]}
  - {name: fair1, type: vessel, location: [5.2, 0.0, -70.0]}
  - {name: fair2, type: vessel, location: [-2.6, 4.5033, -70.0]}
  - {name: fair3, type: vessel, location: [-2.6, -4.5033, -70.0]}
lines:
  - {endA: anchor1, endB: fair1, type: chain, length: 902.2, NumSegs: 40}
  - {endA: anchor2, endB: fair2, type: chain, length: 902.2, NumSegs: 40}
  - {endA: anchor3, endB: fair3, type: chain, length: 902.2, NumSegs: 40}
"""


def test_moorpy_yaml_reads_to_the_moordyn_file_s_answer(tmp_path):
    """MoorPy's YAML of the OC3 system: the same network, to the bit, as the MoorDyn file with
    MoorPy's g (9.81, where the file says 9.80665); the MoorDyn file itself is held to MoorPy
    above (MoorPy's own YAML reader leaves its lines unsolved: its docstring says it is work in
    progress)."""
    path = tmp_path / "oc3.yaml"
    path.write_text(OC3_YAML)
    q = MooringNetwork(moordyn=str(path))
    assert q.g == 9.81 and q.line_list()[0]["n_elems"] == 40
    same = MooringNetwork(moordyn=str(OC3), g=9.81)
    p = MooringNetwork(**{**network_of(read_input(OC3)), "g": 9.81})
    s = q.summary(q.solve())
    assert np.allclose(s["end_tensions"], p.summary(p.solve())["end_tensions"], rtol=1e-9)
    assert same.g == 9.80665  # a file's own g wins over a --set g
    bad = tmp_path / "bad.yaml"
    bad.write_text(OC3_YAML.replace("type: fixed, location: [853.87", "type: body1, location: [853.87"))
    with pytest.raises(InputError) as err:
        MooringNetwork(moordyn=str(bad))
    assert "points[0].type" in err.value.value and "bodies" in err.value.expected


def test_a_dynamic_out_gives_moordyn_s_fairten_the_end_node_s_force_without_its_inertia(tmp_path):
    """MoorDyn-C's ``FairTen`` is the magnitude of the end node's net force without its inertia
    (``Line.cpp``: ``getNodeForce(N).norm()``): here the assembled ``f_int - f_ext`` at the
    fairlead node, with the loads at the node's velocity and no acceleration (a second route,
    by nodes, to the element contact forces the file is written from); the support's force in
    the summary carries the end node's inertia as well, and differs under a pitching vessel."""
    path = tmp_path / "oc3-coarse.txt"
    path.write_text(OC3.read_text().replace("902.2     40", "902.2     8"))
    p = MooringNetwork(moordyn=str(path), analysis="dynamic", t_end=2.0, dt=0.1, pitch_amplitude=5.0,
                       pitch_period=4.0, ramp=0.0)
    result = p.solve()
    (out,) = p.output_files(result, tmp_path)
    rows = out.read_text().splitlines()
    values = np.array([[float(v) for v in row.split()] for row in rows[2:]])
    fair = values[:, rows[0].split().index("FairTen1")]
    asm = result.model.assembler()
    node = p.layout()[0][p.line_list()[0]["ends"][1]]  # line 1's end B: its fairlead's node
    by_nodes = [np.linalg.norm((asm.internal_force(x) - asm.external_force(x, t, v)).reshape(-1, 3)[node])
                for x, v, t in zip(result.x, result.v, result.t)]
    np.testing.assert_allclose(fair, by_nodes, rtol=2e-6)  # the .out's 7 significant digits
    support = np.array(p.summary(result)["fairlead_tension"][0])
    assert np.abs(support - fair).max() > 1e-4 * fair.max()  # the end node's inertia, left out of FairTen
