"""The problem contract and its capabilities.

A problem is a frozen attrs record of physical parameters with defaults. ``build()``
returns a :class:`~cosserat_strings.framework.core.model.Model`; ``solve()`` runs the
right solver on it; ``summary()`` reduces a result to plain numbers and lists;
``exact()`` returns the exact solution where one is known and ``errors()`` compares.
Variants are made with :meth:`Problem.with_settings`. Subclasses with a ``name``
register themselves (entry points make them visible to the command line).

What a problem can take part in is declared by mixing in capabilities; the
tolerance solver, the studies, the command line and the bench ask a problem only
through them, and :func:`require` refuses a problem that lacks one, naming what is
missing:

- :class:`Refinable`: a size parameter (``n_points``) to refine, the quantities of
  interest that ``tol=`` controls, their nominal order, and an optional accuracy knob
  (director inertia ``alpha`` for strings) with the values ``tol=`` may choose from;
- :class:`Dynamic`: integrated in time: ``integrator``, ``dt``, ``t_end``,
  ``record_every`` and ``force`` fields; the step actually used and the record times;
- :class:`Graded`: a graded mesh family and a refinement indicator (``graded=True``);
- :class:`Studyable`: the error keys, methods and refinements of the convergence,
  work-precision and stability studies, and a large-amplitude variant.
"""
from __future__ import annotations

import inspect
import math
from typing import ClassVar

import attrs
import numpy as np

from . import registry
from ..core.errors import InputError
from ..services.results import StaticResult
from ..solvers.base import TimeIntegrator


