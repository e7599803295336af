"""The README's examples run as written (so they cannot rot)."""
import re
import sys
from pathlib import Path

import pytest

from cosserat_strings.framework.meta.cli import main

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def _blocks():
    return re.findall(r"(<!-- file: (\S+) -->\n)?```python\n(.*?)```", README, flags=re.S)


def test_readme_python_blocks_run(tmp_path, monkeypatch, capsys):
    blocks = _blocks()
    assert blocks, "the README shows no Python example"
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    files = [(name, code) for _, name, code in blocks if name]
    for name, code in files:
        (tmp_path / name).write_text(code)
    ran = 0
    for _, name, code in blocks:
        if name:
            continue
        exec(compile(code, "README.md", "exec"), {})  # noqa: S102 - our own documentation
        ran += 1
    assert ran >= 2 and files
    sys.modules.pop("zip_line", None)


def test_readme_tutorial_runs_from_the_command_line(tmp_path, monkeypatch, capsys):
    (name, code), = [(n, c) for _, n, c in _blocks() if n]
    (tmp_path / name).write_text(code)
    monkeypatch.chdir(tmp_path)
    command = re.search(r"cosserat run (zip_line\.py:ZipLine[^\n]*)", README).group(1).split()
    assert main(["run", *command]) == 0
    out = capsys.readouterr().out
    assert "trolley_drop" in out
    assert (tmp_path / "out" / "zip" / "zip-line.pvd").exists()
    assert (tmp_path / "out" / "zip" / "zip-line_shape.png").exists()


def test_tabulated_format_in_the_readme_is_the_real_one(tmp_path):
    from cosserat_strings import materials

    assert "stretch,force" in README
    f = tmp_path / "rope.csv"
    f.write_text("stretch,force\n1.0,0\n1.01,2\n1.03,9\n")
    law = materials.Tabulated.from_csv(f)
    assert law(1.01) == pytest.approx(2.0)
