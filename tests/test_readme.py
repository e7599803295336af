"""The README's examples run as written (so they cannot rot)."""
import re
import sys
from pathlib import Path

import pytest

from cosserat_strings.framework.meta.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
OWN = (ROOT / "docs" / "own-problems.md").read_text()  # the zip-line tutorial


def _blocks(text=README):
    return re.findall(r"(<!-- file: (\S+) -->\n)?```python\n(.*?)```", text, flags=re.S)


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
    assert ran >= 2
    for name, _ in files:
        sys.modules.pop(Path(name).stem, None)


def test_readme_tutorial_runs_from_the_command_line(tmp_path, monkeypatch, capsys):
    (name, code), = [(n, c) for _, n, c in _blocks(OWN) if n == "zip_line.py"]
    (tmp_path / name).write_text(code)
    monkeypatch.chdir(tmp_path)
    command = re.search(r"cosserat run (zip_line\.py:ZipLine[^\n]*)", OWN).group(1).split()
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


def test_readme_is_a_front_door_to_every_guide():
    lines = README.count("\n")
    assert lines <= 300, f"the README is {lines} lines: put the long parts under docs/"
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert f"(docs/{page.name})" in README, f"the README does not link docs/{page.name}"
