"""The API reference builds from the docstrings, with the docs/ pages, warnings as errors.

Also: the README's quick start makes the virtual environment a stock Debian/Ubuntu Python
needs (PEP 668) and ``.ci/run`` runs the README's test command as printed.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _quick_start():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```bash\n(.*?)```", section, re.S).group(1)
    return [re.sub(r"\s+#.*$", "", ln).strip() for ln in block.strip().splitlines()]


def test_docs_build_without_warnings(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("numpydoc")
    pytest.importorskip("myst_parser")
    if not (DOCS / "conf.py").is_file():
        pytest.skip("docs/ not found (installed package tested without the repository)")
    out = tmp_path / "html"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    # -W: every warning (a docstring numpydoc cannot parse, a broken reference in a page)
    # fails the build; --keep-going lists all of them at once; -E: no cached environment
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q",
                           "-b", "html", str(DOCS), str(out)], capture_output=True, text=True,
                          env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-5000:]
    for page in ("index", "api", "elastica", "fem", "paper", "sensitivity", "hinf", "control",
                 "robust", "architecture"):
        assert (out / f"{page}.html").is_file(), page
    # every public name of the top level is documented (once, in its stage)
    import casbeam

    api = (out / "api.html").read_text()
    anchors = set(re.findall(r'id="(casbeam\.[\w.]+)"', api))
    tails = {a.rsplit(".", 1)[-1] for a in anchors}
    public = [n for n in casbeam.__all__ if n != "__version__"
              and not isinstance(getattr(casbeam, n), types.ModuleType)]
    missing = [n for n in public if n not in tails]
    assert missing == [], f"not in the API reference: {missing}"
    assert "casbeam.elastica.solve_elastica" in anchors
    # numpydoc rendered the sections (a Parameters field list, not raw underlined text)
    assert 'class="field-list' in api
    assert not re.search(r"(Parameters|Returns|Raises|Examples)\s*\n\s*-{4,}", api)


def test_quick_start_makes_a_venv_and_ci_runs_its_test_command():
    if not (ROOT / "README.md").is_file():
        pytest.skip("README.md not found")
    cmds = _quick_start()
    assert len(cmds) == 2  # still two commands
    first, second = cmds
    # PEP 668: a stock Debian/Ubuntu pip refuses to install outside a virtual environment
    assert first.startswith("python3 -m venv .venv && . .venv/bin/activate && pip install .")
    assert "casbeam reproduce" in first
    assert second.startswith(". .venv/bin/activate && ") and re.search(r"&& pytest( |$)", second)
    assert 'pip install -e ".[test]"' in second
    ci = (ROOT / ".ci" / "run").read_text()
    assert "python3 -m venv .venv" in ci and 'eval "$cmd"' in ci
    # the CI script reads the same line of the README it runs
    line = subprocess.run(
        ["bash", "-c", "sed -n '/^## Quick start/,/^## /p' README.md | "
                       "sed -n '/^```bash$/,/^```$/p' | sed -n 3p | "
                       "sed 's/[[:space:]]*#.*$//'"],
        cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    assert line == second


def test_extras_for_notebooks_docs_and_the_test_tools():
    import tomllib

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    names = {k: {re.split(r"[\[<>=!~ ]", r, maxsplit=1)[0] for r in v} for k, v in extras.items()}
    assert {"jupyterlab", "ipykernel", "nbconvert"} <= names["notebooks"]
    assert {"sphinx", "numpydoc", "myst-parser"} <= names["docs"]
    assert names["docs"] | {"mypy"} <= names["test"]  # CI builds the docs and runs mypy
