"""MoorDyn (lumped mass, explicit RK2) on the dynamic ``mooring-line``: a test and bench peer.

:func:`run_moordyn` writes MoorDyn's input file for the same line (line type, anchor,
fairlead, N segments, seabed, options), lets MoorDyn find its static start, drives the
fairlead with the problem's own ramped motion, and returns the fairlead and anchor tension
histories. MoorDyn prints to the process's standard output from C; that is silenced here.
It is optional (the ``peers`` extra): callers skip where it is absent.

The fairlead is handed to MoorDyn once per coupling interval, as a position and a velocity
it then moves the fairlead with; a coarse interval delays the motion MoorDyn sees (measured
on the bench line, N = 40: 5.2 deg of fairlead tension phase at 0.1 s, 2.0 at 0.05, under
0.7 at 0.02 and 0.01, against a converged reference), so comparisons of accuracy couple
finely (:data:`FINE_COUPLING`).

:func:`segment_tensions` and :func:`tension_error` measure either code against a reference
history (a converged run of this project): the root-mean-square difference of a tension
history over the steady cycles, relative to the reference's amplitude.
"""
from __future__ import annotations

import contextlib
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np


@contextlib.contextmanager
def _silenced():
    """Redirect the process's stdout and stderr (file descriptors 1 and 2) to /dev/null."""
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


@contextlib.contextmanager
def _system(text: str, beside=()):
    """MoorDyn's system for the input file ``text``, created in a temporary working directory
    (MoorDyn writes its output files there) with copies of the files ``beside`` (a wave
    components file: MoorDyn reads it from beside the input), silenced, and closed after."""
    import moordyn

    here = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp, _silenced():
        os.chdir(tmp)
        try:
            for f in beside:
                (Path(tmp) / Path(f).name).write_bytes(Path(f).read_bytes())
            path = Path(tmp) / "system.dat"
            path.write_text(text)
            system = moordyn.Create(str(path))
            try:
                yield moordyn, system
            finally:
                moordyn.Close(system)
        finally:
            os.chdir(here)


def _input_file(title, types, points, lines, dt, scene, scene_depth, static_relaxation=True) -> str:
    """A MoorDyn v2 input file: ``types``, ``points`` and ``lines`` are the rows of their
    tables; ``scene`` (a problem) gives kbot, cbot, rho_water and g, ``scene_depth`` is the
    water depth; ``static_relaxation`` asks MoorDyn to settle the lines before the run."""
    types, points, lines = ("\n".join(rows) for rows in (types, points, lines))
    relax = "1.0           dtIC\n120           TmaxIC\n1e-5          threshIC\n" if static_relaxation else ""
    return f"""--------------------- MoorDyn Input File ------------------------------------
{title}
---------------------- LINE TYPES ----------------------------------------------------------
TypeName   Diam    Mass/m     EA     BA/-zeta    EI    Cd     Ca     CdAx    CaAx
(name)     (m)     (kg/m)     (N)    (N-s/-)     (N-m^2) (-)  (-)    (-)     (-)
{types}
---------------------- POINTS ---------------------------------------
ID   Attachment  X       Y     Z      Mass   Volume  CdA    Ca
(#)   (word/ID) (m)     (m)   (m)    (kg)   (m^3)   (m^2)  (-)
{points}
---------------------- LINES ----------------------------------------
ID   LineType   AttachA  AttachB  UnstrLen  NumSegs  LineOutputs
(#)   (name)     (ID)     (ID)      (m)       (-)      (-)
{lines}
---------------------- OPTIONS -----------------------------------------
0             writeLog
{dt!r}        dtM
{scene.kbot!r}  kbot
{scene.cbot!r}  cbot
{scene_depth!r}     WtrDpth
{scene.rho_water!r}  rho
{scene.g!r}  g
{relax}1             disableOutput
1             disableOutTime
---------------------- OUTPUTS -----------------------------------------
FAIRTEN1
------------------------- need this line -------------------------------------
"""


