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
