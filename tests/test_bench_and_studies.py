"""The bench and the work-precision study: contracts, and answers checked by a second route."""
import csv
import json

import attrs
import numpy as np
import pytest

from cosserat_strings.framework import Assembler, create_integrator
from cosserat_strings.problems.reports.bench.chains import baseline_iteration, newton_iteration, tensioned_chain
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.meta.semidiscrete import solve_with_scipy
from cosserat_strings.framework.meta.studies import work_precision
from cosserat_strings.problems import RotatingCircle, RotatingStraight


@pytest.mark.parametrize("n_points", [50, 300])
def test_bench_iteration_matches_the_scipy_baseline(n_points):
    """The banded (or dense) Newton step and the straightforward COO + splu step agree."""
    model, x = tensioned_chain(n_points)
    asm = Assembler(model)
    np.testing.assert_allclose(newton_iteration(model, x, asm), baseline_iteration(model, x),
                               rtol=1e-9, atol=1e-12)
    assert asm.storage == ("banded" if n_points == 300 else "dense")


def test_bench_json_contract(capsys):
    code = main(["bench", "--json", "--repeats", "1", "--max-exponent", "3", "--case", "newton-chain",
                 "--case", "ring-N8-T5", "--case", "ring-work-precision-1e-4", "--case", "step-N8-explicit"])
    rec = json.loads(capsys.readouterr().out)
    assert code == 0
    keys = {"name", "n_points", "wall_time_s", "us_per_point_per_iteration", "baseline", "ratio_to_baseline"}
    assert rec["cases"] and all(keys <= set(c) for c in rec["cases"])
    names = {c["name"] for c in rec["cases"]}
    assert {"newton-chain-1000", "baseline-coo-splu-1000", "ring-work-precision-1e-4", "step-N8-explicit"} <= names
    assert any(n.startswith("ring-N8-T5-solve_ivp-RK45") for n in names)
    assert "catenary-N1000" not in names  # only the cases asked for
    assert all(c["wall_time_s"] > 0 for c in rec["cases"])
    wp = next(c for c in rec["cases"] if c["name"] == "ring-work-precision-1e-4")
    assert {"n_points", "alpha", "dt", "integrator", "representation", "error", "baseline_n_points",
            "baseline_wall_time_s"} <= set(wp)
    assert wp["error"] <= 1e-4 and wp["baseline_error"] <= 1e-4


def test_the_work_precision_configuration_reruns_through_the_api(capsys):
    """The bench's configuration, re-run through the Python API, meets its error against an
    exact solution computed here (B2a by scipy, independently of the bench)."""
    from scipy.integrate import solve_ivp

    main(["bench", "--json", "--repeats", "1", "--case", "ring-work-precision-1e-4"])
    wp = json.loads(capsys.readouterr().out)["cases"][0]
    p = RotatingCircle(n_points=wp["n_points"], alpha=wp["alpha"], dt=wp["dt"], integrator=wp["integrator"],
                       stretch0=1.2, spin0=1.0, length=2 * np.pi, material="linear", t_end=20.0)
    traj = p.solve()
    sol = solve_ivp(lambda t, y: [y[1], 1.2**4 / y[0] ** 3 - (y[0] - 1.0)], (0, 20), [1.2, 0.0], method="DOP853",
                    rtol=1e-12, atol=1e-14, t_eval=traj.t)
    a = np.asarray(p.summary(traj)["stretch"])
    assert np.max(np.abs(a / sol.y[0] - 1.0)) == pytest.approx(wp["error"], rel=1e-3)


