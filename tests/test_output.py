"""ParaView output: files read back by meshio and by VTK's own XML reader."""
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from cosserat_strings.framework import Assembler
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.services.output import VTUWriter
from cosserat_strings.problems import RotatingCircle, RotatingStraight


def pvd_entries(path):
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def vtk_read(path):
    xml = pytest.importorskip("vtkmodules.vtkIOXML", reason="the vtk wheel is not available on this platform")
    from vtkmodules.util.numpy_support import vtk_to_numpy

    reader = xml.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() > 0, f"VTK could not read {path}"
    pd, cd = grid.GetPointData(), grid.GetCellData()
    points = vtk_to_numpy(grid.GetPoints().GetData())
    pdata = {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)) for i in range(pd.GetNumberOfArrays())}
    cdata = {cd.GetArrayName(i): vtk_to_numpy(cd.GetArray(i)) for i in range(cd.GetNumberOfArrays())}
    return grid.GetNumberOfCells(), points, pdata, cdata


def test_ring_round_trip_every_field(tmp_path):
    p = RotatingCircle(n_points=7, alpha=1.5, t_end=0.05, dt=0.005, record_every=2)
    writer = VTUWriter(tmp_path, p.name, every=p.record_every)
    traj = p.solve(callbacks=[writer])
    entries = pvd_entries(tmp_path / f"{p.name}.pvd")
    times = np.array([t for t, _ in entries])
    np.testing.assert_allclose(times, traj.t, atol=1e-15)
    assert np.all(np.diff(times) > 0)
    asm = Assembler(traj.model)
    ring = traj.model.groups[0]
    for k, (_, name) in enumerate(entries):
        mesh = meshio.read(tmp_path / name)
        x, v, a = traj.x[k], traj.v[k], traj.acc[k]
        np.testing.assert_allclose(mesh.points, x, rtol=1e-15)
        np.testing.assert_allclose(mesh.point_data["displacement"], x - traj.model.X, atol=1e-15)
        np.testing.assert_allclose(mesh.point_data["velocity"], v, rtol=1e-15)
        np.testing.assert_allclose(mesh.point_data["acceleration"], a, rtol=1e-15)
        cells = mesh.cells_dict["line"]
        np.testing.assert_array_equal(cells, ring.conn)
        assert tuple(cells[-1]) == (6, 0)  # the ring closes its last cell
        np.testing.assert_allclose(mesh.cell_data["stretch"][0], ring.stretch(x), rtol=1e-15)
        np.testing.assert_allclose(mesh.cell_data["tension"][0], ring.tension(x), rtol=1e-15)
        np.testing.assert_allclose(mesh.cell_data["director"][0], ring.director(x), rtol=1e-15)
        cf = asm.contact_forces(x, a, traj.t[k])[0]
        np.testing.assert_allclose(mesh.cell_data["contact_force_1"][0], cf[:, 0], rtol=1e-15)
        np.testing.assert_allclose(mesh.cell_data["contact_force_2"][0], cf[:, 1], rtol=1e-15)
        n_cells, points, pdata, cdata = vtk_read(tmp_path / name)
        assert n_cells == 7 and len(points) == 7
        np.testing.assert_allclose(points, x, rtol=1e-15)
        np.testing.assert_allclose(pdata["velocity"], v, rtol=1e-15)
        np.testing.assert_allclose(cdata["tension"], ring.tension(x), rtol=1e-15)
        assert set(pdata) == {"displacement", "velocity", "acceleration"}
        assert {"stretch", "tension", "director", "contact_force_1", "contact_force_2"} <= set(cdata)


def test_static_run_writes_one_file_per_load_step(tmp_path):
    p = RotatingStraight(n_points=3, gamma=2.0, load_steps=3, dim=2)
    writer = VTUWriter(tmp_path, p.name)
    res = p.solve(callbacks=[writer])
    entries = pvd_entries(tmp_path / f"{p.name}.pvd")
    np.testing.assert_allclose([t for t, _ in entries], [0.0, *res.load_factors])
    mesh = meshio.read(tmp_path / entries[-1][1])
    assert mesh.points.shape == (4, 3)
    np.testing.assert_allclose(mesh.points[:, :2], res.x)
    np.testing.assert_array_equal(mesh.points[:, 2], 0.0)  # a planar model is written with z = 0
    np.testing.assert_allclose(mesh.point_data["velocity"][:, :2], res.velocity, rtol=1e-14)
    n_cells, points, _, cdata = vtk_read(tmp_path / entries[-1][1])
    assert n_cells == 3
    np.testing.assert_allclose(cdata["director"][:, 2], 0.0)


def test_time_interval_recording(tmp_path):
    p = RotatingCircle(n_points=4, alpha=1.0, t_end=0.1, dt=0.01)
    p.solve(callbacks=[VTUWriter(tmp_path, "ring", every=10**6, interval=0.03)])
    times = [t for t, _ in pvd_entries(tmp_path / "ring.pvd")]
    np.testing.assert_allclose(times, [0.0, 0.03, 0.06, 0.09, 0.1], atol=1e-12)


