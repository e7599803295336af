"""The bench case of a line in waves against MoorDyn: the chain of MoorDyn's ``wavekin_7`` benchmark.

The case (its facts: a 0.252 m chain of 70 kg/m, EA 1.674e9, critically damped axially, 410 m
from an anchor 400 m out in 50 m of water to a still vessel at the water line, 82 segments,
a soft seabed with friction, and an irregular sea of ten components) is written as MoorDyn's
input file with its ``wave_frequencies.txt`` by :func:`write_wavekin_7`; the copy in
``examples/wavekin-7/`` is the same text.
"""
from __future__ import annotations

import statistics
import tempfile
from pathlib import Path

import numpy as np

from ....framework import create_integrator
from .timing import timed

#: The sea of the case: rows omega (rad/s), the complex amplitude's real and imaginary parts (m).
WAVEKIN_7_COMPONENTS = (
    (0.0, 0.0, 0.0),
    (0.31415926535897931, 1.0147625855890671e-16, 2.2418840041883435e-16),
    (0.62831853071795862, -0.23303980470304139, -0.081954585013480089),
    (0.94247779607693805, -0.11558156505089684, -0.61343237055795796),
    (1.2566370614359172, -0.16893043716881015, -0.38618599122681102),
    (1.5707963267948966, -0.11842870581358919, -0.23573698180042349),
    (1.8849555921538759, -0.065678390514967419, 0.159711368411108),
    (2.1991148575128552, -0.10553936105999059, 0.05516479578480829),
    (2.5132741228718345, 0.014269349804774192, -0.084663932280200208),
    (2.8274333882308138, -0.027239507485435036, 0.058119376205448388),
)
#: The statistics of the fairlead tension are taken after this time (s), the start's transient gone.
AFTER = 20.0


def write_wavekin_7(folder) -> Path:
    """The case's MoorDyn input file ``wavekin-7.txt`` and its ``wave_frequencies.txt`` in ``folder``."""
    from ...water.moordyn import FIXED, VESSEL, input_text

    folder = Path(folder)
    types = {"chain": {"diameter": 0.252, "mass_per_length": 70.0, "EA": 1.674e9, "BA": -1.0, "Cdn": 1.37,
                       "Can": 1.0, "Cdt": 0.64, "Cat": 0.0}}
    bare = {"mass": 0.0, "volume": 0.0, "CdA": 0.0, "Ca": 0.0}
    points = [{"attachment": FIXED, "position": [-400.0, 0.0, -50.0], **bare},
              {"attachment": VESSEL, "position": [0.0, 0.0, 0.0], **bare}]
    lines = [{"type": "chain", "ends": (0, 1), "length": 410.0, "n_segments": 82}]
    options = {"WtrDpth": 50.0, "WtrDnsty": 1025.0, "kBot": 1.0e5, "cBot": 1.0e4, "FrictionCoefficient": 0.5,
               "dtM": 0.001, "WaveKin": 7}
    text = input_text("A chain in an irregular sea (the case of MoorDyn's wavekin_7 benchmark): 82 segments, the "
                      "vessel still, the waves from wave_frequencies.txt", types, points, lines, options, ["FairTen1"])
    path = folder / "wavekin-7.txt"
    path.write_text(text)
    (folder / "wave_frequencies.txt").write_text("".join(f"{w!r} {re!r} {im!r}\n" for w, re, im in WAVEKIN_7_COMPONENTS))
    return path


def end_segment_tension(result, line: int = 0) -> np.ndarray:
    """The tension of line ``line``'s last element in each recorded state, with its axial damping
    (MoorDyn's FairTen: the end segment's tension, not the support's reaction)."""
    from ...water.axial_damping import AxialDamping

    model = result.model
    group = model.groups[line]
    damping = [ld.compiled(group) for ld in model.loads if isinstance(ld, AxialDamping) and ld.acts_on(group)]
    c = damping[0].c[-1] if damping else 0.0
    i, j = group.conn[-1]
    out = []
    for x, v in zip(result.x, result.v):
        d = x[j] - x[i]
        out.append(group.tension(x)[-1] + c * float(d @ (v[j] - v[i])) / float(np.linalg.norm(d)))
    return np.array(out)


