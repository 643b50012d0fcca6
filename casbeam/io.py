"""Save and load casbeam results: :func:`save` and :func:`load` (JSON or NumPy ``.npz``).

What is stored
    Every casbeam result is a frozen dataclass of plain values and NumPy arrays, so a result
    is written field by field, recursively (a study holds modal results, a modal result its
    FE model, an FE model its statics, ...).  Arrays keep their dtype and shape; floats are
    written with their shortest round-trip representation, so a loaded result holds the very
    same numbers as the saved one, in both formats.  ``.npz`` keeps the arrays binary (smaller,
    faster); ``.json`` is human-readable and diff-able.  Neither format uses pickle: loading a
    file never runs code from it, and only casbeam's own result classes are rebuilt.

Statics (:class:`~casbeam.ElasticaSolution`)
    The fields (``s``, ``x``, ``y``, ``psi``, ``moment``, forces, ``tip``, ...) and the inputs
    (beam, cable, loads, solver statistics) are stored.  :func:`load` returns a full
    :class:`~casbeam.ElasticaSolution` (``evaluate``, ``sensitivity`` and the FE stage work on
    it) whose field arrays are the stored ones, bit for bit; its interpolating polynomials are
    re-solved warm from the stored fields on the stored mesh (its size, degree and grading
    are read back from the file; no adaptive refinement; one Newton check, about 0.1 s) and
    compared with them: a difference above ``1e-9`` of the rod length (a file written by
    another casbeam version, or edited) gives an :class:`~casbeam.InaccurateSolutionWarning`.

Objects that are not data (a beam whose diameter profile is a Python callable, a
python-control object) cannot be stored: :func:`save` raises ``TypeError`` naming the field.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import struct
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from . import _threads

__all__ = ["save", "load"]

#: Version of the stored layout (``load`` refuses files of a newer layout).
FORMAT_VERSION = 1
_MAGIC = "casbeam-result"
_HEADER = "__casbeam__"


# ------------------------------------------------------------------------------ encoding
class _Encoder:
    def __init__(self, binary: bool):
        self.binary = binary
        self.arrays: dict[str, np.ndarray] = {}
        self._active: set[int] = set()

    def array(self, a: np.ndarray, where: str):
        a = np.asarray(a)
        if a.dtype.kind in "fiub":
            if self.binary:
                key = f"a{len(self.arrays)}"
                self.arrays[key] = np.ascontiguousarray(a)
                return {"__ndarray__": key}
            return {"__ndarray__": [self.value(x, where) for x in a.ravel().tolist()],
                    "dtype": a.dtype.str, "shape": list(a.shape)}
        if a.dtype.kind == "c":
            return {"__complex_ndarray__": self.array(a.real.copy(), where),
                    "imag": self.array(a.imag.copy(), where)}
        if a.dtype.kind == "U":
            return {"__str_ndarray__": a.ravel().tolist(), "shape": list(a.shape)}
        if a.dtype.kind == "O":
            return {"__obj_ndarray__": [self.value(x, f"{where}[...]") for x in a.ravel()],
                    "shape": list(a.shape)}
        raise TypeError(f"cannot save {where}: arrays of dtype {a.dtype} are not supported")

    def value(self, v, where: str):
        if v is None or isinstance(v, (bool, str)):
            return v
        if isinstance(v, (int, np.integer)) and not isinstance(v, np.bool_):
            return int(v)
        if isinstance(v, np.bool_):
            return bool(v)
        if isinstance(v, (float, np.floating)):
            f = float(v)
            return f if math.isfinite(f) else {"__float__": repr(f)}
        if isinstance(v, (complex, np.complexfloating)):
            return {"__complex__": [self.value(v.real, where), self.value(v.imag, where)]}
        if isinstance(v, np.ndarray):
            return self.array(v, where)
        if sp.issparse(v):
            m = sp.csr_matrix(v)
            return {"__sparse__": "csr", "shape": list(m.shape),
                    "data": self.array(m.data, where), "indices": self.array(m.indices, where),
                    "indptr": self.array(m.indptr, where)}
        if isinstance(v, tuple):
            return {"__tuple__": [self.value(x, f"{where}[{i}]") for i, x in enumerate(v)]}
        if isinstance(v, list):
            return [self.value(x, f"{where}[{i}]") for i, x in enumerate(v)]
        if isinstance(v, dict):
            return {"__dict__": [[self.value(k, where), self.value(x, f"{where}[{k!r}]")]
                                 for k, x in v.items()]}
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            return self.dataclass(v, where)
        cls = type(v)
        if cls.__module__.startswith("casbeam.") and hasattr(v, "__dict__") and \
                not isinstance(v, type) and not hasattr(cls, "__slots__"):
            # a private casbeam helper object (e.g. the FE model's internal-force evaluator):
            # plain attributes, rebuilt without calling __init__
            return self.helper(v, where)
        raise TypeError(f"cannot save {where}: {type(v).__module__}.{type(v).__qualname__} is "
                        "not data (casbeam stores numbers, arrays, strings and casbeam results)")

    def helper(self, obj, where: str):
        cls = type(obj)
        if id(obj) in self._active:
            raise TypeError(f"cannot save {where}: it refers back to itself")
        self._active.add(id(obj))
        try:
            state = {k: self.value(x, f"{where}.{k}") for k, x in vars(obj).items()}
        finally:
            self._active.discard(id(obj))
        return {"__object__": f"{cls.__module__}:{cls.__qualname__}", "state": state}

    def dataclass(self, obj, where: str):
        cls = type(obj)
        if not cls.__module__.startswith("casbeam."):
            raise TypeError(f"cannot save {where}: {cls.__module__}.{cls.__qualname__} is not a "
                            "casbeam class")
        if id(obj) in self._active:
            raise TypeError(f"cannot save {where}: it refers back to itself")
        self._active.add(id(obj))
        try:
            from .beam import TaperedBeam
            from .elastica import ElasticaSolution

            fields = {}
            for f in dataclasses.fields(obj):
                if isinstance(obj, ElasticaSolution) and f.name in ("_impl", "_cache"):
                    continue  # rebuilt on load (see the module docstring)
                val = getattr(obj, f.name)
                if isinstance(obj, TaperedBeam) and f.name == "profile" and callable(val):
                    raise TypeError(f"cannot save {where}.profile: the beam's diameter profile "
                                    "is a Python callable; give it as an (s, D) table instead")
                fields[f.name] = self.value(val, f"{where}.{f.name}")
            return {"__dataclass__": f"{cls.__module__}:{cls.__qualname__}", "fields": fields}
        finally:
            self._active.discard(id(obj))


# ------------------------------------------------------------------------------ decoding
#: Modules whose classes moved in 0.2.0: files written by 0.1.0 name the old module.
_MOVED_MODULES = {
    "casbeam._sensitivity_core": "casbeam.sensitivity.core",
    "casbeam._studies": "casbeam.sensitivity.studies",
    "casbeam._study_plots": "casbeam.sensitivity.plots",
    "casbeam._calibration": "casbeam.sensitivity.calibration",
    "casbeam._tension": "casbeam.sensitivity.tension",
    "casbeam.paper": "casbeam.reproduction",  # PaperCase, TableComparison
}


class _Decoder:
    def __init__(self, arrays, path):
        self.arrays = arrays
        self.path = path

    def bad(self, what):
        return ValueError(f"{self.path}: not a valid casbeam result file ({what})")

    def value(self, v):
        if v is None or isinstance(v, (bool, int, float, str)):
            return v
        if isinstance(v, list):
            return [self.value(x) for x in v]
        if not isinstance(v, dict):
            raise self.bad(f"unexpected {type(v).__name__}")
        if "__ndarray__" in v:
            ref = v["__ndarray__"]
            if isinstance(ref, str):
                if ref not in self.arrays:
                    raise self.bad(f"missing array {ref!r}")
                return np.array(self.arrays[ref])
            flat = [self.value(x) for x in ref]
            return np.array(flat, dtype=np.dtype(v["dtype"])).reshape(v["shape"])
        if "__complex_ndarray__" in v:
            return self.value(v["__complex_ndarray__"]) + 1j * self.value(v["imag"])
        if "__str_ndarray__" in v:
            return np.array(v["__str_ndarray__"], dtype=str).reshape(v["shape"])
        if "__obj_ndarray__" in v:
            out = np.empty(len(v["__obj_ndarray__"]), dtype=object)
            out[:] = [self.value(x) for x in v["__obj_ndarray__"]]
            return out.reshape(v["shape"])
        if "__float__" in v:
            return float(v["__float__"])
        if "__complex__" in v:
            re, im = (self.value(x) for x in v["__complex__"])
            return complex(re, im)
        if "__sparse__" in v:
            return sp.csr_matrix((self.value(v["data"]), self.value(v["indices"]),
                                  self.value(v["indptr"])), shape=tuple(v["shape"]))
        if "__tuple__" in v:
            return tuple(self.value(x) for x in v["__tuple__"])
        if "__dict__" in v:
            return {_hashable(self.value(k)): self.value(x) for k, x in v["__dict__"]}
        if "__dataclass__" in v:
            return self.dataclass(v["__dataclass__"], v["fields"])
        if "__object__" in v:
            cls = self.cls(v["__object__"])
            obj = cls.__new__(cls)
            obj.__dict__.update({k: self.value(x) for k, x in v["state"].items()})
            return obj
        raise self.bad(f"unknown entry {sorted(v)[:3]}")

    def cls(self, name):
        mod, _, qual = str(name).partition(":")
        # only casbeam's own classes are ever rebuilt: a file cannot name arbitrary code
        if not (mod == "casbeam" or mod.startswith("casbeam.")) or not qual:
            raise self.bad(f"class {name!r} is not a casbeam class")
        mod = _MOVED_MODULES.get(mod, mod)
        try:
            cls = importlib.import_module(mod)
            for part in qual.split("."):
                cls = getattr(cls, part)
        except (ImportError, AttributeError):
            raise self.bad(f"class {name!r} does not exist in this casbeam version") from None
        if not isinstance(cls, type):
            raise self.bad(f"{name!r} is not a class")
        return cls

    def dataclass(self, name, raw):
        cls = self.cls(name)
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
            raise self.bad(f"{name!r} is not a casbeam result class")
        values = {k: self.value(x) for k, x in raw.items()}
        from .elastica import ElasticaSolution

        if cls is ElasticaSolution:
            return _rebuild_statics(values, self.path)
        return _construct(cls, values, self.path)


def _hashable(k):
    return tuple(_hashable(x) for x in k) if isinstance(k, list) else k


def _construct(cls, values: dict, path):
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(values) - set(fields)
    if unknown:
        raise ValueError(f"{path}: {cls.__name__} has no field(s) {sorted(unknown)} in this "
                         "casbeam version")
    init = {k: v for k, v in values.items() if fields[k].init}
    try:
        obj = cls(**init)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: stored {cls.__name__} is not valid in this casbeam version: "
                         f"{exc}") from None
    for k, v in values.items():
        if not fields[k].init:
            object.__setattr__(obj, k, v)
    return obj


class _StoredFields:
    """Linear interpolation of stored statics fields: only a warm start for the re-solve."""

    def __init__(self, values):
        self.v = values

    def evaluate(self, sol, s):
        from .elastica import ElasticaState

        v = self.v
        return ElasticaState(s, *(np.interp(s, v["s"], v[k]) for k in (
            "x", "y", "psi", "moment", "force_x", "force_y", "axial_force", "shear_force")))


def _rebuild_statics(values: dict, path):
    from .elastica import ElasticaSolution, solve_elastica

    keep = {k: v for k, v in values.items() if k not in ("_impl", "_cache")}
    proxy = ElasticaSolution(**keep, _impl=_StoredFields(values))
    stats = values.get("stats") or {}
    opts = {}
    if values["method"] == "collocation":
        opts = {k: stats[k] for k in ("n_intervals", "degree", "scheme", "solver") if k in stats}
        # the stored mesh itself, not a new adaptive one: no refinement, and the grading read
        # back from the first interval bound (grid points k (degree + 1) are the bounds,
        # u_1 = 1 - (1 - 1/N)^grading)
        opts["adaptive"] = False
        N, deg = int(opts.get("n_intervals", 0)), int(opts.get("degree", 0))
        s_grid, L = np.asarray(values["s"], float), float(values["beam"].length)
        if N > 1 and deg >= 1 and s_grid.size == N * (deg + 1) + 1:
            u1 = s_grid[deg + 1] / L
            if 0.0 < u1 < 1.0:
                g = math.log1p(-u1) / math.log1p(-1.0 / N)
                if 1.0 - 1e-9 <= g <= 4.0 + 1e-9:
                    opts["grading"] = min(max(g, 1.0), 4.0)
    new = solve_elastica(values["beam"], cable=values["cable"], tip_mass=values["tip_mass"],
                         tip_force=values["tip_force"], tip_moment=values["tip_moment"],
                         gravity=values["gravity"], method=values["method"], initial=proxy,
                         **opts)
    st = new.evaluate(values["s"])
    L = float(values["beam"].length)
    dev = max(float(np.max(np.abs(getattr(st, k) - values[k]))) for k in ("x", "y"))
    # 1e-9 L: the collocation tolerance is 1e-10 on the residual; the same mesh reproduces the
    # stored nodes to rounding (about 1e-16 L), a different mesh moves them by its own error
    if not dev <= 1e-9 * L:
        from .errors import InaccurateSolutionWarning

        warnings.warn(f"{path}: the stored statics are reproduced only to {dev:.2e} m by this "
                      "casbeam version (another mesh or solver?); the stored fields are kept, "
                      "evaluate() and sensitivity() use the re-solved polynomials",
                      InaccurateSolutionWarning, stacklevel=4)
    return ElasticaSolution(**keep, _impl=new._impl)


# ------------------------------------------------------------------------------ public API
def _format(path) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in (".json", ".npz"):
        raise ValueError(f"path must end in .json or .npz, got {str(path)!r}")
    return suffix[1:]


@_threads.limited
def save(result, path) -> Path:
    """Write a casbeam result (statics, modes, study, FE model, design, ...) to a file.

    Parameters
    ----------
    result : casbeam result
        Any casbeam result dataclass (:class:`~casbeam.ElasticaSolution`,
        :class:`~casbeam.ModalResult`, :class:`~casbeam.StudyResult`,
        :class:`~casbeam.StudyMap`, :class:`~casbeam.FEModel`,
        :class:`~casbeam.HinfResult`, ...), or a list/tuple/dict of them.
    path : str or Path
        ``*.npz`` (binary arrays) or ``*.json`` (text).  An existing file is replaced.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ValueError
        ``path`` does not end in .json or .npz.
    TypeError
        ``result`` holds something that is not data (the message names the field).

    Examples
    --------
    >>> import os, tempfile, numpy as np, casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> path = os.path.join(tempfile.mkdtemp(), "statics.npz")
    >>> _ = casbeam.io.save(sol, path)
    >>> back = casbeam.io.load(path)
    >>> bool(np.array_equal(back.tip, sol.tip)), back.evaluate([0.5]).x.shape   # [m]
    (True, (1,))
    """
    fmt = _format(path)
    enc = _Encoder(binary=fmt == "npz")
    body = {"format": _MAGIC, "version": FORMAT_VERSION,
            "casbeam_version": importlib.import_module("casbeam").__version__,
            "result": enc.value(result, "result")}
    path = Path(path)
    text = json.dumps(body, allow_nan=False)
    if fmt == "json":
        path.write_text(text)
    else:
        with open(path, "wb") as fh:  # a file object: np.savez would append ".npz" to a str
            np.savez_compressed(fh, **{_HEADER: np.array(text)}, **enc.arrays)
    return path


@_threads.limited
def load(path):
    """Read a result written by :func:`save` (same class, same numbers).

    Statics are returned as a working :class:`~casbeam.ElasticaSolution` (see the module
    docstring: stored fields, polynomials re-solved warm and checked).

    Parameters
    ----------
    path : str or Path
        A ``*.npz`` or ``*.json`` file written by :func:`save`.

    Returns
    -------
    casbeam result
        An object of the saved class (or the saved list/tuple/dict).

    Raises
    ------
    ValueError
        Not a casbeam result file (truncated, damaged, or another kind of file: the message
        names the path and the format expected), a newer layout, or a class this casbeam
        does not have.
    OSError
        The file cannot be read (``FileNotFoundError``: it does not exist).

    Examples
    --------
    >>> import os, tempfile, numpy as np, casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> modes = casbeam.modal_analysis(casbeam.build_fe_model(sol), n_modes=4)
    >>> path = os.path.join(tempfile.mkdtemp(), "modes.json")
    >>> _ = casbeam.io.save(modes, path)
    >>> back = casbeam.io.load(path)
    >>> type(back).__name__, bool(np.array_equal(back.frequencies_hz, modes.frequencies_hz))
    ('ModalResult', True)
    """
    fmt = _format(path)
    expected = _EXPECTED[fmt]
    arrays = {}
    try:
        if fmt == "json":
            body = json.loads(Path(path).read_text(encoding="utf-8"))
        else:
            with np.load(path, allow_pickle=False) as z:
                if _HEADER not in z.files:
                    raise ValueError(f"a NumPy archive without the {_HEADER!r} header entry")
                body = json.loads(str(z[_HEADER]))
                arrays = {k: z[k] for k in z.files if k != _HEADER}
    except _CORRUPT as exc:
        # json.JSONDecodeError is a ValueError; np.load raises ValueError on other files,
        # zipfile.BadZipFile on a truncated archive, EOFError on an empty file, zlib.error
        # and BadZipFile (CRC) on damaged members
        raise ValueError(f"{path}: not a casbeam result file: expected {expected}; the file "
                         f"is truncated, damaged or of another kind "
                         f"({type(exc).__name__}: {exc})") from None
    if not isinstance(body, dict) or body.get("format") != _MAGIC:
        raise ValueError(f"{path}: not a casbeam result file: expected {expected} "
                         f"(its header has no \"format\": \"{_MAGIC}\")")
    try:
        version = int(body.get("version", 0))
    except (TypeError, ValueError):
        raise ValueError(f"{path}: not a valid casbeam result file: its layout version "
                         f"{body.get('version')!r} is not a number") from None
    if version > FORMAT_VERSION:
        raise ValueError(f"{path}: written in layout version {body['version']} by casbeam "
                         f"{body.get('casbeam_version')}; this casbeam reads up to "
                         f"{FORMAT_VERSION} (upgrade casbeam)")
    if "result" not in body:
        raise ValueError(f"{path}: not a valid casbeam result file: the header has no result")
    try:
        return _Decoder(arrays, path).value(body["result"])
    except (KeyError, TypeError, IndexError, AttributeError) as exc:
        # a header edited or damaged inside a readable file: entries missing or mistyped
        raise ValueError(f"{path}: not a valid casbeam result file: its content is damaged "
                         f"({type(exc).__name__}: {exc}); expected {expected}") from None


#: What :func:`load` expects of each format (for its error messages).
_EXPECTED = {"npz": "a NumPy .npz zip archive written by casbeam.io.save",
             "json": "UTF-8 JSON text written by casbeam.io.save"}
#: Errors of reading a file that exists but is not an intact casbeam result file.
_CORRUPT = (ValueError, UnicodeDecodeError, zipfile.BadZipFile, EOFError, zlib.error,
            struct.error)