def test_killed_run_leaves_a_valid_series(tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cosserat_strings.framework.meta.cli", "run", "rotating-circle", "--vtu", "--out", str(out),
           "--quiet", "--set", "n_points=64", "--set", "t_end=2.0", "--set", "dt=0.005", "--vtu-interval", "1e-9"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while time.time() < deadline and len(list(out.glob("*.vtu"))) < 20:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    entries = pvd_entries(out / "rotating-circle.pvd")
    written = sorted(p.name for p in out.glob("rotating-circle_*.vtu"))
    # the collection is rewritten as the series doubles: it lists at least half of what was
    # written, in order, and every file it lists is whole
    assert len(entries) >= max(8, len(written) // 2) and [n for _, n in entries] == written[:len(entries)]
    for t, name in entries:
        assert not name.endswith(".tmp")
        mesh = meshio.read(out / name)
        assert mesh.points.shape == (64, 3) and np.all(np.isfinite(mesh.points))
        n_cells, _, pdata, _ = vtk_read(out / name)
        assert n_cells == 64 and np.all(np.isfinite(pdata["velocity"]))


def test_unwritable_directory_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    code = main(["run", "rotating-straight", "--set", "n_points=2", "--vtu", "--out", str(blocker / "sub")])
    err = capsys.readouterr().err
    assert code == 2 and "--out" in err and len(err.strip().splitlines()) == 1


def test_disk_full_exits_3_and_keeps_the_series_valid(tmp_path, capsys, monkeypatch):
    import errno

    real_write, calls = meshio.write, {"n": 0}

    def failing_write(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] > 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(*args, **kwargs)

    monkeypatch.setattr(meshio, "write", failing_write)  # the module the writer imports where it writes
    code = main(["run", "rotating-circle", "--vtu", "--out", str(tmp_path), "--set", "t_end=0.1",
                 "--set", "dt=0.01"])
    err = capsys.readouterr().err
    assert code == 3 and "No space left" in err and "Traceback" not in err
    entries = pvd_entries(tmp_path / "rotating-circle.pvd")
    assert len(entries) == 3
    for _, name in entries:
        meshio.read(tmp_path / name)


def test_plot_writes_figures(tmp_path, capsys):
    code = main(["run", "rotating-circle", "--plot", "--out", str(tmp_path), "--set", "t_end=0.05",
                 "--set", "dt=0.01", "--quiet"])
    assert code == 0
    for suffix in ("shape", "along", "energy"):
        data = (tmp_path / f"rotating-circle_{suffix}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert capsys.readouterr().out == ""


def test_progress_is_silent_off_a_terminal(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cosserat_strings.framework.meta.cli", "run", "rotating-circle", "--set", "t_end=0.05",
                           "--set", "dt=0.01"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stderr == ""


def test_energy_plot_total_includes_the_potential_of_gravity():
    """The swinging tethered mass keeps strain + kinetic + gravity potential (the JSON's total)."""
    from cosserat_strings.framework.services.plotting import energy_panel
    from cosserat_strings.problems import TetheredMass

    p = TetheredMass()
    result = p.solve()
    panel = energy_panel(result)
    total = next(c for c in panel.curves if c.label.startswith("total")).y
    # the JSON's total, less the potential's start (a constant: it would flatten the curves)
    np.testing.assert_allclose(total, np.asarray(p.summary(result)["total_energy"]) - result.potential_energy[0],
                               rtol=1e-12, atol=1e-12 * np.abs(result.potential_energy).max())
    assert np.ptp(total) < 1e-4 * result.kinetic_energy.max()
    assert np.ptp(result.strain_energy + result.kinetic_energy) > 0.1  # without the potential it swings


def test_angular_momentum_panel_takes_the_component_that_is_there():
    from cosserat_strings.framework.services.plotting import angular_momentum_panel
    from cosserat_strings.problems import RotatingCircle, TetheredMass

    swing = angular_momentum_panel(TetheredMass().solve())  # a scene in the x-z plane
    assert "L_y" in swing.ylabel and "e+300" not in swing.title
    ring = angular_momentum_panel(RotatingCircle(t_end=0.2).solve())
    assert "L_z" in ring.ylabel and float(ring.title.split(": ")[1].split()[0]) < 1e-5  # kept to Newton's tolerance


def test_vtu_output_is_linear_in_the_frames_and_defaults_to_about_200(tmp_path):
    """The collection is rewritten as the series doubles (and at the end), not after every
    frame; a dynamic run writes about 200 frames by default."""
    import cosserat_strings.framework.services.output as output

    calls = []
    real = output.write_pvd
    output.write_pvd = lambda path, entries: (calls.append(len(entries)), real(path, entries))
    try:
        assert main(["run", "rotating-circle", "--set", "t_end=2", "--vtu", "--out", str(tmp_path / "a"),
                     "--quiet"]) == 0
    finally:
        output.write_pvd = real
    entries = pvd_entries(tmp_path / "a" / "rotating-circle.pvd")
    assert 190 <= len(entries) <= 210 and entries[-1][0] == pytest.approx(2.0)
    assert calls[-1] == len(entries) and len(calls) <= 12  # log2(200) rewrites, not 200


def test_a_second_run_into_a_held_folder_is_refused_naming_the_holder(tmp_path, capsys):
    """Two runs into one --out destroyed each other; now the second is refused (status 2), and
    a lock left by a run that is gone is taken over."""
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (out / ".cosserat.lock").write_text(str(holder.pid))
        assert main(["run", "catenary", "--out", str(out), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert f"process {holder.pid}" in err and len(err.strip().splitlines()) == 1
    finally:
        holder.kill()
        holder.wait()
    assert main(["run", "catenary", "--out", str(out), "--quiet"]) == 0  # the holder is gone
    assert not (out / ".cosserat.lock").exists() and (out / "catenary.json").exists()
