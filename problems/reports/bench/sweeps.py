"""Bench cases of sweeps: local workers and the Dask overhead."""
from __future__ import annotations

import time






def sweep_cases(log, n_cases=64):
    """``sweep-64-workers-2``: 64 ring cases (about 0.4 s each) on 2 local worker processes
    against the same sweep run serially, pool start-up included; ``sweep-dask-overhead``: the
    time a Dask cluster of 2 workers adds to one trivial case (a 4-point catenary) submitted
    alone and awaited, against calling it directly, per case over 64 (skipped without dask)."""
    import tempfile

    from ....framework.meta import sweep as sweeps

    cases = [dict(n_points=32, t_end=10.0, spin0=1.0 + 0.01 * k) for k in range(n_cases)]
    walls = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            executor, close = sweeps.executor_for(workers)
            try:
                sweeps.sweep("rotating-circle", cases, out, executor, in_flight=4 * workers)
            finally:
                close()
            walls[workers] = time.perf_counter() - t0
    ratio = walls[2] / walls[1]
    log(f"  sweep-{n_cases}-workers-2: {walls[2]:.2f} s on 2 workers, serially {walls[1]:.2f} s; ratio {ratio:.3f} "
        f"(speed-up {1 / ratio:.2f}x)")
    out = [dict(name=f"sweep-{n_cases}-workers-2", n_points=32, wall_time_s=walls[2], us_per_point_per_iteration=None,
                baseline=f"sweep-{n_cases}-serial", baseline_wall_time_s=walls[1], ratio_to_baseline=ratio)]
    try:
        import distributed
    except ImportError:
        log("  sweep-dask-overhead: skipped (dask is not installed: pip install 'cosserat-strings[dask]')")
        return out
    trivial = [{"problem": "catenary", "params": {"n_points": 4, "length": 1.1 + 1e-3 * k}, "key": str(k)}
               for k in range(n_cases)]
    sweeps.run_case(trivial[0])
    t0 = time.perf_counter()
    for spec in trivial:
        sweeps.run_case(spec)
    direct = (time.perf_counter() - t0) / n_cases
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        executor = client.get_executor(pure=False)
        executor.submit(sweeps.run_case, trivial[0]).result()  # the workers warm
        t0 = time.perf_counter()
        for spec in trivial:
            executor.submit(sweeps.run_case, spec).result()
        remote = (time.perf_counter() - t0) / n_cases
    log(f"  sweep-dask-overhead: {1e3 * (remote - direct):.1f} ms a case ({1e3 * remote:.1f} ms through the cluster, "
        f"{1e3 * direct:.1f} ms directly)")
    out.append(dict(name="sweep-dask-overhead", n_points=4, wall_time_s=remote, us_per_point_per_iteration=None,
                    baseline="direct-call", baseline_wall_time_s=direct, ratio_to_baseline=remote / direct,
                    overhead_s=remote - direct))
    return out
