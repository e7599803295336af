"""Whirling rope: the generic co-rotating static solve against an independent solve_bvp."""
import numpy as np
import pytest

from conftest import observed_order
from cosserat_strings.problems import WhirlingRope


def test_converges_to_the_boundary_value_solution_at_second_order():
    Ns, errs = [20, 40, 80], {"midspan_radius": [], "midspan_tension": []}
    for N in Ns:
        p = WhirlingRope(n_points=N)
        res = p.solve()
        assert not res.flags
        e = p.errors(p.summary(res), p.exact())
        for k in errs:
            errs[k].append(e[k])
    for k, v in errs.items():
        assert -observed_order(Ns, v) == pytest.approx(2.0, abs=0.15), k
    assert errs["midspan_tension"][-1] < 2e-4


def test_rope_stays_in_one_plane_through_the_axis():
    res = WhirlingRope(n_points=16).solve()
    np.testing.assert_allclose(res.x[:, 2], 0.0, atol=1e-9)  # started in the e1-e2 plane
    assert np.all(np.diff(res.x[:, 0]) > 0)


@pytest.mark.parametrize("material", ["quadratic", "slack-linear"])
def test_other_laws(material):
    p = WhirlingRope(n_points=40, material=material)
    e = p.errors(p.summary(p.solve()), p.exact())
    assert e["midspan_radius"] < 1e-3


ISSUE = dict(P=20.0, span=0.8, length=1.5, omega=6.0, rho0=1.3, material="quadratic", alpha=2.0)


def test_the_mode_asked_for_is_found_at_every_n():
    """A long, fast rope has one-loop and three-loop equilibria; Newton at full spin from the
    one-loop guess used to land in the three-loop one at most N. Odd N read mid-span in the
    middle element, so their errors sit between their even neighbours'."""
    from cosserat_strings.problems.whirling_rope import loops_of

    ref = WhirlingRope(**ISSUE).exact()
    errs = {}
    for n in (6, 7, 8, 13, 14, 15, 22, 23, 24, 31, 33):
        p = WhirlingRope(n_points=n, **ISSUE)
        res = p.solve()
        s = p.summary(res)
        assert s["loops"] == loops_of(res.x) == 1, n
        errs[n] = p.errors(s, ref)
    for n in (7, 15, 23):
        for key in ("midspan_radius", "midspan_tension"):
            assert errs[n][key] < 1.5 * errs[n - 1][key], (n, key)
    assert errs[33]["midspan_radius"] < 3e-3 and errs[33]["midspan_tension"] < 3e-3


@pytest.mark.parametrize("loops", [2, 3])
def test_several_loops_asked_for_and_found(loops):
    p = WhirlingRope(n_points=40, loops=loops, **ISSUE)
    s = p.summary(p.solve())
    e = p.errors(s, p.exact())
    assert s["loops"] == loops and e["max_radius"] < 2e-2 and e["support_tension"] < 5e-3


def test_another_mode_than_asked_is_a_solver_failure(monkeypatch):
    """Where the solve lands in another mode it says so (status 3), naming the mode it found."""
    from cosserat_strings.framework.core.errors import ConvergenceError
    from cosserat_strings.framework.meta.cli import main

    p = WhirlingRope(n_points=24, loops=3, **ISSUE)
    one_loop = WhirlingRope(n_points=24, loops=1, **ISSUE)._guess()
    monkeypatch.setattr(WhirlingRope, "_guess", lambda self: one_loop)  # a start of the wrong mode
    with pytest.raises(ConvergenceError, match="1-loop equilibrium, not the 3-loop"):
        p.solve()
    args = ["run", "whirling-rope", "--set", "loops=3", "--set", "n_points=24"]
    args += [a for k, v in ISSUE.items() for a in ("--set", f"{k}={v}")]
    assert main(args) == 3


def test_a_rope_no_longer_than_its_span_is_bad_input(capsys):
    from cosserat_strings.framework.meta.cli import main

    assert main(["run", "whirling-rope", "--set", "length=0.5"]) == 2
    assert "longer than the span" in capsys.readouterr().err


def test_a_failing_reference_keeps_the_result_and_says_so(monkeypatch, capsys):
    import json

    from cosserat_strings.framework.core.errors import ConvergenceError
    from cosserat_strings.framework.meta.cli import main

    def broken(self):
        raise ConvergenceError("the reference boundary-value solve failed (test)")

    monkeypatch.setattr(WhirlingRope, "exact", broken)
    assert main(["run", "whirling-rope", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["exact"] is None and rec["error"] == {} and rec["result"]["midspan_radius"] > 0
    assert any("no reference" in n and "test" in n for n in rec["notes"])
