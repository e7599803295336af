"""Failures at the edges: each exits 2 (bad input) or 3 (solver or output failure) with one
line naming the cause, and loses nothing already computed or written."""
import errno
import json

import numpy as np
import pytest

from cosserat_strings.framework.meta.cli import main
from cosserat_strings.framework.meta.problem import check_memory, memory_estimate
from cosserat_strings.problems import Catenary, RotatingCircle

USER_PROBLEMS = '''
import numpy as np
import attrs
from cosserat_strings.problems.catenary import Catenary
from cosserat_strings.materials import from_callable


def law(a):
    if np.size(a) > 2:  # accepted when probed, raises in the solve
        raise ZeroDivisionError("the law blew up")
    return a - 1.0


@attrs.frozen
class RaisingLaw(Catenary):
    name = "raising-law"

    def law(self):
        return from_callable(law)


@attrs.frozen
class RaisingSolve(Catenary):
    name = "raising-solve"

    def solve(self, model=None, callbacks=()):
        raise ValueError("the solve went wrong")


@attrs.frozen
class SingularSolve(Catenary):
    name = "singular-solve"

    def solve(self, model=None, callbacks=()):
        raise np.linalg.LinAlgError("Singular matrix")
'''


def one_line(text):
    lines = [ln for ln in text.strip().splitlines() if ln.startswith("cosserat:")]
    assert len(lines) == 1 and "Traceback" not in text, text
    return lines[0]


@pytest.mark.parametrize("cls, needle", [("RaisingLaw", "ZeroDivisionError: the law blew up"),
                                         ("RaisingSolve", "ValueError: the solve went wrong"),
                                         ("SingularSolve", "LinAlgError: Singular matrix")])
def test_user_code_that_raises_is_a_solver_failure(cls, needle, tmp_path, capsys):
    path = tmp_path / "mine.py"
    path.write_text(USER_PROBLEMS)
    assert main(["run", f"{path}:{cls}"]) == 3
    line = one_line(capsys.readouterr().err)
    assert needle in line and "mine.py:" in line  # where the user's code raised


def test_a_run_that_cannot_fit_in_memory_is_refused_before_it_starts(capsys):
    assert main(["run", "rotating-circle", "--set", "n_points=1000000000"]) == 2
    assert "GiB" in one_line(capsys.readouterr().err)
    assert main(["run", "catenary", "--set", "n_points=1000000000"]) == 2
    capsys.readouterr()
    # the estimate grows with the points and the recorded states, up to the recorder's bound
    # (64 MB of states: a longer run thins its records); small runs pass
    small, long = RotatingCircle(n_points=100, dt=1e-3), RotatingCircle(n_points=100, dt=1e-5)
    assert memory_estimate(long) > 5 * memory_estimate(small)
    assert memory_estimate(RotatingCircle(n_points=100, dt=1e-7)) == memory_estimate(long)
    check_memory(small)
    with pytest.raises(Exception, match="fits in memory"):
        check_memory(Catenary(n_points=10**6), available=10**8)


@pytest.mark.parametrize("content, needle", [(b"stretch,force\n1.0,0.0\n1.1,0.\xff\n", "UTF-8"),
                                             (b"stretch,force\n1.0,0.0\n1.1,0.1\n1.2\n", "row 4 has 1"),
                                             (b"stretch,force\n1.0,0.0\n1.1,0.1,7\n", "row 3 has 3"),
                                             (b"stretch,force\n1.0,0.0\n1.1,x\n", "row 3"),
                                             (b"a,b\n1.0,0.0\n", "header")])
def test_bad_tabulated_law_files_are_bad_input(content, needle, tmp_path, capsys):
    path = tmp_path / "law.csv"
    path.write_bytes(content)
    assert main(["run", "catenary", "--set", f"material={path}"]) == 2
    assert needle in one_line(capsys.readouterr().err)


