"""Parameter studies: tracking, sensitivities along the path, executor == serial."""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import casbeam as cb
from casbeam import paper


@pytest.fixture(scope="module")
def sweep():
    return cb.tension_sweep(paper.TABLE1_BEAM, np.linspace(0.0, 5.0, 11), cable=paper.cable(2),
                            tip_mass=paper.TIP_MASS, chunk_size=4)


def test_sweep_matches_pointwise_solutions(sweep):
    # endpoints recomputed independently (cold static solve, fresh FE and modal analysis)
    for k in (0, 10):
        P = sweep.values[k]
        st = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2, tension=P),
                               tip_mass=paper.TIP_MASS)
        f = cb.modal_analysis(cb.build_fe_model(st)).frequencies_hz
        idx = sweep.mode_index[k]
        # same equilibrium to the static tolerance (1e-10): 1e-8 relative on frequencies
        np.testing.assert_allclose(sweep.frequencies_hz[k], f[idx], rtol=1e-8)
        np.testing.assert_allclose(sweep.tip[k], st.tip, atol=1e-9)


def test_branch_sensitivity_integrates_to_frequency_change(sweep):
    # trapezoidal integral of df/dP along each tracked branch = frequency change (step 0.5 N,
    # error O(h^2 f'''): 1 % of the total change is a safe bound measured at ~0.1 %)
    P = sweep.values
    dfd = sweep.dfdp["tension"]
    integral = np.sum(0.5 * (dfd[1:] + dfd[:-1]) * np.diff(P)[:, None], axis=0)
    change = sweep.frequencies_hz[-1] - sweep.frequencies_hz[0]
    np.testing.assert_allclose(integral, change, atol=0.01 * np.abs(change).max())


def test_tracking_keeps_planes(sweep):
    # the in-plane / out-of-plane character is preserved by MAC tracking (planar problem)
    assert np.all(sweep.planes == sweep.planes[0][None, :])
    assert np.all(sweep.mac[1:] > 0.9)


def test_executor_equals_serial(sweep):
    with ProcessPoolExecutor(2) as ex:
        par = cb.tension_sweep(paper.TABLE1_BEAM, np.linspace(0.0, 5.0, 11),
                               cable=paper.cable(2), tip_mass=paper.TIP_MASS, chunk_size=4,
                               executor=ex)
    # same chunks, same arithmetic: identical results
    np.testing.assert_array_equal(par.frequencies_hz, sweep.frequencies_hz)
    np.testing.assert_array_equal(par.dfdp["tension"], sweep.dfdp["tension"])
    np.testing.assert_array_equal(par.mode_index, sweep.mode_index)
    np.testing.assert_array_equal(par.tip, sweep.tip)


def test_other_parameter_and_map():
    st = cb.parameter_study(paper.TABLE1_BEAM, "tip_mass", [0.0, 0.01, 0.02],
                            cable=paper.cable(2), n_modes=4)
    # heavier tip -> every branch lower (more mass, and the first-order shape effect is small)
    assert np.all(np.diff(st.frequencies_hz, axis=0) < 0)
    assert np.all(st.dfdp["tip_mass"] < 0)
    mp = cb.parameter_map(paper.TABLE1_BEAM, ("tension", "tip_mass"),
                          ([0.0, 1.0], [0.0, 0.015]), cable=paper.cable(2), n_modes=4)
    assert mp.frequencies_hz.shape == (2, 2, 4)
    st2 = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2, tension=1.0), tip_mass=0.015)
    f = cb.modal_analysis(cb.build_fe_model(st2), 4).frequencies_hz
    np.testing.assert_allclose(np.sort(mp.frequencies_hz[1, 1]), f, rtol=1e-8)


def test_dataframe_optional(sweep):
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="needs pandas"):
            sweep.to_dataframe()
    else:
        df = sweep.to_dataframe()
        assert len(df) == 11 * 10 and "dfd_tension" in df


def test_plots(sweep):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ax = cb.plot_study_frequencies(sweep)
    assert len(ax.lines) == 10
    ax = cb.plot_study_sensitivities(sweep)
    assert len(ax.lines) == 10
    ax = cb.plot_study_shapes(sweep, every=5)
    np.testing.assert_allclose(ax.lines[-1].get_ydata()[-1], sweep.tip[10, 1])
    ax = cb.plot_mode_shape_3d(sweep.modal[3], 1)
    assert ax.name == "3d"
    plt.close("all")


