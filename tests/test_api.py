"""Cross-cutting checks of the public API: input validation, no input mutation, docstrings.

These do not test physics; they pin the boundary contract that every public function
raises ValueError/TypeError naming the offending argument (never a silent NaN, an
extrapolated value or an obscure numpy/LAPACK error) and never writes into the caller's
arrays.
"""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest

import casbeam as cb

NAN, INF = float("nan"), float("inf")


@pytest.fixture(scope="module")
def rod():
    return cb.TaperedBeam(length=1.0, d_root=0.01, d_tip=0.005, E=40e9, rho=1900.0)


@pytest.fixture(scope="module")
def static(rod):
    return cb.solve_elastica(rod, tip_mass=0.01)


@pytest.fixture(scope="module")
def fe(static):
    return cb.build_fe_model(static, n_elements=4)


def _G():
    return cb.LTISystem([[-1.0, 0.0], [0.0, -2.0]], np.eye(2), np.eye(2), np.zeros((2, 2)))


_M, _K = np.eye(2), np.diag([1.0, 4.0])
_BW, _BU, _CQ = np.ones((2, 1)), np.ones(2), np.eye(2)

# (case id, argument name the message must contain, exception type, call(rod, static, fe))
# Every case below was a gap found in the API review (silent extrapolation/NaN, a numpy
# reshape error or a LAPACK error instead of a named ValueError/TypeError).
BAD_INPUTS = [
    ("diameter-nan", "s", ValueError, lambda r, s, f: r.diameter(NAN)),
    ("diameter-beyond-tip", "s", ValueError, lambda r, s, f: r.diameter(2.0)),
    ("diameter-negative", "s", ValueError, lambda r, s, f: r.diameter([0.0, -0.5])),
    ("area-beyond-tip", "s", ValueError, lambda r, s, f: r.area(1.5)),
    ("area_integral-nan", "s", ValueError, lambda r, s, f: r.area_integral(NAN)),
    ("fe-orientation-zero", "orientation", ValueError,
     lambda r, s, f: cb.build_fe_model(s, n_elements=4, orientation=(0.0, 0.0, 0.0))),
    ("fe-cable_stiffness-nan", "cable_stiffness", ValueError,
     lambda r, s, f: cb.build_fe_model(s, n_elements=4, cable_stiffness=NAN)),
    ("fe-cable_stiffness-negative", "cable_stiffness", ValueError,
     lambda r, s, f: cb.build_fe_model(s, n_elements=4, cable_stiffness=-1.0)),
    ("modal-tol-zero", "tol", ValueError, lambda r, s, f: cb.modal_analysis(f, 2, tol=0.0)),
    ("modal-tol-nan", "tol", ValueError, lambda r, s, f: cb.modal_analysis(f, 2, tol=NAN)),
    ("modal-sigma-nan", "sigma", ValueError,
     lambda r, s, f: cb.modal_analysis(f, 2, sigma=NAN)),
    ("modal-sigma-inf", "sigma", ValueError,
     lambda r, s, f: cb.modal_analysis(f, 2, method="sparse", sigma=INF)),
    ("similarity_transform-singular", "T", ValueError,
     lambda r, s, f: cb.lti.similarity_transform(_G(), np.zeros((2, 2)))),
    ("parallel-shapes", "sys2", ValueError,
     lambda r, s, f: cb.lti.parallel(_G(), cb.lti.static_gain(np.ones((3, 3))))),
    ("highpass-crossover-nan", "crossover", ValueError,
     lambda r, s, f: cb.highpass_weight(100.0, NAN, 0.5)),
    ("highpass-order-zero", "order", ValueError,
     lambda r, s, f: cb.highpass_weight(100.0, 1.0, 0.5, 0)),
    ("lowpass-crossover-negative", "crossover", ValueError,
     lambda r, s, f: cb.lowpass_weight(0.5, -1.0, 100.0)),
    ("plant_from_arrays-M-shape", "K", ValueError,
     lambda r, s, f: cb.plant_from_arrays(np.eye(3), _K, _BW, _BU, _CQ)),
    ("plant_from_arrays-B_w-shape", "B_w", ValueError,
     lambda r, s, f: cb.plant_from_arrays(_M, _K, np.ones((3, 1)), _BU, _CQ)),
    ("plant_from_arrays-b_u-shape", "b_u", ValueError,
     lambda r, s, f: cb.plant_from_arrays(_M, _K, _BW, np.ones(3), _CQ)),
    ("plant_from_arrays-C_q-shape", "C_q", ValueError,
     lambda r, s, f: cb.plant_from_arrays(_M, _K, _BW, _BU, np.ones((2, 3)))),
    ("plant_from_arrays-M-asymmetric", "M", ValueError,
     lambda r, s, f: cb.plant_from_arrays([[1.0, 2.0], [0.0, 1.0]], _K, _BW, _BU, _CQ)),
    ("structural_model-K-asymmetric", "K", ValueError,
     lambda r, s, f: cb.structural_model(_M, [[1.0, 0.5], [0.0, 4.0]], _BW, _CQ)),
    ("beam_plant-model-type", "model", TypeError, lambda r, s, f: cb.beam_plant("x")),
    ("noise-n_samples-str", "n_samples", TypeError,
     lambda r, s, f: cb.band_limited_noise("x", 1e-3)),
    ("noise-n_samples-fraction", "n_samples", ValueError,
     lambda r, s, f: cb.band_limited_noise(100.5, 1e-3)),
    ("noise-order-zero", "order", ValueError,
     lambda r, s, f: cb.band_limited_noise(100, 1e-3, order=0)),
    ("settling_time-y-nan", "y", ValueError,
     lambda r, s, f: cb.settling_time([0.0, 1.0, 2.0], [1.0, NAN, 0.0])),
    ("settling_time-t-unordered", "t", ValueError,
     lambda r, s, f: cb.settling_time([0.0, 2.0, 1.0], [1.0, 0.5, 0.0])),
    ("save-suffix", "path", ValueError, lambda r, s, f: cb.io.save(s, "result.pkl")),
    ("load-suffix", "path", ValueError, lambda r, s, f: cb.io.load("result.txt")),
    ("save-not-data", "result", TypeError, lambda r, s, f: cb.io.save(print, "x.json")),
    ("plot_frequency_branches-branches", "branches", ValueError,
     lambda r, s, f: cb.plot_frequency_branches(_study(r), branches=[7])),
    ("plot_frequency_branches-values-shape", "values", ValueError,
     lambda r, s, f: cb.plot_frequency_branches(_study(r), values=np.ones((3, 3)))),
]


