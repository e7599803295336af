"""Many cases of one problem: a grid, paired lists or a CSV of cases, run through one executor
seam and recorded so that a sweep can be resumed.

A case travels as a plain dict ``{"problem", "params", "key"}`` and comes back as a plain
record (status, message, wall time, the scalar results, the full JSON record): no model is
pickled, so the same cases run serially, on a local process pool or on a Dask cluster
(``Client.get_executor()``) alike. Each case is keyed by a stable hash of the problem name,
its parameters and the project's version; ``results.jsonl`` receives one line per finished
case, written whole and flushed to disk, so a sweep killed at any moment resumes where it
stopped: recorded cases are skipped, a half-written last line is dropped, and
``results.csv`` is rebuilt from the lines.
"""
from __future__ import annotations

import concurrent.futures
import csv
import functools
import hashlib
import io
import itertools
import json
import math
import os
import sys
import time
from pathlib import Path

from ..core.errors import InputError, SolverError
from .runner import make_problem, run_problem

#: The fields of every row of ``results.csv`` before the parameters and the results.
COLUMNS = ("key", "status", "message", "wall_time_s")


@functools.lru_cache(maxsize=None)
def version() -> str:
    from importlib.metadata import PackageNotFoundError, version as dist_version

    try:
        return dist_version("cosserat-strings")
    except PackageNotFoundError:
        return "unknown"


def case_key(problem: str, params: dict) -> str:
    """A stable hash of the problem, its parameters and the project's version (16 hex digits)."""
    text = json.dumps({"problem": problem, "params": params, "version": version()}, sort_keys=True,
                      separators=(",", ":"), default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def grid_cases(grids: dict, fixed: dict, paired: bool = False) -> list[dict]:
    """The parameter dicts of a Cartesian product of ``grids`` (``{key: [values]}``), or of the
    lists paired in order (``paired``, all of one length), each over the ``fixed`` settings."""
    keys = list(grids)
    if paired:
        lengths = {len(v) for v in grids.values()}
        if len(lengths) > 1:
            raise InputError("--zip", {k: len(v) for k, v in grids.items()}, "grids of one length to pair")
        rows = zip(*grids.values())
    else:
        rows = itertools.product(*grids.values())
    return [{**fixed, **dict(zip(keys, row))} for row in rows] if keys else [dict(fixed)]


def csv_cases(path, fixed: dict, parse) -> list[dict]:
    """One case per row of a CSV file with a header of parameter names; values parsed by ``parse``."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("--cases", str(path), f"a readable UTF-8 CSV file ({exc})") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or not any(h.strip() for h in rows[0]):
        raise InputError("--cases", str(path), "a CSV file whose first row names the parameters")
    header = [h.strip() for h in rows[0]]
    cases = []
    for n, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise InputError("--cases", f"{path}:{n}", f"{len(header)} values in each row, as in the header")
        cases.append({**fixed, **{h: parse(v.strip()) for h, v in zip(header, row)}})
    return cases


def _pin_blas():
    """One BLAS thread per worker: the workers are the parallelism."""
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = "1"
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # the environment variables hold for libraries loaded from here on
        pass


def run_case(case: dict) -> dict:
    """Run one case (a plain dict) and return a plain record; a failure is a record too. The
    status is the command line's: 0 solved, 2 bad input, 3 a solver failure, 4 a flagged state."""
    _pin_blas()
    start = time.perf_counter()
    out = {"key": case["key"], "problem": case["problem"], "params": case["params"]}
    try:
        problem, model = make_problem(case["problem"], dict(case["params"])), None
        if "dim" not in case["params"]:
            problem, model, note = problem.planar_variant()  # model no more than the scene needs
        record, _ = run_problem(problem, model=model)
        flags = record["solver"].get("flags", [])
        out.update(status=4 if flags else 0, message="; ".join(flags), record=record)
    except InputError as exc:
        out.update(status=2, message=str(exc), record=None)
    except (SolverError, ArithmeticError, ValueError, RuntimeError) as exc:
        out.update(status=3, message=f"{type(exc).__name__}: {exc}", record=None)
    out["wall_time_s"] = time.perf_counter() - start
    out["result"] = scalars(out["record"]["result"]) if out["record"] else {}
    return out


def scalars(result: dict) -> dict:
    """The plain numbers of a result (histories and profiles are left to results.jsonl)."""
    return {k: v for k, v in result.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def problem_case(problem) -> dict:
    """A problem as a plain case: its class by import path and its fields as a dict (what a
    worker needs to rebuild it; no model travels). A class that cannot be imported by name
    (loaded from a file path) cannot travel: ``InputError``."""
    import attrs
    import importlib

    cls = type(problem)
    path = f"{cls.__module__}:{cls.__qualname__}"
    try:
        found = getattr(importlib.import_module(cls.__module__), cls.__qualname__)
    except (ImportError, AttributeError):
        found = None
    if found is not cls:
        raise InputError("--workers", path, "a problem importable by name to run on workers (a registered "
                         "one); one loaded from a file runs serially")
    return {"cls": path, "params": attrs.asdict(problem, recurse=False)}


def rebuild(case: dict):
    """The problem of :func:`problem_case`'s dict."""
    import importlib

    module, name = case["cls"].split(":")
    return getattr(importlib.import_module(module), name)(**case["params"])


def map_cases(fn, cases, executor=None) -> list:
    """``[fn(case) for case in cases]`` through ``executor`` (serial when None), in order."""
    if executor is None or isinstance(executor, SerialExecutor):
        return [fn(case) for case in cases]
    return [f.result() for f in [executor.submit(fn, case) for case in cases]]


class SerialExecutor(concurrent.futures.Executor):
    """Runs each case when it is submitted, in this process (the default for one worker)."""

    def submit(self, fn, /, *args, **kwargs):
        future = concurrent.futures.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed back through the future
            future.set_exception(exc)
        return future


#: How local workers start: forked where the platform allows it (they inherit the imported
#: modules and compiled kernels: no start-up of seconds per worker), spawned elsewhere.
_START = "fork" if sys.platform.startswith("linux") else "spawn"


def executor_for(workers: int = 1, scheduler: str | None = None):
    """``(executor, closer)``: serial for one worker, a local process pool for ``workers > 1``,
    or the executor of a Dask cluster at ``scheduler`` (or ``DASK_SCHEDULER_ADDRESS``)."""
    scheduler = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--scheduler", scheduler, "dask installed to run on a cluster: pip install "
                             "'cosserat-strings[dask]'") from None
        try:
            client = Client(scheduler, timeout=30)
        except OSError as exc:
            raise InputError("--scheduler", scheduler, f"the address of a running Dask scheduler ({exc})") from None
        return client.get_executor(pure=False), client.close
    if workers > 1:
        import multiprocessing

        pool = concurrent.futures.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(_START),
                                                      initializer=_pin_blas)
        return pool, lambda: pool.shutdown(wait=True, cancel_futures=True)
    return SerialExecutor(), lambda: None


