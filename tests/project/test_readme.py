"""The README's Python example runs as written, from the project root."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_readme_python_example_runs(monkeypatch, tmp_path, capsys):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "README has no python example"
    monkeypatch.chdir(tmp_path)
    (tmp_path / "assets").symlink_to(ROOT / "assets")
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})
    assert (tmp_path / "bent.amc").is_file()
    assert capsys.readouterr().out.splitlines()[-1].startswith("True ")
