"""Contracts: every registered integrator passes one test; a plug-in integrator and a plug-in
problem, both defined here, take part in `cosserat run`, `tol=` and `cosserat study`."""
import json
import math
import subprocess
import sys
from pathlib import Path

import attrs
import numpy as np
import pytest

from cosserat_strings.elements import CosseratString
from cosserat_strings.framework import (Fixed, Model, NewtonOptions, TimeIntegrator, chain_connectivity,
                                        create_integrator, registry)
from cosserat_strings.framework.core.errors import InputError, SolverError
from cosserat_strings.framework.core.validation import attrs_validator, boolean, integer, positive, real
from cosserat_strings.framework.meta import Dynamic, Problem, Refinable, Studyable
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.solvers import critical_time_step
from cosserat_strings.problems import RotatingCircle


class SymplecticEuler(TimeIntegrator):
    """A plug-in integrator written against the contract alone: v1 = v + dt M^-1 F(x), x1 = x + dt v1."""

    name = "test-symplectic-euler"
    description = "symplectic Euler (a plug-in defined in the test suite)"
    order = 1
    explicit = True

    def _step_impl(self):
        m = self.model
        t1 = self.next_time()
        dt = t1 - self.t
        xp, vp, ap = m.prescribed(t1)
        v1 = m.free_part(self.v) + dt * m.free_part(self.acc)
        self.x = m.expand(m.free_part(self.x) + dt * v1, xp)
        self.v = m.expand(v1, vp)
        self.acc = m.expand(self.acceleration(self.x, t1, ap), ap)
        self.t = t1
        self.check_energy()


@attrs.frozen
class AxialString(Problem, Refinable, Dynamic, Studyable):
    """A pre-stretched Hookean string between fixed supports in its first axial mode.

    With the linear law the axial motion is exactly linear, so the continuum answer at
    mid-span is ``u = A cos(omega t)``, ``omega = (pi / L0) sqrt(P / rho0)``.
    """

    name = "test-axial-string"
    n_points: int = attrs.field(default=8, validator=attrs_validator(integer, low=2))
    alpha: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    integrator: str = "average-acceleration"
    dt: float | None = 0.01
    t_end: float = attrs.field(default=0.5, validator=attrs_validator(positive))
    record_every: int = attrs.field(default=5, validator=attrs_validator(integer, low=1))
    force: bool = attrs.field(default=False, validator=attrs_validator(boolean))

    quantities = ("midpoint",)
    knob = "alpha"
    knob_values = (1.0, 2.0)
    study_errors = ("midpoint",)
    amplitude = 1e-3

    def build(self):
        n = self.n_points
        X = np.zeros((n + 1, 2))
        X[:, 0] = np.linspace(0.0, 1.1, n + 1)  # natural length 1, stretched 10 %
        x0 = X.copy()
        x0[:, 0] += self.amplitude * np.sin(np.pi * np.linspace(0.0, 1.0, n + 1))
        string = CosseratString(chain_connectivity(n + 1), P=1.0, rho0=1.0, alpha=self.alpha, material="linear",
                                D=1.0 / n)
        return Model(X, [string], constraints=[Fixed([0, -1])], x0=x0, xi=np.linspace(0.0, 1.0, n + 1))

    def solve(self, model=None, callbacks=()):
        model = self.build() if model is None else model
        return create_integrator(model, self.integrator, dt=self.time_step(model), t_end=self.t_end,
                                 record_every=self.record_every, force=self.force).solve(callbacks)

    def summary(self, result):
        mid = self.n_points // 2
        return {"t": result.t.tolist(), "midpoint": (result.x[:, mid, 0] - result.model.X[mid, 0]).tolist()}

    def references(self, result):
        return {"midpoint": (self.amplitude * np.cos(np.pi * result.t)).tolist()}, None

    def errors(self, summary, exact, reduced=None):
        u, ref = np.asarray(summary["midpoint"]), np.asarray(exact["midpoint"])
        return {"midpoint": float(np.max(np.abs(u - ref)) / self.amplitude)}

    def study_refinements(self):
        return [{"n_points": n, "dt": 0.01} for n in (4, 8, 16)]

    def stability_variants(self):
        return {"alpha=1": {"alpha": 1.0}}


INTEGRATORS = registry.integrators.names()


def ring(alpha=1.0, **kw):
    return RotatingCircle(n_points=6, alpha=alpha, stretch0=1.3, spin0=1.0, **kw)


def test_builtins_and_the_plug_in_are_registered():
    assert {"average-acceleration", "linear-acceleration", "central-difference", "hht-alpha", "energy-momentum",
            "test-symplectic-euler"} <= set(INTEGRATORS)


