"""Tried as a new user would: each wrong answer that exited 0 is now a refusal or a right
answer, each message names the right cause, and the files open in ParaView's readers."""
import json
import shutil
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from cosserat_strings.framework import Fixed, Gravity, Model, chain_connectivity, create_integrator, load
from cosserat_strings.framework.core.errors import InputError
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.meta.problem import check_memory, memory_estimate
from cosserat_strings.framework.services.output import h5py_available
from cosserat_strings.elements import CosseratString
from cosserat_strings.problems import Catenary, RotatingCircle

needs_h5py = pytest.mark.skipif(not h5py_available(), reason="h5py is not installed (pip install '.[xdmf]')")
vtk = pytest.importorskip("vtk", reason="vtk is not installed (pip install '.[test]')")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# -- ParaView ------------------------------------------------------------------------------------
@needs_h5py
def test_xdmf_is_what_every_paraview_reader_needs(tmp_path, capsys):
    assert run(capsys, "run", "rotating-circle", "--set", "t_end=0.05", "--xdmf", "--out", tmp_path, "--quiet")[0] == 0
    path = tmp_path / "rotating-circle.xdmf"
    root = ET.parse(path).getroot()
    domain = root.find("Domain")
    assert [g.get("GridType") for g in domain.findall("Grid")] == ["Collection"]  # no extra mesh block
    frames = domain.find("Grid").findall("Grid")
    assert len(frames) >= 2 and not [e for e in root.iter() if e.tag.endswith("include")]
    for frame in frames:  # each frame whole: geometry, topology with its nodes per element, time
        assert frame.get("GridType") == "Uniform"
        topology = frame.find("Topology")
        assert topology.get("TopologyType") == "Polyline" and topology.get("NodesPerElement") == "2"
        assert frame.find("Geometry") is not None and frame.find("Time") is not None
    reader = vtk.vtkXdmfReader()  # the legacy reader, the one the vtk wheel has
    reader.SetFileName(str(path))
    reader.Update()
    grid = reader.GetOutputDataObject(0)
    assert grid.GetClassName() == "vtkUnstructuredGrid" and grid.GetNumberOfCells() == 8
    assert reader.GetOutputInformation(0).Length(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS()) == len(frames)
    series = load(path)  # and meshio reads it back
    assert series.x.shape == (len(frames), 8, 3)


def test_the_readme_tube_path_draws_the_line(tmp_path, capsys):
    """Extract Surface, then Tube (the README's steps), on a written frame: cells come out."""
    assert run(capsys, "run", "catenary", "--vtu", "--out", tmp_path, "--quiet")[0] == 0
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(tmp_path / "catenary_000001.vtu"))
    surface = vtk.vtkGeometryFilter()  # ParaView's Extract Surface
    surface.SetInputConnection(reader.GetOutputPort())
    tube = vtk.vtkTubeFilter()
    tube.SetInputConnection(surface.GetOutputPort())
    tube.SetRadius(0.01)
    tube.Update()
    assert tube.GetOutput().GetNumberOfCells() > 0


@pytest.mark.skipif(shutil.which("pvpython") is None, reason="ParaView's pvpython is not installed")
@needs_h5py
def test_paraview_itself_opens_both_series(tmp_path, capsys):
    assert run(capsys, "run", "rotating-circle", "--set", "t_end=0.05", "--xdmf", "--out", tmp_path / "x",
               "--quiet")[0] == 0
    assert run(capsys, "run", "rotating-circle", "--set", "t_end=0.05", "--vtu", "--out", tmp_path / "v",
               "--quiet")[0] == 0
    script = tmp_path / "open.py"
    script.write_text(textwrap.dedent(f"""
        from paraview.simple import OpenDataFile, ExtractSurface, Tube, UpdatePipeline
        for f in [{str(tmp_path / 'x' / 'rotating-circle.xdmf')!r}, {str(tmp_path / 'v' / 'rotating-circle.pvd')!r}]:
            t = Tube(Input=ExtractSurface(Input=OpenDataFile(f)), Radius=0.01)
            UpdatePipeline(proxy=t)
            assert t.GetDataInformation().GetNumberOfCells() > 0, f
        """))
    subprocess.run(["pvpython", str(script)], check=True, timeout=300)


