"""The `casbeam` command: reproduce report, case-file subcommands, user errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from casbeam import cli, paper, reproduction


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert cli.main(["reproduce", "--out", str(out), "--quick", "--quiet"]) == 0
    return out, json.loads((out / "results.json").read_text())


def test_reproduce_writes_report_and_contract_numbers(report):
    out, res = report
    for name in ("report.md", "results.json", "shapes.png", "table2_errors.png",
                 "frequency_tension.png", "control_impulse.png"):
        assert (out / name).is_file(), name
    # Table 2 reproduced within the 2 % RMS goal
    assert res["table2_rms_percent"] < 2.0
    # best model vs the experiments beats the paper's own model (19.9 % RMS)
    assert res["table3_rms_percent"] < reproduction.compare_tables(paper.TABLE2, paper.TABLE3).rms_percent
    for method in ("lmi", "riccati"):
        c = res["control"][method]
        assert c["gamma"] > 0
        # issue 6 targets on the as-reproduced model, full-order plant
        assert c["settling_time_open_s"] > 5.0
        assert c["settling_time_closed_s"] <= 0.5
        assert c["rms_ratio"] <= 0.22
    assert res["min_pretension_taut_N"] > paper.CONFIG_TENSIONS[2]  # the cable goes slack at 0.98 N
    md = (out / "report.md").read_text()
    assert "Table 2" in md and "H-infinity" in md
    # the 1 N s impulse moves the linearised 0.965 m rod's tip by metres: the report says the
    # linear model is out of its range there (issue 12)
    assert res["control"]["riccati"]["peak_open_m"] > 0.05 * paper.TABLE1_BEAM.length
    assert "Range of the linear model" in md


def test_statics_and_modes_commands_json(capsys):
    case = str(cli.resources.files("casbeam").joinpath("cases", "paper_config2.toml"))
    assert cli.main(["statics", case, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = __import__("casbeam").solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2),
                                                tip_mass=paper.TIP_MASS)
    assert out["tip_m"] == pytest.approx(ref.tip.tolist(), abs=1e-12)
    assert cli.main(["modes", case, "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    assert len(modes) == 10 and all(m["plane"] in ("in-plane", "out-of-plane") for m in modes)
    f = [m["frequency_hz"] for m in modes]
    assert f == sorted(f)


@pytest.mark.parametrize("text,field", [
    ("[beam]\nlength = -1\nd_root = 0.01\nd_tip = 0.01\nE = 1e9\nrho = 1000\n", "length"),
    ("[beam]\nlength = 1\nd_root = 0.01\nd_tip = 0.01\nE = 1e9\nrho = 1000\ncolour = 3\n", "colour"),
    ("[beam\nlength = 1\n", "invalid TOML"),
    ("[beam]\nlength = 1\nd_root = 0.01\nd_tip = 0.01\nE = 1e9\nrho = 1000\n"
     "[cable]\nanchor = [0, -1]\ntension = -2\n", "tension"),
    ("[beam]\nlength = 1\nd_root = 0.01\nd_tip = 0.01\nE = 1e9\nrho = 1000\n"
     "[mesh]\nn_elements = 0\n", "n_elements"),
])
def test_malformed_case_gives_one_line_and_exit_code_2(tmp_path, text, field):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "casbeam.cli", "statics", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and field in lines[0]
    assert "Traceback" not in proc.stderr


def test_design_command_matches_the_library(capsys):
    case = str(cli.resources.files("casbeam").joinpath("cases", "paper_config2.toml"))
    assert cli.main(["design", case, "--json", "--method", "riccati"]) == 0
    out = json.loads(capsys.readouterr().out)
    # the case file is the paper's config 2 with the text's parameters ("as stated")
    ref = __import__("casbeam").control.paper_design_case("as_stated", "riccati")
    assert out["stable"] and out["closed_loop_norm"] <= out["gamma"] * (1 + 1e-6)
    assert out["settling_time_open_s"] == pytest.approx(ref.settling_time_open_s, rel=1e-6)
    assert out["gamma"] == pytest.approx(ref.gamma, rel=1e-6)



def test_design_text_output_prints_nested_checks_as_rows(capsys):
    # the human-readable output: the verification's checks are indented rows with yes/NO,
    # never a Python dict literal
    case = str(cli.resources.files("casbeam").joinpath("cases", "paper_config2.toml"))
    assert cli.main(["design", case, "--method", "riccati"]) == 0
    text = capsys.readouterr().out
    assert "{" not in text and "}" not in text
    lines = text.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.strip() == "verification")
    nested = [ln for ln in lines[head + 1:] if ln.startswith("  ")]
    assert nested and all(ln.split() for ln in nested)


# ------------------------------------------------------------------ hardening (issue 12)
_ROD = ("[beam]\nlength = 0.965\nd_root = {d_root}\nd_tip = {d_tip}\nE = {E}\nrho = {rho}\n"
        "[cable]\nanchor = [{ax}, {ay}]\ntension = {P}\nstiffness = 1000.0\n"
        "[loads]\ntip_mass = 0.015\n")
_PAPER = dict(d_root=0.0081, d_tip=0.0015, E=35e9, rho=2150.0, ax=0.040, ay=-0.233, P=0.98)


def _case(tmp_path, name="case.toml", extra="", **changes):
    path = tmp_path / name
    path.write_text(_ROD.format(**{**_PAPER, **changes}) + extra)
    return path


def _cli(*args, cwd=None):
    """Run the installed command in a fresh process (exit code, stdout and stderr as a user sees
    them; in-process main() would hide a traceback printed by the interpreter)."""
    return subprocess.run([sys.executable, "-m", "casbeam.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


def _one_line_error(proc, *needles):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("casbeam: error:")]
    assert len(errors) == 1, proc.stderr
    for n in needles:
        assert n in errors[0], (n, errors[0])
    return errors[0]


@pytest.mark.parametrize("changes, needles", [
    # a case written in mm: the range error plus the unit hint
    (dict(d_root=12, d_tip=3), ("d_root", "did you mean d_root = 0.012 m")),
    # E typed in GPa
    (dict(E=120), ("E", "did you mean E = 1.2e+11 Pa")),
    # 500 N on a 1.5 mm tip: the statics cannot follow the load (a solver failure, one line)
    # (the error names the casbeam exception class, e.g. NoEquilibriumError)
    (dict(P=500), ("case.toml", "Error: ")),
    # tip diameter above the root diameter and the anchor on the rod's path: the tip reaches it
    (dict(d_root=0.0015, d_tip=0.0081, ax=0.965, ay=0.0, P=5.0), ("case.toml",)),
])
def test_bad_cases_fail_in_one_line(tmp_path, changes, needles):
    proc = _cli("statics", _case(tmp_path, **changes))
    if proc.returncode == 0:  # a case the solver handles must at least not be silent nonsense
        pytest.fail(f"exit 0 for {changes}: {proc.stdout}")
    _one_line_error(proc, *needles)


def test_directory_and_missing_file_and_bad_output_paths(tmp_path):
    _one_line_error(_cli("statics", tmp_path), str(tmp_path), "directory")
    _one_line_error(_cli("modes", tmp_path / "nope.toml"), "no such file")
    case = _case(tmp_path)
    # an output folder that does not exist, and an output name that is a folder
    _one_line_error(_cli("sweep", case, "--tension", "0:1:2", "--out", tmp_path / "no" / "a.csv"),
                    "does not exist")
    _one_line_error(_cli("sweep", case, "--tension", "0:1:2", "--out", tmp_path), "directory")
    _one_line_error(_cli("sweep", case, "--tension", "0:1", "--out", tmp_path / "a.csv"),
                    "START:STOP:N")


@pytest.mark.parametrize("extra, key", [
    ("wp_dc = -100.0", "[control] wp_dc"),        # rejected when the case is read
    ("wu_hf = 0.01", "[control] wu_hf"),          # rejected by DesignWeights (not high-pass)
])
def test_control_errors_name_the_case_keys(tmp_path, extra, key):
    case = _case(tmp_path, extra=f"[control]\n{extra}\n")
    line = _one_line_error(_cli("design", case), key)
    assert "perf_dc" not in line and "control_hf" not in line, line


def test_unit_warnings_say_did_you_mean(tmp_path):
    # 5 cm root diameter on a 0.3 m rod is > L/10 (valid, but not a slender rod) and the
    # density typed in g/cm^3: warnings, with the exit code of the solve (0)
    path = tmp_path / "w.toml"
    path.write_text("[beam]\nlength = 0.3\nd_root = 0.05\nd_tip = 0.01\nE = 70e9\nrho = 2.7\n"
                    "[loads]\ntip_mass = 0.01\n")
    proc = _cli("statics", path)
    assert proc.returncode == 0, proc.stderr
    warns = [ln for ln in proc.stderr.splitlines() if ln.startswith("casbeam: warning:")]
    assert any("d_root" in w and "slender" in w for w in warns), proc.stderr
    assert any("rho" in w and "2700 kg/m^3" in w for w in warns), proc.stderr
    assert "Traceback" not in proc.stderr


def test_rod_wound_through_itself_is_not_silent(tmp_path):
    # A pure tip moment M on a uniform, weightless rod bends it into a circular arc of
    # curvature M / EI (exact elastica solution): tip angle M L / EI.  With M L / EI = 3 pi
    # (1.5 turns) the equations are satisfied but the rod passes through itself (the model
    # has no contact): the command must say so, not print it as a normal result.
    import math

    EI = 70e9 * math.pi * 0.01**4 / 64
    M = 3 * math.pi * EI / 1.0
    path = tmp_path / "curl.toml"
    path.write_text("[beam]\nlength = 1.0\nd_root = 0.01\nd_tip = 0.01\nE = 70e9\nrho = 2700.0\n"
                    f"[loads]\ntip_moment = {M!r}\ngravity = 0.0\n")
    proc = _cli("statics", path, "--json")
    assert proc.returncode == 0, proc.stderr
    assert "casbeam: warning:" in proc.stderr and "turns 1.5 times" in proc.stderr, proc.stderr
    out = json.loads(proc.stdout)
    # the solution itself is the exact arc: tip angle 3 pi (1e-8 rad: collocation error
    # estimate tolerance 1e-8 m on a 1 m rod)
    assert out["tip_angle_rad"] == pytest.approx(3 * math.pi, abs=1e-8)
    R = EI / M   # radius of the arc [m]; the tip of 1.5 turns is back at the clamp height 2R
    assert out["tip_m"] == pytest.approx([0.0, 2 * R], abs=1e-8)
    # a physical bend (a quarter turn) gives no such warning
    path.write_text(path.read_text().replace(f"{M!r}", f"{M / 6!r}"))
    proc = _cli("statics", path)
    assert proc.returncode == 0 and "warning" not in proc.stderr, proc.stderr


def test_never_overwrite_without_force(tmp_path):
    dest = tmp_path / "cases"
    assert _cli("cases", "--copy", dest).returncode == 0
    edited = dest / "stepped_rod.toml"
    edited.write_text(edited.read_text() + "# my edit\n")
    _one_line_error(_cli("cases", "--copy", dest), "stepped_rod.toml", "--force")
    assert edited.read_text().endswith("# my edit\n")
    assert _cli("cases", "--copy", dest, "--force").returncode == 0
    assert not edited.read_text().endswith("# my edit\n")
    report_dir = tmp_path / "rep"
    report_dir.mkdir()
    (report_dir / "report.md").write_text("my notes")
    _one_line_error(_cli("reproduce", "--out", report_dir, "--quick"), "--force")
    assert (report_dir / "report.md").read_text() == "my notes"


def test_broken_pipe_is_silent():
    case = cli.resources.files("casbeam").joinpath("cases", "paper_config2.toml")
    proc = subprocess.run(f'"{sys.executable}" -m casbeam.cli modes "{case}" | head -1',
                          shell=True, capture_output=True, text=True, timeout=600)
    assert proc.stdout.startswith("mode")
    assert proc.stderr == "", proc.stderr


def test_solver_section_is_used(tmp_path):
    # [solver] n_intervals reaches the collocation: the reported unknowns are 4 per node,
    # (n_intervals * degree + 1) nodes plus the free tip unknowns; the tip moves by less than
    # the discretisation error between 8 and 16 intervals (both converge spectrally: 1e-8 m)
    a = _case(tmp_path, "a.toml", extra="[solver]\nn_intervals = 16\ndegree = 5\n")
    b = _case(tmp_path, "b.toml")
    ra, rb = (json.loads(_cli("statics", p, "--json").stdout) for p in (a, b))
    assert ra["solver"]["n_unknowns"] > rb["solver"]["n_unknowns"]
    assert ra["tip_m"] == pytest.approx(rb["tip_m"], abs=1e-8)
    _one_line_error(_cli("statics", _case(tmp_path, "c.toml", extra="[solver]\ntol = -1\n")),
                    "[solver] tol")


def test_sweep_command_matches_the_library(tmp_path):
    case = cli.resources.files("casbeam").joinpath("cases", "paper_config2.toml")
    out, fig = tmp_path / "study.csv", tmp_path / "study.png"
    proc = _cli("sweep", case, "--tension", "0:5:6", "--out", out, "--plot", fig, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert fig.stat().st_size > 10_000
    import csv

    rows = list(csv.DictReader(out.open()))
    ref = __import__("casbeam").tension_sweep(paper.TABLE1_BEAM, [0, 1, 2, 3, 4, 5],
                                              cable=paper.cable(2), tip_mass=paper.TIP_MASS,
                                              n_elements=10, n_modes=10)
    f = [[float(r["frequency_hz"]) for r in rows if int(r["branch"]) == b] for b in range(10)]
    # the same computation (same mesh, same path) written with repr(): equal to solver rounding
    np.testing.assert_allclose(f, ref.frequencies_hz.T, rtol=1e-9)
    # refuses to overwrite the CSV
    _one_line_error(_cli("sweep", case, "--tension", "0:5:6", "--out", out), "--force")


def test_design_writes_the_controller(tmp_path):
    case = cli.resources.files("casbeam").joinpath("cases", "paper_config2.toml")
    path = tmp_path / "K.npz"
    proc = _cli("design", case, "--out", path, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert "from the case file" in out["weights"]
    K = __import__("casbeam").load_controller(path)
    assert K.A.shape == (out["controller_order"],) * 2
    # without [control] the output says where the weights came from
    plain = _case(tmp_path, "plain.toml")
    proc = _cli("design", plain, "--json")
    assert proc.returncode == 0, proc.stderr
    assert "case file" not in json.loads(proc.stdout)["weights"]


def test_subcommand_help_has_descriptions():
    for cmd in ("statics", "modes", "design", "sweep", "cases", "reproduce"):
        proc = _cli(cmd, "--help")
        assert proc.returncode == 0
        body = proc.stdout.split("positional arguments")[0].split("options:")[0]
        assert len(body.split("\n\n", 1)[-1].strip()) > 40, (cmd, proc.stdout)


# ----------------------------------------------------------------------------- negative ranges
@pytest.mark.parametrize("argv, joined", [
    (["sweep", "c.toml", "--tension", "-5:5:11"], ["sweep", "c.toml", "--tension=-5:5:11"]),
    (["sweep", "c.toml", "--tension", "-1.5,0,2"], ["sweep", "c.toml", "--tension=-1.5,0,2"]),
    (["sweep", "c.toml", "--tension", "-.5:-2e-1:3", "--quiet"],
     ["sweep", "c.toml", "--tension=-.5:-2e-1:3", "--quiet"]),
    # an option after --tension stays an option (argparse then says the value is missing)
    (["sweep", "c.toml", "--tension", "--quiet"], ["sweep", "c.toml", "--tension", "--quiet"]),
    (["sweep", "c.toml", "--tension=-5:5:11"], ["sweep", "c.toml", "--tension=-5:5:11"]),
])
def test_negative_tension_ranges_parse(argv, joined):
    assert cli._negative_values(argv) == joined
    if "=" in joined[2]:
        args = cli._parser().parse_args(joined)
        assert args.tension == joined[2].split("=", 1)[1]


def test_negative_tension_range_reaches_the_physics_check():
    # `--tension -5:5:11` used to stop in argparse ("expected one argument"); now it is read
    # as the range and refused because a cable cannot push, in the one-line error format
    case = cli.resources.files("casbeam").joinpath("cases", "paper_config2.toml")
    for form in (["--tension", "-5:5:11"], ["--tension=-5:5:11"]):
        err = _one_line_error(_cli("sweep", case, *form, "--quiet"), "--tension", ">= 0 N")
        assert "expected one argument" not in err and "'-5:5:11'" in err


def test_sweep_over_the_wall_of_a_tube_case(tmp_path):
    # issue 20: --vary wall (and the bore's diameters) for tube cases, the library's numbers
    import csv

    import casbeam as cb

    case = tmp_path / "tube.toml"
    text = cli.resources.files("casbeam").joinpath("cases", "tapered_tube.toml").read_text()
    case.write_text(text.replace("n_elements = 20", "n_elements = 8")
                    .replace("n_modes = 8", "n_modes = 3"))
    out = tmp_path / "wall.csv"
    proc = _cli("sweep", case, "--vary", "wall=0.0006:0.001:3", "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.DictReader(out.open()))
    c = cli.load_case(case)
    ref = cb.parameter_study(c.beam, "wall", [0.0006, 0.0008, 0.001], cable=c.cable, **c.loads,
                             n_elements=8, n_modes=3, **c.fe_options())
    f = [[float(r["frequency_hz"]) for r in rows if int(r["branch"]) == b] for b in range(3)]
    # the same computation written with repr(): equal to solver rounding
    np.testing.assert_allclose(f, ref.frequencies_hz.T, rtol=1e-9)
    dfd = [[float(r["dfd_wall"]) for r in rows if int(r["branch"]) == b] for b in range(3)]
    np.testing.assert_allclose(dfd, ref.dfdp["wall"].T, rtol=1e-9)
    # a solid rod has no wall; a constant-wall tube has no inner-diameter parameters
    solid = cli.resources.files("casbeam").joinpath("cases", "stepped_rod.toml")
    _one_line_error(_cli("sweep", solid, "--vary", "wall=0.001:0.002:2", "--quiet"),
                    "[beam]", "'wall' needs a hollow tube", "this beam is solid")
    _one_line_error(_cli("sweep", case, "--vary", "d_inner_root=0.001:0.002:2", "--quiet"),
                    "'d_inner_root' needs a hollow tube", "constant wall")
    _one_line_error(_cli("sweep", case, "--vary", "walls=1:2:2", "--quiet"),
                    "--vary", "tubes also wall, d_inner_root, d_inner_tip")
    # a linearly tapered bore: its inner tip diameter [m] is a sweep parameter
    bore = tmp_path / "bore.toml"
    bore.write_text(case.read_text().replace("wall = 0.0008",
                                             "d_inner_root = 0.0104\nd_inner_tip = 0.0036"))
    out = tmp_path / "bore.csv"
    proc = _cli("sweep", bore, "--vary", "d_inner_tip=0.003,0.0036", "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    b = cli.load_case(bore)
    ref = cb.parameter_study(b.beam, "d_inner_tip", [0.003, 0.0036], cable=b.cable, **b.loads,
                             n_elements=8, n_modes=3, **b.fe_options())
    rows = list(csv.DictReader(out.open()))
    f = [[float(r["frequency_hz"]) for r in rows if int(r["branch"]) == k] for k in range(3)]
    np.testing.assert_allclose(f, ref.frequencies_hz.T, rtol=1e-9)
