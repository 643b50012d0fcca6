"""Unit plausibility (issue 20): each unit slip warns with "did you mean ...?", in Python
and in the CLI, and errors that follow from one name it."""

import warnings

import pytest

from casbeam import CasbeamError, TaperedBeam, paper, solve_elastica
from casbeam.beam import load_hints, unit_hints
from casbeam.errors import UnitsWarning

ROD = dict(length=0.965, d_root=8.1e-3, d_tip=1.5e-3, E=35e9, rho=2150.0)


@pytest.mark.parametrize("field, value, words", [
    ("E", 40e3, "did you mean E = 4e+10 Pa"),
    ("E", 35e6, "did you mean GPa or MPa"),
    ("rho", 1.9, "did you mean rho = 1900 kg/m^3"),
    ("length", 1500.0, "did you mean length = 1.5 m"),
    ("d_root", 8.1e-1, "slender-rod"),
])
def test_beam_unit_slips_warn_in_python(field, value, words):
    kw = dict(ROD, **{field: value})
    if field == "length":
        kw["length"] = value
    with pytest.warns(UnitsWarning, match=words.replace("+", r"\+").replace("^", r"\^")):
        TaperedBeam(**kw)


def test_plausible_rod_is_silent():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitsWarning)
        TaperedBeam(**ROD)
        solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)


def test_tip_mass_in_grams_warns():
    with pytest.warns(UnitsWarning, match=r"did you mean tip_mass = 0.03 kg \(30 g\)"):
        solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=30.0)


def test_tension_far_beyond_the_rod_warns():
    hints = load_hints(paper.TABLE1_BEAM, tension=2e4)
    assert "did you mean tension = 20 N" in hints["tension"]
    assert load_hints(paper.TABLE1_BEAM, tip_mass=0.015, tension=5.0) == {}


def test_error_after_a_unit_slip_names_the_implausible_input():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnitsWarning)
        beam = TaperedBeam(1.0, 0.01, 0.005, 40e3, 2000.0)
    with pytest.raises(CasbeamError, match="implausible input.*did you mean E = 4e"):
        solve_elastica(beam, cable=paper.cable(6))


def test_hints_are_shared_with_the_cli_wording():
    from casbeam.cli import _plausibility
    raw = dict(ROD, E=120)
    assert _plausibility(raw)["E"] == "[beam] " + unit_hints(**raw)["E"]


def test_cli_warns_tip_mass_in_grams(tmp_path, capsys):
    from casbeam.cli import main
    case = tmp_path / "c.toml"
    case.write_text("[beam]\nlength = 0.965\nd_root = 8.1e-3\nd_tip = 1.5e-3\nE = 35e9\n"
                    "rho = 2150.0\n[cable]\nanchor = [0.04, -0.233]\ntension = 0.98\n"
                    "[loads]\ntip_mass = 30.0\n")
    main(["statics", str(case)])
    err = capsys.readouterr().err
    assert err.count("did you mean tip_mass = 0.03 kg") == 1 and "[loads]" in err


def test_out_of_range_E_says_what_was_meant():
    with pytest.raises(ValueError, match=r"did you mean E = 3.5e\+10 Pa \(35 GPa\)"):
        TaperedBeam(**dict(ROD, E=35.0))