def test_point_bodies_leave_the_line_fields_alone(tmp_path, capsys):
    assert run(capsys, "run", "tethered-mass", "--set", "t_end=0.02", "--vtu", "--out", tmp_path, "--quiet")[0] == 0
    import meshio

    mesh = meshio.read(tmp_path / "tethered-mass_000001.vtu")
    assert [c.type for c in mesh.cells] == ["line"]  # no vertex cell carrying tension 0
    assert np.all(mesh.cell_data["stretch"][0] > 0.5)
    body = mesh.point_data["point_body"]
    assert body[-1] > 0 and np.all(body[:-1] == 0)
    assert mesh.point_data["mass"][-1] == pytest.approx(1.0) and np.all(mesh.point_data["mass"][:-1] == 0)


# -- wrong answers that exited 0 ------------------------------------------------------------------
@pytest.mark.parametrize("header,scale", [("force", 100.0), ("g", 1.0)])
def test_a_csv_law_reads_its_column_by_one_rule(tmp_path, capsys, header, scale):
    """A table of the linear law's tensions P (a - 1) (header force) or of g = a - 1 itself
    (header g): both hang as the closed-form linear law (PCHIP reproduces linear data)."""
    table = tmp_path / "rope.csv"
    s = np.linspace(0.8, 1.6, 9)
    table.write_text(f"stretch,{header}\n" + "".join(f"{float(a)!r},{float(scale * (a - 1.0))!r}\n" for a in s))
    base = ["run", "catenary", "--set", "P=100", "--json"]
    ours = json.loads(run(capsys, *base, "--set", f"material={table}")[1])["result"]["sag"]
    closed = json.loads(run(capsys, *base, "--set", "material=linear")[1])["result"]["sag"]
    assert ours == pytest.approx(closed, rel=1e-10)


def test_a_restart_with_other_physics_is_refused(tmp_path, capsys):
    state = tmp_path / "half.npz"
    assert run(capsys, "run", "rotating-circle", "--set", "t_end=0.2", "--save-state", state, "--quiet")[0] == 0
    code, _, err = run(capsys, "run", "rotating-circle", "--set", "t_end=0.4", "--set", "material=linear",
                       "--restart", state, "--quiet")
    assert code == 2 and "material='linear'" in err and "'quadratic'" in err
    assert run(capsys, "run", "rotating-circle", "--set", "t_end=0.4", "--restart", state, "--quiet")[0] == 0


def pendulum():
    X = np.array([[0.0, 0.0], [1.0, 0.0]])
    rope = CosseratString(chain_connectivity(2), P=100.0, rho0=1.0, alpha=1.0, material="linear", D=1.0)
    return Model(X, [rope], constraints=[Fixed([0])], loads=[Gravity([0.0, -9.81])])


def test_an_integrator_refuses_a_step_longer_than_its_run():
    with pytest.raises(InputError) as info:
        create_integrator(pendulum(), "average-acceleration", dt=5.0, t_end=1.0)
    assert info.value.param == "dt" and "no longer than the run" in str(info.value)
    with pytest.raises(InputError) as info:
        create_integrator(pendulum(), "average-acceleration", dt=1e-12, t_end=1.0)
    assert info.value.param == "dt" and "1e+08 steps" in str(info.value)


@pytest.mark.parametrize("law", ["expr:-(a-1)", "expr:(a-1) - 3*(a-1)**3"])
def test_a_decreasing_law_stops_the_run_with_the_reason(capsys, law):
    code, _, err = run(capsys, "run", "rotating-circle", "--set", f"material={law}", "--quiet")
    assert code == 3 and "decreases at the stretch" in err


def test_a_problem_class_is_checked_when_it_loads(tmp_path, capsys):
    (tmp_path / "helpers.py").write_text("SPAN = 1.0\n")  # a neighbour module it imports
    (tmp_path / "mine.py").write_text(textwrap.dedent("""
        import attrs
        from helpers import SPAN
        from cosserat_strings.framework.meta.problem import Problem

        @attrs.frozen
        class NoName(Problem):
            def summary(self, result):
                return {}

        @attrs.frozen
        class BadSolve(Problem):
            name = "bad-solve"
            def build(self):
                return None
            def solve(self):
                return None
            def summary(self, result):
                return {}
        """))
    code, _, err = run(capsys, "run", f"{tmp_path / 'mine.py'}:NoName")
    assert code == 2 and "class attribute name" in err and "build(self)" in err and "solve(self" in err
    code, _, err = run(capsys, "run", f"{tmp_path / 'mine.py'}:BadSolve")
    assert code == 2 and "solve(self, model=None, callbacks=()) instead of solve(self)" in err
    assert "No module named" not in err


