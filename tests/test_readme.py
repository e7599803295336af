"""The README's Python example runs as written (so it cannot rot)."""
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README shows no Python example"
    for code in blocks:
        namespace = {}
        exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - our own documentation
        assert "result" in namespace or "static" in namespace