def test_a_tabulated_law_file_runs(tmp_path, capsys):
    path = tmp_path / "law.csv"
    path.write_text("stretch,force\n0.9,0\n1.0,0\n1.05,10\n1.1,30\n1.3,200\n")
    assert main(["run", "catenary", "--set", f"material={path}", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["result"]["sag"] > 0


@pytest.mark.parametrize("nodes, at", [([0], [1.0, 2.0]), ([0], [[1.0, 2.0, 3.0, 4.0]]), ([0, 1], np.zeros((2, 2))),
                                       ([0, 1], np.zeros(3))])
def test_fixed_at_of_the_wrong_shape_is_bad_input(nodes, at):
    from cosserat_strings.elements import CosseratString
    from cosserat_strings.framework import Fixed, Model, chain_connectivity
    from cosserat_strings.framework.core.errors import InputError

    X = np.zeros((5, 3))
    X[:, 0] = np.arange(5.0)
    chain = CosseratString(chain_connectivity(5), P=1.0, rho0=1.0, material="linear")
    with pytest.raises(InputError, match="at"):
        Model(X, [chain], constraints=[Fixed(nodes, at=at)])
    Model(X, [chain], constraints=[Fixed([0], at=[1.0, 2.0, 3.0]), Fixed([1, 2], at=np.ones((2, 3)))])


def _disk_fills_after(monkeypatch, directory, writes, only=""):
    """Writes into ``directory`` (of files whose names contain ``only``) fail with ENOSPC
    after the first ``writes`` of them."""
    import builtins
    import io

    real = io.open
    count = {"n": 0}

    def full(file, mode="r", *args, **kwargs):
        if any(c in mode for c in "wax") and str(directory) in str(file) and only in str(file):
            count["n"] += 1
            if count["n"] > writes:
                raise OSError(errno.ENOSPC, "No space left on device", str(file))
        return real(file, mode, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", full)
    monkeypatch.setattr(io, "open", full)


def test_paper_on_a_full_disk_fails_cleanly_and_keeps_what_it_wrote(monkeypatch, tmp_path, capsys):
    out = tmp_path / "paper"
    _disk_fills_after(monkeypatch, out, 2)
    assert main(["paper", "--out", str(out), "--quiet"]) == 3
    line = one_line(capsys.readouterr().err)
    assert "No space left" in line and str(out) in line
    files = sorted(p.name for p in out.iterdir())
    assert len(files) == 2 and all((out / f).stat().st_size > 0 for f in files)  # complete, no debris


def test_json_answer_is_printed_even_when_its_file_cannot_be_written(monkeypatch, tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    _disk_fills_after(monkeypatch, out, 0, only="catenary.json")
    assert main(["run", "catenary", "--json", "--out", str(out)]) == 3
    captured = capsys.readouterr()
    assert json.loads(captured.out)["result"]["sag"] > 0
    assert "catenary.json" in one_line(captured.err) and not list(out.iterdir())


@pytest.mark.parametrize("supports, needle", [([], "no supports"), ([0], "mechanism")])
def test_a_mechanism_is_named_instead_of_a_failed_line_search(supports, needle):
    from cosserat_strings.elements import CosseratString
    from cosserat_strings.framework import Fixed, Gravity, Model, StaticSolver, chain_connectivity
    from cosserat_strings.framework.core.errors import ConvergenceError

    X = np.zeros((11, 2))
    X[:, 0] = np.linspace(0.0, 1.0, 11)
    rope = CosseratString(chain_connectivity(11), P=100.0, rho0=1.0, material="linear")
    model = Model(X, [rope], constraints=[Fixed(supports)] if supports else [], loads=[Gravity([0.0, -9.81])])
    with pytest.raises(ConvergenceError, match=needle):
        StaticSolver(model, strategy="newton").solve()
    if not supports:  # no static answer at all: relaxation cannot find one either, and says why
        with pytest.raises(ConvergenceError, match="no supports"):
            StaticSolver(model).solve()
        return
    hung = StaticSolver(model).solve()  # the default strategy relaxes it: it hangs straight down
    assert "kinetic relaxation" in hung.strategy and not hung.flags
    np.testing.assert_allclose(hung.x[:, 0], 0.0, atol=1e-8)
    # each element carries the weight below it: a_I = 1 + w (L - s_I) / P, s_I at its upper end
    w, D = 9.81, 0.1
    stretch = 1.0 + w * D * (np.arange(10, 0, -1) - 0.5) / 100.0  # mid-element weight share, linear law
    np.testing.assert_allclose(-np.diff(hung.x[:, 1]) / D, stretch, rtol=1e-3)


def test_a_slack_rope_between_unequal_supports_solves_from_the_straight_chord():
    """StaticSolver's default: Newton from the chord finds the compressed 'inverted arch'
    (flagged), so kinetic relaxation takes over and finds the hanging rope. Checked against
    Newton from a tensioned start, a second route to the same equilibrium."""
    from cosserat_strings.elements import CosseratString
    from cosserat_strings.framework import Fixed, Gravity, Model, StaticSolver, chain_connectivity

    n, length = 20, 1.5
    ends = np.array([[0.0, 0.0], [1.0, 0.4]])
    X = ends[0] + np.linspace(0.0, 1.0, n + 1)[:, None] * (ends[1] - ends[0])
    rope = CosseratString(chain_connectivity(n + 1), P=500.0, rho0=1.0, material="linear", D=length / n)
    model = Model(X, [rope], constraints=[Fixed([0, -1])], loads=[Gravity([0.0, -9.81])])
    explicit = StaticSolver(model, strategy="newton").solve()
    assert explicit.flags and "compression" in explicit.flags[0]  # returned, flagged, when asked for
    auto = StaticSolver(model).solve()
    assert not auto.flags and "kinetic relaxation" in auto.strategy
    # a tensioned start: a parabola through the supports, a little longer than the rope
    s = np.linspace(0.0, 1.0, n + 1)
    sag = brentq_sag(ends, length * 1.001)
    start = X + np.outer(-4.0 * sag * s * (1.0 - s), [0.0, 1.0])
    second = StaticSolver(model.with_state(x0=start), strategy="newton").solve()
    assert not second.flags
    np.testing.assert_allclose(auto.x, second.x, atol=1e-9)
    assert auto.x[:, 1].min() < -0.25  # it hangs well below the lower support


def brentq_sag(ends, target):
    """The sag of the parabola over the chord of ``ends`` whose length is ``target``."""
    from scipy.optimize import brentq

    t = np.linspace(0.0, 1.0, 4001)

    def length(f):
        pts = ends[0] + np.outer(t, ends[1] - ends[0]) + np.outer(-4.0 * f * t * (1.0 - t), [0.0, 1.0])
        return np.hypot(*np.diff(pts, axis=0).T).sum() - target

    return brentq(length, 0.0, 10.0)


def elastic_catenary(ends, length, w, P, s):
    """Positions at unstretched arc lengths ``s`` of the elastic (linear law) catenary hanging
    between ``ends``, by shooting on ``d(T t)/ds = w e_z``, ``dx/ds = (1 + T/P) t``: an
    independent reference (scipy only)."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import fsolve

    def shape(H, V0, at):
        def rhs(si, y):
            v = V0 + w * si
            T = np.hypot(H, v)
            return [(1.0 + T / P) * H / T, (1.0 + T / P) * v / T]
        return solve_ivp(rhs, (0.0, length), ends[0], t_eval=at, rtol=1e-12, atol=1e-14).y.T

    H, V0 = fsolve(lambda p: shape(p[0], p[1], [length])[-1] - ends[1], [w * length, -0.5 * w * length], xtol=1e-13)
    return shape(H, V0, s)


@pytest.mark.parametrize("stiffness", [1e3, 1e6, 1e8])
def test_a_cable_between_unequal_supports_hangs_from_the_default_start(stiffness):
    """Any EA/(w L) up to 1e8, from the straight chord, to the elastic catenary within the
    discretisation error."""
    from cosserat_strings.elements import CosseratString
    from cosserat_strings.framework import Fixed, Gravity, Model, StaticSolver, chain_connectivity

    n, length, w = 20, 1.5, 9.81
    ends = np.array([[0.0, 0.0], [1.0, 0.4]])
    X = ends[0] + np.linspace(0.0, 1.0, n + 1)[:, None] * (ends[1] - ends[0])
    P = stiffness * w * length
    rope = CosseratString(chain_connectivity(n + 1), P=P, rho0=1.0, material="linear", D=length / n)
    res = StaticSolver(Model(X, [rope], constraints=[Fixed([0, -1])], loads=[Gravity([0.0, -w])])).solve()
    assert not res.flags and res.strategy.startswith("auto")
    ref = elastic_catenary(ends, length, w, P, np.linspace(0.0, length, n + 1))
    assert np.abs(res.x - ref).max() < 3e-3  # second order in 1/N: about 1e-3 at N = 20


def test_graded_meshes_are_refused_where_no_indicator_exists(capsys):
    assert main(["run", "rotating-circle", "--set", "tol=1e-3", "--set", "graded=True"]) == 2
    assert "Graded" in one_line(capsys.readouterr().err)


@pytest.mark.parametrize("make", [lambda F, P: F([11]), lambda F, P: F([-12]),
                                  lambda F, P: P([16], lambda t: np.zeros((1, 2)))])
def test_constraints_on_nodes_out_of_range_are_bad_input(make):
    from cosserat_strings.elements import CosseratString
    from cosserat_strings.framework import Fixed, Model, Prescribed, chain_connectivity
    from cosserat_strings.framework.core.errors import InputError

    X = np.zeros((11, 2))
    X[:, 0] = np.linspace(0.0, 1.0, 11)
    rope = CosseratString(chain_connectivity(11), P=1.0, rho0=1.0, material="linear")
    with pytest.raises(InputError, match="node numbers"):
        Model(X, [rope], constraints=[make(Fixed, Prescribed)])


@pytest.mark.parametrize("argv, status, parameter", [
    (["run", "catenary", "--set", "n_points=0"], 2, "n_points"),
    (["run", "rotating-circle", "--set", "stretch0=1.0", "--set", "stretch_rate0=-50", "--set", "spin0=0",
      "--set", "t_end=0.5"], 3, None)])
def test_errors_under_json_are_one_json_object_on_stdout(argv, status, parameter, capsys):
    assert main(argv + ["--json"]) == status
    captured = capsys.readouterr()
    error = json.loads(captured.out)["error"]
    assert error["status"] == status and error["parameter"] == parameter and error["message"]
    assert error["message"] in one_line(captured.err)
