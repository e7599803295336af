"""Day-to-day use: parameter listings, results read back, restarts, laws and damping from the
command line, XDMF output."""
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from cosserat_strings.framework.meta import registry
from cosserat_strings.framework.core.errors import InputError
from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.services.loading import SavedState, Series, load
from cosserat_strings.framework.services.output import h5py_available
from cosserat_strings.materials.expression import expression_law
from cosserat_strings.materials.from_callable import from_callable

needs_h5py = pytest.mark.skipif(not h5py_available(), reason="h5py is not installed (pip install '.[xdmf]')")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# -- what a problem takes ----------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(n for n, c in registry.problems.items()
                                         if c.__module__.startswith("cosserat_strings.problems")))
def test_every_parameter_is_described(name):
    cls = registry.problems.get(name)
    params = cls.parameters()
    assert [p["name"] for p in params] == cls.fields()
    for p in params:
        assert p["meaning"], f"{name}.{p['name']} has no meaning in its class's `meanings`"
        assert p["valid"] not in ("", "any value") and "documentation" not in p["valid"], p
        assert p["type"]


def test_describe_takes_its_ranges_from_the_validators(capsys):
    code, out, _ = run(capsys, "describe", "catenary", "--json")
    assert code == 0
    params = {p["name"]: p for p in json.loads(out)["parameters"]}
    assert params["n_points"]["default"] == 20 and params["n_points"]["valid"] == "an integer >= 2"
    assert params["P"]["valid"] == "a real number > 0"
    assert params["strategy"]["valid"].startswith("one of auto, newton")
    with pytest.raises(InputError, match="an integer >= 2"):  # the text is the validator's own
        registry.problems.get("catenary")(n_points=1)
    code, out, _ = run(capsys, "run", "whirling-rope", "--help")
    assert code == 0 and "loops = 1" in out and "an integer >= 1" in out and "whirling mode" in out


def test_list_and_paper_speak_json(capsys, tmp_path):
    code, out, _ = run(capsys, "list", "--json")
    rec = json.loads(out)
    assert code == 0 and "rotating-circle" in rec["problems"] and "yoshida-4" in rec["integrators"]
    code, out, _ = run(capsys, "paper", "--json", "--out", str(tmp_path))
    rec = json.loads(out)
    assert code == 0 and rec["report"].endswith("report.md")
    assert rec["table1_worst_relative_difference_vs_closed_forms"] < 1e-10
    assert all(os.path.exists(f) for f in rec["files"]) and len(rec["files"]) >= 8