def test_a_sweep_whose_every_case_fails_says_so_and_fails(tmp_path, capsys):
    code, out, err = run(capsys, "sweep", "catenary", "--grid", "length=-1,-2", "--out", tmp_path)
    assert code == 2 and "2 of 2 cases failed" in err
    code, _, err = run(capsys, "sweep", "catenary", "--grid", "length=-1,1.2", "--out", tmp_path / "mixed")
    assert code == 0 and "1 of 2 cases failed" in err


def test_the_memory_estimate_counts_the_records_a_run_keeps():
    long_run = RotatingCircle(n_points=400, t_end=1000.0, dt=1e-3)
    assert memory_estimate(long_run) < 2**30  # its records are thinned to 64 MB, not 10^6 kept
    check_memory(long_run, available=4 * 2**30)


# -- messages that name the right cause -------------------------------------------------------------
@pytest.mark.parametrize("argv,param", [(["catenary", "--set", "length=1e300"], "length"),
                                        (["rotating-circle", "--set", "dt=1e-12"], "dt")])
def test_the_message_names_the_parameter_at_fault(capsys, argv, param):
    code, out, _ = run(capsys, "run", *argv, "--json")
    assert code == 2 and json.loads(out)["error"]["parameter"] == param


def test_the_logarithmic_catenary_has_its_reference(recwarn):
    p = Catenary(material="logarithmic")
    exact = p.exact()
    assert exact is not None and exact["sag"] > 0
    assert abs(p.summary(p.solve())["sag"] / exact["sag"] - 1) < 5e-3  # the discretisation error at N = 20
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


@pytest.mark.parametrize("argv", [["runn"], ["run"], ["list", "--bogus"]])
def test_json_gets_its_object_when_the_command_line_is_wrong(capsys, argv):
    code, out, err = run(capsys, *argv, "--json")
    assert code == 2 and json.loads(out)["error"]["status"] == 2 and err.startswith("cosserat: error")


def test_flags_go_to_stderr(capsys):
    code, out, err = run(capsys, "run", "catenary", "--set", "strategy=newton")
    assert "WARNING" not in out and "WARNING" in err