@attrs.frozen
class Problem:
    """Base class of problem definitions."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("name"):
            registry.problems.register(cls.name, cls)

    @classmethod
    def contract_gaps(cls) -> list[str]:
        """What this class lacks of the problem contract, each item saying what to add (empty
        where it is whole): a ``name``, ``build()``, ``solve(model=None, callbacks=())`` and
        ``summary(result)``. The command line checks it when it loads a class."""
        gaps = []
        if not cls.name:
            gaps.append("a class attribute name = 'my-problem' (the name of its runs and output files)")
        for method, what in (("build", "build(self) returning the Model"),
                             ("solve", "solve(self, model=None, callbacks=()) returning a result"),
                             ("summary", "summary(self, result) returning a dict of numbers")):
            if getattr(cls, method, None) is getattr(Problem, method, None):
                gaps.append(f"a method {what}")
        if callable(getattr(cls, "solve", None)):
            try:
                inspect.signature(cls.solve).bind(None, None, callbacks=())
            except TypeError:
                gaps.append(f"solve(self, model=None, callbacks=()) instead of solve{inspect.signature(cls.solve)}")
        return gaps

    # -- to be provided by subclasses ------------------------------------------------
    def build(self):
        """The :class:`~cosserat_strings.framework.core.model.Model` of this problem."""
        raise NotImplementedError

    # ``solve(model=None, callbacks=())``: solve (building the model unless one is given) and
    # return a result record. Each problem defines it, or takes the one dynamic template
    # (:class:`~cosserat_strings.framework.meta.settings.TimeDependent`); the base declares
    # none, so that the template is found wherever it stands among a problem's bases.

    def exact(self) -> dict | None:
        """The exact solution as a dict of the same keys as :meth:`summary`, or None."""
        return None

    def reduced(self) -> dict | None:
        """A reduced model's answer (e.g. a symmetry-reduced ODE), or None."""
        return None

    def references(self, result):
        """``(exact, reduced)`` to compare ``result`` with (default: ``exact()``, ``reduced()``)."""
        return self.exact(), self.reduced()

    def summary(self, result) -> dict:
        """The quantities of interest of a result, as plain numbers and lists."""
        raise NotImplementedError

    def errors(self, summary: dict, exact: dict | None, reduced: dict | None) -> dict:
        """Named errors of a summary against the exact (and reduced) answers; empty if none."""
        return {}

    def export(self, path):
        """Write this problem in a format of its domain's own tools to ``path`` (``cosserat run
        --export FILE``); the path written. Default: refused, there is none."""
        raise InputError("--export", str(path), f"a problem with a format of its own to write ({self.name} has none)")

    def output_files(self, result, folder) -> list:
        """Files in formats of the problem's own domain that a run with ``--out`` writes into
        ``folder`` (a mooring network's MoorDyn ``.out``): the paths written. Default: none."""
        return []

    def planar_variant(self, model=None):
        """``(problem, model, note)``: a cheaper equivalent of this problem where the scene
        allows one (a 3-D scene that lies in a plane, solved in 2-D), else ``(self, model, None)``."""
        return self, model, None

    #: What each parameter means, with its unit, by field name: merged along the class
    #: hierarchy, so a field redeclared with another default keeps its meaning. The type,
    #: default and valid range of :meth:`parameters` come from the attrs fields themselves.
    meanings: ClassVar[dict[str, str]] = {}

    #: The unit of each result key of :meth:`summary`, merged along the
    #: class hierarchy like :attr:`meanings`: ``"m"``, ``"N"``, ``"s"`` for a problem in SI units;
    #: a problem in any consistent units names the dimension (``"length"``, ``"force"``,
    #: ``"time"``, ``"force*length"`` for an energy); ``"1"`` where the quantity has none.
    units: ClassVar[dict[str, str]] = {}

    # -- generic --------------------------------------------------------------------------
    @classmethod
    def all_units(cls) -> dict:
        """Every declared result unit, the class's own over its bases'."""
        out = {}
        for klass in reversed(cls.__mro__):
            out.update(klass.__dict__.get("units", {}))
        return out

    @classmethod
    def unit_of(cls, key: str) -> str:
        """The unit of result key ``key`` (:attr:`units`), or ``"not given"``."""
        for klass in cls.__mro__:
            if key in klass.__dict__.get("units", {}):
                return klass.__dict__["units"][key]
        return "not given"

    @classmethod
    def fields(cls) -> list[str]:
        """The parameter names: the physics first, then the run settings (fields so marked)."""
        return [f.name for f in _ordered(cls)]

    @classmethod
    def parameters(cls) -> list[dict]:
        """Every parameter: ``name``, ``type``, ``default``, ``valid`` (from the field's
        validator) and ``meaning`` (from :attr:`meanings`), in declaration order."""
        meanings = {}
        for klass in reversed(cls.__mro__):
            meanings.update(klass.__dict__.get("meanings", {}))
        out = []
        for f in _ordered(cls):
            default = f.default.factory() if isinstance(f.default, attrs.Factory) else f.default
            out.append({"name": f.name, "type": f.type if isinstance(f.type, str) else getattr(f.type, "__name__", ""),
                        "default": default if isinstance(default, (int, float, str, bool, type(None))) else repr(default),
                        "valid": _accepted(f), "meaning": meanings.get(f.name, "")})
        return out

    def params(self) -> dict:
        out = {}
        for name, v in attrs.asdict(self, recurse=False).items():
            out[name] = v if isinstance(v, (int, float, str, bool, type(None))) else repr(v)
        return out

    def with_settings(self, **settings):
        """A copy with some fields changed; unknown keys and bad values raise :class:`InputError`."""
        names = self.fields()
        for key in settings:
            if key not in names:
                raise InputError(key, settings[key], f"a parameter of {self.name}: one of {', '.join(names)}")
        return attrs.evolve(self, **settings)

    def solver_summary(self, result) -> dict:
        c = result.counters
        out = {"wall_time_s": float(result.wall_time_s), "newton_iterations": int(c.newton_iterations)}
        out.update({k: int(v) for k, v in c.asdict().items() if k != "newton_iterations"})
        if isinstance(result, StaticResult):
            out["strategy"] = result.strategy
            out["flags"] = list(result.flags)
        return out


def _ordered(cls) -> list:
    """``cls``'s attrs fields, the physics first (a field's metadata ``rank``, default 0, orders
    groups of them, such as a scene's environment after its own), then how it is run (fields
    marked as run settings)."""
    return sorted(attrs.fields(cls), key=lambda f: (bool(f.metadata.get("run_setting")), f.metadata.get("rank", 0)))


def _accepted(field) -> str:
    """What a field's validator accepts, in words: its ``expected`` text, or the text of the
    error it raises for a value nothing accepts."""
    v = field.validator
    if v is None:
        return "any value"
    if hasattr(v, "expected"):
        return v.expected
    inner = getattr(v, "validator", None)  # attrs.validators.optional
    if inner is not None and hasattr(inner, "expected"):
        return f"{inner.expected}, or None (the problem's default)"
    try:
        v(None, field, object())
    except InputError as exc:
        return exc.expected
    except Exception:  # noqa: BLE001 - a validator that cannot say
        pass
    return "see the problem's documentation"


class Capability:
    """Base of the capability mixins (see the module docstring)."""

    #: Fields a problem with this capability must have.
    required_fields: ClassVar[tuple[str, ...]] = ()


