"""What ``casbeam reproduce`` shares between its design cases changes no number.

The report runs several designs on one paper plant (LMI and Riccati of each variant): inside
``paper_case._sharing_plants`` they get the same plant object, and the open-loop tests (two
simulations and the open loop's H-infinity / H2 norms) and the gate's open-loop numbers are
computed once per plant object (``metrics._open_loop``).  The open loop does not depend on
the controller, so every number must be *bit-identical* to separate runs: the comparisons
below are exact (``==``), not within a tolerance.  The robustness sweep and the pretension
search skip the norms they never report (``norms=False``): the responses are identical too.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

import casbeam as cb
from casbeam.control import metrics
from casbeam.control.paper_case import _PlantSource, _sharing_plants

SHORT = {"t_impulse": 1.0, "random_duration": 1.0}      # [s]: the protocol, shortened


def _same(a: dict, b: dict):
    assert a.keys() == b.keys()
    for k, v in a.items():
        if k == "synthesis_time_s":        # wall time
            continue
        if isinstance(v, float) and math.isnan(v):
            assert math.isnan(b[k]), k
        else:
            assert v == b[k], k


@pytest.fixture(scope="module")
def cases():
    W = cb.paper_weights()
    W2 = dataclasses.replace(W, control_dc=2 * W.control_dc, control_hf=2 * W.control_hf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cb.errors.DesignWarning)   # the tuned weights miss slack
        alone = [cb.paper_design_case(method="riccati", weights=w, **SHORT) for w in (W, W2)]
        with _sharing_plants():
            shared = [cb.paper_design_case(method="riccati", weights=w, **SHORT) for w in (W, W2)]
    return alone, shared


def test_shared_design_cases_share_the_plant_and_the_open_loop(cases):
    alone, (a, b) = cases
    assert a.problem.plant is b.problem.plant
    assert alone[0].problem.plant is not alone[1].problem.plant     # outside: one plant each
    for key in ("impulse_open", "random_open"):
        assert a.responses[key] is b.responses[key]
    # two controllers: the closed loops differ (the sharing did not copy those)
    assert a.rms_ratio != b.rms_ratio


def test_sharing_changes_no_number(cases):
    alone, shared = cases
    for x, y in zip(alone, shared):
        _same(x.as_dict(), y.as_dict())
        for key in x.responses:
            np.testing.assert_array_equal(x.responses[key].tip, y.responses[key].tip)


def test_sharing_is_scoped_to_the_block():
    with _sharing_plants():
        p = _PlantSource("table1").plant()
        assert _PlantSource("table1").plant() is p
        assert _PlantSource("table1").plant(tension=2.0) is not p    # another operating point
    assert _PlantSource("table1").plant() is not p


def test_without_norms_the_responses_and_metrics_are_the_same(cases):
    (case, _), _ = cases
    G, K = case.problem.plant, case.controller
    m, resp = metrics._tests(G, K, **SHORT)
    m0, resp0 = metrics._tests(G, K, norms=False, **SHORT)
    norms = {"hinf_norm", "h2_norm", "hinf_norm_open", "h2_norm_open"}
    d, d0 = m.as_dict(), m0.as_dict()
    assert all(math.isnan(d0[k]) for k in norms) and all(d[k] > 0 for k in norms)
    _same({k: v for k, v in d.items() if k not in norms},
          {k: v for k, v in d0.items() if k not in norms})
    for key in resp:
        np.testing.assert_array_equal(resp[key].tip, resp0[key].tip)


def test_a_given_disturbance_or_an_unseeded_test_is_not_kept():
    # kept results are keyed by the protocol; a disturbance object (its identity is not its
    # content) or seed=None (new forces every call) must be simulated again
    G = cb.paper_plant()
    d = cb.random_disturbance(0.5, 1e-3, seed=1)
    _, r1 = metrics._tests(G, None, t_impulse=0.2, random=d, norms=False)
    _, r2 = metrics._tests(G, None, t_impulse=0.2, random=d, norms=False)
    assert r1["random_open"] is not r2["random_open"]
    _, u1 = metrics._tests(G, None, t_impulse=0.2, random_duration=0.5, random_seed=None,
                           norms=False)
    _, u2 = metrics._tests(G, None, t_impulse=0.2, random_duration=0.5, random_seed=None,
                           norms=False)
    assert not np.array_equal(u1["random_open"].tip, u2["random_open"].tip)
    _, s1 = metrics._tests(G, None, t_impulse=0.2, random_duration=0.5, norms=False)
    _, s2 = metrics._tests(G, None, t_impulse=0.2, random_duration=0.5, norms=False)
    assert s1["random_open"] is s2["random_open"]                  # seeded default: kept