def moordyn_input(problem, dt: float, joints=None) -> str:
    """MoorDyn's v2 input file for ``problem`` (a dynamic :class:`MooringLine`): the anchor at
    the seabed, the fairlead coupled; MoorDyn's z is measured from the water surface, which is
    put at the fairlead's height. A line of segments is one MoorDyn line per segment, each of
    its own line type, joined at free points that carry the junctions' mass, volume, CdA and Ca
    (none: a massless connection), started at ``joints`` (their positions ``(x, z)`` from the
    anchor; default on the chord), from where MoorDyn's own static relaxation settles them."""
    anchor = (-problem.x, 0.0, -problem.z)
    segs = problem.segment_list()
    types = [f"type{k + 1}  {seg['diameter']!r}  {seg['mass']!r}  {seg['EA']!r}  {seg['BA']!r}  0  "
             f"{seg['Cdn']!r}  {seg['Can']!r}  {seg['Cdt']!r}  {seg['Cat']!r}" for k, seg in enumerate(segs)]
    if joints is None:
        fractions = np.cumsum([seg["length"] for seg in segs])[:-1] / problem.length
        joints = [(problem.x * f, problem.z * f) for f in fractions]
    points = [f"1     Fixed   {anchor[0]!r}  0  {anchor[2]!r}  0  0  0  0"]
    for k, (point, (px, pz)) in enumerate(zip(problem.junction_list() or [None] * (len(segs) - 1), joints)):
        p = point or {"mass": 0.0, "volume": 0.0, "CdA": 0.0, "Ca": 0.0}
        points.append(f"{k + 2}  Free  {float(px - problem.x)!r}  0  {float(pz - problem.z)!r}  "
                      f"{float(p['mass'])!r}  {float(p['volume'])!r}  {float(p['CdA'])!r}  {float(p['Ca'])!r}")
    points.append(f"{len(segs) + 1}     Coupled  0  0  0  0  0  0  0")
    lines = [f"{k + 1}  type{k + 1}  {k + 1}  {k + 2}  {seg['length']!r}  {seg['n_elems']}  -"
             for k, seg in enumerate(segs)]
    return _input_file("mooring-line, analysis=dynamic", types, points, lines, dt, problem,
                       problem.z + problem.seabed_height())


#: A coupling interval (s) below which MoorDyn's tension histories no longer change measurably.
FINE_COUPLING = 0.01


