"""Timing helpers of the bench: medians over repeats, and the marginal cost of a step."""
from __future__ import annotations

import gc
import statistics
import time


def median_time(fn, repeats):
    return timed(fn, repeats)[0]


def timed(fn, repeats):
    """Median wall time of ``repeats`` consecutive calls and the last result. Garbage is
    collected once before them and the collector is paused during them: a collection walks
    every object of the process and leaves the caches cold, which a run of a millisecond
    or two then pays for in full (measured: 2.1 ms against 1.3 ms on the N = 22 ring)."""
    times, out = [], None
    gc.collect()
    gc.disable()
    try:
        for _ in range(max(1, repeats)):
            start = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - start)
    finally:
        gc.enable()
    return statistics.median(times), out


def marginal_step(run, t_end, repeats):
    """Wall time per step, from runs to ``t_end`` and ``2 t_end``: set-up costs cancel.
    ``run(t_end)`` returns the number of steps it took."""
    (w1, n1), (w2, n2) = (timed(lambda t=t: run(t), repeats) for t in (t_end, 2.0 * t_end))
    return (w2 - w1) / (n2 - n1)


def medians_in_turns(fns, repeats):
    """Median wall times of the calls ``fns`` timed in turns: ``repeats`` rounds of one call of
    each, so that a drift of the machine's pace between batches falls on all of them alike
    (timed one batch after the other, the same law swapped in read 0.92 and 2.99 of the
    built-in one in two bench runs). The collector is paused as in :func:`timed`."""
    times = [[] for _ in fns]
    gc.collect()
    gc.disable()
    try:
        for _ in range(max(1, repeats)):
            for fn, out in zip(fns, times):
                start = time.perf_counter()
                fn()
                out.append(time.perf_counter() - start)
    finally:
        gc.enable()
    return [statistics.median(t) for t in times]