def test_bad_input():
    with pytest.raises(ValueError, match="parameter must be one of"):
        cb.parameter_study(paper.TABLE1_BEAM, "length", [1.0])
    with pytest.raises(ValueError, match="tension"):
        cb.tension_sweep(paper.TABLE1_BEAM, [-1.0], cable=paper.cable(2))
    with pytest.raises(TypeError, match="executor"):
        cb.tension_sweep(paper.TABLE1_BEAM, [1.0], cable=paper.cable(2), executor=3)
    with pytest.raises(ValueError, match="chunk_size"):
        cb.tension_sweep(paper.TABLE1_BEAM, [1.0], cable=paper.cable(2), chunk_size=0)


# ---------------------------------------------------------------------------------- issues 12, 13
import pickle  # noqa: E402

from casbeam.sensitivity import studies as _studies  # noqa: E402


def test_dask_local_cluster_equals_serial(sweep):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as lc, distributed.Client(lc) as client:
        par = cb.tension_sweep(paper.TABLE1_BEAM, np.linspace(0.0, 5.0, 11), cable=paper.cable(2),
                               tip_mass=paper.TIP_MASS, chunk_size=4,
                               executor=client.get_executor())
        assert _studies._n_workers(client.get_executor()) == 2
    # the same chunks on other processes: the same arithmetic, bit-identical
    np.testing.assert_array_equal(par.frequencies_hz, sweep.frequencies_hz)
    np.testing.assert_array_equal(par.dfdp["tension"], sweep.dfdp["tension"])
    np.testing.assert_array_equal(par.tip, sweep.tip)


def test_auto_chunks_keep_every_worker_busy():
    with ProcessPoolExecutor(2) as ex:
        # 100 points on 2 workers: 4 chunks (2 per worker); a fixed 50 gave 2, so a third
        # worker would have idled
        assert _studies._chunk_size("auto", 100, ex) == 25
        assert _studies._chunk_size("auto", 12, ex) == _studies.MIN_CHUNK
        P = np.linspace(0.0, 4.0, 20)
        kw = dict(cable=paper.cable(2), tip_mass=paper.TIP_MASS, n_modes=4)
        par = cb.tension_sweep(paper.TABLE1_BEAM, P, executor=ex, **kw)     # chunks of 10
    with ProcessPoolExecutor(4) as ex4:
        assert _studies._chunk_size("auto", 100, ex4) == 13                 # 8 chunks
    assert _studies._chunk_size("auto", 100, None) == _studies.CHUNK_SIZE
    same = cb.tension_sweep(paper.TABLE1_BEAM, P, chunk_size=10, **kw)
    np.testing.assert_array_equal(par.frequencies_hz, same.frequencies_hz)
    # other chunking = other cold starts: equal to the static solver's accuracy (1e-10
    # residual moves frequencies by ~1e-12 relative; 1e-9 leaves margin)
    one = cb.tension_sweep(paper.TABLE1_BEAM, P, **kw)
    np.testing.assert_allclose(par.frequencies_hz, one.frequencies_hz, rtol=1e-9)
    with pytest.raises(ValueError, match="chunk_size"):
        cb.tension_sweep(paper.TABLE1_BEAM, P, chunk_size="big", **kw)


def test_progress_bar_counts_every_point(capsys):
    pytest.importorskip("tqdm")
    cb.tension_sweep(paper.TABLE1_BEAM, [0.0, 1.0, 2.0], cable=paper.cable(2),
                     tip_mass=paper.TIP_MASS, n_modes=2, progress=True, chunk_size=2)
    assert "3/3" in capsys.readouterr().err


def test_map_dataframe_matches_the_arrays():
    pytest.importorskip("pandas")
    mp = cb.parameter_map(paper.TABLE1_BEAM, ("tension", "tip_mass"),
                          ([0.0, 1.0, 2.0], [0.01, 0.02]), cable=paper.cable(2), n_modes=3)
    df = mp.to_dataframe()
    assert len(df) == 3 * 2 * 3
    row = df[(df.i == 2) & (df.j == 1) & (df.branch == 1)].iloc[0]
    assert row.tension == 2.0 and row.tip_mass == 0.02
    assert row.frequency_hz == mp.frequencies_hz[2, 1, 1]
    assert row.dfd_tip_mass == mp.dfdp["tip_mass"][2, 1, 1]
    assert row.tip_y == mp.tip[2, 1, 1]
    text = repr(mp)
    assert "\n" not in text and "tension/tip_mass" in text


def test_study_results_pickle_with_short_repr(sweep):
    back = pickle.loads(pickle.dumps(sweep))
    np.testing.assert_array_equal(back.frequencies_hz, sweep.frequencies_hz)
    assert "\n" not in repr(sweep) and "<table>" in sweep._repr_html_()


