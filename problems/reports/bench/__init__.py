"""``cosserat bench``: performance targets as ratios against baselines measured in the same run.

Cases (medians over repeats; the machine is shared and noisy):

- ``newton-chain-N``: one Newton iteration (residual + tangent + linear solve) on a 3-D
  open chain of N Cosserat points, tensioned by an end force, for N = 10^2 .. 10^6;
  ``baseline-coo-splu-N``: the same step written the straightforward way (indices built
  per call, COO -> CSC, constrained rows sliced out, ``splu``). Ratio = ours / baseline.
- ``ring-N8-T5-<method>``: the rotating ring, N = 8, to t = 5: Newmark average
  acceleration (dt = 1e-3), scipy ``solve_ivp`` (RK45, DOP853, Radau) on the same
  semi-discrete equations, and the lumped-mass (alpha = 3) chain with explicit central
  difference at 0.9 of its stable step. Each reports its error against the exact
  solution of the same semi-discrete equations (35a), so the cost compares like with like.
- ``ring-work-precision-1e-4``, ``-1e-6``: the paper's ring (linear law, stretch0 = 1.2,
  spin0 = 1, length 2 pi, T = 20), error = max over the recorded t of ``|a / a_exact - 1|``
  (a the mean chord stretch, a_exact from (B2a)); the project's fastest full 3-D
  configuration found by a search over integrator, N and dt (``problem.solve()`` timed
  end to end: model, checks, run and diagnostics), against the numpy Verlet peer at its own
  cheapest N (:mod:`.peers`). The configuration is in the case, to re-run through the API.
- ``step-N8-implicit``, ``step-N8-explicit``: wall time per step of the N = 8 ring
  (average acceleration; the compiled fourth-order composition) over the peer's step.
- ``ring-newton-N100000``: one Newton iteration on a closed 3-D ring against COO + splu.
- ``rotating-straight-N200000``: the paper's spinning straight string through the problem,
  per point and Newton iteration, against the bare chain's iteration at the same N.
- ``ring-reduced-N2048``: the symmetry-reduced ring (``representation="reduced"``) at
  N = 2048, 1001 records, against its three-variable ODE (35a, b) alone.
- ``ring-tol-1e-4``: ``tol=1e-4`` on the default ring against the level it chooses, alone.
- ``step-N8-<integrator>`` (asked for as ``step-N8-integrators``): every registered
  integrator's step on the N = 8 ring, against the peer's Verlet step
  (:func:`integrator_step_cases`).
- ``law-<expression|table|callable>-<explicit|implicit>``: the ring with the linear law given
  each way a user gives a law, against the built-in ``linear`` law it equals (:func:`law_cases`).
- ``catenary-N1000``: the catenary problem solved against a minimal banded Newton from a
  tensioned parabola (:func:`.peers.catenary_newton`).
- ``mooring-dynamic-N40``, ``spread-mooring-dynamic-N20``, ``bridle-dynamic-N40``: a line, a
  spread mooring and a bridle network in water against MoorDyn at its cheapest stable,
  accurate step, at matched accuracy (:mod:`.mooring`).
- ``wavekin-7``: a chain in an irregular sea (MoorDyn's ``wavekin_7`` case) through the MoorDyn
  reader, against MoorDyn on the same file at its cheapest stable, accurate step (:mod:`.waves`).
"""
from __future__ import annotations

import time

from .chains import chain_cases, peak_memory_newton, ring_newton_case, rotating_straight_case
from .mooring import bridle_case, mooring_case, spread_case
from .rings import reduced_ring_case, ring_cases, ring_work_precision, tolerance_case
from .statics import catenary_case
from .steps import integrator_step_cases, law_cases, step_cases
from .sweeps import sweep_cases
from .waves import wavekin_case