def test_an_entry_point_script_sees_its_neighbours(tmp_path):
    (tmp_path / "balloon.py").write_text("LIFT = 2.0\n")
    (tmp_path / "mine.py").write_text("from balloon import LIFT\n" + textwrap.dedent("""
        import attrs
        from cosserat_strings.problems import Catenary

        @attrs.frozen
        class Lifted(Catenary):
            name = "lifted"
        """))
    out = subprocess.run([sys.executable, "-m", "cosserat_strings.framework.meta.cli", "run", f"{tmp_path / 'mine.py'}:Lifted",
                          "--json"], cwd=tmp_path.parent, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["result"]["sag"] > 0


# -- plots and numbers a user trusts --------------------------------------------------------------
CHEAP = {"rotating-circle": ["t_end=0.05"], "taut-string": ["t_end=0.05"], "tethered-mass": ["t_end=0.05"],
         "falling-chain": ["t_end=0.05"], "released-cable": ["t_end=0.05"], "spread-mooring": [],
         "mooring-line": [], "mooring-bridle": [], "mooring-network": [], "catenary": [],
         "rotating-straight": [], "whirling-rope": []}


@pytest.mark.parametrize("name", sorted(CHEAP))
def test_every_result_key_says_its_unit(capsys, name):
    code, out, _ = run(capsys, "run", name, "--json", *sum((["--set", s] for s in CHEAP[name]), []))
    record = json.loads(out)
    assert code == 0 and set(record["units"]) == set(record["result"])
    missing = [k for k, u in record["units"].items() if u == "not given"]
    assert not missing, f"{name}: no unit for {missing}"


def test_describe_says_what_a_run_decides(capsys):
    code, out, _ = run(capsys, "describe", "rotating-circle", "--json")
    params = {p["name"]: p for p in json.loads(out)["parameters"]}
    assert params["dim"]["as_run"] == 2  # the ring lies in a plane
    assert params["dt"]["as_run"] == pytest.approx(RotatingCircle().time_step())
    assert json.loads(out)["units"]["stretch"] == "1"


def test_a_static_series_has_distinct_times(tmp_path, capsys):
    for name in ("catenary", "mooring-line"):
        assert run(capsys, "run", name, "--vtu", "--out", tmp_path / name, "--quiet")[0] == 0
        root = ET.parse(tmp_path / name / f"{name}.pvd").getroot()
        times = [float(d.get("timestep")) for d in root.iter("DataSet")]
        assert times == sorted(set(times)) and times[-1] == 1.0


def test_the_energy_plot_measures_drift_against_the_motion():
    from cosserat_strings.framework.services.plotting import dynamic_panels
    from cosserat_strings.problems import ReleasedCable, TetheredMass

    cable = ReleasedCable(t_end=0.5)  # released from rest: E0 = 0
    panels = dynamic_panels(cable.solve())
    drift = float(panels[0].title.split("drift ")[1].split()[0])
    assert "of the largest kinetic energy" in panels[0].title and drift < 1e-2
    assert len(panels) == 1  # supports and gravity: angular momentum is no conserved quantity here
    assert any("from its start" in c.label for c in panels[0].curves)
    assert len(dynamic_panels(RotatingCircle(t_end=0.2).solve())) == 2  # a free ring keeps it
    assert len(dynamic_panels(TetheredMass(t_end=0.1).solve())) == 1


def test_the_shape_plot_marks_bodies_and_compression(tmp_path):
    from cosserat_strings.framework.services.plotting import shape_figure
    from cosserat_strings.problems import TetheredMass

    result = TetheredMass(t_end=0.05).solve()
    fig = shape_figure(result.model, [result.x[-1]], [result.t[-1]], "pendulum")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(label.startswith("point bodies") for label in labels)
    x = result.x[-1].copy()
    x[-1, :] = 0.5 * x[-1, :]  # the string shortened to half: compressed
    fig = shape_figure(result.model, [x], [result.t[-1]], "pressed")
    assert "compression: T down to" in fig.axes[0].get_title()
    import matplotlib.pyplot as plt

    plt.close("all")


def test_view_writes_a_ready_paraview_script(tmp_path, capsys):
    assert run(capsys, "run", "catenary", "--vtu", "--out", tmp_path, "--quiet")[0] == 0
    code, out, _ = run(capsys, "view", tmp_path, "--json")
    record = json.loads(out)
    script = tmp_path / "view.py"
    assert code == 0 and record["script"] == str(script)
    text = script.read_text()
    compile(text, str(script), "exec")  # valid Python for pvpython
    assert "'catenary.pvd'" in text and "ExtractSurface" in text and "Tube(" in text and '"tension"' in text
    if shutil.which("pvpython"):
        assert record["png"] and (tmp_path / "view.png").stat().st_size > 0
    else:
        assert record["png"] is None
    code, _, err = run(capsys, "view", tmp_path / "nothing-here")
    assert code == 2 and "a .pvd or .xdmf file" in err


def test_a_run_that_will_compile_says_so_once(monkeypatch, capsys):
    from cosserat_strings.framework.core import jit
    from cosserat_strings.framework.services.progress import Progress

    monkeypatch.setattr(jit, "cache_is_cold", lambda: True)
    Progress(1.0, enabled=True).close()
    assert "compiling its kernels" in capsys.readouterr().err
    monkeypatch.setattr(jit, "cache_is_cold", lambda: False)
    Progress(1.0, enabled=True).close()
    assert "compiling" not in capsys.readouterr().err


def test_the_compile_cache_is_cold_only_before_anything_is_compiled(tmp_path, monkeypatch):
    from cosserat_strings.framework.core import jit

    if not jit.available():
        pytest.skip("numba is not installed")
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    assert jit.cache_is_cold()
    (tmp_path / "solvers_x").mkdir()
    (tmp_path / "solvers_x" / "compiled.run-1.py311.nbi").write_bytes(b"")
    assert not jit.cache_is_cold()
