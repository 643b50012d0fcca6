"""The control subpackage's structure: old module names kept, layering, module sizes."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import casbeam
import casbeam.control as control

ROOT = Path(casbeam.__file__).resolve().parent

# the former casbeam.statespace / casbeam.simulate public names (their __all__ before the
# split): every one must stay importable from the old module, from casbeam.control and from
# casbeam, and be the same object
OLD_STATESPACE = (
    "Actuator", "BeamPlant", "DesignProblem", "DesignWeights", "ModalDamping",
    "RayleighDamping", "SecondOrderModel", "Sensor", "append_actuator", "beam_plant",
    "design_plant", "modal_reduce", "paper_fe_model", "paper_plant", "plant_from_arrays",
    "plant_from_control", "plant_to_control", "structural_model")
OLD_SIMULATE = (
    "PAPER_TARGETS", "ClosedLoop", "DesignCaseResult", "Disturbance", "PretensionResult",
    "ResponseMetrics", "RobustnessResult", "ScheduleResult", "SimulationResult", "TimeResponse",
    "band_limited_noise", "closed_loop", "design_controller", "evaluate_design", "h2_norm",
    "impulse_disturbance", "loop_margins", "min_pretension_taut", "paper_design_case",
    "paper_weights", "plot_impulse", "plot_random", "plot_robustness", "plot_singular_values",
    "plot_weights", "random_disturbance", "response_metrics", "robustness_sweep",
    "series_disturbance", "settling_time", "simulate_closed_loop", "simulate_linear",
    "tension_schedule")
NEW = ("derive_weights", "rod_plant", "DesignEvaluation", "save_controller", "load_controller",
       "discretize_controller", "DiscreteController", "StoredController")


@pytest.mark.parametrize("module, names", [("casbeam.statespace", OLD_STATESPACE),
                                           ("casbeam.simulate", OLD_SIMULATE)])
def test_old_module_names_still_work(module, names):
    mod = importlib.import_module(module)
    assert set(names) <= set(mod.__all__)
    for n in names:
        obj = getattr(mod, n)
        assert obj is getattr(control, n) is getattr(casbeam, n), n


def test_new_names_are_public():
    for n in NEW:
        assert n in casbeam.__all__ and getattr(casbeam, n) is getattr(control, n)
    assert callable(casbeam.hinf.HinfResult.save) and callable(casbeam.hinf.HinfResult.load)


def _imports(path: Path) -> set:
    """Absolute names of the casbeam modules a file imports at module level."""
    tree = ast.parse(path.read_text())
    pkg = ["casbeam"] + list(path.relative_to(ROOT).parent.parts)
    out = set()
    for node in tree.body:  # module level only: lazy imports inside functions are allowed
        if isinstance(node, ast.ImportFrom):
            base = pkg[:len(pkg) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            out.add(mod)
            if node.module is None:
                out.update(f"{mod}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m.startswith("casbeam")}


def test_control_respects_the_stage_order():
    # control may use the stages below it; never the CLI, the report or plotting
    forbidden = ("casbeam.cli", "casbeam.report", "casbeam.plotting", "casbeam.simulate",
                 "casbeam.statespace")
    # guard: the import reader sees relative imports of both levels (else the loop below
    # would pass vacuously)
    assert {"casbeam.control.plant", "casbeam.errors"} <= _imports(ROOT / "control" / "design.py")
    for path in sorted((ROOT / "control").glob("*.py")):
        bad = [m for m in _imports(path) if m.startswith(forbidden)]
        assert not bad, f"{path.name} imports {bad}"
    # hinf (a lower stage) reaches the export code only lazily, inside HinfResult.save/load
    for path in sorted((ROOT / "hinf").glob("*.py")):
        assert not [m for m in _imports(path) if m.startswith("casbeam.control")], path.name


def test_modules_stay_small():
    # project standard: no module past ~800 lines (the split was made for this)
    for path in sorted((ROOT / "control").glob("*.py")):
        n = len(path.read_text().splitlines())
        assert n <= 800, f"{path.name}: {n} lines"
    for path in (ROOT / "simulate.py", ROOT / "statespace.py"):
        assert len(path.read_text().splitlines()) < 100  # thin re-export shims
