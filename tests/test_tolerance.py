"""Tolerance-driven solves: the estimate (never the exact solution) chooses N, dt and alpha;
checked here against the exact solutions."""
import json

import numpy as np
import pytest

from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.meta.tolerance import solve_to_tolerance
from cosserat_strings.problems import RotatingCircle, RotatingStraight


def check(out, true, tol):
    for key, est in out.estimate.items():
        assert true[key] <= tol, (key, true[key], tol)
        assert true[key] / 3 <= est <= 3 * true[key], (key, est, true[key])


@pytest.mark.parametrize("gamma", [1.0, 10.0])
@pytest.mark.parametrize("tol", [1e-2, 1e-3, 1e-4])
def test_straight_string_meets_the_tolerance(gamma, tol):
    problem = RotatingStraight(gamma=gamma)
    out = solve_to_tolerance(problem, tol)
    check(out, out.problem.errors(out.summary, out.problem.exact()), tol)
    assert out.alpha_used in problem.knob_values


@pytest.mark.parametrize("tol", [1e-2, 1e-3, 1e-4])
def test_ring_meets_the_tolerance_and_picks_alpha_2(tol):
    out = solve_to_tolerance(RotatingCircle(), tol)
    exact, reduced = out.problem.references(out.result)
    true = out.problem.errors(out.summary, exact, reduced)["stretch_vs_exact"]
    check(out, {"stretch": true}, tol)
    assert out.alpha_used == 2.0 and out.dt_used is not None


def test_fixed_alpha_is_kept():
    out = solve_to_tolerance(RotatingStraight(gamma=1.0, alpha=0.0), 1e-3, alpha=None)
    assert out.alpha_used == 0.0


def test_cli_tolerance_record(capsys):
    assert main(["run", "rotating-straight", "--set", "gamma=1", "--set", "tol=1e-3", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    t = rec["tolerance"]
    assert {"n_points_used", "dt_used", "error_estimate", "true_error", "alpha_used"} <= set(t)
    assert max(t["true_error"].values()) <= 1e-3
    assert main(["run", "rotating-straight", "--set", "tol=-1"]) == 2


def test_non_uniform_mesh_converges_to_exact():
    errs = []
    for n in (8, 16, 32):
        s = np.linspace(0.0, 1.0, n + 1) ** 0.8  # finer towards the free end
        p = RotatingStraight(gamma=3.0, mesh=tuple(s))
        errs.append(p.errors(p.summary(p.solve()), p.exact())["root_tension"])
    assert errs[2] < errs[1] < errs[0] and errs[1] / errs[2] > 3.5


@pytest.mark.parametrize("tol", [1e-3, 1e-4])
def test_graded_mesh_needs_several_times_fewer_points_for_the_free_end(tol):
    """gamma = 10: the steep stretch layer at the free end. The grading comes from the
    stretch-jump indicator of one probe solve; the tip displacement then meets the tolerance
    with at least 4 times fewer points than on uniform meshes."""
    problem = RotatingStraight(gamma=10.0, alpha=1.0)
    keys = ("tip_displacement",)
    uniform = solve_to_tolerance(problem, tol, keys=keys, alpha=None, max_points=4096)
    graded = solve_to_tolerance(problem, tol, keys=keys, alpha=None, graded=True, max_points=4096)
    for out in (uniform, graded):
        check(out, out.problem.errors(out.summary, out.problem.exact()), tol)
    assert graded.problem.grading > 1.0
    assert uniform.n_points_used / graded.n_points_used >= 4


def test_graded_mesh_helps_both_quantities_too():
    problem = RotatingStraight(gamma=10.0, alpha=1.0)
    uniform = solve_to_tolerance(problem, 1e-4, alpha=None)
    graded = solve_to_tolerance(problem, 1e-4, alpha=None, graded=True)
    check(graded, graded.problem.errors(graded.summary, graded.problem.exact()), 1e-4)
    assert uniform.n_points_used / graded.n_points_used >= 2


def test_cli_chooses_alpha_per_quantity(capsys):
    assert main(["run", "rotating-straight", "--set", "tol=1e-3", "--json"]) == 0
    per = json.loads(capsys.readouterr().out)["tolerance"]["per_quantity"]
    assert set(per) == {"tip_displacement", "root_tension"}
    for key, rec in per.items():
        assert rec["true_error"] <= 1e-3 and rec["alpha_used"] in RotatingStraight.knob_values
    assert per["root_tension"]["alpha_used"] == 2.0  # the contact-force-like quantity prefers alpha = 2


@pytest.mark.parametrize("name", ["catenary", "whirling-rope", "taut-string", "tethered-mass"])
def test_gallery_problems_take_tol_through_their_capabilities(name):
    """Every gallery problem with n_points is Refinable; the estimate (never the exact answer)
    chooses N, and where an exact answer exists it confirms the tolerance."""
    from cosserat_strings.framework import registry

    problem = registry.problems.get(name)()
    out = solve_to_tolerance(problem, 1e-2)
    assert max(out.estimate.values()) <= 1e-2 and out.n_points_used >= 4
    exact, reduced = out.problem.references(out.result)
    if exact is not None and name != "taut-string":  # the string's exact record has its own keys
        true = out.problem.errors(out.summary, exact, reduced)
        assert all(true[k] <= 1e-2 for k in out.estimate if k in true)


def test_a_quantity_whose_shape_follows_n_is_refused():
    import attrs

    from cosserat_strings.framework.core.errors import InputError

    @attrs.frozen
    class Profile(RotatingStraight):
        quantities = ("tension",)  # one value per node: its length changes with N

    with pytest.raises(InputError, match="same shape"):
        solve_to_tolerance(Profile(gamma=1.0), 1e-3, alpha=None)


def test_estimator_refuses_a_sign_change_that_mimics_a_high_order():
    """Errors e_N = N^-2 - 3 N^-3 change sign between coarse levels: the differences of the first
    three levels show an 'order' of 4.6; the fourth level refutes it."""
    from cosserat_strings.framework.meta.tolerance import _estimates

    Ns = [2, 4, 8, 16, 32, 64, 128]
    err = [1.0 / n**2 - 3.0 / n**3 for n in Ns]
    values = [{"q": np.array([1.0 + e])} for e in err]
    _, orders, asymptotic = _estimates(values[:4], 2.0)
    assert not asymptotic
    est, orders, asymptotic = _estimates(values, 2.0)
    assert asymptotic and orders["q"] == pytest.approx(2.0, abs=0.3)
    assert est["q"] == pytest.approx(abs(err[-1]), rel=0.3)  # the estimate holds the true error


@pytest.mark.parametrize("gamma, tol", [(3.0, 1e-4), (2.0, 1e-5)])
def test_the_straight_string_estimate_holds_where_it_did_not(gamma, tol):
    from cosserat_strings.framework.meta.tolerance import per_quantity

    p = RotatingStraight(gamma=gamma)
    for key, rec in per_quantity(p, tol).items():
        assert rec["true_error"] <= tol, key
        assert rec["error_estimate"] == pytest.approx(rec["true_error"], rel=0.5), key


def test_the_ring_estimate_is_in_the_measure_of_its_true_error():
    p = RotatingCircle(stretch0=1.2, spin0=5.0, t_end=2.0)
    out = solve_to_tolerance(p, 1e-4)
    exact, reduced = out.problem.references(out.result)
    true = out.problem.errors(out.summary, exact, reduced)["stretch_vs_exact"]
    assert true <= 1e-4 and true / 2 <= out.estimate["stretch"] <= 3 * true