@pytest.mark.parametrize("name", INTEGRATORS)
def test_integrator_contract(name):
    """Start, step, land exactly on t_end, count, check options, report failures, and keep
    energy and angular momentum within the integrator's known order on a conservative ring."""
    cls = registry.integrators.get(name)
    model = ring().build()
    dt = 0.3 * critical_time_step(model) if cls.explicit else 4e-3
    t_end = 0.1003  # not a multiple of dt: the last step is shortened
    solver = cls.create(model, dt=dt, t_end=t_end, record_every=3)
    assert solver.status == "ready"
    traj = solver.solve()
    assert solver.status == "finished"
    assert traj.t[0] == 0.0 and traj.t[-1] == t_end and np.all(np.diff(traj.t) > 0)
    again = solver.solve()  # a second solve starts afresh: nothing of the first carries over
    assert np.array_equal(again.t, traj.t) and np.array_equal(again.x, traj.x) and np.array_equal(again.v, traj.v)
    c = traj.counters
    assert c.n_steps == math.ceil(t_end / dt - 1e-9) and c.n_fev >= c.n_steps
    if not cls.explicit:
        assert c.newton_iterations >= c.n_steps and c.n_solve >= c.newton_iterations and c.n_factor >= 1
    # the option check names the valid options
    with pytest.raises(InputError, match="one of .*dt"):
        cls.create(model, dt=dt, t_end=t_end, no_such_option=1)
    # failure reporting: a step that cannot succeed is located in time and step
    failing = (dict(dt=4.0 * critical_time_step(model), force=True, t_end=50.0) if cls.explicit
               else dict(dt=0.3, t_end=3.0, newton=NewtonOptions(max_iter=1)))
    broken = cls.create(ring().build(), **failing)
    with pytest.raises(SolverError) as info:
        broken.solve()
    assert info.value.time is not None and info.value.step is not None and broken.status == "failed"
    # accuracy, energy and angular momentum at two steps against the reduced ODE (35a)
    errors, energy, momentum = [], [], []
    for h in (dt, dt / 2):
        p = ring(t_end=0.4, dt=h, integrator=name, record_every=1)
        run = cls.create(p.build(), dt=h, t_end=0.4)
        out = run.solve()
        a = np.asarray(p.summary(out)["stretch"])
        ref = np.asarray(p.reduced(t=out.t)["stretch"])
        errors.append(np.max(np.abs(a - ref) / ref))
        E, L = out.total_energy, out.angular_momentum[:, 2]
        energy.append(np.max(np.abs(E - E[0])) / E[0])
        momentum.append(np.max(np.abs(L - L[0])) / abs(L[0]))
    assert math.log2(errors[0] / errors[1]) == pytest.approx(cls.order, abs=0.25)
    if cls.conserves_energy:
        assert max(energy) < 1e-10 and max(momentum) < 1e-10
    else:
        assert energy[1] < energy[0] and max(energy) < 0.1
        assert max(momentum) < 0.1


def test_plug_in_integrator_runs_from_the_command_line(capsys):
    dt = 0.5 * critical_time_step(RotatingCircle(n_points=8, alpha=2.0).build())
    assert main(["run", "rotating-circle", "--set", "integrator=test-symplectic-euler", "--set", "alpha=2",
                 "--set", f"dt={dt}", "--set", "t_end=0.5", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["params"]["integrator"] == "test-symplectic-euler"
    assert rec["error"]["stretch_vs_reduced"] < 0.1  # first order at this step
    assert main(["run", "rotating-circle", "--set", "integrator=test-symplectic-euler", "--set", "dt=0.5"]) == 2
    assert "dt_crit" in capsys.readouterr().err


def test_plug_in_problem_runs_meets_a_tolerance_and_is_studied(capsys, tmp_path):
    assert main(["run", "test-axial-string", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["error"]["midpoint"] < 2e-2
    assert main(["run", "test-axial-string", "--set", "integrator=test-symplectic-euler", "--set", "dt=0.002",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["error"]["midpoint"] < 5e-2
    # tol=: the estimate (never the exact answer) chooses N, dt and alpha; checked here against exact
    assert main(["run", "test-axial-string", "--set", "tol=2e-3", "--json"]) == 0
    t = json.loads(capsys.readouterr().out)["tolerance"]
    assert t["true_error"]["midpoint"] <= 2e-3 and t["alpha_used"] in (1.0, 2.0) and t["dt_used"] < 0.01
    # the studies: convergence at order 2 in N for alpha = 1, and the stability map over every integrator
    assert main(["study", "convergence", "test-axial-string", "--set", "dt=0.001", "--set", "integrator=energy-momentum",
                 "--out", str(tmp_path / "c"), "--json"]) == 0
    orders = json.loads(capsys.readouterr().out)["observed_orders"]
    assert orders["alpha=1: midpoint"] == pytest.approx(2.0, abs=0.3)
    assert main(["study", "stability", "test-axial-string", "--out", str(tmp_path / "s"), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["stability_map"]
    ratio = {r["integrator"]: r["ratio"] for r in rows}
    assert set(ratio) >= set(INTEGRATORS) - {"hht-alpha"}
    assert 0.9 < ratio["central-difference"] < 1.2 and ratio["energy-momentum"] > 20


def test_a_problem_without_a_capability_is_refused_naming_it(capsys, tmp_path):
    assert main(["study", "stability", "rotating-straight", "--out", str(tmp_path)]) == 2
    assert "dynamic" in capsys.readouterr().err
    assert main(["run", "tethered-mass", "--set", "graded=True", "--set", "tol=1e-2"]) == 2
    assert "Graded" in capsys.readouterr().err


def test_no_top_level_framework_module_is_installed(tmp_path):
    """The four folders install under cosserat_strings only."""
    code = ("import importlib.util, sys; sys.path = [p for p in sys.path if p not in ('', '.')]; "
            "print([n for n in ('framework', 'elements', 'materials', 'problems') "
            "if importlib.util.find_spec(n) is not None])")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    from importlib.metadata import distribution

    files = [str(f) for f in distribution("cosserat-strings").files or []]
    assert not any(f.split("/")[0] in ("framework", "elements", "materials", "problems") for f in files)


def test_framework_imports_run_one_way():
    """No framework module imports elements, materials or problems; each layer only those below."""
    root = Path(__file__).resolve().parents[1] / "framework"
    order = {"core": 0, "services": 1, "solvers": 2, "meta": 3}
    for path in root.rglob("*.py"):
        text = path.read_text()
        for name in ("elements", "materials", "problems"):
            assert f"from ..{name}" not in text and f"from ...{name}" not in text, path
        layer = path.relative_to(root).parts[0]
        if layer in order:
            for other, rank in order.items():
                if rank > order[layer]:
                    assert f"..{other}" not in text, (path, other)
