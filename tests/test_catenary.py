"""The elastic catenary: exact solution by two routes, and the slack start where Newton fails."""
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from cosserat_strings import materials
from conftest import observed_order
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.core.errors import ConvergenceError
from cosserat_strings.problems import Catenary
from cosserat_strings.problems.catenary import catenary_exact


def test_irvine_closed_form_equals_quadrature():
    s = np.linspace(0.0, 1.2, 13)
    a = catenary_exact(1.0, 1.2, 100.0, 9.81, materials.Linear(), s, linear_closed_form=True)
    b = catenary_exact(1.0, 1.2, 100.0, 9.81, materials.Linear(), s, linear_closed_form=False)
    assert a["H"] == pytest.approx(b["H"], rel=1e-12)
    np.testing.assert_allclose(a["x"], b["x"], atol=1e-13)
    np.testing.assert_allclose(a["z"], b["z"], atol=1e-13)
    assert a["x"][-1] == pytest.approx(1.0, abs=1e-13) and abs(a["z"][-1]) < 1e-13


def test_stiff_limit_is_the_classical_catenary():
    """P -> inf: L0 = 2 c sinh(S / 2c), sag = c (cosh(S / 2c) - 1), H = w c."""
    span, length, w = 1.0, 1.2, 9.81
    c = brentq(lambda c: 2 * c * math.sinh(span / (2 * c)) - length, 0.05, 10.0, xtol=1e-15)
    ex = catenary_exact(span, length, 1e10, w, materials.Linear(), linear_closed_form=True)
    assert ex["sag"] == pytest.approx(c * (math.cosh(span / (2 * c)) - 1), rel=1e-8)
    assert ex["H"] == pytest.approx(w * c, rel=1e-8)


@pytest.mark.parametrize("material", ["linear", "quadratic"])
def test_plain_newton_from_the_straight_start_is_never_a_silent_success(material):
    """It converges to the inverted arch, a compressed equilibrium; the result says so."""
    res = Catenary(strategy="newton", material=material).solve()
    assert res.flags and "compression" in res.flags[0]
    sag = Catenary().summary(res)["sag"]
    assert sag < 0.05  # nowhere near the true sag of about 0.34


def test_tension_only_string_makes_newton_fail_cleanly():
    with pytest.raises(ConvergenceError):
        Catenary(strategy="newton", material="slack-linear").solve()


@pytest.mark.parametrize("strategy", ["auto", "dynamic-relaxation", "tensioned-guess"])
def test_working_strategies_agree(strategy):
    ref = Catenary(strategy="tensioned-guess").solve()
    res = Catenary(strategy=strategy, material="slack-linear").solve()
    assert not res.flags
    np.testing.assert_allclose(res.x, ref.x, atol=1e-9)


def test_default_strategy_converges_at_second_order():
    Ns, errs = [50, 100, 200], []
    for N in Ns:
        p = Catenary(n_points=N)
        errs.append(p.errors(p.summary(p.solve()), p.exact())["sag"])
    assert -observed_order(Ns, errs) == pytest.approx(2.0, abs=0.1)
    assert errs[-1] < 1e-4


def test_json_contract(capsys):
    code = main(["run", "catenary", "--set", "n_points=10", "--json"])
    rec = json.loads(capsys.readouterr().out)
    assert code == 0
    for part in ("result", "exact"):
        assert {"sag", "horizontal_tension", "support_tension"} <= set(rec[part])
    assert rec["solver"]["strategy"] == "tensioned-guess" and rec["solver"]["flags"] == []
    code = main(["run", "catenary", "--set", "strategy=newton", "--json"])
    captured = capsys.readouterr()
    assert code == 4 and json.loads(captured.out)["solver"]["flags"] and "warning" in captured.err
    assert main(["run", "catenary", "--set", "strategy=guess"]) == 2


@pytest.mark.parametrize("stiffness", [1e4, 1e6, 1e8])
def test_near_inextensible_cables_solve_from_the_default_start(stiffness):
    """Steel wire and chain have EA/(w L) from 1e4 to 1e8: each converges from the default start
    to the elastic catenary within the discretisation error of a soft one at the same N."""
    soft = Catenary(n_points=20)
    p = Catenary(n_points=20, P=stiffness * soft.weight * soft.length)
    res = p.solve()
    assert not res.flags and "stiffness" in res.strategy
    err = p.errors(p.summary(res), p.exact())
    ref = soft.errors(soft.summary(soft.solve()), soft.exact())
    for key in ("sag", "horizontal_tension", "support_tension"):
        assert err[key] < 2.0 * ref[key] + 1e-6, key
    # the residual reached its round-off floor, set by P eps, not by the tension alone
    assert res.newton_results[-1].converged
