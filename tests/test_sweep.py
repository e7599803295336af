"""cosserat sweep: cases from grids and files, failures recorded, resuming after a kill, and the
same results serially, on a local pool and on a real Dask cluster."""
import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from cosserat_strings.framework.meta import sweep as sweeps
from cosserat_strings.framework.meta.cli import main

SLOW = textwrap.dedent('''
    import os, time
    import attrs
    from cosserat_strings.problems.catenary import Catenary

    @attrs.frozen
    class SlowCatenary(Catenary):
        """The catenary, taking its time; with die_once, the first solve ends its process."""
        delay: float = 0.0
        die_once: str = ""

        def solve(self, model=None, callbacks=()):
            if self.die_once and not os.path.exists(self.die_once):
                open(self.die_once, "w").close()
                os._exit(1)  # a worker that dies mid-case
            time.sleep(self.delay)
            return super().solve(model, callbacks)
''')


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_grid_zip_and_csv_cases(tmp_path):
    grid = sweeps.grid_cases({"n_points": [4, 8], "length": [1.1, 1.2, 1.3]}, {"P": 50.0})
    assert len(grid) == 6 and all(c["P"] == 50.0 for c in grid)
    assert {(c["n_points"], c["length"]) for c in grid} == {(n, L) for n in (4, 8) for L in (1.1, 1.2, 1.3)}
    paired = sweeps.grid_cases({"n_points": [4, 8], "length": [1.1, 1.2]}, {}, paired=True)
    assert paired == [{"n_points": 4, "length": 1.1}, {"n_points": 8, "length": 1.2}]
    (tmp_path / "cases.csv").write_text("n_points,length\n4,1.1\n\n8,1.25\n")
    from cosserat_strings.framework.meta.cli import parse_value
    assert sweeps.csv_cases(tmp_path / "cases.csv", {"P": 9.0}, parse_value) == [
        {"P": 9.0, "n_points": 4, "length": 1.1}, {"P": 9.0, "n_points": 8, "length": 1.25}]
    assert sweeps.case_key("catenary", {"a": 1, "b": 2}) == sweeps.case_key("catenary", {"b": 2, "a": 1})
    assert sweeps.case_key("catenary", {"a": 1}) != sweeps.case_key("catenary", {"a": 2})


def test_a_sweep_records_failures_and_resumes(tmp_path, capsys):
    out = tmp_path / "s"
    argv = ["sweep", "catenary", "--grid", "n_points=1,6,12", "--grid", "length=1.2,1.3", "--out", str(out), "--json"]
    code, text, _ = run(capsys, *argv)
    summary = json.loads(text)
    assert code == 0 and summary["cases"] == 6 and summary["ran"] == 6
    table = rows(out / "results.csv")
    assert len(table) == 6
    # one Cosserat point is bad input for the catenary (status 2), recorded with its message,
    # and the sweep goes on; the others solve and agree with a run of their own
    bad = [r for r in table if r["n_points"] == "1"]
    assert len(bad) == 2 and all(r["status"] == "2" and "n_points" in r["message"] for r in bad)
    good = [r for r in table if r["status"] == "0"]
    assert len(good) == 4
    code, single, _ = run(capsys, "run", "catenary", "--set", "n_points=12", "--set", "length=1.2", "--json")
    sag = json.loads(single)["result"]["sag"]
    assert any(float(r["sag"]) == sag for r in good if r["n_points"] == "12")
    code, text, _ = run(capsys, *argv)  # a rerun skips every recorded case
    assert json.loads(text)["ran"] == 0 and len(rows(out / "results.csv")) == 6
    code, text, _ = run(capsys, *argv[:-1], "--grid", "P=50.0", "--json")  # a new grid key: new cases
    assert code == 0 and json.loads(text)["ran"] == 6
    # a solver failure is a record too (status 3): an explicit step far past its limit, forced
    code, text, _ = run(capsys, "sweep", "tethered-mass", "--grid", "dt=0.001,0.2", "--set", "t_end=20.0",
                        "--set", "integrator='central-difference'", "--set", "force=True", "--out", str(tmp_path / "t"),
                        "--json")
    assert code == 0 and json.loads(text)["status_counts"] == {"0": 1, "2": 0, "3": 1, "4": 0}


def test_a_killed_sweep_resumes_with_each_case_once(tmp_path):
    (tmp_path / "slow.py").write_text(SLOW)
    out = tmp_path / "s"
    argv = [sys.executable, "-m", "cosserat_strings.framework.meta.cli", "sweep", f"{tmp_path / 'slow.py'}:SlowCatenary",
            "--grid", "n_points=4,5,6,7,8,9,10,11", "--grid", "length=1.1,1.2", "--set", "delay=0.15",
            "--out", str(out), "--quiet"]
    proc = subprocess.Popen(argv)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            log = out / "results.jsonl"
            if log.exists() and log.read_text().count("\n") >= 4:
                break
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    before = (out / "results.jsonl").read_text().count("\n")
    assert 4 <= before < 16
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    keys = [json.loads(line)["key"] for line in (out / "results.jsonl").read_text().splitlines()]
    assert len(keys) == 16 and len(set(keys)) == 16
    assert len(rows(out / "results.csv")) == 16


def test_local_workers_give_the_serial_results(tmp_path, capsys):
    grid = ["--grid", "n_points=6,9,12", "--grid", "length=1.1,1.3"]
    assert run(capsys, "sweep", "catenary", *grid, "--out", str(tmp_path / "a"), "--quiet")[0] == 0
    assert run(capsys, "sweep", "catenary", *grid, "--out", str(tmp_path / "b"), "--workers", "2", "--quiet")[0] == 0
    strip = lambda t: sorted((r["key"], r["status"], r["sag"], r["horizontal_tension"]) for r in t)  # noqa: E731
    assert strip(rows(tmp_path / "a" / "results.csv")) == strip(rows(tmp_path / "b" / "results.csv"))


