"""What ``.ci/run``'s second-version step installs and runs (issue 22).

The first CI step runs the whole suite on the newest numpy/scipy pip resolves; the second
runs the numerical tests again on numpy 1.x and the oldest scipy ``pyproject.toml`` admits,
so that no tolerance rests on one version's rounding.  Left out of the second run, because
they test no numerics that a numpy/scipy version could move, or need what is not installed
there (see ``EXCLUDED_FILES`` and ``EXCLUDED_EXTRAS``), and to keep CI within its budget.

Usage (from the repository root): ``python tests/_ci.py extra`` prints the test extra's
requirements to install, one per line; ``python tests/_ci.py files`` prints the test files to
run.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: not installed in the second-version environment: slycot has no numpy-1.x wheel for
#: Python 3.11 (a source build needs Fortran and scikit-build); the docs build, mypy and
#: the notebook runner are version-independent and run in the first step
EXCLUDED_EXTRAS = ("slycot", "sphinx", "numpydoc", "myst-parser", "mypy", "nbmake",
                   "ipykernel")

#: test files with no numerics a numpy/scipy version could move, or that re-run the
#: first step's installation (README commands, notebooks, docs, typing, figure layout, the
#: CLI's subprocesses, which exercise the same library calls as the in-process tests).  The
#: docstring examples are not rerun either: they are the tests' cases in short (about 150
#: CPU-s of the 900 a serial run takes), and CI has a 15-minute budget
EXCLUDED_FILES = ("test_readme.py", "test_docs_build.py", "test_typing.py", "test_jupyter.py",
                  "test_architecture.py", "test_api.py", "test_cli.py", "test_figures.py")


def extra() -> list[str]:
    """The ``test`` extra's requirements minus :data:`EXCLUDED_EXTRAS`."""
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]["test"]
    name = re.compile(r"[A-Za-z0-9_.-]+")
    return [d for d in deps if name.match(d).group(0).lower() not in EXCLUDED_EXTRAS]


def files() -> list[str]:
    """Every ``tests/test_*.py`` minus :data:`EXCLUDED_FILES`."""
    missing = [f for f in EXCLUDED_FILES if not (ROOT / "tests" / f).is_file()]
    if missing:  # a renamed file would otherwise silently join the run
        raise SystemExit(f"tests/_ci.py: EXCLUDED_FILES names missing files {missing}")
    chosen = sorted(p.name for p in (ROOT / "tests").glob("test_*.py")
                    if p.name not in EXCLUDED_FILES)
    return [f"tests/{f}" for f in chosen]


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else ""
    if what not in ("extra", "files"):
        raise SystemExit("usage: python tests/_ci.py extra|files")
    print("\n".join(extra() if what == "extra" else files()))
