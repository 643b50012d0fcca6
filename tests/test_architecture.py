"""The package's architecture (docs/architecture.md): layers, no import cycles, an explicit
public namespace, small modules.

Every import a module makes of another casbeam module is read from its source with ``ast``:
module level *and* inside functions (a lazy import is still a dependency), except blocks
under ``if TYPE_CHECKING:``.  The tests fail on a cycle between modules, on an import of a
higher layer, and on names a reader or a type checker could not trace to their module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import casbeam

ROOT = Path(casbeam.__file__).resolve().parent

#: Layers, lowest first.  A module may import its own group and the groups of lower rank
#: only (two groups of the same rank do not know each other).
RANKS = {
    "_version": 0, "errors": 0, "_validate": 0, "_display": 0, "_threads": 0, "_plot": 0,
    "beam": 1,
    "paper": 2,
    "elastica": 3,
    "fem": 4,
    "modal": 5,
    "sensitivity": 6, "reproduction": 6,
    "lti": 7,
    "hinf": 8,
    "control": 9,
    "plotting": 10, "io": 10,
    "report": 11,
    "cli": 12,
    "": 13,  # casbeam/__init__.py: re-exports only
}

#: Generic LTI verbs and file verbs: they live in casbeam.lti / casbeam.io, never at the top,
#: where they would shadow what users import from numpy, python-control or the stdlib.
NOT_AT_TOP = ("zeros", "parallel", "series", "append", "partition", "load", "save", "feedback",
              "poles", "sigma", "freqresp", "dcgain", "lft", "balance")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(["casbeam", *parts])


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def _walk(tree):
    """Every node except the bodies of ``if TYPE_CHECKING:`` blocks."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                stack.extend(child.orelse)
                continue
            stack.append(child)


def _imports(name: str, path: Path, modules: dict) -> set[str]:
    """The casbeam modules (keys of ``modules``) that the module ``name`` imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in _walk(ast.parse(path.read_text())):
        targets = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # `from pkg import sub` imports the submodule sub when there is one
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in modules else mod
                       for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        for t in targets:
            while t and t not in modules:  # `import casbeam.x.y` -> the deepest module
                t = t.rpartition(".")[0]
            if t.startswith("casbeam") and t != name:
                out.add(t)
    return out


@pytest.fixture(scope="module")
def graph():
    modules = _modules()
    return {m: _imports(m, p, modules) for m, p in modules.items()}


def _group(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_the_import_reader_sees_relative_and_lazy_imports(graph):
    # guard against a reader that finds nothing (the tests below would pass vacuously)
    assert {"casbeam.control.plant", "casbeam.errors"} <= graph["casbeam.control.design"]
    assert "casbeam.sensitivity.core" in graph["casbeam.sensitivity.studies"]
    assert "casbeam.report" in graph["casbeam.cli"]  # imported inside a function
    assert len(graph) > 60


def test_every_module_has_a_layer(graph):
    missing = sorted({_group(m) for m in graph} - set(RANKS))
    assert not missing, f"add these module groups to RANKS and docs/architecture.md: {missing}"


def test_no_import_cycles(graph):
    # depth-first search for a back edge; report the cycle itself
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "open":
                cycle = stack[stack.index(n):] + [n]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if n not in state:
                visit(n)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_imports_flow_downward(graph):
    bad = []
    for m, deps in graph.items():
        g = _group(m)
        for d in deps:
            h = _group(d)
            if h != g and not RANKS[h] < RANKS[g]:
                bad.append(f"{m} (layer {RANKS[g]}) imports {d} (layer {RANKS[h]})")
    assert not bad, "\n".join(sorted(bad))


def test_paper_is_data_only(graph):
    # the paper module holds the paper's numbers; computations on them are reproduction's
    assert graph["casbeam.paper"] <= {"casbeam.beam"}


def test_namespaces_are_explicit():
    # no names injected by loops (import_module / globals()): every public name is imported
    # by name in the __init__ that exports it, so readers and type checkers can follow it
    for path in ROOT.rglob("__init__.py"):
        text = path.read_text()
        assert "import_module" not in text and "globals()" not in text, path
        tree = ast.parse(text)
        imported = {a.asname or a.name for node in tree.body
                    if isinstance(node, (ast.Import, ast.ImportFrom)) for a in node.names}
        declared = next((ast.literal_eval(node.value) for node in tree.body
                         if isinstance(node, ast.Assign)
                         and any(getattr(t, "id", None) == "__all__" for t in node.targets)),
                        None)
        assert declared is not None, f"{path}: no literal __all__"
        assert len(set(declared)) == len(declared), f"{path}: duplicate names in __all__"
        defined = {node.name for node in tree.body
                   if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
        undeclared = set(declared) - imported - defined - {"__version__"}
        assert not undeclared, f"{path}: __all__ names not imported by name: {undeclared}"


def test_public_names_resolve_and_top_level_is_the_pipeline():
    for name in casbeam.__all__:
        assert getattr(casbeam, name, None) is not None, name
    assert not set(NOT_AT_TOP) & set(casbeam.__all__)
    for name in NOT_AT_TOP:
        assert not hasattr(casbeam, name), name
    assert casbeam.lti.series is not None and casbeam.io.save is not None
    # the pipeline's entry points stay at the top
    for name in ("solve_elastica", "build_fe_model", "modal_analysis", "frequency_sensitivity",
                 "hinfsyn", "hinfnorm", "rod_plant", "design_controller", "TaperedBeam"):
        assert name in casbeam.__all__, name


def test_compatibility_shims_are_gone():
    for name in ("statespace.py", "simulate.py", "sensitivity.py", "_sensitivity_core.py",
                 "_studies.py", "_calibration.py", "_tension.py", "_study_plots.py"):
        assert not (ROOT / name).exists(), name


def test_modules_stay_small():
    # project standard: no module past ~800 lines
    long = {m: n for m, p in _modules().items()
            if (n := len(p.read_text().splitlines())) > 820}
    assert not long, long
