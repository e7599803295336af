"""The bracketed scalar root (Brent's method) the problems' starts use, against exact roots."""
import math

import pytest

from cosserat_strings.framework.core.errors import ConvergenceError
from cosserat_strings.framework.core.roots import bracketed_root


@pytest.mark.parametrize("f, lo, hi, root", [
    (lambda x: x * x - 2.0, 0.0, 2.0, math.sqrt(2.0)),
    (lambda x: math.exp(x) - 5.0, -3.0, 10.0, math.log(5.0)),
    (lambda x: math.atan(50.0 * (x - 0.3)), -5.0, 5.0, 0.3),  # flat far from a steep root
    (lambda x: -1.0 if x < 0.123 else 1.0, 0.0, 1.0, 0.123),  # a jump: bisection's case
    (lambda x: (x - 1.0) ** 3, 3.7, 0.0, 1.0),  # a triple root, the bracket given high end first
])
def test_root_to_its_tolerance(f, lo, hi, root):
    calls = []

    def counted(x):
        calls.append(x)
        return f(x)

    x = bracketed_root(counted, lo, hi, xtol=1e-12)
    assert abs(x - root) <= 1e-11 * max(1.0, abs(root))
    assert len(calls) < 130
    assert all(min(lo, hi) <= c <= max(lo, hi) for c in calls)  # never outside the bracket


def test_smooth_root_converges_superlinearly():
    calls = []
    x = bracketed_root(lambda x: calls.append(x) or math.cos(x) - x, 0.0, 1.0, xtol=1e-15)
    assert abs(x - math.cos(x)) < 1e-15
    assert len(calls) <= 10  # bisection alone takes 50 to reach 1e-15


def test_no_sign_change_and_non_finite_ends_are_named():
    with pytest.raises(ConvergenceError, match=r"no sign change over \[1, 2\]"):
        bracketed_root(lambda x: x * x + 1.0, 1.0, 2.0)
    with pytest.raises(ConvergenceError, match="non-finite end"):
        bracketed_root(lambda x: math.inf if x > 1 else -1.0, 0.0, 2.0)