class ResultLog:
    """``results.jsonl``: one line per finished case, appended whole and flushed to disk."""

    def __init__(self, directory):
        self.path = Path(directory) / "results.jsonl"
        self.records = self._read()

    def _read(self) -> dict:
        records = {}
        if not self.path.exists():
            return records
        data = self.path.read_bytes()
        good = 0
        for line in data.splitlines(keepends=True):
            if not line.endswith(b"\n"):
                break  # a line cut off by a kill: dropped, its case runs again
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                break
            records.setdefault(rec["key"], rec)
            good += len(line)
        if good != len(data):
            with open(self.path, "r+b") as fh:
                fh.truncate(good)
        return records

    def append(self, record: dict) -> None:
        line = (json.dumps(record, allow_nan=False) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line)  # one write of the whole line
            os.fsync(fd)
        finally:
            os.close(fd)
        self.records[record["key"]] = record


def write_table(path, records) -> Path:
    """``results.csv``: one row per case, the parameters and scalar results as columns."""
    from ..services.output import write_atomically

    records = list(records)
    params = list(dict.fromkeys(k for r in records for k in r["params"]))
    results = list(dict.fromkeys(k for r in records for k in r["result"]))
    header = [*COLUMNS, *params, *results]

    def write(tmp):
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for r in records:
                w.writerow([r["key"], r["status"], r["message"], f"{r['wall_time_s']:.6g}",
                            *[_cell(r["params"].get(k)) for k in params], *[_cell(r["result"].get(k)) for k in results]])
    return write_atomically(Path(path), write)


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return value


def sweep(problem: str, cases: list[dict], out_dir, executor=None, progress=None, log=None,
          in_flight: int = 64) -> dict:
    """Run every case not yet recorded in ``out_dir``; returns a summary. At most ``in_flight``
    cases are submitted at a time, and each is recorded as it finishes (so a kill loses only
    the cases running). ``progress(n)`` is called as cases finish, ``log(line)`` for each."""
    out = Path(out_dir)
    book = ResultLog(out)
    specs, queued = [], set()
    keys = [case_key(problem, params) for params in cases]
    for params, key in zip(cases, keys):
        if key not in book.records and key not in queued:
            queued.add(key)
            specs.append({"problem": problem, "params": params, "key": key})
    executor = executor or SerialExecutor()
    start = time.perf_counter()
    done = 0
    if isinstance(executor, SerialExecutor):
        in_flight = 1
    waiting, pending = list(reversed(specs)), set()
    while waiting or pending:
        while waiting and len(pending) < in_flight:
            pending.add(executor.submit(run_case, waiting.pop()))
        finished, pending = concurrent.futures.wait(pending, return_when=concurrent.futures.FIRST_COMPLETED)
        for future in finished:
            record = future.result()
            book.append(record)
            done += 1
            if progress is not None:
                progress(1)
            if log is not None:
                log(f"  {record['key']} status {record['status']} {record['wall_time_s']:.3f} s "
                    + ", ".join(f"{k}={v!r}" for k, v in record["params"].items()))
    records = [book.records[k] for k in dict.fromkeys(keys) if k in book.records]
    table = write_table(out / "results.csv", records)
    counts = {s: sum(r["status"] == s for r in records) for s in (0, 2, 3, 4)}
    return {"problem": problem, "cases": len(set(keys)), "ran": done, "skipped": len(set(keys)) - len(specs),
            "status_counts": {str(k): v for k, v in counts.items()}, "wall_time_s": time.perf_counter() - start,
            "csv": str(table), "jsonl": str(book.path)}


def plot_sweep(path, records, y: str, grid_keys: list[str]):
    """``y`` against the first grid key, one curve per value of the second."""
    from ..services.plotting import Curve, Panel, save_panels

    x_key = grid_keys[0]
    group_key = grid_keys[1] if len(grid_keys) > 1 else None
    ok = [r for r in records if r["status"] == 0 and y in r["result"]]
    if not ok:
        raise InputError("--plot", y, "a scalar result of the problem that some case produced")
    groups = dict.fromkeys(r["params"].get(group_key) for r in ok) if group_key else {None: None}
    curves = []
    for g in groups:
        rows = sorted((r for r in ok if group_key is None or r["params"].get(group_key) == g),
                      key=lambda r: r["params"][x_key])
        curves.append(Curve([r["params"][x_key] for r in rows], [r["result"][y] for r in rows],
                            None if group_key is None else f"{group_key} = {g}", "o-"))
    return save_panels(path, [Panel(curves, x_key, y, f"{y} against {x_key}")])
