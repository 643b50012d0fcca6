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


def test_readme_commands_exist():
    # every `casbeam <command> ...` the README mentions is a real subcommand and its options
    # parse (docs that name a removed command or option would send users into an error)
    if not README.is_file():
        pytest.skip("README.md not found")
    from casbeam import cli

    sub = next(a for a in cli._parser()._actions if a.dest == "command")
    cmds = re.findall(r"`casbeam ([a-z]+)([^`]*)`", README.read_text())
    assert cmds, "the README shows no casbeam command"
    for name, rest in cmds:
        assert name in sub.choices, f"README mentions `casbeam {name}`, which does not exist"
        options = re.findall(r"(--[a-z-]+)", rest)
        known = {s for a in sub.choices[name]._actions for s in a.option_strings}
        for opt in options:
            assert opt in known, f"README: `casbeam {name} ... {opt}` is not an option"


def test_readme_lists_the_public_namespace():
    # the README's namespace table is the user's index of the top level: it must list every
    # name of casbeam.__all__ and nothing that is not there
    if not README.is_file():
        pytest.skip("README.md not found")
    import types

    import casbeam

    text = README.read_text()
    section = text.split("## The public namespace", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| ") and "`" in line]
    listed = {n for line in rows for n in re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)`",
                                                     line.split("|")[3])}
    public = {n for n in casbeam.__all__ if n != "__version__"
              and not isinstance(getattr(casbeam, n), types.ModuleType)}
    assert public - listed == set(), "names missing from the README table"
    assert listed - public == set(), "README table lists names casbeam does not export"


def test_readme_test_command_runs_in_parallel_with_a_plugin_of_the_test_extra():
    # .ci/run executes the quick start's test command as printed on a 2-core machine with a
    # 15-minute budget: it must distribute the tests (pytest-xdist), the test extra must
    # install that plugin, and the options must parse (a typo would fail CI after install)
    import shlex
    import subprocess
    import sys
    import tomllib

    if not README.is_file():
        pytest.skip("README.md not found")
    section = README.read_text().split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```bash\n(.*?)```", section, re.S).group(1).strip().splitlines()
    cmd = re.sub(r"\s+#.*$", "", block[1]).strip()
    args = shlex.split(cmd.rsplit("&& pytest", 1)[1])
    assert "-n" in args, f"the README's test command does not run in parallel: {cmd!r}"
    extras = tomllib.loads((README.parent / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    assert any(re.match(r"pytest-xdist\b", r) for r in extras["test"])
    pytest.importorskip("xdist")
    # the same options, one process (-n 0), collecting one test: they parse
    serial = [a if args[i - 1] != "-n" else "0" for i, a in enumerate(args)] if args else []
    proc = subprocess.run([sys.executable, "-m", "pytest", *serial, "--co", "-q",
                           "-p", "no:cacheprovider", f"{__file__}::test_readme_commands_exist"],
                          cwd=README.parent, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "1 test collected" in proc.stdout


def test_readme_reproduce_time_is_the_benchmarks_measurement():
    # the README quotes the CPU time of `casbeam reproduce`: it must be the number that
    # benchmarks/bench_reproduce.py measured and stored (not a guess that drifts)
    import json

    bench = README.parent / "benchmarks" / "results" / "bench_reproduce.json"
    if not (README.is_file() and bench.is_file()):
        pytest.skip("README.md or the benchmark results not found")
    m = re.search(r"`casbeam reproduce` takes about (\d+) CPU-s on 2 cores \((\d+\.\d) s on",
                  README.read_text())
    assert m, "the README no longer states the CPU time of `casbeam reproduce`"
    best = json.loads(bench.read_text())["best_cpu_s"]
    assert float(m.group(2)) == round(best, 1)
    assert abs(int(m.group(1)) - best) <= 1.0


def test_ci_second_version_step_runs_numerics_on_an_admitted_older_pair():
    # .ci/run's second step (numpy 1.x, the oldest scipy admitted) must pin versions that
    # pyproject admits, drop only extras the test extra has, and run the numerical files
    import sys
    import tomllib

    root = README.parent
    ci = (root / ".ci" / "run").read_text() if (root / ".ci" / "run").is_file() else None
    if ci is None:
        pytest.skip(".ci/run not found")
    sys.path.insert(0, str(root / "tests"))
    try:
        import _ci
    finally:
        sys.path.pop(0)
    assert "tests/_ci.py extra" in ci and "tests/_ci.py files" in ci
    pins = dict(re.findall(r'"(numpy|scipy)==([0-9.]+)\.\*"', ci))
    assert set(pins) == {"numpy", "scipy"}, pins
    deps = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    floor = {m.group(1): m.group(2) for d in deps["dependencies"]
             if (m := re.match(r"(numpy|scipy)>=([0-9.]+)", d))}

    def v(s):
        return tuple(int(x) for x in s.split("."))

    for name in ("numpy", "scipy"):
        assert v(pins[name]) >= v(floor[name]), (name, pins[name], floor[name])
    assert v(pins["numpy"]) < (2,), "the second version exists to test numpy 1.x"
    names = {re.match(r"[A-Za-z0-9_.-]+", d).group(0).lower()
             for d in deps["optional-dependencies"]["test"]}
    assert set(_ci.EXCLUDED_EXTRAS) <= names
    files = _ci.files()
    assert {"tests/test_elastica.py", "tests/test_fem.py", "tests/test_hinf_norm.py",
            "tests/test_modal.py", "tests/test_hinf_riccati.py"} <= set(files)
    assert not set(_ci.EXCLUDED_FILES) & {f.split("/")[-1] for f in files}
