"""Parameter studies: frequency branches along a path in parameter space.

Public names are re-exported by :mod:`casbeam.sensitivity`; this module builds on
:mod:`casbeam.sensitivity.core` only (no import cycle).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..beam import Cable, TaperedBeam
from ..elastica._solve import solve_elastica_chained
from ..fem import build_fe_model
from ..fem._model import _check_n_elements
from ..modal import modal_analysis, track_modes
from .core import (
    SENSITIVITY_PARAMETERS,
    TUBE_SENSITIVITY_PARAMETERS,
    _check_fe_options,
    _get_parameter,
    _set_parameter,
    frequency_sensitivities,
)

__all__ = [
    "StudyMap",
    "StudyResult",
    "parameter_map",
    "parameter_study",
    "tension_sweep",
]

#: Points per chunk of a serial study (each chunk starts cold and warm-starts inside).
CHUNK_SIZE = 50

#: With an executor, ``chunk_size="auto"`` cuts the path into this many chunks per worker
#: (two, so a slower worker or chunk does not leave the other idle for long) ...
CHUNKS_PER_WORKER = 2
#: ... but never below this many points per chunk: each chunk starts cold (about one warm
#: point's cost) and its first warm steps are longer; 100 paper points serially cost 0.30 s
#: in chunks of 50, 0.33 s of 25, 0.35 s of 13, 0.45 s of 5.
MIN_CHUNK = 10


@dataclass(frozen=True, eq=False)
class _LightModel:
    """Picklable stand-in for an FEModel inside study results (what plots and MAC need)."""

    M: Any
    dof_map: np.ndarray
    node_coords: np.ndarray
    s_nodes: np.ndarray

    @property
    def n_nodes(self) -> int:
        return int(self.node_coords.shape[0])


@dataclass(frozen=True, eq=False, repr=False)
class StudyResult(SummaryMixin):
    """Frequencies, tracked branches and sensitivities along a parameter path.

    Branch ``b`` is the mode ``b`` of the first point, followed by MAC
    (:func:`casbeam.track_modes`) so crossings keep the mode's identity.

    Attributes
    ----------
    parameter : str or tuple of str
        Swept parameter(s).
    values : ndarray (n,) or (n, k)
        Parameter values [SI] in path order.
    frequencies_hz : ndarray (n, n_branches)
        Branch frequencies [Hz].
    planes : ndarray of str (n, n_branches)
        Plane of each branch at each point.
    mode_index : ndarray of int (n, n_branches)
        Index of the branch's mode in that point's modal analysis.
    mac : ndarray (n, n_branches)
        MAC with the previous point (1 at the first point).
    dfdp : dict of str -> ndarray (n, n_branches)
        Exact ``d f / d p`` of each branch [Hz per SI unit] for each swept parameter
        (empty if ``with_sensitivity=False``).
    degenerate : ndarray of bool (n, n_branches)
        True where the branch's mode is in a degenerate cluster (``dfdp`` is then the
        projected one-sided derivative).
    tip : ndarray (n, 2)
        Static tip position [m].
    tip_angle : ndarray (n,)
        Static tip angle [rad].
    s_shape : ndarray (k,)
        Arc lengths [m] of the stored static shapes.
    shape_x, shape_y : ndarray (n, k)
        Static deformed shapes [m].
    modal : tuple of ModalResult
        Per-point modal results (mode shapes; ``model`` is a light stand-in with
        ``M``, ``dof_map``, ``node_coords``, ``s_nodes``).
    time : float
        Wall time [s].

    Examples
    --------
    Get one from :func:`parameter_study` or :func:`tension_sweep`:

    >>> import numpy as np, casbeam
    >>> st = casbeam.tension_sweep(casbeam.paper.TABLE1_BEAM, np.linspace(0.0, 2.0, 3),
    ...                            cable=casbeam.paper.cable(2), tip_mass=0.015, n_modes=4)
    >>> st.frequencies_hz.shape, st.tip.shape          # [Hz], [m]
    ((3, 4), (3, 2))
    >>> st.planes[0].tolist()
    ['out-of-plane', 'in-plane', 'out-of-plane', 'in-plane']
    >>> bool(st.frequencies_hz[-1, 1] < st.frequencies_hz[0, 1])   # 1st in-plane softens [Hz]
    True
    """

    parameter: Any
    values: np.ndarray
    frequencies_hz: np.ndarray
    planes: np.ndarray
    mode_index: np.ndarray
    mac: np.ndarray
    dfdp: dict
    degenerate: np.ndarray
    tip: np.ndarray
    tip_angle: np.ndarray
    s_shape: np.ndarray
    shape_x: np.ndarray
    shape_y: np.ndarray
    modal: tuple = field(repr=False)
    time: float = 0.0

    def _summary(self):
        v = self.values
        return [("parameter", self.parameter if isinstance(self.parameter, str)
                 else "/".join(self.parameter)), ("points", len(self)),
                ("range", [float(np.min(v)), float(np.max(v))] if v.ndim == 1 else v.shape),
                ("n_branches", self.n_branches), ("sensitivities", list(self.dfdp)),
                ("time_s", self.time)]

    def __len__(self) -> int:
        return int(self.frequencies_hz.shape[0])

    @property
    def n_branches(self) -> int:
        return int(self.frequencies_hz.shape[1])

    @property
    def branch_planes(self) -> np.ndarray:
        """Majority plane of each branch along the path."""
        inp = (self.planes == "in-plane").mean(axis=0) >= 0.5
        return np.where(inp, "in-plane", "out-of-plane")

    def to_dataframe(self):
        """Long-format :class:`pandas.DataFrame` (one row per point and branch).

        Columns: the parameter name(s), ``branch``, ``frequency_hz``, ``plane``, ``mac``,
        ``degenerate``, ``tip_x``, ``tip_y`` and ``dfd_<parameter>`` for each sensitivity.

        Raises
        ------
        ImportError
            If pandas is not installed (it is an optional dependency).
        """
        pd = _pandas("StudyResult")
        n, nb = self.frequencies_hz.shape
        names = (self.parameter,) if isinstance(self.parameter, str) else tuple(self.parameter)
        vals = self.values.reshape(n, -1)
        cols = {nm: np.repeat(vals[:, k], nb) for k, nm in enumerate(names)}
        cols.update(branch=np.tile(np.arange(nb), n), frequency_hz=self.frequencies_hz.ravel(),
                    plane=self.planes.ravel(), mac=self.mac.ravel(),
                    degenerate=self.degenerate.ravel(), tip_x=np.repeat(self.tip[:, 0], nb),
                    tip_y=np.repeat(self.tip[:, 1], nb))
        for p, d in self.dfdp.items():
            cols[f"dfd_{p}"] = d.ravel()
        return pd.DataFrame(cols)


def _pandas(owner):
    try:
        import pandas as pd  # noqa: PLC0415  (optional dependency, imported when used)
    except ImportError as exc:
        raise ImportError(f"{owner}.to_dataframe() needs pandas, an optional dependency: "
                          "pip install 'casbeam[pandas]' (or pip install pandas)") from exc
    return pd


@dataclass(frozen=True, eq=False, repr=False)
class StudyMap(SummaryMixin):
    """A 2D parameter map (grid), computed along a serpentine path.

    Attributes
    ----------
    parameters : (str, str)
    values : (ndarray (n1,), ndarray (n2,))
        Grid values [SI units of each parameter].
    frequencies_hz : ndarray (n1, n2, n_branches)
        Tracked branches on the grid [Hz].
    planes : ndarray of str (n1, n2, n_branches)
    dfdp : dict of str -> ndarray (n1, n2, n_branches)
        ``d f / d p`` [Hz per SI unit of ``p``].
    tip : ndarray (n1, n2, 2)
        Static tip position [m].
    path : StudyResult
        The underlying path study (serpentine order).

    Examples
    --------
    Get one from :func:`parameter_map`:

    >>> import numpy as np, casbeam
    >>> mp = casbeam.parameter_map(casbeam.paper.TABLE1_BEAM, ("tension", "tip_mass"),
    ...                            (np.linspace(0.0, 2.0, 3), np.array([0.01, 0.02])),
    ...                            cable=casbeam.paper.cable(2), n_modes=4)
    >>> mp.parameters, mp.tip.shape
    (('tension', 'tip_mass'), (3, 2, 2))
    >>> len(mp.path)                        # grid points visited
    6
    """

    parameters: tuple
    values: tuple
    frequencies_hz: np.ndarray
    planes: np.ndarray
    dfdp: dict
    tip: np.ndarray
    path: StudyResult = field(repr=False)

    def _summary(self):
        return [("parameters", "/".join(self.parameters)),
                ("grid", (self.values[0].size, self.values[1].size)),
                ("n_branches", self.frequencies_hz.shape[2]),
                ("sensitivities", list(self.dfdp)), ("time_s", self.path.time)]

    def to_dataframe(self):
        """Long-format :class:`pandas.DataFrame`: one row per grid point and branch.

        Columns: the two parameter names [SI], ``i``, ``j`` (grid indices), ``branch``,
        ``frequency_hz``, ``plane``, ``tip_x``, ``tip_y`` [m] and ``dfd_<parameter>``
        [Hz per SI unit] for each sensitivity.

        Raises
        ------
        ImportError
            If pandas is not installed (optional dependency, extra ``pandas``).

        Examples
        --------
        >>> import numpy as np, casbeam
        >>> mp = casbeam.parameter_map(casbeam.paper.TABLE1_BEAM, ("tension", "tip_mass"),
        ...                            (np.array([0.5, 1.0]), np.array([0.01, 0.02])),
        ...                            cable=casbeam.paper.cable(2), n_modes=2)
        >>> df = mp.to_dataframe()
        >>> len(df), list(df.columns[:4])
        (8, ['tension', 'tip_mass', 'i', 'j'])
        """
        pd = _pandas("StudyMap")
        n1, n2, nb = self.frequencies_hz.shape
        I, J, B = np.meshgrid(np.arange(n1), np.arange(n2), np.arange(nb), indexing="ij")
        p1, p2 = self.parameters
        cols = {p1: self.values[0][I.ravel()], p2: self.values[1][J.ravel()], "i": I.ravel(),
                "j": J.ravel(), "branch": B.ravel(), "frequency_hz": self.frequencies_hz.ravel(),
                "plane": self.planes.ravel(), "tip_x": self.tip[I.ravel(), J.ravel(), 0],
                "tip_y": self.tip[I.ravel(), J.ravel(), 1]}
        for p, d in self.dfdp.items():
            cols[f"dfd_{p}"] = d.ravel()
        return pd.DataFrame(cols)


# ---------------------------------------------------------------------------------- engine
def _run_chunk(task):
    """Solve one contiguous piece of a path (module-level so process pools can pickle it)."""
    with _threads.blas_threads():  # once per chunk: the calls inside are nested (no cost)
        return _run_points(*task)


def _run_points(inputs, fe_options, static_options, n_elements, n_modes, names, points,
                sens_params, s_shape):
    history = []        # (values, solution) of the last points: warm start and predictor
    out = []
    for vals in points:
        inp, fo = inputs, fe_options
        for nm, v in zip(names, vals):
            inp, fo = _set_parameter(inp, fo, nm, v)
        st = solve_elastica_chained(inp, history, vals, static_options)
        model = build_fe_model(st, n_elements=n_elements, **fo)
        modal = modal_analysis(model, n_modes=n_modes)
        sens = frequency_sensitivities(st, sens_params, modal=modal, **fo) if sens_params else {}
        ev = st.evaluate(s_shape)
        light = _LightModel(model.M, model.dof_map, model.node_coords, model.s_nodes)
        out.append({
            "tip": np.array(st.tip), "tip_angle": float(st.tip_angle),
            "shape": np.vstack([np.asarray(ev.x, float), np.asarray(ev.y, float)]),
            "modal": dataclasses.replace(modal, model=light),
            "dfdp": {p: np.asarray(d.dfdp) for p, d in sens.items()},
            "degenerate": sorted({i for d in sens.values() for g in d.degenerate_groups for i in g})})
    return out


def _n_workers(executor) -> int:
    """Number of parallel workers behind ``executor`` (process/thread pools, dask)."""
    n = getattr(executor, "_max_workers", None)
    if isinstance(n, int) and n > 0:
        return n
    client = getattr(executor, "_client", None)  # distributed.client.ClientExecutor
    if client is not None:
        try:
            return max(1, int(sum(client.nthreads().values())))
        except Exception:  # noqa: BLE001  (a scheduler that cannot tell: fall through)
            pass
    import os  # noqa: PLC0415

    return max(1, os.cpu_count() or 1)


def _chunk_size(chunk_size, n, executor) -> int:
    if isinstance(chunk_size, str):
        if chunk_size != "auto":
            raise ValueError(f"chunk_size must be 'auto' or an integer >= 1, got {chunk_size!r}")
        if executor is None:
            return CHUNK_SIZE
        per = math.ceil(n / (CHUNKS_PER_WORKER * _n_workers(executor)))
        return max(MIN_CHUNK, per)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or \
            chunk_size < 1:
        raise ValueError(f"chunk_size must be 'auto' or an integer >= 1, got {chunk_size!r}")
    return int(chunk_size)


def _validate_names(names, inputs, fe_options):
    for nm in names:
        if nm not in SENSITIVITY_PARAMETERS + TUBE_SENSITIVITY_PARAMETERS:
            raise ValueError(f"parameter must be one of {SENSITIVITY_PARAMETERS} (tubes also "
                             f"{TUBE_SENSITIVITY_PARAMETERS}), got {nm!r}")
        # raises for cable parameters without a cable, bore parameters of another bore
        _get_parameter(inputs, fe_options, nm)


def _run_path(inputs, fe_options, static_options, names, points, *, n_elements, n_modes,
              with_sensitivity, executor, progress, chunk_size, n_shape):
    t0 = time.perf_counter()
    n = len(points)
    chunk_size = _chunk_size(chunk_size, n, executor)
    s_shape = np.linspace(0.0, inputs["beam"].length, int(n_shape))
    sens_params = tuple(names) if with_sensitivity else ()
    chunks = [points[i:i + chunk_size] for i in range(0, n, chunk_size)]
    tasks = [(inputs, fe_options, static_options, n_elements, n_modes, tuple(names), c,
              sens_params, s_shape) for c in chunks]
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=n, desc=f"study {'/'.join(names)}", unit="pt")
    results = []
    try:
        if executor is None:
            for t in tasks:
                results.append(_run_chunk(t))
                if bar is not None:
                    bar.update(len(t[6]))
        else:
            futures = [executor.submit(_run_chunk, t) for t in tasks]
            if bar is not None:
                # the bar follows completion, the results are collected in path order
                from concurrent.futures import as_completed  # noqa: PLC0415

                sizes = {id(f): len(t[6]) for f, t in zip(futures, tasks)}
                try:
                    for fut in as_completed(futures):
                        bar.update(sizes[id(fut)])
                except TypeError:  # futures of an executor as_completed does not know
                    pass
            results = [fut.result() for fut in futures]
    finally:
        if bar is not None:
            bar.close()
    recs = [r for chunk in results for r in chunk]
    modals = [r["modal"] for r in recs]
    tr = track_modes(modals)
    idx = tr.index
    rows = np.arange(n)[:, None]
    dfdp = {p: np.array([r["dfdp"][p] for r in recs])[rows, idx] for p in sens_params}
    deg = np.zeros((n, modals[0].n_modes), bool)
    for k, r in enumerate(recs):
        deg[k, r["degenerate"]] = True
    shapes = np.array([r["shape"] for r in recs])
    return {"frequencies_hz": tr.frequencies_hz, "planes": tr.planes, "mode_index": idx, "mac": tr.mac,
                "dfdp": dfdp, "degenerate": deg[rows, idx], "tip": np.array([r["tip"] for r in recs]),
                "tip_angle": np.array([r["tip_angle"] for r in recs]), "s_shape": s_shape,
                "shape_x": shapes[:, 0], "shape_y": shapes[:, 1], "modal": tuple(modals),
                "time": time.perf_counter() - t0}


@_threads.limited
def parameter_study(beam: TaperedBeam, parameter: str, values, *, cable: Cable | None = None,
                    tip_mass: float = 0.0, tip_force: Sequence[float] = (0.0, 0.0),
                    tip_moment: float = 0.0, gravity: float = 9.81, n_elements: int = 10,
                    n_modes: int = 10, with_sensitivity: bool = True, executor=None,
                    progress: bool = False, chunk_size: int | str = "auto", n_shape: int = 41,
                    static_options: dict | None = None, fe_tip_mass: float | None = None,
                    **fe_options) -> StudyResult:
    """Sweep one parameter: statics, FE modes, MAC-tracked branches and exact ``d f / d p``.

    The path is cut into contiguous chunks of ``chunk_size`` points; each chunk solves its
    first point from scratch (load continuation from the unloaded rod, so it lies on the
    principal branch) and warm-starts every next static solve from the previous one.
    Chunks run serially by default, or in parallel on ``executor``: any
    :class:`concurrent.futures.Executor`, e.g. ``ProcessPoolExecutor(4)`` on one machine
    or, unchanged, ``dask.distributed.Client(...).get_executor()`` on a cluster.  With the
    same ``chunk_size`` parallel and serial runs are the same computation (identical
    results); the default ``"auto"`` sizes the chunks from the number of workers.
    Branches are tracked afterwards over the whole path.

    Parameters
    ----------
    beam : TaperedBeam
    parameter : str
        One of :data:`casbeam.SENSITIVITY_PARAMETERS` (e.g. "tension" [N], "tip_mass" [kg],
        "E" [Pa], "anchor_y" [m], "cable_stiffness" [N/m]) or, for a tube, of
        ``TUBE_SENSITIVITY_PARAMETERS`` ("wall" [m] of a constant wall, "d_inner_root",
        "d_inner_tip" [m] of a linearly tapered bore).
    values : array_like (n,)
        Values of the parameter in path order [SI].
    cable, tip_mass, tip_force, tip_moment, gravity
        Base static inputs (:func:`casbeam.solve_elastica`); the swept parameter overrides
        its own entry.
    n_elements, n_modes : int
        FE mesh and number of modes (branches).
    with_sensitivity : bool
        Also compute ``d f / d parameter`` of every branch (exact).
    executor : concurrent.futures.Executor, optional
        Where to run the chunks (default: serially in this process).
    progress : bool
        Show a tqdm progress bar (updated as chunks finish; needs ``tqdm``).
    chunk_size : int or "auto"
        Points per chunk.  "auto" (default): 50 serially; with an executor,
        :data:`CHUNKS_PER_WORKER` chunks per worker (at least :data:`MIN_CHUNK` points
        each) so every worker stays busy.  Chunks start cold, so results depend on the
        chunking at the level of the static solver's tolerance: give the same integer to a
        serial and a parallel run for bit-identical results.
    n_shape : int
        Points of the stored static shapes.
    static_options : dict, optional
        Collocation options of :func:`casbeam.solve_elastica`.
    fe_tip_mass : float, optional
        Dynamic tip mass of the FE stage [kg] (``build_fe_model(tip_mass=)``) when it
        differs from the static ``tip_mass`` (e.g. the paper's "as_reproduced" case).
    **fe_options
        Options of :func:`casbeam.build_fe_model` (``prestress``, ``cable_ground``, ...).

    Returns
    -------
    StudyResult

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> st = casbeam.parameter_study(casbeam.paper.TABLE1_BEAM, "tip_mass",
    ...                              np.linspace(0.0, 0.03, 4), cable=casbeam.paper.cable(2))
    >>> st.frequencies_hz.shape
    (4, 10)
    """
    names = (parameter,)
    fe_options = _with_fe_tip_mass(fe_options, fe_tip_mass)
    vals = _v.finite_array("values", values, ndim=1)
    if vals.size == 0:
        raise ValueError("values must not be empty")
    return _study(beam, names, vals[:, None], cable, tip_mass, tip_force, tip_moment, gravity,
                  n_elements, n_modes, with_sensitivity, executor, progress, chunk_size, n_shape,
                  static_options, fe_options, parameter, vals)


def _with_fe_tip_mass(fe_options, fe_tip_mass):
    if fe_tip_mass is None:
        return fe_options
    if "tip_mass" in fe_options:
        raise TypeError("give the FE tip mass once, as fe_tip_mass=")
    return {**fe_options, "tip_mass": _v.nonnegative("fe_tip_mass", fe_tip_mass)}


def _study(beam, names, points, cable, tip_mass, tip_force, tip_moment, gravity, n_elements,
           n_modes, with_sensitivity, executor, progress, chunk_size, n_shape, static_options,
           fe_options, label, values):
    _check_fe_options(fe_options)
    if not isinstance(beam, TaperedBeam):
        raise TypeError(f"beam must be a TaperedBeam, got {type(beam).__name__}")
    if cable is not None and not isinstance(cable, Cable):
        raise TypeError(f"cable must be a Cable or None, got {type(cable).__name__}")
    inputs = {"beam": beam, "cable": cable, "tip_mass": tip_mass, "tip_force": tuple(tip_force),
                  "tip_moment": tip_moment, "gravity": gravity}
    _validate_names(names, inputs, fe_options)
    if isinstance(n_elements, str):
        raise ValueError(f"n_elements = {n_elements!r}: a study needs one fixed mesh (the MAC "
                         "tracking compares shapes DOF by DOF); choose it with "
                         "build_fe_model(static, n_elements='auto') at the most deformed point "
                         "and pass its n_elements")
    _check_n_elements(n_elements)
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or \
            not 1 <= n_modes <= 6 * n_elements:
        raise ValueError(f"n_modes must be an integer in 1..{6 * n_elements} (the free DOFs of "
                         f"{n_elements} elements), got {n_modes!r}")
    if isinstance(n_shape, bool) or not isinstance(n_shape, (int, np.integer)) or \
            not 2 <= n_shape <= 10_000:
        raise ValueError(f"n_shape must be an integer in 2..10000, got {n_shape!r}")
    for name, flag in (("with_sensitivity", with_sensitivity), ("progress", progress)):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False, got {type(flag).__name__} {flag!r}")
    for row in points:  # validate every value before any work is spent
        inp, fo = inputs, dict(fe_options)
        for nm, v in zip(names, row):
            inp, fo = _set_parameter(inp, fo, nm, v)
    if executor is not None and not hasattr(executor, "submit"):
        raise TypeError(f"executor must be a concurrent.futures.Executor, got "
                        f"{type(executor).__name__}")
    res = _run_path(inputs, dict(fe_options), dict(static_options or {}), names,
                    [tuple(float(x) for x in row) for row in points], n_elements=n_elements,
                    n_modes=n_modes, with_sensitivity=with_sensitivity, executor=executor,
                    progress=progress, chunk_size=chunk_size, n_shape=n_shape)
    for a in res.values():
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    return StudyResult(parameter=label, values=values, **res)


@_threads.limited
def tension_sweep(beam: TaperedBeam, tensions, *, cable: Cable, tip_mass: float = 0.0,
                  n_elements: int = 10, n_modes: int = 10, prestress: bool = False,
                  with_sensitivity: bool = True, executor=None, progress: bool = False,
                  **options) -> StudyResult:
    """Frequency branches and ``d f / d P`` versus cable tension ``P`` [N].

    Shorthand for ``parameter_study(beam, "tension", tensions, cable=cable, ...)``; see
    :func:`parameter_study` for ``executor`` (parallel chunks, e.g. a process pool or a
    dask cluster's ``Client.get_executor()``), chunking and the remaining ``options``.

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> sw = casbeam.tension_sweep(casbeam.paper.TABLE1_BEAM, np.linspace(0, 5, 6),
    ...                            cable=casbeam.paper.cable(2), tip_mass=0.015)
    >>> sw.dfdp["tension"].shape
    (6, 10)
    """
    if not isinstance(cable, Cable):
        raise TypeError(f"cable must be a Cable, got {type(cable).__name__}")
    return parameter_study(beam, "tension", tensions, cable=cable, tip_mass=tip_mass,
                           n_elements=n_elements, n_modes=n_modes, prestress=prestress,
                           with_sensitivity=with_sensitivity, executor=executor,
                           progress=progress, **options)


@_threads.limited
def parameter_map(beam: TaperedBeam, parameters: tuple, values: tuple, *, cable=None,
                  tip_mass: float = 0.0, tip_force=(0.0, 0.0), tip_moment: float = 0.0,
                  gravity: float = 9.81, n_elements: int = 10, n_modes: int = 10,
                  with_sensitivity: bool = True, executor=None, progress: bool = False,
                  chunk_size: int | str = "auto", static_options: dict | None = None,
                  fe_tip_mass: float | None = None, **fe_options) -> StudyMap:
    """2D map over a grid of two parameters (e.g. tension x tip mass).

    The grid is traversed as a serpentine (boustrophedon) path, so consecutive points are
    neighbours: the statics warm-start and the MAC tracking stay continuous.  Same
    ``executor`` semantics as :func:`parameter_study`.

    Parameters
    ----------
    beam : TaperedBeam
    parameters : (str, str)
        Two distinct names of :data:`casbeam.elastica.PARAMETERS` (e.g. "tension" [N],
        "tip_mass" [kg]).
    values : (array_like (n1,), array_like (n2,))
        Grid values of each parameter [SI units of the parameter].
    cable, tip_mass, tip_force, tip_moment, gravity, n_elements, n_modes, with_sensitivity
        As in :func:`parameter_study` (``tip_mass`` [kg], ``tip_force`` [N],
        ``tip_moment`` [N m], ``gravity`` [m/s^2]).
    executor, progress, chunk_size, static_options, fe_tip_mass, **fe_options
        As in :func:`parameter_study` (``fe_tip_mass`` [kg]).

    Returns
    -------
    StudyMap

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> mp = casbeam.parameter_map(casbeam.paper.TABLE1_BEAM, ("tension", "tip_mass"),
    ...                            (np.linspace(0.0, 2.0, 3), np.array([0.01, 0.02])),
    ...                            cable=casbeam.paper.cable(2), n_modes=4)
    >>> mp.frequencies_hz.shape             # (n_tension, n_tip_mass, branches) [Hz]
    (3, 2, 4)
    >>> mp.dfdp["tip_mass"].shape           # [Hz/kg]
    (3, 2, 4)
    """
    fe_options = _with_fe_tip_mass(fe_options, fe_tip_mass)
    if not (isinstance(parameters, (tuple, list)) and len(parameters) == 2):
        raise ValueError(f"parameters must be a pair of names, got {parameters!r}")
    if not (isinstance(values, (tuple, list)) and len(values) == 2):
        raise ValueError("values must be a pair of 1D arrays")
    if parameters[0] == parameters[1]:
        raise ValueError(f"parameters must differ, got {parameters!r}")
    v1 = _v.finite_array("values[0]", values[0], ndim=1)
    v2 = _v.finite_array("values[1]", values[1], ndim=1)
    if v1.size == 0 or v2.size == 0:
        raise ValueError("values must not be empty")
    order = []
    for i in range(v1.size):
        js = range(v2.size) if i % 2 == 0 else range(v2.size - 1, -1, -1)
        order.extend((i, j) for j in js)
    pts = np.array([(v1[i], v2[j]) for i, j in order])
    path = _study(beam, tuple(parameters), pts, cable, tip_mass, tip_force, tip_moment, gravity,
                  n_elements, n_modes, with_sensitivity, executor, progress, chunk_size, 41,
                  static_options, fe_options, tuple(parameters), pts)
    n1, n2, _nb = v1.size, v2.size, path.n_branches
    where = np.empty((n1, n2), int)
    for k, (i, j) in enumerate(order):
        where[i, j] = k
    return StudyMap(tuple(parameters), (v1, v2), path.frequencies_hz[where],
                    path.planes[where], {p: d[where] for p, d in path.dfdp.items()},
                    path.tip[where], path)