@pytest.mark.parametrize("argv, needle", [
    (["run", "catenary", "--set", "n_points=4", "--set", "n_points=5"], "set twice"),
    (["run", "catenary", "--vtu-interval", "0.1"], "--vtu or --xdmf together"),
    (["run", "rotating-circle", "--vtu", "--vtu-interval", "-1"], "> 0"),
    (["run", "rotating-circle", "--vtu", "--vtu-interval", "nan"], "finite"),
    (["run", "catenary", "--out", ""], "not empty"),
    (["run", "taut-string", "--set", "material=expr:__import__('os').system('true')"], "not allowed"),
    (["run", "taut-string", "--set", "material=expr:a+"], "arithmetic expression"),
    (["run", "taut-string", "--set", "integrator=central-difference", "--set", "damping=1.0"], "damping"),
    (["run", "catenary", "--restart", "nowhere.npz"], "--restart"),
])
def test_bad_command_lines_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_plain_run_writes_nothing_and_says_so(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(capsys, "run", "catenary", "--quiet")
    assert code == 0 and list(tmp_path.iterdir()) == []
    from cosserat_strings.framework.meta.cli import build_parser
    assert "written only" in build_parser()._subparsers._group_actions[0].choices["run"].format_help()


def test_every_problem_prints_its_results(capsys):
    code, out, _ = run(capsys, "run", "tethered-mass", "--set", "t_end=0.2")
    assert code == 0
    assert "tip_x" in out and "at t=0.2" in out and "exact" in out and "range [" in out


def test_the_record_names_the_step_it_used(capsys):
    code, out, _ = run(capsys, "run", "rotating-circle", "--set", "t_end=0.5", "--json")
    rec = json.loads(out)
    assert rec["params"]["dt"] == pytest.approx(1e-3)  # dt=None: the problem's default, now stated
    code, out2, _ = run(capsys, "run", "rotating-circle", "--set", "t_end=0.5", "--set", f"dt={rec['params']['dt']!r}",
                        "--json")
    assert json.loads(out2)["result"]["stretch"] == rec["result"]["stretch"]  # the record reruns as it ran
    assert rec["solver"]["n_solve"] >= rec["solver"]["newton_iterations"]  # solves, not factorisations


# -- laws ------------------------------------------------------------------------------------
def test_expression_law_against_hand_values():
    law = expression_law("expr:(a-1)+5*(a-1)**3")
    g, dg = law.response(np.array([0.9, 1.0, 1.2]))
    np.testing.assert_allclose(g, [-0.1 - 5e-3, 0.0, 0.2 + 0.04], rtol=1e-14)
    np.testing.assert_allclose(dg, [1 + 15 * 0.01, 1.0, 1 + 15 * 0.04], rtol=1e-12)
    np.testing.assert_allclose(law.energy(np.array([1.2])), [0.02 + 5 * 0.2**4 / 4], rtol=1e-12)
    smooth = expression_law("expr:log(a) + sqrt(a) - 1")
    assert smooth.slope == "given"  # differentiated from its tree
    np.testing.assert_allclose(smooth.response(np.array([1.5]))[1], [1 / 1.5 + 0.5 / math.sqrt(1.5)], rtol=1e-12)


def test_expression_law_runs_like_the_registered_one(capsys):
    base = ["run", "taut-string", "--set", "t_end=0.5", "--json"]
    _, a, _ = run(capsys, *base, "--set", "material=linear")
    code, b, _ = run(capsys, *base, "--set", "material=expr:a - 1")
    assert code == 0
    np.testing.assert_allclose(json.loads(b)["result"]["midpoint_displacement"],
                               json.loads(a)["result"]["midpoint_displacement"], rtol=1e-9, atol=1e-15)


def test_non_analytic_callable_gets_the_central_difference():
    law = from_callable(lambda a: 0.7 * np.abs(a - 1) + 0.7 * (a - 1))  # 1.4 (a - 1) for a > 1, 0 below
    assert law.slope == "central-difference"
    np.testing.assert_allclose(law.response(np.array([1.2, 0.8]))[1], [1.4, 0.0], atol=1e-8)
    assert from_callable(lambda a: a**2 / 2 - 0.5).slope == "complex-step"
    real_only = from_callable(lambda a: np.asarray(a).astype(float, casting="safe") - 1.0)  # refuses complex
    assert real_only.slope == "central-difference"
    np.testing.assert_allclose(real_only.response(np.array([1.3]))[1], [1.0], rtol=1e-8)


# -- damping ---------------------------------------------------------------------------------
@pytest.mark.parametrize("setting, value, zeta", [
    ("damping", 0.4, lambda w: 0.4 / (2 * w)),  # -c M v: e^{-ct/2}, the envelope at 30 % by t = 6
    ("stiffness_damping", 0.2, lambda w: 0.2 * w / 2),  # -b K v: zeta = b w / 2, at 37 % by t = 6
])
def test_rayleigh_damping_decays_a_mode_as_the_damped_oscillator(capsys, setting, value, zeta):
    """A mode of the linearised string under ``-c M v - b K v``: ``q'' + 2 zeta w q' + w^2 q = 0``
    exactly, ``zeta = c / (2 w) + b w / 2``, so from rest
    ``q = A e^{-zeta w t} (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t)``, ``wd = w sqrt(1 - zeta^2)``."""
    code, out, _ = run(capsys, "run", "taut-string", "--set", f"{setting}={value}", "--set", "t_end=6",
                       "--set", "dt=0.002", "--set", "n_points=32", "--set", "alpha=2.0", "--json")
    rec = json.loads(out)
    assert code == 0
    t = np.array(rec["result"]["t"])
    u = np.array(rec["result"]["midpoint_displacement"])
    w = rec["exact"]["frequencies"][0]
    z = zeta(w)
    wd = w * math.sqrt(1 - z * z)
    q = u[0] * np.exp(-z * w * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    assert np.abs(u - q).max() < 2e-3 * abs(u[0])


def test_explicit_integrators_refuse_damping(capsys):
    code, _, err = run(capsys, "run", "taut-string", "--set", "integrator=yoshida-4", "--set", "stiffness_damping=0.1")
    assert code == 2 and "stiffness_damping" in err


# -- results read back, restarts --------------------------------------------------------------
@needs_h5py
def test_xdmf_and_vtu_series_read_back_alike(tmp_path, capsys):
    common = ["run", "rotating-circle", "--set", "t_end=0.3", "--set", "dim=3", "--quiet"]
    assert run(capsys, *common, "--vtu", "--out", str(tmp_path / "v"))[0] == 0
    assert run(capsys, *common, "--xdmf", "--out", str(tmp_path / "x"))[0] == 0
    assert sorted(p.name for p in (tmp_path / "x").iterdir()) == ["rotating-circle.h5", "rotating-circle.json",
                                                                   "rotating-circle.xdmf"]
    v, x = load(tmp_path / "v" / "rotating-circle.pvd"), load(tmp_path / "x" / "rotating-circle.xdmf")
    record = load(tmp_path / "x" / "rotating-circle.json")
    assert isinstance(v, Series) and len(v) == len(x) == 151  # every other step of 300: about 200 frames at most
    np.testing.assert_array_equal(v.t, x.t)
    np.testing.assert_array_equal(v.x, x.x)
    for name in ("stretch", "tension", "director"):
        np.testing.assert_array_equal(v.cell_data[name], x.cell_data[name])
    np.testing.assert_allclose(x.t, record["result"]["t"][::2], rtol=0, atol=1e-15)
    # the stretch of every chord, from the positions read back, is the record's mean stretch
    chord = np.linalg.norm(np.roll(x.x, -1, axis=1) - x.x, axis=2)
    D = 1.0 / 8  # the natural length of each of the 8 elements of the ring of length 1
    np.testing.assert_allclose(chord.mean(axis=1) / D, record["result"]["stretch"][::2], rtol=1e-12)


@needs_h5py
def test_a_killed_xdmf_run_leaves_a_readable_series(tmp_path):
    out = tmp_path / "k"
    proc = subprocess.Popen([sys.executable, "-m", "cosserat_strings.framework.meta.cli", "run", "rotating-circle",
                             "--set", "t_end=500", "--set", "n_points=32", "--xdmf", "--vtu-interval", "0.005",
                             "--out", str(out), "--quiet"])
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(list(out.glob(".rotating-circle.part*.h5"))) < 4:
            time.sleep(0.1)
        time.sleep(0.5)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    series = load(out / "rotating-circle.xdmf")
    assert len(series) >= 4 and np.all(np.diff(series.t) > 0) and np.all(np.isfinite(series.x))


def test_restart_continues_a_run(tmp_path, capsys):
    base = ["run", "rotating-circle", "--json"]
    _, full, _ = run(capsys, *base, "--set", "t_end=1.0")
    state = tmp_path / "half.npz"
    code, _, _ = run(capsys, *base, "--set", "t_end=0.5", "--save-state", str(state))
    assert code == 0
    saved = load(state)
    assert isinstance(saved, SavedState) and saved.t == pytest.approx(0.5) and saved.problem == "rotating-circle"
    code, rest, _ = run(capsys, *base, "--set", "t_end=1.0", "--restart", str(state))
    assert code == 0
    full, rest = json.loads(full), json.loads(rest)
    assert rest["solver"]["restarted_at"] == pytest.approx(0.5) and rest["params"]["t_end"] == 1.0
    k = len(full["result"]["t"]) - len(rest["result"]["t"])
    np.testing.assert_allclose(rest["result"]["t"], full["result"]["t"][k:], rtol=0, atol=1e-12)
    # the same steps from the same state and the same integrator memory (the reused tangent is
    # formed again where it was): equal to round-off
    assert set(saved.memory) >= {"f_int", "acc_prev", "tangent_at", "tangent_dt"}
    np.testing.assert_allclose(rest["result"]["stretch"], full["result"]["stretch"][k:], rtol=1e-13)
    assert rest["solver"]["newton_iterations"] == full["solver"]["newton_iterations"] // 2
    assert rest["error"]["stretch_vs_exact"] == pytest.approx(full["error"]["stretch_vs_exact"], rel=1e-12)
    code, _, err = run(capsys, "run", "tethered-mass", "--restart", str(state))
    assert code == 2 and "a state saved by tethered-mass" in err
    code, _, err = run(capsys, "run", "rotating-circle", "--set", "t_end=0.4", "--restart", str(state))
    assert code == 2 and "after the saved state" in err
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    code, _, err = run(capsys, *base, "--restart", str(empty))  # not a state at all: a clear refusal
    assert code == 2 and "a state written by --save-state" in err


def test_start_static_rests_in_the_hand_computed_equilibrium(capsys):
    """One Cosserat point: the tip carries the mass and half the string's weight, so
    ``P (a - 1) = (m + rho0 L / 2) g`` and the string hangs straight down at that stretch."""
    code, out, _ = run(capsys, "run", "tethered-mass", "--set", "start=static", "--set", "t_end=0.5", "--json")
    rec = json.loads(out)
    assert code == 0 and rec["exact"] is None and any("start=static" in n for n in rec["notes"])
    p = rec["params"]
    a = 1 + (p["mass"] + p["rho0"] * p["length"] / 2) * p["gravity"] / p["P"]
    np.testing.assert_allclose(rec["result"]["tip_z"], -p["length"] * a, rtol=1e-12)
    assert np.abs(rec["result"]["tip_x"]).max() < 1e-12


def test_load_refuses_what_it_cannot_read(tmp_path):
    with pytest.raises(InputError, match="existing result file"):
        load(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(InputError, match="JSON record"):
        load(tmp_path / "bad.json")
    (tmp_path / "x.txt").write_text("")
    with pytest.raises(InputError, match=".npz state"):
        load(tmp_path / "x.txt")


@pytest.mark.parametrize("integrator", ["average-acceleration", "yoshida-4"])
def test_a_series_writer_lets_the_compiled_steps_run_between_its_frames(tmp_path, integrator):
    from cosserat_strings.framework.services.output import VTUWriter
    from cosserat_strings.problems.rotating_circle import RotatingCircle

    p = RotatingCircle(t_end=0.5, integrator=integrator, dt=1e-3 if integrator == "average-acceleration" else None)
    plain = p.solve()
    calls = []

    class Counting(VTUWriter):
        def __call__(self, model, t, state):
            calls.append(state.step)
            super().__call__(model, t, state)

    writer = Counting(tmp_path, "ring", every=50)
    written = p.solve(callbacks=[writer])
    np.testing.assert_allclose(written.x, plain.x, rtol=0, atol=1e-13)
    assert [t for t, _ in writer.entries] == pytest.approx(list(np.r_[np.arange(0, plain.t[-1], 50 * plain.dt),
                                                                      plain.t[-1]]), abs=1e-12)
    assert len(calls) <= len(writer.entries) + 2  # woken for its frames, not every step


# -- plots a user would trust -----------------------------------------------------------------
def test_the_material_coordinate_is_the_natural_arc_length():
    from cosserat_strings.elements.cosserat_string import CosseratString
    from cosserat_strings.framework import Model, chain_connectivity
    from cosserat_strings.framework.services.plotting import element_midpoints
    from cosserat_strings.materials.laws import Linear

    N = 5
    X = np.zeros((N + 1, 3))
    X[:, 0] = np.linspace(0.0, 1.5, N + 1)  # laid out stretched: natural length 1, span 1.5
    g = CosseratString(chain_connectivity(N + 1), P=1.0, rho0=1.0, material=Linear(), D=1.0 / N)
    model = Model(X, [g])
    np.testing.assert_allclose(element_midpoints(model, model.groups[0]), (np.arange(N) + 0.5) / N, rtol=1e-14)
    given = Model(X, [g], xi=np.linspace(0.0, 2.0, N + 1))  # a coordinate the user gave is kept
    np.testing.assert_allclose(element_midpoints(given, given.groups[0])[1], 0.4 + 0.1, rtol=1e-14)


def test_round_off_is_not_drawn_as_a_zig_zag():
    import matplotlib.pyplot as plt
    from cosserat_strings.framework.services.plotting import _flat_limits

    fig, ax = plt.subplots()
    y = 1.2459 + 1e-13 * np.array([1, -1, 1, -1, 1.0])
    ax.plot(y)
    _flat_limits(ax, y)
    lo, hi = ax.get_ylim()
    assert hi - lo == pytest.approx(2e-3 * 1.2459, rel=1e-6)
    fig2, ax2 = plt.subplots()
    z = np.array([1.0, 1.1, 1.3])
    ax2.plot(z)
    before = ax2.get_ylim()
    _flat_limits(ax2, z)  # real variation: the limits are matplotlib's
    assert ax2.get_ylim() == before
    plt.close("all")


def test_a_catenary_released_under_a_new_load_sways_about_the_new_equilibrium(capsys):
    """The cable starts at rest in the catenary under start_gravity (start=static) and moves under
    gravity: the first sag is Irvine's under the old load, the sag averaged over ten sways
    Irvine's under the new one, and the total energy stays put."""
    errors = {}
    for n in (20, 40):
        code, out, _ = run(capsys, "run", "released-cable", "--set", f"n_points={n}", "--json")
        rec = json.loads(out)
        assert code == 0 and rec["params"]["start"] == "static"
        errors[n] = rec["error"]
        assert np.ptp(rec["result"]["sag"]) > 5e-3  # it does move
    assert errors[20]["initial_sag"] < 2e-3 and errors[40]["initial_sag"] < 0.5 * errors[20]["initial_sag"]
    assert errors[40]["mean_sag"] < 1.5e-3 and errors[40]["energy_drift"] < 1e-6
    from cosserat_strings.problems import Catenary, ReleasedCable

    p = ReleasedCable(n_points=20, dim=2, t_end=0.01)
    start = p.solve().x[0]
    np.testing.assert_allclose(start, Catenary(n_points=20, dim=2, gravity=p.start_gravity).solve().x, atol=1e-12)
