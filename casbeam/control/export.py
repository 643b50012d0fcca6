"""Controller export: save and load a controller (.npz, .mat, .json).

A saved controller holds the state-space matrices of ``u = K y`` (the sensor signal in, the
actuator command [N] out, positive-feedback convention of :func:`casbeam.hinfsyn`), the sample
time (continuous controllers: none), a sample of its frequency response, the closed loop of
the synthesis when there is one, and design metadata (gamma, method, weights, the plant it was
designed on, the casbeam version).  The three formats hold the same content:

``.npz``   NumPy archive (loads without pickle);
``.mat``   MATLAB/Octave file (scipy.io); ``ss(A, B, C, D)`` (or ``ss(A, B, C, D, dt)``) in
           MATLAB rebuilds it, ``metadata_json`` is the metadata as JSON text;
``.json``  plain text (``{"A": [[...]], ..., "metadata": {...}}``) for any language.

Loading recomputes the frequency response from the stored matrices and compares it with the
stored sample, so a file whose matrices were edited or truncated is refused.

Discretisation for a real-time loop is :mod:`casbeam.control.discretize`.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import pathlib
from dataclasses import asdict, is_dataclass

import numpy as np

from .. import _validate as _v
from ..hinf import HinfResult
from ..lti import LTISystem
from ._controllers import DiscreteController, StoredController, _controller_abcd, _freq

__all__ = [
    "StoredController",
    "load_controller",
    "load_hinf_result",
    "save_controller",
]

_FORMAT = "casbeam-controller"
_FORMAT_VERSION = 1
_SUFFIXES = (".npz", ".mat", ".json")
_EXPECTED = {".npz": "a NumPy .npz archive with A, B, C, D, dt, omega, response and "
                     "metadata_json",
             ".mat": "a MATLAB 5 .mat file (scipy.io.savemat) with A, B, C, D, dt, omega, "
                     "response and metadata_json",
             ".json": "a casbeam controller JSON document (format, A, B, C, D, dt, "
                      "frequency_response, metadata)"}
#: relative mismatch allowed between the stored frequency-response sample and the one
#: recomputed on load: both are the same formula on the same float64 matrices, so only
#: round-off of the (balanced) solves differs, ~1e-12 for well-conditioned controllers;
#: 1e-6 leaves room for ill-conditioned ones and still catches any edited digit that matters
_RESPONSE_RTOL = 1e-6
_CONVENTION = ("u = K y: input the sensor signal y [sensor units], output the actuator "
               "command u [N] (positive feedback, as casbeam.hinfsyn)")


def save_controller(K_or_result, path, *, metadata: dict | None = None, omega=None,
                    overwrite: bool = False) -> pathlib.Path:
    """Write a controller, its frequency response and the design metadata to a file.

    Parameters
    ----------
    K_or_result : HinfResult, (DesignProblem, HinfResult), DesignCaseResult, DesignResult,
        LTISystem, DiscreteController, (A, B, C, D) or control.StateSpace
        The controller ``u = K y``.  Design results contribute their metadata (gamma,
        method, the independently verified closed-loop norm, weights and where they came
        from, the design plant).
    path : str or path-like
        Ends in ``.npz``, ``.mat`` or ``.json`` (the format).
    metadata : dict, optional
        Extra JSON-serialisable items (e.g. ``{"rod": "carbon 2 m"}``); they override the
        collected ones of the same key.
    omega : array_like, optional
        Frequencies [rad/s] of the stored response sample (default 241 log-spaced points
        from 0.1 rad/s to 1e5 rad/s, or to the Nyquist frequency of a discrete controller).
    overwrite : bool
        Replace an existing file.  Default False: an existing file raises
        ``FileExistsError`` (like ``casbeam design`` without ``--force``).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    FileExistsError
        If ``path`` exists and ``overwrite`` is False.

    Examples
    --------
    >>> import os, tempfile
    >>> from casbeam import hinfsyn, save_controller, load_controller
    >>> P = ([[0.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...      [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> r = hinfsyn(P, 1, 1)
    >>> path = save_controller(r, os.path.join(tempfile.mkdtemp(), "K.npz"))
    >>> s = load_controller(path)
    >>> bool(abs(s.metadata["gamma"] - r.gamma) == 0.0), s.metadata["method"]
    (True, 'riccati')
    """
    p = pathlib.Path(path)
    if p.suffix.lower() not in _SUFFIXES:
        raise ValueError(f"path must end in one of {_SUFFIXES} (the file format), got {str(path)!r}")
    if not isinstance(overwrite, bool):
        raise TypeError(f"overwrite must be True or False, got {overwrite!r}")
    if p.exists() and not overwrite:
        raise FileExistsError(f"{p} exists (pass overwrite=True to replace it)")
    if metadata is not None and not isinstance(metadata, dict):
        raise TypeError(f"metadata must be a dict, got {type(metadata).__name__}")
    A, B, C, D, dt = _controller_abcd(K_or_result, "K_or_result")
    meta = _collect_metadata(K_or_result)
    meta.update(_jsonable(metadata or {}, "metadata"))
    meta.update({"format": _FORMAT, "format_version": _FORMAT_VERSION,
                 "convention": _CONVENTION, "time": "continuous" if dt is None else "discrete"})
    if omega is None:
        top = 5.0 if dt is None else math.log10(math.pi / dt)
        w = np.logspace(-1.0, top, 241)
    else:
        w = _v.finite_array("omega", omega).reshape(-1)
        if w.size == 0 or np.any(w < 0):
            raise ValueError(f"omega must be non-empty frequencies >= 0 [rad/s], got {omega!r}")
    H = _response(A, B, C, D, dt, w)
    cl = _closed_loop_of(K_or_result)
    content = {"A": A, "B": B, "C": C, "D": D, "dt": dt, "omega": w, "response": H,
               "closed_loop": cl, "metadata": meta}
    writer = {".npz": _write_npz, ".mat": _write_mat, ".json": _write_json}[p.suffix.lower()]
    writer(p, content)
    return p


def load_controller(path) -> StoredController:
    """Read a controller written by :func:`save_controller` (.npz, .mat or .json).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    StoredController
        ``.controller`` (``LTISystem``, or ``DiscreteController`` with ``dt``), ``.metadata``,
        the stored frequency response and the synthesis closed loop when saved.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file is not a casbeam controller (damaged, truncated or another format: the
        message names the path and the expected format) or its matrices do not reproduce
        the stored frequency response (edited or damaged file).

    Examples
    --------
    >>> import os, tempfile
    >>> from casbeam import discretize_controller, save_controller, load_controller
    >>> Kd = discretize_controller(([[-10.0]], [[1.0]], [[10.0]], [[0.0]]), 1e-3, "tustin")
    >>> s = load_controller(save_controller(Kd, os.path.join(tempfile.mkdtemp(), "Kd.mat")))
    >>> s.dt, s.controller.method, s.metadata["time"]
    (0.001, 'tustin', 'discrete')
    """
    p = pathlib.Path(path)
    suffix = p.suffix.lower()
    if suffix not in _SUFFIXES:
        raise ValueError(f"path must end in one of {_SUFFIXES}, got {str(path)!r}")
    reader = {".npz": _read_npz, ".mat": _read_mat, ".json": _read_json}[suffix]
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such controller file")
    try:
        c = reader(p)
    except Exception as exc:   # zipfile.BadZipFile, scipy's MatReadError, ValueError, ...
        raise ValueError(f"{p}: not a casbeam controller file: expected {_EXPECTED[suffix]} "
                         f"as written by save_controller ({type(exc).__name__}: {exc})"
                         ) from None
    meta = c["metadata"]
    if meta.get("format") != _FORMAT:
        raise ValueError(f"{p}: not a casbeam controller file (format {meta.get('format')!r})")
    A, B, C, D = (np.atleast_2d(np.asarray(c[k], dtype=float)) for k in "ABCD")
    n = A.shape[0] if A.size else 0
    A = A.reshape(n, n)
    D = D.reshape(1, 1) if D.size == 1 else D
    B = B.reshape(n, D.shape[1])
    C = C.reshape(D.shape[0], n)
    dt = c["dt"]
    w = np.asarray(c["omega"], dtype=float).reshape(-1)
    H = np.asarray(c["response"], dtype=complex).reshape(w.size, D.shape[0], D.shape[1])
    H2 = _response(A, B, C, D, dt, w)
    err = np.max(np.abs(H2 - H)) / max(np.max(np.abs(H)), 1e-300) if H.size else 0.0
    if not err <= _RESPONSE_RTOL:
        raise ValueError(f"{p}: the stored matrices do not reproduce the stored frequency "
                         f"response (relative mismatch {err:.2e} > {_RESPONSE_RTOL:g}); the "
                         "file was edited or damaged")
    if dt is None:
        K = LTISystem(A, B, C, D)
    else:
        K = DiscreteController(A, B, C, D, float(dt), str(meta.get("discretization", "unknown")))
    cl = c.get("closed_loop")
    cl = None if cl is None else LTISystem(*cl)
    return StoredController(K, meta, w, H, cl, str(p))


# ---------------------------------------------------------------------------- private

def load_hinf_result(path) -> HinfResult:
    """Read back an H-infinity synthesis result written by :func:`save_controller`.

    Parameters
    ----------
    path : str or Path
        A ``.npz``, ``.mat`` or ``.json`` file written from an ``HinfResult`` (or a design).

    Returns
    -------
    HinfResult
        Its controller, weighted closed loop, gamma, method and status as saved.

    Raises
    ------
    ValueError
        If the file holds a controller but not the synthesis data (use
        :func:`load_controller`).

    Examples
    --------
    >>> import os, tempfile
    >>> from casbeam import hinfsyn, save_controller, load_hinf_result
    >>> P = ([[0.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...      [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> r = hinfsyn(P, 1, 1)
    >>> path = save_controller(r, os.path.join(tempfile.mkdtemp(), "K.json"))
    >>> r2 = load_hinf_result(path)
    >>> r2.gamma == r.gamma, r2.method, r2.closed_loop.nstates == r.closed_loop.nstates
    (True, 'riccati', True)
    """
    s = load_controller(path)
    m = s.metadata
    if s.closed_loop is None or m.get("gamma") is None or s.dt is not None:
        raise ValueError(f"{path}: holds a controller but not an H-infinity synthesis "
                         "result (use casbeam.load_controller)")
    return HinfResult(gamma=float(m["gamma"]), controller=s.controller, closed_loop=s.closed_loop,
                      closed_loop_norm=float(m.get("closed_loop_norm") or float("nan")),
                      method=str(m.get("method", "unknown")),
                      solve_time=float(m.get("solve_time") or float("nan")),
                      status=str(m.get("status", "loaded")),
                      diagnostics={"loaded_from": str(path)})


def _closed_loop_of(obj):
    if isinstance(obj, tuple) and len(obj) == 2:
        obj = obj[1]
    obj = getattr(obj, "synthesis", obj)
    cl = getattr(obj, "closed_loop", None)
    if cl is None or not all(hasattr(cl, k) for k in "ABCD"):
        return None
    return tuple(np.array(getattr(cl, k), dtype=float) for k in "ABCD")


def _collect_metadata(obj) -> dict:
    from .._version import __version__

    meta = {"casbeam_version": __version__,
            "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "input_names": ["sensor"], "output_names": ["u"]}
    problem = None
    if isinstance(obj, tuple) and len(obj) == 2:
        problem, obj = obj
    if hasattr(obj, "problem"):
        problem = obj.problem
    if isinstance(obj, DiscreteController):
        meta["discretization"] = obj.method
        meta["dt_s"] = obj.dt
    syn = getattr(obj, "synthesis", obj)
    for k in ("gamma", "closed_loop_norm", "method", "solve_time", "status"):
        v = getattr(syn, k, None)
        if isinstance(v, (int, float, str)) and not isinstance(v, bool):
            meta[k] = v
    if problem is not None:
        W = getattr(problem, "weights", None)
        if W is not None and is_dataclass(W):
            meta["weights"] = asdict(W)
        meta["weights_source"] = getattr(problem, "weights_source", "given")
        meta["open_loop_weighted_norm"] = getattr(problem, "open_loop_norm", None)
        G = getattr(problem, "design", None)
        full = getattr(problem, "plant", None)
        if G is not None:
            meta["plant"] = {
                "design_states": int(G.n_states),
                "design_modes_rad_s": [float(x) for x in G.omega],
                "full_order_states": None if full is None else int(full.n_states),
                "pretension_N": G.pretension,
                "input_names": list(G.input_names), "output_names": list(G.output_names),
                "sensor_output": G.sensor.output, "sensor_gain": G.sensor.gain,
                "actuator_time_constant_s": G.actuator.time_constant}
    for k in ("name", "variant", "rod", "config"):
        v = getattr(obj, k, None)
        if isinstance(v, (int, str)) and not isinstance(v, bool):
            meta[k] = v
    return _jsonable(meta, "metadata")


def _jsonable(obj, name):
    """A JSON-safe deep copy (tuples -> lists, numpy scalars -> Python, non-finite -> None)."""
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"{name} keys must be strings, got {k!r}")
            out[k] = _jsonable(v, f"{name}[{k!r}]")
        return out
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v, name) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist(), name)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if obj is None or isinstance(obj, str):
        return obj
    raise TypeError(f"{name} must hold only JSON values (numbers, strings, lists, dicts), got "
                    f"{type(obj).__name__}")


def _response(A, B, C, D, dt, w):
    return _freq(A, B, C, D, 1j * w if dt is None else np.exp(1j * w * dt))


def _write_npz(p, c):
    arrays = {k: c[k] for k in ("A", "B", "C", "D", "omega", "response")}
    arrays["dt"] = np.array(np.nan if c["dt"] is None else c["dt"])
    arrays["metadata_json"] = np.array(json.dumps(c["metadata"]))
    if c["closed_loop"] is not None:
        for k, m in zip("ABCD", c["closed_loop"]):
            arrays[f"closed_loop_{k}"] = m
    with open(p, "wb") as fh:  # np.savez(path) would append .npz to other suffixes
        np.savez(fh, **arrays)


def _read_npz(p):
    with np.load(p, allow_pickle=False) as z:
        dt = float(z["dt"])
        c = {k: z[k] for k in ("A", "B", "C", "D", "omega", "response")}
        c["dt"] = None if math.isnan(dt) else dt
        c["metadata"] = json.loads(str(z["metadata_json"]))
        if "closed_loop_A" in z:
            c["closed_loop"] = tuple(z[f"closed_loop_{k}"] for k in "ABCD")
    return c


def _write_mat(p, c):
    from scipy.io import savemat

    d = {k: c[k] for k in ("A", "B", "C", "D", "omega", "response")}
    d["dt"] = np.nan if c["dt"] is None else c["dt"]
    d["metadata_json"] = json.dumps(c["metadata"])
    for k in ("gamma", "method"):
        if k in c["metadata"] and c["metadata"][k] is not None:
            d[k] = c["metadata"][k]  # plain MATLAB variables for the common items
    if c["closed_loop"] is not None:
        for k, m in zip("ABCD", c["closed_loop"]):
            d[f"closed_loop_{k}"] = m
    savemat(p, d, do_compression=True)


def _read_mat(p):
    from scipy.io import loadmat

    z = loadmat(p)
    dt = float(np.asarray(z["dt"]).reshape(-1)[0])
    c = {k: z[k] for k in ("A", "B", "C", "D", "omega", "response")}
    c["dt"] = None if math.isnan(dt) else dt
    c["metadata"] = json.loads(str(np.asarray(z["metadata_json"]).reshape(-1)[0]))
    if "closed_loop_A" in z:
        c["closed_loop"] = _mat_system(z)
    return c


def _mat_system(z):
    D = np.atleast_2d(z["closed_loop_D"])
    A = np.asarray(z["closed_loop_A"], dtype=float)
    n = A.shape[0] if A.size else 0
    return (A.reshape(n, n), np.asarray(z["closed_loop_B"]).reshape(n, D.shape[1]),
            np.asarray(z["closed_loop_C"]).reshape(D.shape[0], n), D)


def _write_json(p, c):
    doc = {"format": _FORMAT, "format_version": _FORMAT_VERSION,
           **{k: np.asarray(c[k]).tolist() for k in "ABCD"},
           "dt": c["dt"],
           "frequency_response": {"omega_rad_s": c["omega"].tolist(),
                                  "real": c["response"].real.tolist(),
                                  "imag": c["response"].imag.tolist()},
           "closed_loop": (None if c["closed_loop"] is None else
                           {k: m.tolist() for k, m in zip("ABCD", c["closed_loop"])}),
           "metadata": c["metadata"]}
    # repr-exact floats: json writes the shortest string that reads back to the same double
    p.write_text(json.dumps(doc, indent=1, allow_nan=False))


def _read_json(p):
    doc = json.loads(p.read_text())
    fr = doc["frequency_response"]
    D = np.atleast_2d(np.asarray(doc["D"], dtype=float))
    c = {k: np.asarray(doc[k], dtype=float) for k in "ABC"}
    c["D"] = D
    c["dt"] = doc["dt"]
    c["omega"] = np.asarray(fr["omega_rad_s"], dtype=float)
    c["response"] = np.asarray(fr["real"], dtype=float) + 1j * np.asarray(fr["imag"], dtype=float)
    c["metadata"] = doc["metadata"]
    cl = doc.get("closed_loop")
    if cl is not None:
        Dc = np.atleast_2d(np.asarray(cl["D"], dtype=float))
        Ac = np.asarray(cl["A"], dtype=float)
        n = Ac.shape[0] if Ac.size else 0
        c["closed_loop"] = (Ac.reshape(n, n), np.asarray(cl["B"], float).reshape(n, Dc.shape[1]),
                            np.asarray(cl["C"], float).reshape(Dc.shape[0], n), Dc)
    return c