@pytest.mark.parametrize("argv", [["--case", "nosuch"], ["--repeats", "0"]])
def test_bench_refuses_bad_arguments(capsys, argv):
    assert main(["bench", *argv]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_scipy_route_matches_newmark_on_the_ring():
    p = RotatingCircle(n_points=6, t_end=0.3, dt=5e-4, record_every=100)
    a_newmark = np.asarray(p.summary(p.solve())["stretch"])
    traj = solve_with_scipy(p.build(), p.t_end, "DOP853", rtol=1e-11, atol=1e-13, t_eval=p.record_times())
    a_scipy = np.asarray(p.summary(traj)["stretch"])
    np.testing.assert_allclose(a_newmark, a_scipy, rtol=1e-6)  # Newmark's O(dt^2) error at dt = 5e-4
    L = traj.angular_momentum[:, 2]
    assert np.ptp(L) / abs(L[0]) < 1e-8


@attrs.frozen
class SmallStraight(RotatingStraight):
    def study_methods(self):
        return {"alpha=1": {"alpha": 1.0}, "alpha=2": {"alpha": 2.0}}

    def study_refinements(self):
        return [{"n_points": n} for n in (1, 2, 4)]


def test_work_precision_study_records_honest_errors(tmp_path):
    problem = SmallStraight(gamma=1.0)
    summary = work_precision(problem, tmp_path, log=lambda m: None)
    with open(tmp_path / "work_precision.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6 and (tmp_path / "work_precision.png").stat().st_size > 10_000
    for row in rows:
        p = RotatingStraight(gamma=1.0, n_points=int(row["n_points"]), alpha=float(row["method"].split("=")[1]))
        direct = p.errors(p.summary(p.solve()), p.exact())
        assert float(row["tip_displacement"]) == pytest.approx(direct["tip_displacement"], rel=1e-9)
        assert float(row["wall_time_s"]) > 0
    assert summary["cheapest_root_tension_below_0.01"]["method"] in ("alpha=1", "alpha=2")


def test_convergence_study_orders(tmp_path):
    from cosserat_strings.framework.meta.studies import convergence

    summary = convergence(SmallStraight(gamma=1.0), tmp_path, log=lambda m: None, sizes=(8, 16, 32))
    assert (tmp_path / "convergence.png").exists() and (tmp_path / "convergence.csv").exists()
    for name, order in summary["observed_orders"].items():
        assert order == pytest.approx(2.0, abs=0.1), name
    direct = RotatingStraight(gamma=1.0, n_points=16, alpha=2.0)
    err = direct.errors(direct.summary(direct.solve()), direct.exact())["root_tension"]
    row = [r for r in summary["runs"] if r["method"] == "alpha=2" and r["n_points"] == 16][0]
    assert row["root_tension"] == pytest.approx(err, rel=1e-9)


def test_the_mooring_cases_pick_the_fastest_configuration_as_accurate_as_the_peer():
    """The MoorDyn cases' search (:func:`as_accurate_and_fastest`) over integrators, steps and
    Newton's modes, on a short line: the configuration it returns is one that ran, with an
    error at most the peer's, and each (integrator, step) has one error (both Newton modes
    reach the same states); with a peer more accurate than every run, the most accurate."""
    from cosserat_strings.problems import MooringLine
    from cosserat_strings.problems.reports.bench.mooring import INTEGRATORS, NEWTON, as_accurate_and_fastest

    p = MooringLine(analysis="dynamic", n_points=8, t_end=2.0, dt=0.05)
    start = p.static_start(p.build())
    fine = create_integrator(start, "average-acceleration", dt=0.0125, t_end=p.t_end).solve()
    x_ref = np.asarray(fine.x)[-1]

    def error_of(run):
        return float(np.abs(np.asarray(run.x)[-1] - x_ref).max())

    steps = (0.2, 0.1)
    config, errors = as_accurate_and_fastest(start, p, steps, np.inf, error_of)
    assert set(errors) == {(i, dt) for i in INTEGRATORS for dt in steps}
    assert config[:2] in errors and config[2] in NEWTON
    bar = sorted(errors.values())[len(errors) // 2]  # half of the configurations as accurate as this
    config, _ = as_accurate_and_fastest(start, p, steps, bar, error_of)
    assert errors[config[:2]] <= bar
    config, _ = as_accurate_and_fastest(start, p, steps, -1.0, error_of)  # none is: the most accurate
    assert errors[config[:2]] == min(errors.values())
    # both modes converge to the same states: the error does not depend on the mode
    for newton in NEWTON.values():
        run = create_integrator(start, "hht-alpha", dt=0.1, t_end=p.t_end, newton=newton).solve()
        assert error_of(run) == pytest.approx(errors[("hht-alpha", 0.1)], rel=1e-6, abs=1e-9)
