"""mypy reads the top-level names as a user's script uses them (explicit re-exports, py.typed).

A type checker cannot follow names injected by a loop over ``import_module``: mypy would say
``Module has no attribute "solve_elastica"``.  The user-style script below is checked with
the casbeam this test imports (its folder on ``MYPYPATH``: an editable install's import hook
is invisible to mypy), errors inside casbeam and its dependencies silenced
(``follow_imports = silent``): what is tested is the user's view of the API.  A second script
with a misspelt name must fail, so the check cannot pass by seeing nothing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

USER_SCRIPT = '''
import numpy as np
import casbeam
from casbeam import paper

rod = casbeam.TaperedBeam(length=0.965, d_root=8.1e-3, d_tip=1.5e-3, E=35e9, rho=2150.0)
cable = casbeam.Cable(anchor=(0.040, -0.233), tension=2.015, stiffness=1e3)
sol: casbeam.ElasticaSolution = casbeam.solve_elastica(rod, cable=cable, tip_mass=0.015)
model: casbeam.FEModel = casbeam.build_fe_model(sol, n_elements=10)
modes: casbeam.ModalResult = casbeam.modal_analysis(model, n_modes=6)
f = np.asarray(modes.frequencies_hz)
plant: casbeam.BeamPlant = casbeam.rod_plant(rod, cable, tip_mass=0.015)
design = casbeam.design_controller(plant)                          # automatic search
K: casbeam.LTISystem = design.controller
result: casbeam.HinfResult = design.synthesis
norm, peak = casbeam.hinfnorm(result.closed_loop)                # (norm, rad/s)
gamma: float = float(result.gamma) + norm + peak
print(sol.tip, f, K, gamma, paper.TABLE1_BEAM, casbeam.io.save, casbeam.lti.feedback)
'''

TYPO_SCRIPT = '''
import casbeam

casbeam.solve_elastika(None)
'''

CONFIG = """
[mypy]
follow_imports = silent
warn_unused_configs = False
python_version = {py}

[mypy-casadi.*,scipy.*,cvxpy.*,clarabel.*,threadpoolctl.*,tqdm.*,control.*,slycot.*,pandas.*,dask.*,distributed.*,mpmath.*,scs.*]
ignore_missing_imports = True
"""


def _mypy(tmp_path, name, code):
    import casbeam

    script = tmp_path / f"{name}.py"
    script.write_text(textwrap.dedent(code))
    cfg = tmp_path / "mypy.ini"
    cfg.write_text(CONFIG.format(py=f"{sys.version_info.major}.{sys.version_info.minor}"))
    # the folder holding the casbeam package that this interpreter imports
    env = {**os.environ, "MYPYPATH": str(Path(casbeam.__file__).resolve().parents[1])}
    return subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(cfg),
                           "--cache-dir", str(tmp_path / ".mypy_cache"), "--no-error-summary",
                           "--show-error-codes", str(script)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)


@pytest.fixture(scope="module")
def mypy_available():
    pytest.importorskip("mypy")


def test_user_script_type_checks(tmp_path, mypy_available):
    proc = _mypy(tmp_path, "user_script", USER_SCRIPT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "has no attribute" not in proc.stdout


def test_misspelt_name_is_caught(tmp_path, mypy_available):
    # the same setup does see casbeam: a name it does not export is an error
    proc = _mypy(tmp_path, "typo_script", TYPO_SCRIPT)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert 'Module has no attribute "solve_elastika"' in proc.stdout