def relative_difference(a, b) -> float:
    """``max |a - b| / max |b|`` (a scalar or a history)."""
    return float(np.max(np.abs(np.asarray(a) - b)) / max(float(np.max(np.abs(b))), 1e-300))


class Refinable(Capability):
    """Discretised by a size parameter that can be refined (``tol=``, the studies).

    Class attributes: ``quantities`` (keys of ``summary()`` that ``tol=`` controls),
    ``knob`` (the name of an accuracy knob field such as ``alpha``, or None) and
    ``knob_values`` (the values ``tol=`` may choose from when the user leaves it open).
    """

    required_fields = ("n_points",)
    quantities: ClassVar[tuple[str, ...]] = ()
    knob: ClassVar[str | None] = None
    knob_values: ClassVar[tuple[float, ...]] = ()

    def size(self) -> int:
        """The size parameter (number of Cosserat points)."""
        return self.n_points

    def refined(self, size: int):
        """This problem at another size."""
        return self.with_settings(n_points=size)

    def nominal_order(self) -> float:
        """The order in N that the theory predicts for the quantities of interest."""
        return 2.0

    def difference(self, a, b) -> float:
        """The relative difference of a quantity between two refinements, in the measure the
        problem's ``errors()`` uses (so that an estimate and a true error compare): by default
        :func:`relative_difference`."""
        return relative_difference(a, b)

    def knob_value(self):
        """The current value of the accuracy knob, or None."""
        return None if self.knob is None else self.params()[self.knob]

    def with_knob(self, value):
        return self.with_settings(**{self.knob: value})


def runs_in_time(problem) -> bool:
    """Whether ``problem`` is integrated in time, as its settings stand."""
    return isinstance(problem, Dynamic) and problem.in_time()


class Dynamic(Capability):
    """Integrated in time by a registered integrator."""

    required_fields = ("integrator", "dt", "t_end", "record_every", "force")
    #: What a ``--restart`` may change of the saved run's parameters: how far and how often.
    RESTART_FREE: ClassVar[frozenset] = frozenset({"t_end", "dt", "record_every", "force"})

    def in_time(self) -> bool:
        """Whether this instance runs in time (a problem with a static and a dynamic analysis
        says which its settings choose)."""
        return True

    def time_step(self, model=None) -> float | None:
        """The step to run with (``dt``; None lets an explicit integrator choose its own)."""
        return self.dt

    def with_step(self, dt: float, records: int | None = None):
        """This problem at step ``dt``, recording about ``records`` states (every step if None)."""
        every = 1 if records is None else max(1, round((self.t_end / records) / dt))
        return self.with_settings(dt=dt, record_every=every)

    def restarted(self, state, model=None):
        """``(problem, model)`` that continue a run from a saved state (``--restart``): the model
        started from the state's positions, velocities and accelerations, with the integrator's
        memory (so the steps are those the run would have taken), run for the time left to ``t_end``;
        the caller adds ``state.t`` to the times. Exact for autonomous models (fixed supports,
        loads constant in time), the only ones it accepts: there a shift of time changes nothing."""
        from ..core.constraints import Fixed

        model = self.build() if model is None else model
        if state.problem != self.name:
            raise InputError("--restart", state.problem, f"a state saved by {self.name}")
        if state.x.shape != model.X.shape:
            raise InputError("--restart", f"a state of shape {state.x.shape}",
                             f"a state of this discretisation, shape {model.X.shape} (the same n_points and dim)")
        if any(not isinstance(c, Fixed) for c in model.constraints) or any(not ld.constant_force for ld in model.loads):
            raise InputError("--restart", self.name, "a problem whose supports are fixed and whose loads are constant "
                             "in time (a prescribed motion or a time-dependent load cannot be shifted in time)")
        if not state.t < self.t_end:
            raise InputError("t_end", self.t_end, f"a time after the saved state's t = {state.t:.6g}")
        mine = jsonable(self.params())
        for key, saved in state.params.items():  # the physics is the saved run's; only its span may change
            if key in self.RESTART_FREE or key not in mine or mine[key] == saved:
                continue
            raise InputError(key, mine[key], f"{saved!r}, as in the run whose state is restarted (a restart "
                             f"continues that run: only {', '.join(sorted(self.RESTART_FREE))} may differ)")
        dt = self.dt if self.dt is not None else state.params.get("dt") or self.time_step(model)
        rest = self.with_settings(t_end=self.t_end - state.t, dt=dt)  # the saved run's step
        return rest, model.with_state(x0=state.x, v0=state.v, a0=state.acc, resume=getattr(state, "memory", None))

    def record_times(self, model=None) -> np.ndarray:
        """The times a fixed-step run records: step k ends at ``min(k dt, t_end)``."""
        dt = self.time_step(model)
        n = math.ceil(self.t_end / dt - 1e-9)
        k = np.arange(n + 1)
        keep = (k % self.record_every == 0) | (k == n)
        return np.minimum(k[keep] * dt, self.t_end)