def test_study_mesh_is_validated_up_front():
    with pytest.raises(ValueError, match="fixed mesh"):
        cb.tension_sweep(paper.TABLE1_BEAM, [1.0], cable=paper.cable(2), n_elements="auto")
    with pytest.raises(ValueError, match=r"allowed: 1\.\."):
        cb.tension_sweep(paper.TABLE1_BEAM, [1.0], cable=paper.cable(2), n_elements=10**7)
    with pytest.raises(ValueError, match="n_modes"):
        cb.tension_sweep(paper.TABLE1_BEAM, [1.0], cable=paper.cable(2), n_modes=0)
    with pytest.raises(ValueError, match="n_shape"):
        cb.parameter_study(paper.TABLE1_BEAM, "tension", [1.0], cable=paper.cable(2), n_shape=1)
    with pytest.raises(TypeError, match="progress"):
        cb.tension_sweep(paper.TABLE1_BEAM, [1.0], cable=paper.cable(2), progress="yes")
    with pytest.raises(TypeError, match="with_sensitivity"):
        cb.tension_sweep(paper.TABLE1_BEAM, [1.0], cable=paper.cable(2), with_sensitivity="no")


# ---------------------------------------------------------------------------------- issue 20
TUBE = cb.TaperedBeam(1.2, 0.016, 0.006, 70e9, 2700.0, wall=0.001)
BORE = cb.TaperedBeam(1.2, 0.016, 0.006, 70e9, 2700.0, d_inner_root=0.012, d_inner_tip=0.003)
TUBE_LOADS = dict(cable=cb.Cable((0.1, -0.4), 3.0), tip_mass=0.01)


@pytest.mark.parametrize("rod, name, values", [
    (TUBE, "wall", [0.0008, 0.0009, 0.0010, 0.0011, 0.0012]),
    (BORE, "d_inner_root", [0.011, 0.0115, 0.012, 0.0125, 0.013]),
    (BORE, "d_inner_tip", [0.002, 0.0025, 0.003, 0.0035, 0.004]),
])
def test_study_over_the_wall_and_the_bore(rod, name, values):
    st = cb.parameter_study(rod, name, values, **TUBE_LOADS, n_elements=10, n_modes=4)
    # the middle point recomputed independently: cold solve, fresh FE model and modes
    sol = cb.solve_elastica(rod.replace(**{name: values[2]}), **TUBE_LOADS)
    f = cb.modal_analysis(cb.build_fe_model(sol, n_elements=10), 4).frequencies_hz
    # same equilibrium to the static tolerance (1e-10): 1e-8 relative on frequencies
    np.testing.assert_allclose(np.sort(st.frequencies_hz[2]), f, rtol=1e-8)
    # the exact d f / d p along the branches integrates (trapezoid, step h) to the change:
    # error O(h^2 f''') measured ~1e-3 of the change; 2 % is a safe bound
    dfd = st.dfdp[name]
    integral = np.sum(0.5 * (dfd[1:] + dfd[:-1]) * np.diff(values)[:, None], axis=0)
    change = st.frequencies_hz[-1] - st.frequencies_hz[0]
    np.testing.assert_allclose(integral, change, atol=0.02 * np.abs(change).max())
    assert np.abs(change).max() > 1e-3 * np.abs(st.frequencies_hz[0]).max()   # not a no-op


def test_map_over_the_wall_and_bad_tube_parameters():
    mp = cb.parameter_map(TUBE, ("wall", "tension"), ([0.0008, 0.0012], [1.0, 3.0]),
                          **TUBE_LOADS, n_elements=8, n_modes=3)
    assert mp.frequencies_hz.shape == (2, 2, 3)
    # with the tip mass a thicker wall adds more stiffness (I ~ t) than vibrating mass
    # (the rod's A ~ t is a part of it only): the first frequency rises
    assert np.all(mp.frequencies_hz[1, :, 0] > mp.frequencies_hz[0, :, 0])
    with pytest.raises(ValueError, match="'wall' needs a hollow tube.*this beam is solid"):
        cb.parameter_study(paper.TABLE1_BEAM, "wall", [1e-3], cable=paper.cable(2))
    with pytest.raises(ValueError, match="'d_inner_root' needs a hollow tube.*constant wall"):
        cb.parameter_map(TUBE, ("d_inner_root", "tension"), ([0.001], [1.0]), **TUBE_LOADS)
    with pytest.raises(ValueError, match=r"parameter must be one of .*tubes also"):
        cb.parameter_study(TUBE, "inner", [1e-3], **TUBE_LOADS)
