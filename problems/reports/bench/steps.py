"""Bench cases of one time step: the implicit and explicit steps, every integrator, every way of giving a law."""
from __future__ import annotations

from ...rotating_circle import RotatingCircle
from .. import peers

from .rings import WP_RING
from .timing import marginal_step, medians_in_turns


def step_cases(repeats, log, t_end=5.0):
    """Wall time per step on the N = 8 ring (marginal: set-up excluded): implicit, explicit,
    and the peer's Verlet step."""
    peer_step = marginal_step(lambda t: len(peers.verlet_ring(8, t)[0]) - 1, 4 * t_end, repeats)
    ring = RotatingCircle(n_points=8, t_end=t_end, record_every=10**6, **WP_RING)
    cases = []
    for name, integrator, dt, horizon in (("step-N8-implicit", "average-acceleration", 1e-3, t_end),
                                          ("step-N8-explicit", "yoshida-4", None, 400 * t_end)):
        p = ring.with_settings(integrator=integrator, dt=dt)
        p.solve()  # warm-up (compiled kernels)
        per_step = marginal_step(lambda t, p=p: p.with_settings(t_end=t).solve().counters.n_steps, horizon,
                                  repeats)
        traj = p.solve()
        wall = traj.wall_time_s
        cases.append(dict(name=name, n_points=8, integrator=integrator, dt=traj.dt, wall_time_s=wall,
                          steps=traj.counters.n_steps, us_per_step=per_step * 1e6, us_per_point_per_iteration=None,
                          baseline="numpy-verlet-peer-step", baseline_us_per_step=peer_step * 1e6,
                          ratio_to_baseline=per_step / peer_step))
        log(f"  {name}: {integrator} {per_step * 1e6:.2f} us/step, the peer's Verlet step "
            f"{peer_step * 1e6:.2f} us; ratio {per_step / peer_step:.3f}")
    return cases


def integrator_step_cases(repeats, log, budget_s=0.15):
    """``step-N8-<integrator>``: wall time per step (marginal: set-up excluded) of every registered
    integrator on the N = 8 ring (alpha 2; dt 1e-3 for the implicit ones, a quarter of the default
    0.9 of the stable step for the explicit ones, so that enough steps fit in a horizon over which
    the ring stays stable), against the numpy velocity-Verlet peer's step. Each is timed over
    about ``budget_s`` of stepping, from a first short run."""
    from ....framework.core import registry

    peer_step = marginal_step(lambda t: len(peers.verlet_ring(8, t)[0]) - 1, 20.0, repeats)
    ring = RotatingCircle(n_points=8, t_end=0.2, record_every=10**6, **WP_RING)
    cases = []
    for name in registry.integrators.names():
        cls = registry.integrators.get(name)
        p = ring.with_settings(integrator=name, dt=None if cls.explicit else 1e-3, t_end=20.0 if cls.explicit else 0.2)
        p.solve()  # warm-up: compiled kernels loaded (a first solve's pace includes it)
        # its pace sets the horizon (taken from the warm-up, the first integrator's came out 10x
        # too short: 0.11 s for average acceleration against 1.2 s for energy-momentum)
        first = p.solve()
        if cls.explicit:  # a step's cost does not depend on its length: a quarter of it, for a long enough
            p = p.with_settings(dt=0.25 * first.dt)  # count of steps within a horizon the ring stays stable over
        per = first.wall_time_s / max(1, first.counters.n_steps)
        horizon = max(50.0 * p.time_step(), min(200.0, budget_s / max(per, 1e-9) * p.time_step()))
        per_step = marginal_step(lambda t, p=p: p.with_settings(t_end=t).solve().counters.n_steps, horizon,
                                  repeats)
        cases.append(dict(name=f"step-N8-{name}", n_points=8, integrator=name, dt=p.time_step(), wall_time_s=per_step,
                          us_per_step=per_step * 1e6, us_per_point_per_iteration=None,
                          baseline="numpy-verlet-peer-step", baseline_us_per_step=peer_step * 1e6,
                          ratio_to_baseline=per_step / peer_step))
        log(f"  step-N8-{name}: {per_step * 1e6:.2f} us/step (dt {p.time_step():.3g}), the peer's Verlet step "
            f"{peer_step * 1e6:.2f} us; ratio {per_step / peer_step:.3f}")
    return cases


def law_cases(repeats, log, n_points=22, t_end=20.0):
    """``law-<kind>-<explicit|implicit>``: the paper's ring (``WP_RING``, N = 22, T = 20) with the
    linear law given as an expression, a CSV table and a Python callable, each against the same
    run with the built-in ``linear`` law it equals (``problem.solve()`` end to end), by the
    compiled composition (yoshida-4) and by average acceleration (dt = 0.01)."""
    import tempfile

    from ....materials import from_callable

    cases = []
    with tempfile.TemporaryDirectory() as folder:
        table = f"{folder}/linear.csv"
        with open(table, "w", encoding="utf-8") as fh:
            fh.write("stretch,force\n" + "".join(f"{s!r},{s - 1.0!r}\n" for s in (0.5, 1.0, 1.5, 2.0, 3.0)))
        laws = {"expression": "expr:a - 1", "table": table, "callable": from_callable(lambda a: a - 1.0)}
        for kind, integrator, dt in (("explicit", "yoshida-4", None), ("implicit", "average-acceleration", 0.01)):
            ring = RotatingCircle(n_points=n_points, t_end=t_end, integrator=integrator, dt=dt,
                                  **WP_RING)
            ring.solve()  # warm-up (compiled kernels)
            for name, law in laws.items():
                p = ring.with_settings(material=law)
                p.solve()  # warm-up: the law's own compiled functions
                base, wall = medians_in_turns((ring.solve, p.solve), repeats)  # the baseline in the same turns
                cases.append(dict(name=f"law-{name}-{kind}", n_points=n_points, integrator=integrator,
                                  wall_time_s=wall, us_per_point_per_iteration=None, baseline="builtin-linear-law",
                                  baseline_wall_time_s=base, ratio_to_baseline=wall / base))
                log(f"  law-{name}-{kind}: {integrator} {wall * 1e3:.1f} ms, the built-in linear law in the same turns "
                    f"{base * 1e3:.1f} ms; ratio {wall / base:.2f}")
    return cases
