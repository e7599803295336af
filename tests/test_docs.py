"""The guides under docs/ run as written: each page's Python blocks in order, in one namespace
(a block after ``<!-- file: NAME -->`` is written to NAME instead, to be imported), from a
folder that holds the repository's ``examples/`` as its root does."""
import re
import shutil
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
PAGES = sorted(p for p in DOCS.glob("*.md") if "```python" in p.read_text())


def test_there_are_guides():
    assert PAGES, "docs/ holds no guide with Python in it"


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_guide_runs(page, tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"(<!-- file: (\S+) -->\n)?```python\n(.*?)```", page.read_text(), flags=re.S)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    shutil.copytree(DOCS.parent / "examples", tmp_path / "examples")  # the guides run from the repository's root
    names = [name for _, name, _ in blocks if name]
    for _, name, code in blocks:
        if name:
            (tmp_path / name).write_text(code)
    namespace = {}
    ran = 0
    for _, name, code in blocks:
        if not name:
            exec(compile(code, str(page.name), "exec"), namespace)  # noqa: S102 - our own documentation
            ran += 1
    for name in names:
        sys.modules.pop(Path(name).stem, None)
    assert ran >= 1
