"""Running one case: a problem found by name or file, made from settings, solved, and its JSON
record of DESIGN.md assembled. The command line, the sweeps, the tolerance search and the
studies all run cases through here.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import attrs

from . import registry
from ..core.errors import InputError, SolverError
from ..services.results import Trajectory
from .problem import Problem, check_memory, jsonable


def load_problem(spec: str):
    """A problem class from a registered name or ``path/to/file.py:ClassName``."""
    if ":" in spec and spec.split(":", 1)[0].endswith(".py"):
        import importlib.util

        path, cls_name = spec.split(":", 1)
        file = Path(path)
        if not file.is_file():
            raise InputError("problem", spec, "an existing file path/to/file.py:ClassName")
        module_spec = importlib.util.spec_from_file_location(file.stem, file)
        module = importlib.util.module_from_spec(module_spec)
        folder = str(file.resolve().parent)
        if folder not in sys.path:  # its neighbours import as they do under `python file.py`
            sys.path.insert(0, folder)
        try:
            module_spec.loader.exec_module(module)
        except Exception as exc:  # noqa: BLE001 - user code: report, don't crash
            raise InputError("problem", spec, f"a file that imports cleanly ({type(exc).__name__}: {exc})") from None
        cls = getattr(module, cls_name, None)
        if not (isinstance(cls, type) and issubclass(cls, Problem)):
            raise InputError("problem", spec, f"a Problem subclass named {cls_name} in {path}")
        gaps = cls.contract_gaps()
        if gaps:
            raise InputError("problem", spec, f"a whole problem class: {cls_name} lacks " + "; ".join(gaps))
        return cls
    return registry.problems.get(spec)


def make_problem(spec: str, settings: dict):
    cls = load_problem(spec)
    names = cls.fields()
    for key, value in settings.items():
        if key not in names:
            raise InputError(key, value, f"a parameter of {spec}: one of {', '.join(names)}")
    try:
        problem = cls(**settings)
    except InputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputError("--set", settings, str(exc)) from None
    check_memory(problem)
    return problem


def finite_record(obj, where="result"):
    if isinstance(obj, float) and not math.isfinite(obj):
        raise SolverError(f"non-finite value in {where}")
    if isinstance(obj, dict):
        for k, v in obj.items():
            finite_record(v, f"{where}.{k}")
    elif isinstance(obj, list):
        for v in obj:
            finite_record(v, where)


def units_of(problem, record) -> dict:
    """``{key: unit}`` of every key of the record's ``result`` (the problem's
    :attr:`~cosserat_strings.framework.meta.problem.Problem.units`)."""
    return {k: problem.unit_of(k) for k in record["result"]}


def run_problem(problem, callbacks=(), model=None, t0: float = 0.0):
    """Solve and assemble the JSON record of DESIGN.md; returns ``(record, result)``. A run
    that continues another (``--restart``) starts at ``t0``: its times are shifted by it."""
    result = problem.solve(model, callbacks=callbacks)
    if t0 and isinstance(result, Trajectory):
        result = attrs.evolve(result, t=result.t + t0)
        problem = problem.with_settings(t_end=problem.t_end + t0)
    summary = jsonable(problem.summary(result))
    notes = []
    try:
        start = attrs.fields_dict(type(problem)).get("start")
        if start is not None and problem.params()["start"] != start.default:
            raise ValueError(f"the references are those of the problem's own start (start={start.default}), not of "
                             f"start={problem.params()['start']}")
        exact, reduced = (jsonable(r) for r in problem.references(result))
    except (SolverError, ArithmeticError, RuntimeError, ValueError) as exc:
        # the answer stands; only the check against the reference is lost
        exact = reduced = None
        notes.append(f"no reference to compare with: {exc}")
    record = {
        "problem": problem.name,
        "params": jsonable(problem.params()),
        "result": summary,
        "exact": exact,
        "reduced": reduced,
        "error": jsonable(problem.errors(summary, exact, reduced)) if exact is not None or reduced is not None
        else {},
        "solver": jsonable(problem.solver_summary(result)),
        "notes": notes,
    }
    record["units"] = units_of(problem, record)
    if isinstance(result, Trajectory):  # the step actually used: the record reruns as it ran
        record["params"]["dt"] = float(result.dt)
    if t0:
        record["solver"]["restarted_at"] = float(t0)
    if isinstance(result, Trajectory) and result.accepted_dt is not None:
        record["solver"]["accepted_dt"] = jsonable(result.accepted_dt)
        record["solver"]["rejected_steps"] = [{"t": t, "dt": dt, "reason": why} for t, dt, why in result.rejected]
    finite_record(record)
    return record, result