def run_moordyn(problem, dt: float = 1e-4, record_dt: float | None = None):
    """MoorDyn on ``problem`` at its step ``dt`` (RK2), coupled every ``record_dt`` (default
    the problem's ``dt``; see :data:`FINE_COUPLING`) over ``problem.t_end``. Returns ``(t,
    fairlead_tension, anchor_tension, wall_time_s)``, the wall time of the time stepping
    alone (not the input or the static start)."""
    if problem.current:
        raise ValueError("the MoorDyn peer here covers still water (current = 0)")
    record_dt = problem.dt if record_dt is None else record_dt
    joints = None
    if len(problem.segment_list()) > 1:  # free points start where this project's static start has them
        x0 = problem.static_start(problem.build()).x0
        nodes = np.cumsum([seg["n_elems"] for seg in problem.segment_list()])[:-1]
        joints = [(x0[k, 0], x0[k, -1]) for k in nodes]
    motion = problem.motion_of_fairlead()
    fair0 = problem._ends()[-1]
    with _system(moordyn_input(problem, dt, joints)) as (moordyn, system):
        moordyn.Init(system, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        line, top = moordyn.GetLine(system, 1), moordyn.GetLine(system, len(problem.segment_list()))
        n = moordyn.GetLineN(top)
        times = np.arange(0.0, problem.t_end + 0.5 * record_dt, record_dt)
        fair, anchor = np.empty(times.size), np.empty(times.size)
        fair[0], anchor[0] = _tension(moordyn, top, n), _tension(moordyn, line, 0)
        start = time.perf_counter()
        for k in range(1, times.size):
            x, v, _ = motion.state(times[k])
            pos = np.zeros(3)
            vel = np.zeros(3)
            pos[[0, 2]] = (x - fair0)[[0, -1]]
            vel[[0, 2]] = v[[0, -1]]
            moordyn.Step(system, pos.tolist(), vel.tolist(), float(times[k - 1]), float(record_dt))
            fair[k], anchor[k] = _tension(moordyn, top, n), _tension(moordyn, line, 0)
        wall = time.perf_counter() - start
    return times, fair, anchor, wall


def _tension(moordyn, line, node):
    """The magnitude of MoorDyn's tension vector at an end node."""
    return float(np.linalg.norm(moordyn.GetLineNodeTen(line, node)))


def segment_tensions(result, arc_lengths):
    """The tension of a recorded run at the given arc lengths (unstretched, from the anchor),
    interpolated between element midpoints: shape (n_records, len(arc_lengths)). At the
    midpoints of the end segments of a line of N segments, it is what MoorDyn reports."""
    model = result.model
    group = model.groups[0]
    mids = 0.5 * (model.xi[1:] + model.xi[:-1])
    return np.array([np.interp(arc_lengths, mids, group.tension(x)) for x in result.x])


def tension_error(t, T, t_ref, T_ref, after: float) -> np.ndarray:
    """Per column: the root-mean-square of ``T - T_ref`` over ``t_ref >= after`` (``T``
    interpolated linearly to the reference times), over half the reference's peak-to-peak
    range there."""
    keep = t_ref >= after - 1e-9
    out = []
    for k in range(T_ref.shape[1]):
        diff = np.interp(t_ref[keep], t, T[:, k]) - T_ref[keep, k]
        out.append(float(np.sqrt(np.mean(diff**2)) / (0.5 * np.ptp(T_ref[keep, k]))))
    return np.array(out)


def statistics_after(t, histories, after: float) -> np.ndarray:
    """Mean, largest and smallest value of each history (columns of ``histories``) over
    ``t >= after``, shape (3, k)."""
    keep = np.asarray(t) >= after - 1e-9
    h = np.asarray(histories, dtype=float)[keep]
    return np.stack([h.mean(axis=0), h.max(axis=0), h.min(axis=0)])


def cheapest_step(run, after: float, dt0: float = 5e-4, rtol: float = 1e-3, bisections: int = 4, swing=False):
    """MoorDyn's cheapest stable, accurate step for a case, as a user would find it: the
    largest ``dtM`` whose run stays finite and whose statistics after ``after`` (mean, max,
    min of each history: :func:`statistics_after`) agree with those at ``dtM / 2`` to ``rtol``
    of the histories' mean (``swing``: of their range, for a path that swings about zero). ``run(dt) -> (t, histories)``; a run that raises or returns a
    non-finite value is unstable. Doubles from ``dt0`` while the step is good, then bisects (in
    the logarithm) between the last good step and the first bad one. Returns ``(dt, {dt:
    good})``."""
    tried, stats = {}, {}

    def statistics(dt):
        if dt not in stats:
            try:
                t, h = run(dt)
                s = statistics_after(t, h, after)
                stats[dt] = s if np.all(np.isfinite(s)) else None
            except Exception:  # noqa: BLE001 - MoorDyn reports a blown-up run by raising
                stats[dt] = None
        return stats[dt]

    def good(dt):
        if dt not in tried:
            coarse, fine = statistics(dt), statistics(dt / 2)
            scale = None if fine is None else (fine[1] - fine[2] if swing else np.abs(fine[0]))
            tried[dt] = coarse is not None and fine is not None and float(np.max(np.abs(coarse - fine) / scale)) <= rtol
        return tried[dt]

    if not good(dt0):
        return dt0, tried
    lo, hi = dt0, None
    while hi is None and lo < 1.0:
        if good(2 * lo):
            lo *= 2
        else:
            hi = 2 * lo
    for _ in range(bisections if hi is not None else 0):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if good(mid) else (lo, mid)
    return lo, tried


def spread_input(problem, dt: float, height: float | None = None) -> str:
    """MoorDyn's v2 input file for a :class:`~cosserat_strings.problems.spread_mooring.SpreadMooring`
    released from ``buoy_offset``: three fixed anchors, the buoy a free point (its mass and
    volume) at its start (at ``height`` above the seabed; default the closed-form still-water
    height), z measured from the surface."""
    from ..spread_mooring import HEADINGS

    p = problem
    z_buoy = (p.buoy_height_still() if height is None else height) - p.depth
    types = [f"line  {p.diameter!r}  {p.mass_per_length!r}  {p.EA!r}  {p.BA!r}  0  {p.Cdn!r}  {p.Can!r}  {p.Cdt!r}  "
             f"{p.Cat!r}"]
    points = [f"{k + 1}  Fixed  {p.radius * math.cos(math.radians(h))!r}  {p.radius * math.sin(math.radians(h))!r}"
              f"  {-p.depth!r}  0  0  0  0" for k, h in enumerate(HEADINGS)]
    points.append(f"4  Free  {p.buoy_offset!r}  0  {z_buoy!r}  {p.buoy_mass!r}  {p.buoy_volume!r}  {p.buoy_cda!r}  "
                  f"{p.buoy_ca!r}")
    lines = [f"{k + 1}  line  {k + 1}  4  {p.length!r}  {p.n_points}  -" for k in range(3)]
    return _input_file("spread-mooring", types, points, lines, dt, p, p.depth, static_relaxation=False)


def run_moordyn_spread(problem, dt: float = 5e-4, record_dt: float = 0.1, height: float | None = None):
    """MoorDyn on a released spread mooring (still water), from the lines' catenaries through
    the held buoy at ``height`` (see :func:`spread_input`; no static relaxation:
    ``Init_NoIC``). Returns ``(t, buoy_position (n, 3) in the problem's coordinates,
    wall_time_s)``, the wall time of the time stepping alone."""
    if problem.current:
        raise ValueError("the MoorDyn peer here covers still water (current = 0)")
    with _system(spread_input(problem, dt, height)) as (moordyn, system):
        moordyn.Init_NoIC(system, [], [])
        buoy = moordyn.GetPoint(system, 4)
        times = np.arange(0.0, problem.t_end + 0.5 * record_dt, record_dt)
        pos = np.empty((times.size, 3))
        pos[0] = moordyn.GetPointPos(buoy)
        start = time.perf_counter()
        for k in range(1, times.size):
            moordyn.Step(system, [], [], float(times[k - 1]), float(record_dt))
            pos[k] = moordyn.GetPointPos(buoy)
        wall = time.perf_counter() - start
    pos[:, 2] += problem.depth
    return times, pos, wall


def network_input(problem, dt: float, start) -> str:
    """MoorDyn's v2 input file for a dynamic
    :class:`~cosserat_strings.problems.mooring_network.MooringNetwork`: each line its own line
    type, each point Fixed (an anchor), Coupled (a vessel point) or Free (its body: mass,
    volume, CdA, Ca; a point given only a net weight has none here), the free points started
    at ``start`` (positions, one per point); MoorDyn's z is measured from the water surface,
    put at the highest point."""
    points, lines = problem.point_list(), problem.line_list()
    surface = max(float(p["position"][2]) for p in points)
    types = [f"type{k + 1}  {line['diameter']!r}  {line['mass']!r}  {line['EA']!r}  {line['BA']!r}  0  "
             f"{line['Cdn']!r}  {line['Can']!r}  {line['Cdt']!r}  {line['Cat']!r}" for k, line in enumerate(lines)]
    rows = []
    for i, (p, r) in enumerate(zip(points, start)):
        kind = "Coupled" if p["vessel"] else "Fixed" if p["fixed"] else "Free"
        rows.append(f"{i + 1}  {kind}  {float(r[0])!r}  {float(r[1])!r}  {float(r[2]) - surface!r}  {p['mass']!r}  "
                    f"{p['volume']!r}  {p['CdA']!r}  {p['Ca']!r}")
    line_rows = [f"{k + 1}  type{k + 1}  {line['ends'][0] + 1}  {line['ends'][1] + 1}  {line['length']!r}  "
                 f"{line['n_elems']}  -" for k, line in enumerate(lines)]
    return _input_file("mooring-network, analysis=dynamic", types, rows, line_rows, dt, problem, surface,
                       static_relaxation=False)


def run_moordyn_network(problem, dt: float = 5e-4, record_dt: float | None = None):
    """MoorDyn on a dynamic network (still water), the free points started where this project's
    static start has them and each line on MoorDyn's own catenary between its ends (no static
    relaxation: ``Init_NoIC``), the vessel's points driven by the problem's own motion, handed
    over every ``record_dt`` (default the problem's ``dt``). Returns ``(t, tensions (n, k),
    wall_time_s)``: the tension at each vessel end of :meth:`MooringNetwork.fairlead_ends`."""
    if problem.current:
        raise ValueError("the MoorDyn peer here covers still water (current = 0)")
    record_dt = problem.dt if record_dt is None else record_dt
    model = problem.build()
    x0 = problem.static_start(model).x0
    point_node, _ = problem.layout()
    start = [x0[n] for n in point_node]
    vessel = [i for i, p in enumerate(problem.point_list()) if p["vessel"]]
    motions = [problem.vessel_motion(problem.point_list()[i]["position"]) for i in vessel]
    ends = problem.fairlead_ends()
    surface = max(float(p["position"][2]) for p in problem.point_list())

    def coupled(t):
        states = [m.state(t) for m in motions]
        pos = [float(c) for x, _, _ in states for c in x - np.array([0.0, 0.0, surface])]
        vel = [float(c) for _, v, _ in states for c in v]
        return pos, vel

    with _system(network_input(problem, dt, start)) as (moordyn, system):
        moordyn.Init_NoIC(system, *coupled(0.0))
        handles = [moordyn.GetLine(system, k + 1) for k, _ in ends]
        nodes = [0 if e == 0 else moordyn.GetLineN(h) for h, (_, e) in zip(handles, ends)]
        times = np.arange(0.0, problem.t_end + 0.5 * record_dt, record_dt)
        T = np.empty((times.size, len(ends)))
        T[0] = [_tension(moordyn, h, n) for h, n in zip(handles, nodes)]
        begin = time.perf_counter()
        for k in range(1, times.size):
            moordyn.Step(system, *coupled(times[k]), float(times[k - 1]), float(record_dt))
            T[k] = [_tension(moordyn, h, n) for h, n in zip(handles, nodes)]
        wall = time.perf_counter() - begin
    return times, T, wall


def run_moordyn_file(path, dt: float, t_end: float, scheme: str = "RK2", record_dt: float = 0.1):
    """MoorDyn on its own input file ``path`` (with the ``wave_frequencies.txt`` beside it, where
    there is one), its step ``dtM`` and scheme ``tScheme`` set to ``dt`` and ``scheme``, the
    vessel's points held where the file puts them, its own static start. Returns ``(t,
    tension, wall_time_s)``: the tension of the first line's end B (MoorDyn's FairTen1, the
    end segment's tension) every ``record_dt`` to ``t_end``."""
    import re

    from ..water.moordyn import VESSEL, read_input

    spec = read_input(path)
    text = Path(path).read_text()
    text = re.sub(r"(?im)^\s*\S+(\s+)dtM\b.*$", f"{dt!r}  dtM", text)
    text = re.sub(r"(?im)^\s*\S+(\s+)tScheme\b.*$", "", text)
    text = re.sub(r"(?im)^(\s*\S+\s+dtM)", rf"{scheme}  tScheme\n\1", text, count=1)
    waves = Path(path).parent / "wave_frequencies.txt"
    held = [c for pt in spec.points if pt["attachment"] == VESSEL for c in pt["position"]]
    with _system(text, [waves] if waves.is_file() else []) as (moordyn, system):
        moordyn.Init(system, held, [0.0] * len(held))
        line = moordyn.GetLine(system, 1)
        node = moordyn.GetLineN(line)
        times = np.arange(0.0, t_end + 0.5 * record_dt, record_dt)
        T = np.empty(times.size)
        T[0] = _tension(moordyn, line, node)
        begin = time.perf_counter()
        for k in range(1, times.size):
            moordyn.Step(system, held, [0.0] * len(held), float(times[k - 1]), float(record_dt))
            T[k] = _tension(moordyn, line, node)
        wall = time.perf_counter() - begin
    return times, T, wall