def _study(rod):
    return cb.parameter_study(rod, "tip_mass", [0.0, 0.01], n_elements=4, n_modes=2)


@pytest.mark.parametrize("arg, exc, call", [c[1:] for c in BAD_INPUTS],
                         ids=[c[0] for c in BAD_INPUTS])
def test_bad_input_names_the_argument(rod, static, fe, arg, exc, call):
    with pytest.raises(exc) as info:
        call(rod, static, fe)
    assert arg in str(info.value), str(info.value)


def test_diameter_accepts_the_closed_interval(rod):
    # the range check must not reject the end points or round-off just past them
    # (1e-12 relative is 1000x inside the accepted 1e-9): same values as before the check
    assert rod.diameter(0.0) == rod.d_root
    assert rod.diameter(rod.length * (1 + 1e-12)) == pytest.approx(rod.d_tip, rel=1e-9)
    assert rod.area_integral(rod.length) > 0.0


def test_inputs_are_not_mutated(rod):
    # the library copies array inputs; write-back into them would corrupt a user's data
    A = np.array([[-1.0, 0.0], [0.0, -2.0]])
    G = cb.LTISystem(A, np.eye(2), np.eye(2), np.zeros((2, 2)))
    A[0, 0] = 5.0
    assert G.A[0, 0] == -1.0  # no aliasing either

    M, K = np.eye(2), np.diag([1.0, 4.0])
    Bw, bu, Cq = np.ones((2, 1)), np.ones(2), np.eye(2)
    saved = [a.copy() for a in (M, K, Bw, bu, Cq)]
    cb.plant_from_arrays(M, K, Bw, bu, Cq)
    for a, b in zip((M, K, Bw, bu, Cq), saved):
        np.testing.assert_array_equal(a, b)

    t = np.linspace(0.0, 1.0, 51)
    u, x0 = np.ones((51, 2)), np.ones(2)
    saved = [a.copy() for a in (t, u, x0)]
    cb.simulate_linear(G, t, u, x0)
    cb.settling_time(t, np.exp(-t))
    for a, b in zip((t, u, x0), saved):
        np.testing.assert_array_equal(a, b)

    xyz = np.c_[np.linspace(0.0, 1.0, 6), np.zeros(6), np.zeros(6)]
    saved = xyz.copy()
    cb.build_fe_model_from_geometry(rod, xyz)
    np.testing.assert_array_equal(xyz, saved)


def _public_callables():
    for name in cb.__all__:
        obj = getattr(cb, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield name, obj


@pytest.mark.parametrize("name, obj", list(_public_callables()))
def test_public_callable_has_docstring(name, obj):
    # inspect.getdoc would inherit a base class's text; a class must document itself
    doc = obj.__doc__ if inspect.isclass(obj) else inspect.getdoc(obj)
    assert doc and doc.strip(), f"{name} has no docstring"
    # @dataclass fills a missing class docstring with the bare signature "Name(field: ...)"
    assert not doc.startswith(f"{obj.__name__}("), f"{name} has only the dataclass signature"


@pytest.mark.parametrize("name, obj", list(_public_callables()))
def test_public_callable_has_examples_section(name, obj):
    # issue 7: numpydoc docstrings "with units and examples" on every public function and
    # class; the section header (title + dashes) is required, not just the word
    doc = obj.__doc__ if inspect.isclass(obj) else inspect.getdoc(obj)
    assert doc and re.search(r"^\s*Examples\n\s*-{8,}\n", doc, flags=re.M), (
        f"{name} has no numpydoc 'Examples' section")
    # the section must hold runnable code (a doctest prompt), not only prose
    section = re.split(r"^\s*Examples\n\s*-{8,}\n", doc, flags=re.M)[1]
    assert ">>> " in section, f"{name}'s Examples section has no >>> example"


def test_public_list_is_not_empty():
    # guard for the parametrised docstring test above: an empty __all__ would pass vacuously
    assert len(list(_public_callables())) > 100
