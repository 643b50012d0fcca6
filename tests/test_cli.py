"""The `casbeam` command: reproduce report, case-file subcommands, user errors."""

import json
import subprocess
import sys

import pytest

from casbeam import cli, paper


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
    assert res["table3_rms_percent"] < paper.compare_tables(paper.TABLE2, paper.TABLE3).rms_percent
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
    ref = __import__("casbeam").simulate.paper_design_case("as_stated", "riccati")
    assert out["stable"] and out["closed_loop_norm"] <= out["gamma"] * (1 + 1e-6)
    assert out["settling_time_open_s"] == pytest.approx(ref.settling_time_open_s, rel=1e-6)
    assert out["gamma"] == pytest.approx(ref.gamma, rel=1e-6)
