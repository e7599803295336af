"""Bench case of a static solve: the catenary against a minimal banded Newton."""
from __future__ import annotations

from ...catenary import Catenary
from .. import peers

from .timing import timed


def catenary_case(repeats, log, n_points=1000):
    """The catenary problem at N = 1000 against a minimal banded Newton from a tensioned parabola."""
    p = Catenary(n_points=n_points, dim=2)
    wall, result = timed(p.solve, repeats)
    peer, x = timed(lambda: peers.catenary_newton(p.span, p.length, p.P, p.weight, n_points), repeats)
    sag, sag_peer = p.summary(result)["sag"], float(-x[:, 1].min())
    log(f"  catenary-N{n_points}: {wall * 1e3:.2f} ms ({result.counters.newton_iterations} Newton iterations, "
        f"{result.counters.n_fev} residuals), minimal banded Newton {peer * 1e3:.2f} ms; ratio {wall / peer:.3f} "
        f"(sag {sag:.10g} vs {sag_peer:.10g})")
    return [dict(name=f"catenary-N{n_points}", n_points=n_points, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="minimal-banded-newton", baseline_wall_time_s=peer, ratio_to_baseline=wall / peer,
                 newton_iterations=result.counters.newton_iterations, residual_evaluations=result.counters.n_fev)]
