"""The README's API tour runs as printed (a user's first contact with casbeam)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_tour_runs(capsys):
    if not README.is_file():  # installed package tested without the repository
        pytest.skip("README.md not found")
    code = re.search(r"```python\n(.*?)```", README.read_text(), re.S).group(1)
    exec(compile(code, "README tour", "exec"), {})
    out = capsys.readouterr().out
    assert "in-plane" in out and "out-of-plane" in out