def statistics_of(t, T) -> np.ndarray:
    """Mean, standard deviation and maximum of ``T`` after :data:`AFTER`."""
    keep = np.asarray(t) > AFTER
    T = np.asarray(T)[keep]
    return np.array([T.mean(), T.std(), T.max()])


def wavekin_case(repeats, log, dt=0.1, integrator="hht-alpha:-0.1"):
    """``wavekin-7``: the chain in the irregular sea, 60 s, through the MoorDyn reader, against
    MoorDyn on the same file at its cheapest stable, accurate step (RK2; found by
    :func:`~..moordyn_peer.cheapest_step` over 30 s), time stepping alone on both sides. The
    fairlead tension's mean, standard deviation and maximum after 20 s are compared (targets:
    0.5 %, 5 %, 1 %), and ours at ``dt`` against ours at ``dt / 4`` (its time convergence).
    HHT (alpha -0.1) damps the stiff chain's unresolved axial modes, which the trapezoidal rule
    keeps ringing (measured: 5-7 Newton iterations a step against 1.4, for the same statistics
    to 0.3 %). Skipped without MoorDyn."""
    try:
        import moordyn  # noqa: F401
    except ImportError:
        log("  wavekin-7: skipped (moordyn is not installed: pip install '.[peers]')")
        return []
    from ...mooring_network import MooringNetwork
    from ..moordyn_peer import cheapest_step, run_moordyn_file

    with tempfile.TemporaryDirectory() as tmp:
        path = write_wavekin_7(tmp)
        dt_md, tried = cheapest_step(lambda h: run_moordyn_file(path, h, 30.0)[:2], AFTER, dt0=1e-3, bisections=2)
        t_md, T_md, _ = run_moordyn_file(path, dt_md, 60.0)
        p = MooringNetwork(moordyn=str(path), analysis="dynamic", t_end=60.0, dt=dt, integrator=integrator)
        start = p.dynamic_start(p.build())
        fine = create_integrator(start, integrator, dt=dt / 4, t_end=60.0, record_every=4).solve()
        ours, theirs = [], []
        for _ in range(max(repeats, 3)):
            wall, result = timed(create_integrator(start, integrator, dt=dt, t_end=60.0).solve, 1)
            ours.append(wall)
            theirs.append(run_moordyn_file(path, dt_md, 60.0)[2])
    wall, base = statistics.median(ours), statistics.median(theirs)
    s_md = statistics_of(t_md, T_md)
    s_ours = statistics_of(result.t, end_segment_tension(result))
    s_fine = statistics_of(fine.t, end_segment_tension(fine))
    diff = (s_ours - s_md) / s_md
    log(f"  wavekin-7: {wall * 1e3:.0f} ms ({integrator}, dt = {dt:g} s), MoorDyn {base * 1e3:.0f} ms (RK2 at its "
        f"cheapest stable, accurate step dtM = {dt_md:.3g} s); ratio {wall / base:.3f}; fairlead tension after "
        f"{AFTER:g} s against MoorDyn's: mean {diff[0]:+.2%}, std {diff[1]:+.2%}, max {diff[2]:+.2%} (ours at dt / 4: "
        f"{np.abs(s_ours / s_fine - 1).max():.2%} apart)")
    return [dict(name="wavekin-7", n_points=82, wall_time_s=wall, us_per_point_per_iteration=None,
                 baseline="moordyn-rk2-cheapest-step", baseline_dt=dt_md,
                 baseline_steps_tried={f"{k:.4g}": bool(v) for k, v in tried.items()}, baseline_wall_time_s=base,
                 ratio_to_baseline=wall / base, dt=dt, integrator=integrator,
                 statistics={"mean_N": s_ours[0], "std_N": s_ours[1], "max_N": s_ours[2]},
                 baseline_statistics={"mean_N": s_md[0], "std_N": s_md[1], "max_N": s_md[2]},
                 relative_differences={"mean": diff[0], "std": diff[1], "max": diff[2]},
                 time_convergence=float(np.abs(s_ours / s_fine - 1).max()),
                 newton_iterations=result.counters.newton_iterations)]