def test_without_dask_the_scheduler_is_refused(capsys, monkeypatch, tmp_path):
    import builtins

    real_import = builtins.__import__

    def no_distributed(name, *args, **kwargs):
        if name == "distributed" or name.startswith("distributed."):
            raise ImportError("no distributed")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_distributed)
    code, _, err = run(capsys, "sweep", "catenary", "--grid", "n_points=4,5", "--out", str(tmp_path),
                       "--scheduler", "tcp://127.0.0.1:1")
    assert code == 2 and "pip install 'cosserat-strings[dask]'" in err


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed", reason="dask is not installed (pip install '.[dask]')")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as c:
        yield c


def test_a_dask_cluster_gives_the_serial_results(tmp_path, capsys, cluster):
    grid = ["--grid", "n_points=4,6,8,10,12,14", "--grid", "length=1.1,1.2,1.3,1.4"]  # 24 cases
    assert run(capsys, "sweep", "catenary", *grid, "--out", str(tmp_path / "serial"), "--quiet")[0] == 0
    code, text, _ = run(capsys, "sweep", "catenary", *grid, "--out", str(tmp_path / "dask"),
                        "--scheduler", cluster.scheduler_address, "--json")
    assert code == 0 and json.loads(text)["ran"] == 24
    strip = lambda t: sorted((r["key"], r["status"], r["sag"], r["support_tension"]) for r in t)  # noqa: E731
    assert strip(rows(tmp_path / "serial" / "results.csv")) == strip(rows(tmp_path / "dask" / "results.csv"))


def test_a_worker_that_dies_mid_case_is_retried(tmp_path, capsys, cluster):
    (tmp_path / "slow.py").write_text(SLOW)
    marker = tmp_path / "died"
    code, text, _ = run(capsys, "sweep", f"{tmp_path / 'slow.py'}:SlowCatenary", "--grid", "n_points=4,5,6,7",
                        "--set", f"die_once='{marker}'", "--out", str(tmp_path / "s"),
                        "--scheduler", cluster.scheduler_address, "--json")
    assert code == 0 and marker.exists()  # one worker died in a case; Dask ran it again elsewhere
    keys = [json.loads(line)["key"] for line in (tmp_path / "s" / "results.jsonl").read_text().splitlines()]
    assert len(keys) == 4 == len(set(keys))
    assert all(r["status"] == "0" for r in rows(tmp_path / "s" / "results.csv"))


def test_a_long_run_keeps_its_records_bounded():
    """Memory flat in the number of steps: beyond ``max_records`` every other record goes and
    the run records half as often; the records kept are the same states a sparser run records."""
    from cosserat_strings.problems.rotating_circle import RotatingCircle
    from cosserat_strings.framework.solvers import create_integrator

    p = RotatingCircle(t_end=2.0, dt=1e-3)
    model = p.build()
    full = create_integrator(model, p.integrator, dt=1e-3, t_end=2.0).solve()
    capped = create_integrator(model, p.integrator, dt=1e-3, t_end=2.0, max_records=300).solve()
    assert len(full.t) == 2001 and 150 <= len(capped.t) <= 301
    kept = np.isin(np.round(full.t, 9), np.round(capped.t, 9))
    assert kept.sum() == len(capped.t) and capped.t[-1] == 2.0
    np.testing.assert_allclose(capped.x, full.x[kept], rtol=0, atol=1e-12)
    step = np.diff(capped.t[:-1])
    assert np.allclose(step, step[0])  # evenly spaced: steps 0, 8, 16, ... at dt = 1e-3


def test_studies_send_their_independent_runs_through_the_seam(tmp_path, capsys):
    from cosserat_strings.framework.meta.studies import convergence

    from cosserat_strings.problems import TautString

    problem = TautString(t_end=0.5)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    serial = convergence(problem, tmp_path / "a", log=lambda m: None, sizes=(4, 8, 16))
    executor, close = sweeps.executor_for(2)
    try:
        pooled = convergence(problem, tmp_path / "b", log=lambda m: None, sizes=(4, 8, 16), executor=executor)
    finally:
        close()
    assert pooled["runs"] == serial["runs"] and pooled["observed_orders"] == serial["observed_orders"]
    # a problem loaded from a file cannot travel to workers: refused, never silently serial
    (tmp_path / "slow.py").write_text(SLOW)
    code, _, err = run(capsys, "study", "convergence", f"{tmp_path / 'slow.py'}:SlowCatenary", "--workers", "2",
                       "--out", str(tmp_path / "c"))
    assert code == 2 and "importable by name" in err
    # the work-precision study times its runs: it runs them one at a time
    code, _, err = run(capsys, "study", "work-precision", "taut-string", "--workers", "2", "--out", str(tmp_path / "d"))
    assert code == 2 and "timed" in err


def test_the_tolerance_solver_shares_out_its_independent_solves(capsys):
    argv = ["run", "rotating-straight", "--set", "tol=1e-3", "--json"]
    code, serial, _ = run(capsys, *argv)
    code2, pooled, _ = run(capsys, *argv, "--workers", "2")
    assert code == code2 == 0
    a, b = json.loads(serial), json.loads(pooled)
    assert a["result"] == b["result"] and a["tolerance"]["alpha_used"] == b["tolerance"]["alpha_used"]
    code, _, err = run(capsys, "run", "rotating-straight", "--set", "rtol=1e-3", "--workers", "2")
    assert code == 2 and "tol=" in err
