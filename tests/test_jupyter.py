"""Results fit Jupyter habits: a one-line ``repr``, an HTML summary table, pickling.

One instance of every public dataclass of casbeam is taken from its own docstring example
(the Examples section runs as a doctest elsewhere; here its statements are executed and the
first object of the class is kept), so a new result class is checked without editing this
file.  A class whose example binds no instance gets one from ``_FALLBACK``.

Checks (issue 12: ``modes`` printed 270 lines, a plant 670, a design 970; ``ModalResult``
could not be pickled):

* ``repr`` is one line of at most ``MAX_REPR`` characters;
* results (not the input/configuration classes) have ``_repr_html_`` returning a table;
* ``pickle.loads(pickle.dumps(x))`` works and gives an object with the same summary (its
  repr), i.e. the numbers that matter survive, for use with process pools and dask.
"""

from __future__ import annotations

import dataclasses
import doctest
import inspect
import pickle
import re
import sys
import warnings

import pytest

import casbeam as cb

#: a summary must fit a notebook line or two; 300 characters is ~3 lines of a narrow cell
MAX_REPR = 300

#: inputs and configuration objects: short dataclass reprs suffice, no HTML table needed
INPUTS = {"TaperedBeam", "Cable", "CalibrationCase", "Actuator", "ModalDamping",
          "RayleighDamping", "Sensor", "DesignWeights"}

#: classes whose docstring example evaluates an expression instead of binding an instance
_FALLBACK = {
    "Cable": lambda: cb.Cable(anchor=(0.040, -0.233), tension=0.98, stiffness=1e3),
    "Actuator": lambda: cb.Actuator(time_constant=0.005),
    "ModalDamping": lambda: cb.ModalDamping(0.02),
    "RayleighDamping": lambda: cb.RayleighDamping(),
    "PretensionResult": lambda: cb.min_pretension_taut(random_duration=1.0),
    # the smallest design of robust_controller's own docstring example (a few s)
    "RobustDesign": lambda: cb.robust_controller(
        cb.paper.TABLE1_BEAM, cb.paper.cable(2), [1.0, 3.0], order=2, tip_mass=cb.paper.TIP_MASS,
        fe_options={"tip_mass": cb.paper.REPRODUCED_TIP_MASS,
                    "cable_ground": cb.paper.REPRODUCED_CABLE_GROUND},
        weights=cb.paper_weights(), n_random=0, riccati_starts=1, max_iter=60, t_impulse=2.0,
        random_duration=2.0),
}

#: gaps in classes owned by other parts of the code base at the time of writing
#: (xfail, not strict: they pass as soon as the class gets its summary)
KNOWN_GAPS: dict[str, tuple[set, str]] = {}


def _public_dataclasses():
    for name in cb.__all__:
        obj = getattr(cb, name)
        if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
            yield name


_CACHE: dict[str, object] = {}


def _instance(name):
    if name in _CACHE:
        return _CACHE[name]
    cls = getattr(cb, name)
    found = None
    doc = cls.__doc__ or ""
    parts = re.split(r"^\s*Examples\n\s*-{8,}\n", doc, flags=re.M)
    if name not in _FALLBACK and len(parts) > 1:
        glob = dict(sys.modules[cls.__module__].__dict__)  # what the doctest sees
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for ex in doctest.DocTestParser().get_examples(parts[1]):
                if ex.options.get(doctest.SKIP):
                    continue
                exec(compile(ex.source, f"{name} example", "exec"), glob)
                found = next((v for v in glob.values() if isinstance(v, cls)), None)
                if found is not None:
                    break
    if found is None:
        if name not in _FALLBACK:
            pytest.fail(f"{name}: its docstring example binds no instance; add a _FALLBACK")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = _FALLBACK[name]()
    _CACHE[name] = found
    return found


def _params(check):
    for name in _public_dataclasses():
        checks, reason = KNOWN_GAPS.get(name, (set(), ""))
        marks = [pytest.mark.xfail(reason=reason, strict=False)] if check in checks else []
        yield pytest.param(name, marks=marks, id=name)


@pytest.mark.parametrize("name", list(_params("repr")))
def test_repr_is_one_short_line(name):
    text = repr(_instance(name))
    assert "\n" not in text, f"{name} repr has {text.count(chr(10)) + 1} lines"
    assert len(text) <= MAX_REPR, f"{name} repr has {len(text)} characters: {text[:120]}..."
    assert text.startswith(name), text[:80]


@pytest.mark.parametrize("name", [p for p in _params("html") if p.values[0] not in INPUTS])
def test_result_has_an_html_table(name):
    obj = _instance(name)
    html = getattr(obj, "_repr_html_", None)
    assert html is not None, f"{name} has no _repr_html_"
    text = html()
    assert isinstance(text, str) and text.lstrip().startswith("<table") and "</table>" in text
    assert "<td" in text, f"{name}: empty summary table"


@pytest.mark.parametrize("name", list(_params("pickle")))
def test_pickle_round_trip(name):
    obj = _instance(name)
    back = pickle.loads(pickle.dumps(obj))
    assert type(back) is type(obj)
    assert repr(back) == repr(obj)


def test_every_public_dataclass_is_covered():
    # guard against a vacuous pass: the parametrisations above must see the result classes
    names = set(_public_dataclasses())
    for must in ("ElasticaSolution", "ModalResult", "StudyResult", "StudyMap", "BeamPlant",
                 "HinfResult", "DesignCaseResult", "FEModel"):
        assert must in names, must
    assert len(names) > 30
