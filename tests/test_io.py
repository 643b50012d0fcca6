"""casbeam.save / casbeam.load: results survive a file round trip with the same numbers.

The reference of every check is the in-memory result that was saved: the formats are
lossless (float64 arrays binary in .npz, shortest round-trip reprs in .json), so stored
fields must come back bit for bit; what is recomputed on load (the statics' polynomials)
must agree with the original to the solver's rounding.
"""

from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np
import pytest

import casbeam as cb
from casbeam import paper


@pytest.fixture(scope="module")
def statics():
    return cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)


@pytest.fixture(scope="module")
def modes(statics):
    return cb.modal_analysis(cb.build_fe_model(statics, n_elements=10), n_modes=6)


_FIELDS = ("s", "x", "y", "psi", "moment", "force_x", "force_y", "axial_force",
           "shear_force", "tip", "clamp_force")


def _same_arrays(a, b, path="result"):
    """Walk two results field by field; arrays and floats must be identical (NaN == NaN)."""
    if dataclasses.is_dataclass(a):
        assert type(a) is type(b), path
        for f in dataclasses.fields(a):
            if f.name in ("_impl", "_cache"):
                continue
            _same_arrays(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, path
        if a.dtype.kind in "fc":
            np.testing.assert_array_equal(a, b, err_msg=path)
        else:
            assert a.tolist() == b.tolist(), path
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same_arrays(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same_arrays(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and np.isnan(a):
        assert isinstance(b, float) and np.isnan(b), path
    elif hasattr(a, "__dict__") and type(a).__module__.startswith("casbeam"):
        assert type(a) is type(b), path
        _same_arrays(vars(a), vars(b), path)
    elif hasattr(a, "toarray"):  # scipy sparse
        np.testing.assert_array_equal(a.toarray(), b.toarray(), err_msg=path)
    else:
        assert a == b, (path, a, b)


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_statics_round_trip(tmp_path, statics, suffix):
    path = cb.io.save(statics, tmp_path / f"sol{suffix}")
    back = cb.io.load(path)
    assert type(back) is cb.ElasticaSolution
    for k in _FIELDS:
        np.testing.assert_array_equal(getattr(back, k), getattr(statics, k), err_msg=k)
    assert back.stats == statics.stats and back.beam.E == statics.beam.E
    assert back.cable.anchor == statics.cable.anchor
    # the polynomials are re-solved warm on the same mesh: the same discrete solution, so
    # off-grid values agree to rounding (1e-13 m << the 1e-10 residual tolerance)
    s = np.linspace(0.0, paper.TABLE1_BEAM.length, 37)
    np.testing.assert_allclose(back.evaluate(s).y, statics.evaluate(s).y, rtol=0, atol=1e-13)
    # exact sensitivities and the FE stage work on the loaded object and agree to rounding
    np.testing.assert_allclose(back.sensitivity("tension").tip, statics.sensitivity("tension").tip,
                               rtol=1e-9)
    f0 = cb.modal_analysis(cb.build_fe_model(statics, n_elements=8), n_modes=4).frequencies_hz
    f1 = cb.modal_analysis(cb.build_fe_model(back, n_elements=8), n_modes=4).frequencies_hz
    np.testing.assert_allclose(f1, f0, rtol=1e-11)


def test_statics_with_profile_and_no_cable(tmp_path):
    rod = cb.TaperedBeam.from_profile(1.2, ([0.0, 0.6, 0.6, 1.2], [0.01, 0.01, 0.006, 0.006]),
                                      70e9, 2700.0)
    sol = cb.solve_elastica(rod, tip_mass=0.02)
    back = cb.io.load(cb.io.save(sol, tmp_path / "stepped.json"))
    assert back.cable is None
    np.testing.assert_array_equal(back.beam.diameter(np.array([0.3, 0.9])), [0.01, 0.006])
    np.testing.assert_array_equal(back.tip, sol.tip)


@pytest.mark.parametrize("options", [dict(n_intervals=5, grading=1.0), dict(grading=2.5, degree=4),
                                     dict(tol_position=1e-11)])
def test_statics_on_other_meshes_round_trip(tmp_path, options):
    # non-default meshes (uniform, strongly graded, adaptively refined): the loaded solution is
    # the same discrete solution, so off-grid values agree to rounding (1e-14 m), silently
    sol = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(6), tip_mass=paper.TIP_MASS,
                            **options)
    with warnings.catch_warnings():
        warnings.simplefilter("error", cb.InaccurateSolutionWarning)
        back = cb.io.load(cb.io.save(sol, tmp_path / "sol.npz"))
    s = np.linspace(0.0, paper.TABLE1_BEAM.length, 41)
    np.testing.assert_allclose(back.evaluate(s).x, sol.evaluate(s).x, rtol=0, atol=1e-14)
    assert back.error_estimate.tip == sol.error_estimate.tip


def test_tampered_statics_warn(tmp_path, statics):
    # a file whose fields no longer satisfy the equations (an edited digit, another casbeam):
    # load keeps the stored numbers but must say that it could not reproduce them
    path = cb.io.save(statics, tmp_path / "sol.json")
    body = json.loads(path.read_text())
    flds = body["result"]["fields"]
    flds["y"]["__ndarray__"] = [v + 1e-4 for v in flds["y"]["__ndarray__"]]
    path.write_text(json.dumps(body))
    with pytest.warns(cb.InaccurateSolutionWarning, match="reproduced only to"):
        back = cb.io.load(path)
    np.testing.assert_allclose(back.y, statics.y + 1e-4, rtol=0, atol=1e-15)


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_modal_result_round_trip(tmp_path, modes, suffix):
    back = cb.io.load(cb.io.save(modes, tmp_path / f"modes{suffix}"))
    _same_arrays(modes, back)
    # the stored FE model is a working one: the eigenproblem again gives the same modes
    again = cb.modal_analysis(back.model, n_modes=6)
    np.testing.assert_allclose(again.frequencies_hz, modes.frequencies_hz, rtol=1e-12)


def test_study_and_map_round_trip(tmp_path):
    st = cb.tension_sweep(paper.TABLE1_BEAM, np.linspace(0.0, 2.0, 3), cable=paper.cable(2),
                          tip_mass=paper.TIP_MASS, n_modes=4)
    mp = cb.parameter_map(paper.TABLE1_BEAM, ("tension", "tip_mass"),
                          (np.array([0.5, 1.0]), np.array([0.01, 0.02])), cable=paper.cable(2),
                          n_modes=4)
    for obj, name in ((st, "study.npz"), (mp, "map.json")):
        back = cb.io.load(cb.io.save(obj, tmp_path / name))
        _same_arrays(obj, back)
    # a container of results is stored too
    both = cb.io.load(cb.io.save({"study": st, "note": "tension 0-2 N"}, tmp_path / "both.npz"))
    np.testing.assert_array_equal(both["study"].frequencies_hz, st.frequencies_hz)
    assert both["note"] == "tension 0-2 N"


def test_design_round_trip(tmp_path):
    G = cb.paper_plant()
    prob, res = cb.design_controller(G)
    back = cb.io.load(cb.io.save(res, tmp_path / "hinf.npz"))
    _same_arrays(res, back)
    assert back.gamma == res.gamma and back.controller.A.shape == res.controller.A.shape
    # the whole design (problem with its plant and weights) and its evaluation with responses
    ev = cb.evaluate_design(G, (prob, res), t_impulse=1.0, random_duration=1.0)
    for obj, name in (((prob, res), "design.json"), (ev, "evaluation.npz")):
        _same_arrays(obj, cb.io.load(cb.io.save(obj, tmp_path / name)))
    # a loaded plant is a working one: the stored controller closes the loop to the same
    # metrics (the same simulation on bit-identical matrices)
    prob2, res2 = cb.io.load(tmp_path / "design.json")
    ev2 = cb.evaluate_design(prob2.plant, res2.controller, t_impulse=1.0, random_duration=1.0,
                             margins=False)
    assert ev2.rms_ratio == pytest.approx(ev.rms_ratio, rel=1e-12)


def test_bad_paths_and_files(tmp_path, statics):
    with pytest.raises(ValueError, match="path must end in .json or .npz"):
        cb.io.save(statics, tmp_path / "sol.pkl")
    with pytest.raises(FileNotFoundError):
        cb.io.load(tmp_path / "missing.npz")
    np.savez(tmp_path / "plain.npz", x=np.ones(3))
    with pytest.raises(ValueError, match="not a casbeam result file"):
        cb.io.load(tmp_path / "plain.npz")
    (tmp_path / "other.json").write_text('{"a": 1}')
    with pytest.raises(ValueError, match="not a casbeam result file"):
        cb.io.load(tmp_path / "other.json")
    # a file naming a class outside casbeam is refused, never imported
    evil = {"format": "casbeam-result", "version": 1,
            "result": {"__dataclass__": "os:system", "fields": {}}}
    (tmp_path / "evil.json").write_text(json.dumps(evil))
    with pytest.raises(ValueError, match="not a casbeam class"):
        cb.io.load(tmp_path / "evil.json")
    newer = {"format": "casbeam-result", "version": 99, "result": None}
    (tmp_path / "newer.json").write_text(json.dumps(newer))
    with pytest.raises(ValueError, match="upgrade casbeam"):
        cb.io.load(tmp_path / "newer.json")


def test_not_data_is_refused_naming_the_field(tmp_path):
    rod = cb.TaperedBeam.from_profile(1.0, lambda s: 0.01 - 0.004 * np.asarray(s), 70e9, 2700.0)
    sol = cb.solve_elastica(rod, tip_mass=0.01)
    with pytest.raises(TypeError, match="beam.profile"):
        cb.io.save(sol, tmp_path / "callable.json")
    with pytest.raises(TypeError, match=r"result\['f'\]"):
        cb.io.save({"f": print}, tmp_path / "f.json")


def test_save_does_not_mutate(tmp_path, statics):
    before = statics.y.copy(), dict(statics.stats)
    cb.io.save(statics, tmp_path / "a.npz")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a faithful file loads without any warning
        cb.io.load(tmp_path / "a.npz")
    np.testing.assert_array_equal(statics.y, before[0])
    assert statics.stats == before[1]


# ----------------------------------------------------------------------------- damaged files
def _damaged_message(path):
    with pytest.raises(ValueError) as info:
        cb.io.load(path)
    msg = str(info.value)
    assert str(path) in msg  # names the file ...
    return msg


def test_truncated_or_damaged_npz_names_path_and_format(tmp_path, modes):
    good = tmp_path / "modes.npz"
    cb.io.save(modes, good)
    data = good.read_bytes()
    # truncated anywhere (an interrupted copy), empty, or one byte flipped in a member
    cuts = [0, 10, len(data) // 2, len(data) - 1]
    for n in cuts:
        bad = tmp_path / f"cut{n}.npz"
        bad.write_bytes(data[:n])
        msg = _damaged_message(bad)
        assert ".npz zip archive written by casbeam.io.save" in msg  # ... and the format
        assert "truncated" in msg
    rng = np.random.default_rng(0)
    kinds = set()
    for k in range(40):
        b = bytearray(data)
        b[int(rng.integers(30, len(b) - 30))] ^= 0xFF
        bad = tmp_path / f"flip{k}.npz"
        bad.write_bytes(bytes(b))
        try:
            cb.io.load(bad)  # a flip in padding or in a stored float can go unnoticed
        except ValueError as exc:
            assert str(bad) in str(exc)
            kinds.add(str(exc).split("(", 1)[-1].split(":", 1)[0])
        # any other exception type (BadZipFile, zlib.error, EOFError) fails the test
    assert kinds  # the flips did hit compressed members


def test_garbage_and_wrong_kind_files_name_path_and_format(tmp_path, modes):
    (tmp_path / "garbage.npz").write_bytes(b"\x00\x01garbage" * 20)
    assert "NumPy .npz" in _damaged_message(tmp_path / "garbage.npz")
    (tmp_path / "half.json").write_text('{"format": "casbeam-result", "version": 1, "res')
    assert "UTF-8 JSON text" in _damaged_message(tmp_path / "half.json")
    (tmp_path / "binary.json").write_bytes(b"\xff\xfe\x00garbage")
    assert "UTF-8 JSON text" in _damaged_message(tmp_path / "binary.json")
    # an .npz saved under a .json name and the other way round
    cb.io.save(modes, tmp_path / "m.npz")
    (tmp_path / "swapped.json").write_bytes((tmp_path / "m.npz").read_bytes())
    assert "JSON" in _damaged_message(tmp_path / "swapped.json")
    cb.io.save(modes, tmp_path / "m.json")
    (tmp_path / "swapped.npz").write_bytes((tmp_path / "m.json").read_bytes())
    assert "NumPy .npz" in _damaged_message(tmp_path / "swapped.npz")
    # a readable file whose content was edited into nonsense
    body = json.loads((tmp_path / "m.json").read_text())
    body["result"] = {"__ndarray__": [1.0, 2.0]}  # no dtype, no shape
    (tmp_path / "edited.json").write_text(json.dumps(body))
    assert "damaged" in _damaged_message(tmp_path / "edited.json")
    del body["result"]
    (tmp_path / "noresult.json").write_text(json.dumps(body))
    assert "no result" in _damaged_message(tmp_path / "noresult.json")
