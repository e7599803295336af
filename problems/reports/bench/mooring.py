"""Bench cases of mooring dynamics against MoorDyn: one line, the spread mooring, a bridle network."""
from __future__ import annotations

import statistics

import numpy as np

from ....framework import create_integrator
from ....framework.core.errors import SolverError
from ....framework.solvers.newton import NewtonOptions

from .timing import timed


#: Timed runs of each candidate step when the fastest is chosen (their median): with one run
#: each, noise chose (the spread mooring's fastest step came out 0.25 s in one bench run, 77 ms,
#: and 0.2 s in the next, 83 ms).
CHOICE_REPEATS = 3

#: The steps (s) tried on the single line and the spread mooring, as a user sweeping the step
#: would: up to 0.75 s, since the line's error is set by its N up to about 0.6 s (3.3e-2 to
#: 4.0e-2 from dt = 0.2 to 0.6 s at N = 40) and the spread's up to about 0.3 s.
STEPS = (0.75, 0.6, 0.5, 0.4, 0.3, 0.25, 0.2, 0.1)


#: The implicit schemes tried with each step: average acceleration and HHT-alpha (its default
#: alpha, -0.1, and more damping, -0.2 and -0.3 of the family's -1/3), whose damping of the
#: highest modes takes the single line through fewer Newton iterations at the same step (560
#: against 629 at dt = 0.6 s, N = 40; full Newton at dt = 0.5 s: 416 at -0.1, 343 at -0.3).
INTEGRATORS = ("average-acceleration", "hht-alpha", "hht-alpha:-0.2", "hht-alpha:-0.3")


#: Newton's two modes, tried with each: factors kept while they contract (Newmark's default),
#: and a fresh factor every iteration (``reuse_jacobian=False``), which takes the single line,
#: whose touchdown moves every step, through 413 iterations instead of 627 at dt = 0.4 s.
NEWTON = {"kept-factors": NewtonOptions(reuse_jacobian=True), "full": NewtonOptions(reuse_jacobian=False)}


def _integrator(start, problem, config):
    integrator, dt, newton = config
    return create_integrator(start, integrator, dt=dt, t_end=problem.t_end, newton=NEWTON[newton])


def as_accurate_and_fastest(start, problem, steps, error_md, error_of):
    """Of the configurations ``(integrator, dt, newton)`` (:data:`INTEGRATORS` with each of
    ``steps`` and each of :data:`NEWTON`'s modes) whose run from ``start`` has an error
    (``error_of(result)``) at most the peer's ``error_md`` (the most accurate if none has), the
    fastest (the median of :data:`CHOICE_REPEATS` timed runs each): ``((integrator, dt,
    newton), {(integrator, dt): error})`` (the modes converge to the same states, to Newton's
    tolerance: the error is measured with the first that runs)."""
    errors, walls = {}, {}
    for config in ((integrator, dt, newton) for integrator in INTEGRATORS for dt in steps for newton in NEWTON):
        try:
            walls[config], run = timed(_integrator(start, problem, config).solve, CHOICE_REPEATS)
        except SolverError:
            continue
        if config[:2] not in errors:
            errors[config[:2]] = error_of(run)
    best = min(errors, key=errors.get)
    accurate = [c for c in walls if errors[c[:2]] <= error_md] or [c for c in walls if c[:2] == best]
    return min(accurate, key=walls.get), errors


def against_peer(start, problem, config, peer_wall, repeats):
    """Our run from ``start`` in the configuration ``(integrator, dt, newton)`` and the peer's
    (``peer_wall()``, its wall time), timed in turns: ``(median ours, median peer, our last
    result)``."""
    ours, theirs = [], []
    for _ in range(max(repeats, 3)):
        wall, result = timed(_integrator(start, problem, config).solve, 1)
        ours.append(wall)
        theirs.append(peer_wall())
    return statistics.median(ours), statistics.median(theirs), result


def peer_case(name, problem, ours, peer, log, measure):
    """The line and the record of a case timed against MoorDyn at matched accuracy: ``ours =
    (config, errors, wall, result)`` (:func:`as_accurate_and_fastest`, :func:`against_peer`),
    ``peer = (error, wall, dt, tried)``, MoorDyn at its cheapest stable, accurate step ``dt``
    (:func:`~..moordyn_peer.cheapest_step`, the steps ``tried``)."""
    (integrator, dt, newton), errors, wall, result = ours
    error_md, base, dt_md, tried = peer
    log(f"  {name}: {wall * 1e3:.1f} ms ({integrator}, dt = {dt:g} s, Newton {newton}), MoorDyn {base * 1e3:.1f} ms (RK2 at "
        f"its cheapest stable, accurate step dtM = {dt_md:.3g} s); ratio {wall / base:.3f}; {measure} "
        f"{errors[(integrator, dt)]:.2e}, MoorDyn's {error_md:.2e}")
    by_integrator = {i: {str(d): e for (j, d), e in errors.items() if j == i} for i in INTEGRATORS}
    return [dict(name=name, n_points=problem.n_points, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="moordyn-rk2-cheapest-step", baseline_dt=dt_md,
                 baseline_steps_tried={f"{k:.4g}": bool(v) for k, v in tried.items()}, baseline_wall_time_s=base,
                 ratio_to_baseline=wall / base, dt=dt, integrator=integrator, newton=newton,
                 error=errors[(integrator, dt)],
                 baseline_error=error_md, errors_by_dt=by_integrator[integrator], errors_by_integrator=by_integrator,
                 newton_iterations=result.counters.newton_iterations)]