CASES = ("newton-chain", "ring-N8-T5", "ring-work-precision-1e-4", "ring-work-precision-1e-6", "step-N8-implicit",
         "step-N8-explicit", "ring-newton-N100000", "ring-reduced-N2048", "ring-tol-1e-4", "catenary-N1000",
         "sweep-64-workers-2", "sweep-dask-overhead", "mooring-dynamic-N40", "spread-mooring-dynamic-N20",
         "law-expression-explicit", "law-table-explicit", "law-callable-explicit", "law-expression-implicit",
         "law-table-implicit", "law-callable-implicit", "step-N8-integrators", "bridle-dynamic-N40", "wavekin-7",
         "rotating-straight-N200000")


def run_bench(sizes=(10**2, 10**3, 10**4, 10**5, 10**6), repeats=5, log=print, memory=True, cases=None) -> dict:
    """Run the cases (all, or those whose names start with one of ``cases``); returns
    ``{"cases": [...], "scaling_exponent": float, ...}``."""
    def wanted(name):
        return cases is None or any(name.startswith(c) or c.startswith(name) for c in cases)

    if cases is not None:
        unknown = [c for c in cases if not any(c.startswith(k) or k.startswith(c) for k in CASES)]
        if unknown:
            from ....framework.core.errors import InputError

            raise InputError("--case", unknown[0], "one of " + ", ".join(CASES))
    log("cosserat bench (medians; ratio = ours / baseline, lower is better)")
    out = {"cases": [], "scaling_exponent": None}
    start = time.perf_counter()
    if wanted("newton-chain"):
        chain, exponent = chain_cases(sizes, repeats, log)
        out["cases"] += chain
        out["scaling_exponent"] = exponent
        if exponent is not None:
            log(f"  time per Newton iteration grows as N^{exponent:.3f} (N >= 1e4)")
        if memory:
            peak = peak_memory_newton(max(sizes))
            out["peak_memory_bytes"] = {f"newton-chain-{max(sizes)}": peak}
            log(f"  peak traced memory, set-up + one iteration at N={max(sizes)}: {peak / 2**30:.2f} GiB")
    if wanted("ring-N8-T5"):
        out["cases"] += ring_cases(repeats, log)
    for target in (1e-4, 1e-6):
        if wanted(f"ring-work-precision-{target:.0e}".replace("e-0", "e-")):
            out["cases"] += ring_work_precision(target, min(repeats, 3), log)
    if wanted("step-N8-implicit") or wanted("step-N8-explicit"):
        out["cases"] += [c for c in step_cases(repeats, log) if wanted(c["name"])]
    if wanted("step-N8-integrators"):
        out["cases"] += integrator_step_cases(min(repeats, 3), log)
    if any(wanted(f"law-{k}-{m}") for k in ("expression", "table", "callable") for m in ("explicit", "implicit")):
        out["cases"] += [c for c in law_cases(min(repeats, 5), log) if wanted(c["name"])]
    if wanted("ring-newton-N100000"):
        out["cases"] += ring_newton_case(min(repeats, 3), log)
    if wanted("rotating-straight-N200000"):
        out["cases"] += rotating_straight_case(min(repeats, 3), log)
    if wanted("ring-reduced-N2048"):
        out["cases"] += reduced_ring_case(repeats, log)
    if wanted("ring-tol-1e-4"):
        out["cases"] += tolerance_case(min(repeats, 3), log)
    if wanted("catenary-N1000"):
        out["cases"] += catenary_case(repeats, log)
    if wanted("sweep-64-workers-2") or wanted("sweep-dask-overhead"):
        out["cases"] += sweep_cases(log)
    if wanted("mooring-dynamic-N40"):
        out["cases"] += mooring_case(min(repeats, 3), log)
    if wanted("spread-mooring-dynamic-N20"):
        out["cases"] += spread_case(min(repeats, 3), log)
    if wanted("bridle-dynamic-N40"):
        out["cases"] += bridle_case(min(repeats, 3), log)
    if wanted("wavekin-7"):
        out["cases"] += wavekin_case(min(repeats, 3), log)
    out["wall_time_s"] = time.perf_counter() - start
    log(f"  bench finished in {out['wall_time_s']:.0f} s")
    return out
