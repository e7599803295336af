"""The ``cosserat`` command: list, run, paper, bench.

``run --vtu`` writes a ParaView series, ``--plot`` PNG figures, and a progress bar is
drawn on a terminal (never with ``--quiet``, ``--json`` or when stdout is not a TTY).

Exit status: 0 success, 2 bad input (one line on stderr naming the parameter, the
value and what would be valid), 3 solver failure (where, when and why).
"""
from __future__ import annotations

import argparse
import ast
import json
import math
import os
import sys
from pathlib import Path


from . import registry
from ..core.errors import InputError, SolverError
from ..core.validation import boolean, positive
from ..services.loading import load_state, save_state
from ..services.output import (OutputError, OutputLock, VTUWriter, XDMFWriter, ensure_writable, h5py_available,
                               write_atomically)
from ..services.progress import Progress
from ..services.results import Trajectory
from . import sweep as sweeps
from .problem import Dynamic, Graded, Refinable, jsonable, require, runs_in_time
from .runner import finite_record, load_problem, make_problem, run_problem, units_of
from .tolerance import per_quantity, solve_to_tolerance


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, no usage dump
        raise InputError("arguments", " ".join(sys.argv[1:]), f"valid arguments ({message}); see cosserat --help")


def parse_value(text: str):
    """A ``--set`` value: a Python literal or JSON (``true``, ``null``: lists of mappings as
    either), ``nan``/``inf`` as floats, else the bare word as a string."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        pass
    if text[:1] in "[{":
        try:
            return json.loads(text)
        except ValueError:
            pass
    try:
        return float(text)  # nan, inf: kept as floats so that the finiteness check names them
    except ValueError:
        return text


def parse_settings(pairs) -> dict:
    out = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise InputError("--set", pair, "KEY=VALUE")
        if key.strip() in out:
            raise InputError("--set", pair, f"each key once ({key.strip()} is set twice)")
        out[key.strip()] = parse_value(value.strip())
    return out


def _print_human(record, out=None):
    w = (out or sys.stdout).write
    units = record.get("units", {})

    def unit(key):
        u = units.get(key, "")
        return "" if u in ("", "1", "not given") else f" {u}"
    w(f"{record['problem']}: " + ", ".join(f"{k}={v}" for k, v in record["params"].items()) + "\n")
    exact = record["exact"] or {}
    times = record["result"].get("t")
    for key, value in record["result"].items():
        ref = exact.get(key)
        if isinstance(value, bool) or value is None:
            continue
        if isinstance(value, (int, float)):
            tail = f"   exact {ref:.10g}" if isinstance(ref, (int, float)) and not isinstance(ref, bool) else ""
            w(f"  {key:<24s} {value:.10g}{unit(key)}{tail}\n")
        elif _numbers(value) and key != "t":  # a history or a profile: its last value and range
            at = f" at t={times[-1]:.6g}" if _numbers(times) and len(times) == len(value) else " (last)"
            tail = f"   exact {ref[-1]:.10g}" if _numbers(ref) and len(ref) == len(value) else ""
            w(f"  {key:<24s} {value[-1]:.10g}{unit(key)}{at}{tail}   range [{min(value):.6g}, {max(value):.6g}]\n")
    for key, value in (record["error"] or {}).items():
        w(f"  error {key:<18s} {value:.3e}\n")
    s = record["solver"]
    for flag in s.get("flags", []):  # on stderr, as the exit status 4 that goes with them
        print(f"cosserat: WARNING: {flag}", file=sys.stderr)
    w(f"  solved in {s['wall_time_s']:.3f} s: {s['n_steps']} steps, {s['newton_iterations']} Newton iterations\n")


def _numbers(value) -> bool:
    return (isinstance(value, list) and len(value) > 0
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value))


def cmd_list(args):
    sections = [("problems", registry.problems), ("elements", registry.elements),
                ("materials", registry.materials), ("integrators", registry.integrators)]
    if args.json:
        print(json.dumps({title: {name: registry.describe(obj) for name, obj in reg.items()}
                          for title, reg in sections}))
        return 0
    for title, reg in sections:
        print(f"{title}:")
        for name, obj in reg.items():
            print(f"  {name:<22s} {registry.describe(obj)}")
    return 0


def _as_run(cls, name, default) -> dict:
    """``{"as_run": value}`` where the run decides a parameter itself: ``dt=None`` (the problem's
    own step) and ``dim`` (2 where the default scene lies in a plane); else empty."""
    if name not in ("dt", "dim"):
        return {}
    try:
        problem = cls()
        if name == "dt" and default is None and runs_in_time(problem):
            return {"as_run": float(problem.time_step())}
        if name == "dim":
            planar, _, note = problem.planar_variant()
            return {"as_run": int(planar.params()["dim"])} if note else {}
    except (InputError, SolverError, TypeError, ValueError):  # a default that cannot run: nothing to add
        return {}
    return {}


def cmd_view(args):
    """``cosserat view DIR``: the pvpython script of a ready view, and its picture where it can."""
    from ..services import view

    script = view.write_view_script(args.directory)
    png = view.render(script)
    if args.json:
        print(json.dumps({"script": str(script), "png": None if png is None else str(png)}))
    else:
        print(f"wrote {script}" + (f" and rendered {png}" if png else " (pvpython view.py renders view.png; "
                                   "pvpython is not installed here)"))
    return 0


def cmd_describe(args):
    """Every parameter of a problem: type, default, what is valid, what it means."""
    cls = load_problem(args.problem)
    params = cls.parameters()
    for p in params:  # what a default that is decided at run time comes to, for the defaults
        p.update(_as_run(cls, p["name"], p["default"]))
    if args.json:
        print(json.dumps({"problem": args.problem, "description": registry.describe(cls),
                          "parameters": jsonable(params), "units": cls.all_units()}, allow_nan=False))
        return 0
    print(f"{args.problem}: {registry.describe(cls)}")
    print("parameters (cosserat run PROBLEM --set NAME=VALUE):")
    for p in params:
        as_run = f"   (runs as {p['as_run']!r} with these defaults)" if "as_run" in p else ""
        print(f"  {p['name']} = {p['default']!r}   [{p['type']}; {p['valid']}]{as_run}")
        if p["meaning"]:
            print(f"      {p['meaning']}")
    extra = []
    if issubclass(cls, Refinable):
        extra.append("tol=TOL (choose n_points, and dt and alpha where left open, to meet a tolerance)")
    if issubclass(cls, Graded):
        extra.append("graded=True (with tol=: refine a graded mesh)")
    for line in extra:
        print(f"  {line}")
    units = cls.all_units()
    if units:
        print("results (unit):")
        for key, u in units.items():
            print(f"  {key}   [{u}]")
    return 0


def run_to_tolerance(problem, tol, knob_open, graded=False, executor=None) -> dict:
    """``--set tol=...``: choose N (and dt, and the accuracy knob where it was left open) to meet ``tol``."""
    out = solve_to_tolerance(problem, tol, alpha="auto" if knob_open else None, graded=graded, executor=executor)
    p, result = out.problem, out.result
    summary = jsonable(out.summary)
    exact, reduced = (jsonable(r) for r in p.references(result))
    errors = jsonable(p.errors(summary, exact, reduced)) if exact is not None else {}
    record = {
        "problem": p.name, "params": jsonable(p.params()), "result": summary, "exact": exact,
        "reduced": reduced, "error": errors,
        "tolerance": {"tol": tol, "n_points_used": out.n_points_used, "dt_used": out.dt_used,
                      "alpha_used": out.alpha_used, "grading": p.params().get("grading"),
                      "error_estimate": out.estimate,
                      "observed_order": out.observed_order, "true_error": errors or None,
                      "levels": jsonable(out.levels)},
        "solver": jsonable({**p.solver_summary(result), "wall_time_s": out.wall_time_s}),
    }
    record["units"] = units_of(p, record)
    if knob_open and problem.knob is not None and len(problem.quantities) > 1:
        record["tolerance"]["per_quantity"] = jsonable(per_quantity(problem, tol, graded=graded))
    finite_record(record)
    return record


#: Frames ``--vtu`` writes for a dynamic run by default.
VTU_FRAMES = 200


def cmd_run(args):
    if args.out is not None and not args.out.strip():
        raise InputError("--out", args.out, "a directory name (not empty)")
    if args.vtu_interval is not None:
        if not (args.vtu or args.xdmf):
            raise InputError("--vtu-interval", args.vtu_interval, "--vtu or --xdmf together with it")
        positive("--vtu-interval", args.vtu_interval)
    if args.workers < 1:
        raise InputError("--workers", args.workers, "an integer >= 1")
    if args.xdmf:
        if not h5py_available():
            raise InputError("--xdmf", True, "h5py installed (pip install 'cosserat-strings[xdmf]'), or --vtu")
    settings = parse_settings(args.set)
    if (args.workers > 1 or args.scheduler) and "tol" not in settings:
        raise InputError("--workers", args.workers, "--set tol=... with it (one run has nothing to share out; "
                         "cosserat sweep runs many)")
    restart = load_state(args.restart) if args.restart else None
    if restart is not None and "dim" not in settings and "dim" in load_problem(args.problem).fields():
        settings["dim"] = int(restart.x.shape[1])  # the saved run's dimension
    tol = settings.pop("tol", None)
    graded = settings.pop("graded", False)
    problem = make_problem(args.problem, settings)
    if args.export:  # the problem in its domain's own format, before it runs (a run that fails keeps it)
        path = problem.export(args.export)
        if not (args.quiet or args.json):
            print(f"  wrote {path}")
    model, note = None, None
    if restart is not None:
        require(problem, Dynamic, "--restart")
    if "dim" not in settings:
        problem, model, note = problem.planar_variant()  # model no more than the scene needs
        if note and not (args.quiet or args.json):
            print(f"note: {note}")
    args.restart_state = restart
    if graded is not False and tol is None:
        raise InputError("graded", graded, "graded=True together with tol=...")
    if tol is not None:
        if args.vtu or args.xdmf or args.plot or args.out or args.save_state or args.restart:
            raise InputError("tol", tol, "no --vtu, --xdmf, --plot, --out, --save-state or --restart with it: run "
                             "the chosen n_points and dt (in the JSON) again to write files")
        require(problem, Refinable, "tol=")
        executor, close = _executor(args)
        try:
            record = run_to_tolerance(problem, positive("tol", tol), knob_open=problem.knob not in settings,
                                      graded=boolean("graded", graded), executor=executor)
        finally:
            close()
        record["notes"] = [note] if note else []
        if args.json:
            print(json.dumps(record, allow_nan=False))
        elif not args.quiet:
            _print_human(record)
            t = record["tolerance"]
            print(f"  tolerance {t['tol']:g}: n_points {t['n_points_used']}, dt {t['dt_used']}, "
                  f"alpha {t['alpha_used']:g}, estimated error {max(t['error_estimate'].values()):.2e}")
        return 0
    out = Path(args.out) if args.out else Path("cosserat-out")
    if not (args.vtu or args.xdmf or args.plot or args.out):
        return _run_and_report(args, problem, model, note, out)
    with OutputLock(ensure_writable(out)):  # one run at a time into a folder
        return _run_and_report(args, problem, model, note, out)


def _run_and_report(args, problem, model, note, out):
    """Solve, print the record, and write the files asked for; the exit status."""
    callbacks = []
    dynamic = runs_in_time(problem)
    t0 = 0.0
    if args.restart_state is not None:  # continue the saved run: its state, the time left, times shifted
        t0 = args.restart_state.t
        problem, model = problem.restarted(args.restart_state, model)
    writers = [cls for flag, cls in ((args.vtu, VTUWriter), (args.xdmf, XDMFWriter)) if flag]
    if writers:
        every = 1
        if dynamic:  # about VTU_FRAMES frames a run by default, never more often than recorded
            dt = problem.time_step(model if model is not None else problem.build())
            steps = math.ceil(problem.t_end / dt - 1e-9) if dt else 1
            every = problem.record_every if args.vtu_interval else max(problem.record_every,
                                                                       math.ceil(steps / VTU_FRAMES))
        for cls in writers:
            writer = cls(out, problem.name, every=every, interval=args.vtu_interval)
            callbacks.append(writer if not t0 else TimeShifted(writer, t0))
    if not (args.quiet or args.json) and sys.stdout.isatty():
        callbacks.append(Progress(problem.t_end if dynamic else 1.0, enabled=True,
                                  label=problem.name + (" t" if dynamic else " load")))
    try:
        record, result = run_problem(problem, callbacks, model, t0=t0)
        record["notes"] = ([note] if note else []) + record["notes"]
    finally:
        for cb in callbacks:
            if isinstance(cb, Progress):
                cb.close()
            else:  # a failed or interrupted run still lists every frame it wrote
                writer = getattr(cb, "inner", cb)
                writer.flush()
                if isinstance(writer, XDMFWriter):
                    writer.release()
    text = json.dumps(record, allow_nan=False)
    if args.json:  # the answer first: a file that cannot be written must not lose it
        print(text, flush=True)
        args.printed = True
    elif not args.quiet:
        _print_human(record)
    written = []
    if args.vtu or args.xdmf or args.plot or args.out:
        written.append(write_atomically(out / f"{problem.name}.json", lambda tmp: tmp.write_text(text)))
        if args.plot:
            from ..services.plotting import plot_result  # matplotlib only when a figure is asked for

            written += plot_result(result, out, problem.name, exact=record["exact"], summary=record["result"])
        written += [cb.path for cb in (getattr(c, "inner", c) for c in callbacks) if hasattr(cb, "path")]
        written += problem.output_files(result, out)
    if args.save_state:
        written.append(_save_final_state(args.save_state, problem, result, record))
    for flag in record["solver"].get("flags", []):
        if args.json or args.quiet:
            print(f"cosserat: warning: {flag}", file=sys.stderr)
    if not (args.json or args.quiet):
        for path in written:
            print(f"  wrote {path}")
    # a converged state with warnings (compressed elements, an unstable equilibrium) is no
    # plain success: the default strategies take the robust path instead of returning one
    return 4 if record["solver"].get("flags") else 0


class TimeShifted:
    """A callback seen through a shift of time: a restarted run's times are those of the run
    it continues."""

    def __init__(self, inner, t0: float):
        self.inner, self.t0 = inner, t0

    def __call__(self, model, t, state):
        self.inner(model, t + self.t0, state)

    def close(self, model, t, state):
        self.inner.close(model, t + self.t0, state)


def _save_final_state(path, problem, result, record) -> Path:
    """``--save-state FILE``: the final state, for ``--restart`` (and :func:`load`)."""
    memory = None
    if isinstance(result, Trajectory):
        t, x, v, acc = float(result.t[-1]), result.x[-1], result.v[-1], result.acc[-1]
        memory = result.solver_state
    else:
        t, x, v, acc = 0.0, result.x, result.velocity, result.acceleration
    params = dict(record["params"])
    return save_state(path, t, x, v, acc, problem.name, params, memory)


def cmd_paper(args):
    reproduce = registry.reports.get("paper")
    if not str(args.out).strip():
        raise InputError("--out", args.out, "a directory name (not empty)")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError("--out", str(out), f"a writable directory ({exc.strerror})") from None
    record = {}
    quiet = args.quiet or args.json
    try:
        report = reproduce(out, log=(lambda msg: None) if quiet else (lambda msg: print(msg, flush=True)),
                           record=record)
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
    if args.json:
        print(json.dumps(jsonable(record), allow_nan=False))
    elif not args.quiet:
        print(f"report: {report}")
    return 0


def cmd_bench(args):
    run_bench = registry.reports.get("bench")
    sizes = tuple(10**k for k in range(2, args.max_exponent + 1))
    if args.repeats < 1:
        raise InputError("--repeats", args.repeats, "an integer >= 1")
    log = (lambda msg: None) if (args.json or args.quiet) else (lambda msg: print(msg, flush=True))
    record = jsonable(run_bench(sizes=sizes, repeats=args.repeats, log=log, cases=args.case))
    if args.json:
        print(json.dumps(record, allow_nan=False))
    return 0


def _remote(args) -> bool:
    return bool(args.scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS"))


def _executor(args):
    """``(executor, close)`` for ``--workers`` / ``--scheduler``: None (run here) for one local worker."""
    if args.workers < 1:
        raise InputError("--workers", args.workers, "an integer >= 1")
    if args.workers > 1 or _remote(args):
        return sweeps.executor_for(args.workers, args.scheduler)
    return None, lambda: None


def parse_grid(pairs) -> dict:
    """``--grid KEY=V1,V2,...`` (repeatable) as ``{key: [values]}``."""
    grids = {}
    for pair in pairs or []:
        key, sep, values = pair.partition("=")
        key = key.strip()
        if not sep or not key or not values.strip():
            raise InputError("--grid", pair, "KEY=V1,V2,...")
        if key in grids:
            raise InputError("--grid", pair, f"each key once ({key} is given twice)")
        grids[key] = [parse_value(v.strip()) for v in values.split(",")]
    return grids


def cmd_sweep(args):
    fixed = parse_settings(args.set)
    grids = parse_grid(args.grid)
    cls = load_problem(args.problem)
    names = cls.fields()
    for key in [*fixed, *grids]:
        if key not in names:
            raise InputError(key, (fixed | grids)[key], f"a parameter of {args.problem}: one of {', '.join(names)}")
    if args.cases:
        if grids:
            raise InputError("--cases", args.cases, "either --cases or --grid, not both")
        cases = sweeps.csv_cases(args.cases, fixed, parse_value)
        for key in (cases[0] if cases else {}):
            if key not in names:
                raise InputError("--cases", key, f"columns named after parameters of {args.problem}")
    else:
        cases = sweeps.grid_cases(grids, fixed, paired=args.zip)
    out = ensure_writable(Path(args.out) if args.out else Path("cosserat-out") / f"sweep-{cls.name or 'problem'}")
    executor, close = _executor(args)
    bar = None
    if not (args.quiet or args.json) and sys.stdout.isatty():
        from tqdm import tqdm

        tqdm.monitor_interval = 0  # no monitor thread: local workers are forked
        bar = tqdm(total=len(cases), unit=" case", desc=f"sweep {args.problem}", file=sys.stderr)
    try:
        with OutputLock(out):
            summary = sweeps.sweep(args.problem, cases, out, executor, progress=bar.update if bar else None,
                                   in_flight=1024 if _remote(args) else 4 * args.workers)
            if args.plot:
                records = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
                keys = {sweeps.case_key(args.problem, c) for c in cases}
                figure = sweeps.plot_sweep(out / f"sweep_{args.plot}.png", [r for r in records if r["key"] in keys],
                                           args.plot, list(grids))
                summary["figure"] = str(figure)
    finally:
        if bar is not None:
            bar.close()
        close()
    c = summary["status_counts"]
    failed = sum(c[k] for k in ("2", "3", "4"))
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    elif not args.quiet:
        print(f"{summary['cases']} cases: {summary['ran']} run, {summary['skipped']} already recorded; "
              f"status 0: {c['0']}, 2: {c['2']}, 3: {c['3']}, 4: {c['4']}; {summary['wall_time_s']:.2f} s")
        print(f"wrote {summary['csv']} and {summary['jsonl']}" + (f" and {summary['figure']}" if args.plot else ""))
    if failed and not args.json:
        print(f"cosserat sweep: {failed} of {summary['cases']} cases failed (their messages are in "
              f"{summary['csv']})", file=sys.stderr)
    return sweep_status(c)


def sweep_status(counts) -> int:
    """The exit status of a sweep: 0 when a case succeeded (or there were none); when none did, the
    status most of its cases ended with (2 bad input, 3 solver failure, 4 a flagged state)."""
    if counts["0"] or not any(counts[k] for k in ("2", "3", "4")):
        return 0
    return int(max(("3", "2", "4"), key=lambda k: counts[k]))


def cmd_study(args):
    from .studies import convergence, stability, work_precision  # matplotlib: only for a study

    problem = make_problem(args.problem, parse_settings(args.set))
    out = ensure_writable(Path(args.out) if args.out else Path("cosserat-out") / f"study-{args.kind}-{problem.name}")
    log = (lambda msg: None) if (args.json or args.quiet) else (lambda msg: print(msg, flush=True))
    if (args.workers > 1 or _remote(args)) and args.kind == "work-precision":
        raise InputError("--workers", args.workers, "1 for the work-precision study: its runs are timed, and runs "
                         "that share the machine time each other")
    executor, close = _executor(args)
    try:
        study = {"convergence": convergence, "work-precision": work_precision, "stability": stability}[args.kind]
        summary = study(problem, out, log=log, **({"executor": executor} if executor is not None else {}))
    except OSError as exc:
        raise OutputError(f"cannot write into {out}: {exc.strerror or exc}") from None
    finally:
        close()
    record = jsonable({"study": args.kind, "problem": problem.name, "params": problem.params(), **summary})
    finite_record(record)
    if args.json:
        print(json.dumps(record, allow_nan=False))
    elif not args.quiet:
        print(f"wrote {summary['csv']} and {summary['figure']}")

    return 0


def build_parser():
    p = _Parser(prog="cosserat", description="Non-linear elastic strings with Rubin's Cosserat point.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    lst = sub.add_parser("list", help="problems, elements, materials and integrators")
    lst.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    lst.set_defaults(func=cmd_list)
    desc = sub.add_parser("describe", help="a problem's parameters: type, default, valid values, meaning "
                                           "(also: cosserat run PROBLEM --help)")
    desc.add_argument("problem", help="a registered name or path/to/file.py:ClassName")
    desc.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    desc.set_defaults(func=cmd_describe)
    run = sub.add_parser("run", help="solve one problem (cosserat run PROBLEM --help lists its parameters)")
    run.add_argument("problem", help="a registered name or path/to/file.py:ClassName")
    run.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a parameter (repeatable)")
    run.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    run.add_argument("--out", help="directory for the JSON record, VTU files and plots; files are written only "
                                   "with --out, --vtu or --plot (these two write into cosserat-out unless --out "
                                   "says otherwise)")
    run.add_argument("--vtu", action="store_true",
                     help=f"write a ParaView time series (OUT/PROBLEM.pvd): about {VTU_FRAMES} frames a dynamic "
                          "run (every record_every-th step if that is rarer), the first and last always")
    run.add_argument("--vtu-interval", type=float, metavar="DT",
                     help="with --vtu: write every record_every-th step, and whenever DT of time has passed")
    run.add_argument("--xdmf", action="store_true",
                     help="write the time series as one XDMF + HDF5 pair (OUT/PROBLEM.xdmf, .h5; needs h5py), "
                          "the frames chosen as for --vtu")
    run.add_argument("--save-state", metavar="FILE",
                     help="save the final state (positions, velocities, accelerations, time, parameters) as .npz")
    run.add_argument("--restart", metavar="FILE",
                     help="continue a dynamic run from a state saved by --save-state, to this run's t_end")
    run.add_argument("--plot", action="store_true", help="write PNG figures of the run")
    run.add_argument("--export", metavar="FILE", help="also write the problem in its domain's own format (a mooring "
                     "network: a MoorDyn v2 input file)")
    run.add_argument("--workers", type=int, default=1, help="with --set tol=...: local workers for its independent "
                                                            "solves (default 1)")
    run.add_argument("--scheduler", metavar="ADDRESS", help="with --set tol=...: run its independent solves on a "
                                                            "Dask cluster")
    run.add_argument("--quiet", action="store_true", help="print nothing")
    run.set_defaults(func=cmd_run)
    view = sub.add_parser("view", help="a ready ParaView view of a written series: DIR/view.py (pvpython), "
                                       "rendered to DIR/view.png where pvpython is installed")
    view.add_argument("directory", help="the --out folder of a run written with --vtu or --xdmf")
    view.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    view.set_defaults(func=cmd_view)
    paper = sub.add_parser("paper", help="reproduce the paper: Table 1, Figs 3-5, ring dynamics")
    paper.add_argument("--out", default="cosserat-out/paper", help="output directory (default %(default)s)")
    paper.add_argument("--quiet", action="store_true")
    paper.add_argument("--json", action="store_true", help="print one JSON object (the headline figures and the "
                                                           "files written) and nothing else")
    paper.set_defaults(func=cmd_paper)
    study = sub.add_parser("study", help="studies over N, dt, alpha and integrators against exact solutions")
    study.add_argument("kind", choices=["convergence", "work-precision", "stability"], help="which study")
    study.add_argument("problem", help="a registered name or path/to/file.py:ClassName")
    study.add_argument("--set", action="append", metavar="KEY=VALUE", help="base parameters (repeatable)")
    study.add_argument("--out", help="output directory (default cosserat-out/study-KIND-PROBLEM)")
    study.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    study.add_argument("--workers", type=int, default=1, help="local worker processes for the independent runs "
                                                              "(convergence, stability; default 1)")
    study.add_argument("--scheduler", metavar="ADDRESS", help="run the independent runs on a Dask cluster")
    study.add_argument("--quiet", action="store_true")
    study.set_defaults(func=cmd_study)
    sw = sub.add_parser("sweep", help="many cases of a problem: a grid, paired lists or a CSV; resumable")
    sw.add_argument("problem", help="a registered name or path/to/file.py:ClassName")
    sw.add_argument("--grid", action="append", metavar="KEY=V1,V2,...",
                    help="values of one parameter (repeatable: the Cartesian product)")
    sw.add_argument("--zip", action="store_true", help="pair the grids in order instead of crossing them")
    sw.add_argument("--cases", metavar="FILE.csv", help="one case per row, columns named after the parameters")
    sw.add_argument("--set", action="append", metavar="KEY=VALUE", help="a fixed parameter (repeatable)")
    sw.add_argument("--out", help="directory for results.csv and results.jsonl (default cosserat-out/sweep-PROBLEM); "
                                  "a rerun into it skips the cases it holds")
    sw.add_argument("--workers", type=int, default=1, help="local worker processes (default 1: serial)")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="run on a Dask cluster (or set DASK_SCHEDULER_ADDRESS); needs the [dask] extra")
    sw.add_argument("--plot", metavar="KEY", help="draw this scalar result against the first grid key, a curve per "
                                                  "value of the second")
    sw.add_argument("--json", action="store_true", help="print one JSON object (the summary) and nothing else")
    sw.add_argument("--quiet", action="store_true")
    sw.set_defaults(func=cmd_sweep)
    bench = sub.add_parser("bench", help="performance benchmarks, as ratios against baselines of the same run")
    bench.add_argument("--json", action="store_true", help="print one JSON object and nothing else")
    bench.add_argument("--repeats", type=int, default=5, help="repeats per case (the median is kept)")
    bench.add_argument("--max-exponent", type=int, default=6, choices=range(2, 8), metavar="K",
                       help="largest chain is 10^K points (default 6)")
    bench.add_argument("--case", action="append", metavar="NAME",
                       help="run only this case (repeatable; a family such as newton-chain, or a full name)")
    bench.add_argument("--quiet", action="store_true")
    bench.set_defaults(func=cmd_bench)
    return p


def _problem_help(argv) -> bool:
    return (len(argv) >= 3 and argv[0] == "run" and not argv[1].startswith("-")
            and any(a in ("-h", "--help") for a in argv[2:]))


def _origin(exc) -> str:
    """``file:line`` of the innermost frame that raised ``exc`` (where a user's code failed)."""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    return f"{Path(tb.tb_frame.f_code.co_filename).name}:{tb.tb_lineno}" if tb is not None else "?"


def main(argv=None) -> int:
    args = None
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if _problem_help(argv):  # cosserat run PROBLEM --help: the problem's parameters
            return cmd_describe(argparse.Namespace(problem=argv[1], json=False))
        args = build_parser().parse_args(argv)
        return args.func(args)
    except InputError as exc:
        if args is None:  # the command line itself could not be parsed: --json still gets its object
            args = argparse.Namespace(json="--json" in argv)
            if exc.param == "arguments":  # name the arguments given, also when main() is called from Python
                exc = InputError("arguments", " ".join(argv), exc.expected)
        return _fail(args, 2, f"error: {exc}", exc, parameter=exc.param)
    except SolverError as exc:
        return _fail(args, 3, f"solver failed: {exc}", exc)
    except OutputError as exc:
        return _fail(args, 3, f"output failed: {exc}", exc)
    except (ArithmeticError, ValueError, RuntimeError) as exc:  # raised inside a computation (a user law or solve)
        return _fail(args, 3, f"solver failed: {type(exc).__name__}: {exc} (raised at {_origin(exc)})", exc)
    except KeyboardInterrupt:
        return _fail(args, 130, "interrupted", None)


def _fail(args, status: int, line: str, exc, parameter=None) -> int:
    """The one line on stderr; under ``--json`` also one object ``{"error": {...}}`` on stdout
    (unless the answer is already there: a file that failed after it), so that a script
    reading stdout always gets one JSON object."""
    print(f"cosserat: {line}", file=sys.stderr)
    if getattr(args, "json", False) and not getattr(args, "printed", False):  # one object on stdout, always
        error = {"status": status, "message": str(exc) if exc is not None else line, "parameter": parameter}
        print(json.dumps({"error": error}, allow_nan=False), flush=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