def mooring_case(repeats, log, n_points=40, steps=STEPS):
    """The dynamic mooring line (N = 40 segments, 30 s of surge) against MoorDyn on the same
    line, N and motion, MoorDyn at its cheapest stable, accurate step (RK2, its default scheme;
    found by :func:`~..moordyn_peer.cheapest_step` as a user would: the largest dtM whose
    tension statistics after the ramp agree with dtM / 2 to 0.1 %): time stepping alone on both
    sides, the static starts left out. Skipped, with a note, without MoorDyn.

    Accuracy is matched, then time compared. The error of each code is measured against a
    converged run of this project (8 N segments, a step of 0.0125 s): the RMS error of the
    end segments' tension histories over the steady cycles, relative to their amplitude
    (the larger of the two ends). MoorDyn's is taken at a fine coupling
    (:data:`~.moordyn_peer.FINE_COUPLING`), where the coupling adds none; ours with each of
    :data:`INTEGRATORS` at each of ``steps``. Of the configurations whose error is at most
    MoorDyn's (the most accurate if none is), the fastest is the one timed against MoorDyn (a
    larger step needs more Newton iterations a step: the largest is not always the fastest).
    MoorDyn is timed at its cheapest coupling (every 0.1 s)."""
    try:
        import moordyn  # noqa: F401
    except ImportError:
        log("  mooring-dynamic-N40: skipped (moordyn is not installed: pip install '.[peers]')")
        return []
    from ...mooring_line import MooringLine
    from ..moordyn_peer import FINE_COUPLING, cheapest_step, run_moordyn, segment_tensions, tension_error

    line = dict(analysis="dynamic", t_end=30.0, mass_per_length=28.4, EA=5e7, BA=3e5, surge_amplitude=5.0,
                surge_period=10.0)
    p = MooringLine(n_points=n_points, dt=0.1, **line)
    ends = [p.length * (1.0 - 0.5 / n_points), p.length * 0.5 / n_points]  # the end segments' midpoints
    fine = MooringLine(n_points=8 * n_points, dt=0.0125, record_every=8, **line)
    reference = create_integrator(fine.static_start(fine.build()), p.integrator, dt=fine.dt, t_end=p.t_end,
                                  record_every=8).solve()
    T_ref, after = segment_tensions(reference, ends), p.ramp_time()

    def moordyn_at(dt):
        t, fair, anchor, _ = run_moordyn(p, dt=dt)
        return t, np.stack([fair, anchor], 1)

    dt_md, tried = cheapest_step(moordyn_at, after)
    t_md, fair_md, anchor_md, _ = run_moordyn(p, dt=dt_md, record_dt=FINE_COUPLING)
    error_md = float(tension_error(t_md, np.stack([fair_md, anchor_md], 1), reference.t, T_ref, after).max())
    start = p.static_start(p.build())
    config, errors = as_accurate_and_fastest(
        start, p, steps, error_md,
        lambda run: float(tension_error(run.t, segment_tensions(run, ends), reference.t, T_ref, after).max()))
    wall, base, result = against_peer(start, p, config, lambda: run_moordyn(p, dt=dt_md)[3], repeats)
    return peer_case(f"mooring-dynamic-N{n_points}", p, (config, errors, wall, result), (error_md, base, dt_md, tried),
                     log, f"tension error (RMS over the amplitude, against N = {8 * n_points}, dt = {fine.dt:g})")


