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
