"""Folded falling chain (Calkin & March): faster than free fall, and hard on integrators."""
import math

import numpy as np
import pytest

from cosserat_strings.framework.core.errors import ConvergenceError
from cosserat_strings.problems import FallingChain
from cosserat_strings.problems.falling_chain import calkin_march_speed


def test_speed_formula_from_energy_conservation():
    L, g, x = 1.0, 9.81, 0.3
    # kinetic energy of the moving side equals the potential energy released (hand derivation)
    released = g / 4 * (2 * L * x - x**2)
    assert 0.5 * (L - x) / 2 * calkin_march_speed(x, L, g) ** 2 == pytest.approx(released)


def test_tip_follows_calkin_march_and_outruns_free_fall():
    p = FallingChain(integrator="central-difference", alpha=3.0, dt=None)
    traj = p.solve()
    s = p.summary(traj)
    exact, _ = p.references(traj)
    assert p.errors(s, exact)["tip_speed"] < 0.06
    x, v = np.asarray(s["fall"]), np.asarray(s["tip_speed"])
    k = np.argmin(np.abs(x - 0.5))
    assert v[k] > 1.15 * math.sqrt(2 * 9.81 * x[k])  # free fall: sqrt(2 g x); Calkin-March: 1.22 times that


def test_fixed_implicit_steps_fail_at_the_whip_and_adaptive_steps_get_through():
    with pytest.raises(ConvergenceError) as info:
        FallingChain(integrator="average-acceleration", dt=1e-3).solve()
    assert info.value.time > 0.3  # late in the fall, where the end whips
    p = FallingChain(integrator="average-acceleration", dt=1e-3)
    from cosserat_strings.framework import create_integrator

    traj = create_integrator(p.build(), "average-acceleration", adaptive=True, dt=1e-3, t_end=p.t_end, rtol=1e-3,
                             record_every=5).solve()
    exact, _ = p.references(traj)
    assert traj.rejected and p.errors(p.summary(traj), exact)["tip_speed"] < 0.06


@pytest.mark.parametrize("gap", [10.0, 0.64, 2.0 / 3.1415926535])
def test_a_fold_wider_than_the_chain_can_make_is_bad_input(gap, capsys):
    from cosserat_strings.framework.meta.cli import main

    assert main(["run", "falling-chain", "--set", f"gap={gap}"]) == 2
    assert "gap" in capsys.readouterr().err
    FallingChain(gap=0.6)  # legs of 0.03 each: buildable