def spread_case(repeats, log, n_points=20, steps=STEPS):
    """``spread-mooring-dynamic-N20``: three lines (N = 20 segments each) and a free buoy let go
    10 m from its still-water equilibrium, two minutes of decaying swing, against MoorDyn on
    the same system (RK2 at its cheapest stable, accurate step, the buoy's path statistics
    agreeing with dtM / 2 to 0.1 % of its swing), time stepping alone on both sides. Accuracy is matched
    as in :func:`mooring_case`: the RMS error of the buoy's horizontal path, relative to half
    its range, against a converged run of this project (4 N segments, a step of 0.025 s);
    ours at the fastest configuration as accurate as MoorDyn. Skipped without MoorDyn."""
    try:
        import moordyn  # noqa: F401
    except ImportError:
        log(f"  spread-mooring-dynamic-N{n_points}: skipped (moordyn is not installed: pip install '.[peers]')")
        return []
    from ...spread_mooring import SpreadMooring
    from ..moordyn_peer import cheapest_step, run_moordyn_spread, tension_error

    scene = dict(analysis="dynamic", current=0.0, buoy_offset=10.0, t_end=120.0)
    fine = SpreadMooring(n_points=4 * n_points, dt=0.025, record_every=4, **scene)
    reference = fine.solve()
    x_ref = np.asarray(reference.x)[:, fine.buoy, :1]
    p = SpreadMooring(n_points=n_points, dt=0.1, **scene)
    def moordyn_at(dt):
        t, pos, _ = run_moordyn_spread(p, dt=dt)
        return t, pos[:, :1]  # the buoy's path along its release (its other coordinates stay put)

    dt_md, tried = cheapest_step(moordyn_at, 0.0, swing=True)
    t_md, pos_md, _ = run_moordyn_spread(p, dt=dt_md)
    error_md = float(tension_error(t_md, pos_md[:, :1], reference.t, x_ref, 0.0)[0])
    start = p.dynamic_start(p.build())
    config, errors = as_accurate_and_fastest(
        start, p, steps, error_md,
        lambda run: float(tension_error(run.t, np.asarray(run.x)[:, p.buoy, :1], reference.t, x_ref, 0.0)[0]))
    wall, base, result = against_peer(start, p, config, lambda: run_moordyn_spread(p, dt=dt_md)[2], repeats)
    return peer_case(f"spread-mooring-dynamic-N{n_points}", p, (config, errors, wall, result),
                     (error_md, base, dt_md, tried), log,
                     f"buoy path error (RMS over half its range, against N = {4 * n_points}, dt = {fine.dt:g})")


#: The surging bridle: a main line from a raised anchor to a bridle point carrying a body
#: (mass, volume, drag, added mass), two legs to two vessel points.
BRIDLE_POINTS = ({"position": [0.0, 0.0, 30.0], "fixed": True},
                 {"position": [370.0, 0.0, 150.0], "mass": 2000.0, "volume": 0.5, "CdA": 1.0, "Ca": 0.5},
                 {"position": [400.0, 20.0, 200.0], "vessel": True}, {"position": [400.0, -20.0, 200.0], "vessel": True})
BRIDLE_LINES = ({"ends": [0, 1], "length": 420.0, "EA": 5e8, "mass_per_length": 60.0, "diameter": 0.1, "BA": 1e5},
                {"ends": [1, 2], "length": 60.0, "EA": 2e8, "mass_per_length": 20.0, "diameter": 0.05, "BA": 5e4},
                {"ends": [1, 3], "length": 60.0, "EA": 2e8, "mass_per_length": 20.0, "diameter": 0.05, "BA": 5e4})


def bridle_case(repeats, log, n_points=40, steps=(0.2, 0.1, 0.05)):
    """``bridle-dynamic-N40``: the surging bridle network (3 m of surge over 10 s, 40 s), against
    MoorDyn on the same network (its segments ours, started from our static start) at its
    cheapest stable, accurate step, time stepping alone on both sides. Accuracy is matched as
    in :func:`mooring_case` on the tension at the first vessel point, against a converged run
    of this project (4 N, a step of 0.0125 s). Skipped without MoorDyn."""
    try:
        import moordyn  # noqa: F401
    except ImportError:
        log(f"  bridle-dynamic-N{n_points}: skipped (moordyn is not installed: pip install '.[peers]')")
        return []
    from ...mooring_network import MooringNetwork
    from ..moordyn_peer import FINE_COUPLING, cheapest_step, run_moordyn_network, tension_error

    scene = dict(points=BRIDLE_POINTS, lines=BRIDLE_LINES, analysis="dynamic", t_end=40.0, surge_amplitude=3.0,
                 surge_period=10.0)
    p = MooringNetwork(n_points=n_points, dt=0.1, **scene)
    after = p.ramp_time()

    def vessel_tension(problem, run):
        return np.asarray(problem.summary(run)["fairlead_tension"][0])[:, None]

    fine = MooringNetwork(n_points=4 * n_points, dt=0.0125, record_every=4, **scene)
    reference = fine.solve()
    T_ref = vessel_tension(fine, reference)

    def moordyn_at(dt):
        t, T, _ = run_moordyn_network(p, dt=dt)
        return t, T[:, :1]

    dt_md, tried = cheapest_step(moordyn_at, after)
    t_md, T_md, _ = run_moordyn_network(p, dt=dt_md, record_dt=FINE_COUPLING)
    error_md = float(tension_error(t_md, T_md[:, :1], reference.t, T_ref, after)[0])
    start = p.static_start(p.build())
    config, errors = as_accurate_and_fastest(
        start, p, steps, error_md,
        lambda run: float(tension_error(run.t, vessel_tension(p, run), reference.t, T_ref, after)[0]))
    wall, base, result = against_peer(start, p, config, lambda: run_moordyn_network(p, dt=dt_md)[2], repeats)
    return peer_case(f"bridle-dynamic-N{n_points}", p, (config, errors, wall, result), (error_md, base, dt_md, tried),
                     log, f"vessel-end tension error (RMS over the amplitude, against N = {4 * n_points}, "
                     f"dt = {fine.dt:g})")
