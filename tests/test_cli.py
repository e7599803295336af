"""The `cosserat` command: the JSON contract, exit codes and one-line errors."""
import json
import subprocess
import sys

import pytest

from cosserat_strings.framework.meta.cli import main, parse_value


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_parse_value():
    assert parse_value("10") == 10
    assert parse_value("1e-3") == 1e-3
    assert parse_value("linear") == "linear"
    assert parse_value("'linear'") == "linear"
    assert parse_value("nan") != parse_value("nan")  # a float NaN, so the finiteness check names it


def test_list_names_everything(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    for name in ("rotating-straight", "rotating-circle", "cosserat-string", "point-mass", "quadratic",
                 "linear", "logarithmic", "average-acceleration", "central-difference", "hht-alpha"):
        assert name in out


def test_run_straight_json_contract(capsys):
    code, out, err = run(capsys, "run", "rotating-straight", "--set", "n_points=4", "--set", "gamma=1",
                         "--json")
    assert code == 0 and err == ""
    rec = json.loads(out)
    assert set(rec) >= {"problem", "params", "result", "exact", "solver"}
    assert rec["problem"] == "rotating-straight" and rec["params"]["n_points"] == 4
    for part in ("result", "exact"):
        assert set(rec[part]) >= {"tip_displacement", "root_tension", "xi", "displacement", "tension"}
    assert len(rec["result"]["xi"]) == 5
    assert rec["solver"]["newton_iterations"] > 0 and rec["solver"]["wall_time_s"] > 0
    assert rec["result"]["tip_displacement"] == pytest.approx(rec["exact"]["tip_displacement"], rel=2e-2)


def test_run_circle_json_contract(capsys, tmp_path):
    code, out, _ = run(capsys, "run", "rotating-circle", "--set", "t_end=0.05", "--set", "dt=0.01",
                       "--json", "--out", str(tmp_path))
    assert code == 0
    rec = json.loads(out)
    assert set(rec["result"]) >= {"t", "stretch", "angle", "angular_momentum"}
    assert set(rec["exact"]) >= {"t", "stretch", "angle"}
    assert set(rec["reduced"]) >= {"t", "stretch", "angle"}
    assert rec["result"]["t"] == rec["exact"]["t"]
    assert json.loads((tmp_path / "rotating-circle.json").read_text()) == rec


def test_human_output(capsys):
    code, out, _ = run(capsys, "run", "rotating-straight", "--set", "n_points=2", "--set", "gamma=0.5")
    assert code == 0 and "tip_displacement" in out and "exact" in out


@pytest.mark.parametrize("argv, needle", [
    (["run", "rotating-circle", "--set", "n_points=2"], "n_points=2"),
    (["run", "rotating-straight", "--set", "length=-1"], "length"),
    (["run", "rotating-straight", "--set", "rho0=0"], "rho0"),
    (["run", "nosuch"], "nosuch"),
    (["run", "rotating-straight", "--set", "material=steel"], "steel"),
    (["run", "rotating-straight", "--set", "colour=red"], "colour"),
    (["run", "rotating-straight", "--set", "alpha=-1"], "alpha"),
    (["run", "rotating-circle", "--set", "dt=0"], "dt"),
    (["run", "rotating-circle", "--set", "dt=-0.1"], "dt"),
    (["run", "rotating-straight", "--set", "n_points=ten"], "ten"),
    (["run", "rotating-straight", "--set", "gamma=nan"], "gamma"),
    (["run", "rotating-straight", "--set", "gamma=inf"], "gamma"),
    (["run", "rotating-straight", "--set", "gamma"], "KEY=VALUE"),
    (["run", "rotating-circle", "--set", "alpha=0", "--set", "n_points=8"], "alpha"),
    (["run", "rotating-circle", "--set", "integrator=rk4"], "rk4"),
    (["frobnicate"], "frobnicate"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err and "Traceback" not in err


def test_solver_failure_exits_3(capsys):
    code, _, err = run(capsys, "run", "rotating-straight", "--set", "material=logarithmic", "--set", "gamma=1",
                       "--set", "n_points=3")
    assert code == 3 and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_user_problem_file(capsys, tmp_path):
    f = tmp_path / "mine.py"
    f.write_text(
        "import attrs\n"
        "from cosserat_strings.problems import RotatingStraight\n"
        "@attrs.frozen\n"
        "class Faster(RotatingStraight):\n"
        "    '''The straight string, spun harder by default.'''\n"
        "    gamma: float = 2.0\n")
    code, out, _ = run(capsys, "run", f"{f}:Faster", "--set", "n_points=3", "--json")
    assert code == 0 and json.loads(out)["params"]["gamma"] == 2.0
    code, _, err = run(capsys, "run", f"{f}:Nope")
    assert code == 2 and "Nope" in err


def test_console_script_has_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "cosserat_strings.framework.meta.cli", "run", "rotating-straight", "--set",
                           "n_points=0"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and "n_points" in proc.stderr