class Graded(Capability):
    """A mesh family graded by one parameter, and a refinement indicator (``graded=True``)."""

    required_fields = ("grading",)

    def indicator(self, result) -> np.ndarray:
        """Per element: where refinement pays (large where the solution is steep)."""
        raise NotImplementedError

    def with_grading(self, grading: float):
        return self.with_settings(grading=grading)


class Studyable(Capability):
    """Takes part in the convergence, work-precision and stability studies.

    ``study_errors`` are the keys of ``errors()`` to chart (they need ``exact()``).
    """

    study_errors: ClassVar[tuple[str, ...]] = ()

    def study_methods(self) -> dict:
        """Label -> settings of the methods to compare (default: the accuracy knob's values)."""
        if isinstance(self, Refinable) and self.knob is not None and self.knob_values:
            return {f"{self.knob}={v:g}": {self.knob: v} for v in self.knob_values}
        return {"default": {}}

    def study_refinements(self) -> list:
        """The settings each method is run at, coarse to fine."""
        return [{"n_points": n} for n in (2, 4, 8, 16, 32, 64)]

    def stability_variants(self) -> dict:
        """Label -> settings at which the stability study maps the largest stable step."""
        return self.study_methods()

    def large_amplitude(self, level: float):
        """A large-amplitude variant for the energy-drift study (``level`` 2, 3, ...), or None."""
        return None


def require(problem, capability: type, purpose: str) -> None:
    """Refuse (status 2) a problem that lacks ``capability`` or one of its required fields."""
    if not isinstance(problem, capability):
        raise InputError("problem", problem.name or type(problem).__name__,
                         f"a {capability.__name__.lower()} problem for {purpose} (it declares no {capability.__name__} "
                         f"capability; see docs/own-problems.md)")
    missing = [f for f in capability.required_fields if f not in problem.fields()]
    if missing:
        raise InputError("problem", problem.name or type(problem).__name__,
                         f"the {capability.__name__} fields {', '.join(missing)} for {purpose}")


def redefined(base: type, name: str, default):
    """An attrs field that overrides the default of ``base``'s field ``name`` and keeps its
    validator (a subclass that writes ``dim: int = 2`` would silently drop it)."""
    field = attrs.fields_dict(base)[name]
    return attrs.field(default=default, validator=field.validator, metadata=dict(field.metadata))


def jsonable(value):
    """Convert numpy scalars and arrays (recursively) to plain Python for JSON."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


#: Memory a Cosserat point takes in a solve: set-up plus one Newton iteration of a 3-D chain,
#: measured at 1.14 GiB for 10^6 points (``cosserat bench``), with some room.
BYTES_PER_POINT = 1500


def memory_estimate(problem) -> int:
    """Bytes a run of ``problem`` needs, roughly: its points, and for a dynamic run with a
    fixed step the recorded states (positions, velocities, accelerations)."""
    params = problem.params()
    n = int(params.get("n_points") or 0)
    need = BYTES_PER_POINT * n
    dt = params.get("dt") if runs_in_time(problem) else None
    if dt:
        per_record = (n + 1) * int(params.get("dim", 3)) * 3 * 8
        records = math.ceil(problem.t_end / dt) // max(1, int(problem.record_every)) + 2
        # a long run thins its records to stay within the recorder's bound (max_records)
        records = min(records, max(2, min(TimeIntegrator.MAX_RECORDS, TimeIntegrator.RECORD_BYTES // per_record)) + 2)
        need += records * per_record * 2  # the recorder and the result
    return need


def available_memory() -> int | None:
    """Bytes of memory available now (Linux ``MemAvailable``, else free pages), or None."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        import os

        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(problem, available: int | None = None) -> None:
    """Refuse (:class:`InputError`) a problem whose run would not fit in memory, before it starts."""
    available = available_memory() if available is None else available
    need = memory_estimate(problem)
    if available and need > 0.8 * available:
        n = problem.params().get("n_points")
        raise InputError("n_points", n, f"a run that fits in memory: this one needs about {need / 2**30:.3g} GiB "
                         f"and {available / 2**30:.3g} GiB is available (about {BYTES_PER_POINT} bytes a point, "
                         "plus the recorded states: fewer points, or a larger record_every)")
