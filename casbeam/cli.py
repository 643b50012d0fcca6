"""The ``casbeam`` command.

``casbeam reproduce [--out DIR] [--force]``
    The reference paper end to end, written as a report (Markdown + PNG figures +
    ``results.json``).
``casbeam statics CASE.toml``, ``casbeam modes CASE.toml``
    A user's own rod from a TOML case file; a table on stdout or ``--json``.
``casbeam sweep CASE.toml --tension 0:5:51 --out study.csv [--plot fig.png]``
    Frequencies (tracked branches) and exact sensitivities along one parameter.
``casbeam design CASE.toml [--out K.npz|K.json|K.mat]``
    H-infinity design for the case's rod; the controller can be written to a file.
``casbeam cases [--copy DIR] [--force]``
    List (or copy) the example case files shipped with casbeam.

Mistakes in a case file, on the command line or on the file system, and solver failures,
print one line naming the file and the field (or what failed and what to try) and exit
with code 2; they never print a traceback.  Values that look like a wrong unit (a
diameter in mm, E in GPa) give a one-line warning with "did you mean ...?".  No command
overwrites a file unless ``--force`` is given.  Output cut short by a closed pipe
(``casbeam modes case.toml | head``) ends quietly.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tomllib
import warnings
from dataclasses import dataclass, field
from importlib import resources
from numbers import Real
from pathlib import Path

import numpy as np

from .errors import CasbeamError, CasbeamWarning, UnitsWarning

__all__ = ["main", "load_case", "Case", "CaseError", "CaseWarning"]


class CaseError(ValueError):
    """A problem in a TOML case file or a command-line value (the message names the field).

    Examples
    --------
    >>> from casbeam.cli import CaseError
    >>> issubclass(CaseError, ValueError)
    True
    """


class CaseWarning(CasbeamWarning):
    """A case value that is valid but implausible (most often a wrong unit).

    Examples
    --------
    >>> from casbeam.cli import CaseWarning
    >>> from casbeam import CasbeamWarning
    >>> issubclass(CaseWarning, CasbeamWarning)
    True
    """


#: collocation options of casbeam.solve_elastica that a case may set in [solver]
_SOLVER_KEYS = {"n_intervals", "degree", "scheme", "grading", "solver", "tol", "max_iter",
                "continuation", "max_jump", "adaptive", "tol_position", "max_intervals",
                "check_stability"}
_SCHEMA = {
    "beam": {"length", "d_root", "d_tip", "E", "rho", "nu", "profile", "wall", "d_inner_root",
             "d_inner_tip"},
    "cable": {"anchor", "tension", "stiffness"},
    "loads": {"tip_mass", "tip_force", "tip_moment", "gravity"},
    # n_intervals/degree are accepted under [mesh] too (older case files put them there)
    "mesh": {"n_elements", "n_modes", "prestress", "cable_ground", "n_intervals", "degree"},
    "solver": _SOLVER_KEYS,
    "control": {"modes", "planes", "method", "sigma", "tau", "actuator_time_constant",
                "wp_dc", "wp_crossover", "wu_hf", "wu_crossover", "noise_gain", "disturbances"},
}

#: internal DesignWeights/Actuator names -> the case file's keys (error messages use the keys)
_CONTROL_KEYS = {"perf_dc": "wp_dc", "perf_crossover": "wp_crossover", "control_hf": "wu_hf",
                 "control_crossover": "wu_crossover", "noise": "noise_gain",
                 "time_constant": "actuator_time_constant"}
#: DesignWeights fields a case file cannot set (their defaults are used)
_FIXED_WEIGHTS = {"perf_hf", "control_dc", "disturbance", "static_penalty", "static_corner"}


@dataclass(frozen=True)
class Case:
    """A parsed case file: model objects plus the mesh, solver and control options.

    Attributes
    ----------
    path : str
        The case file.
    beam : TaperedBeam
    cable : Cable or None
    loads : dict
        ``tip_mass`` [kg], ``tip_force`` [N], ``tip_moment`` [N m], ``gravity`` [m/s^2].
    mesh : dict
        ``[mesh]``: ``n_elements``, ``n_modes``, ``prestress``, ``cable_ground``.
    control : dict
        ``[control]`` as written in the file.
    solver : dict
        Collocation options of :func:`casbeam.solve_elastica` (``[solver]``, plus
        ``n_intervals``/``degree`` given under ``[mesh]``).

    Examples
    --------
    >>> from importlib import resources
    >>> from casbeam.cli import load_case
    >>> case = load_case(resources.files("casbeam").joinpath("cases", "paper_config2.toml"))
    >>> round(case.beam.length, 3), case.cable.tension          # [m], [N]
    (0.965, 0.98)
    """

    path: str
    beam: object
    cable: object | None
    loads: dict
    mesh: dict = field(default_factory=dict)
    control: dict = field(default_factory=dict)
    solver: dict = field(default_factory=dict)

    def solve_statics(self):
        """Statics of the case (:func:`casbeam.solve_elastica` with the case's options)."""
        from .elastica import solve_elastica

        return solve_elastica(self.beam, cable=self.cable, **self.loads, **self.solver)

    def fe_options(self) -> dict:
        """Options of :func:`casbeam.build_fe_model` from ``[mesh]`` (without n_elements)."""
        kw = {k: self.mesh[k] for k in ("prestress", "cable_ground") if k in self.mesh}
        if isinstance(kw.get("cable_ground"), list):
            kw["cable_ground"] = tuple(kw["cable_ground"])
        return kw

    def fe_model(self, static=None):
        """FE model of the case on its statics (computed when not given)."""
        from .fem import build_fe_model

        static = static or self.solve_statics()
        kw = self.fe_options()
        if "n_elements" in self.mesh:
            kw["n_elements"] = self.mesh["n_elements"]
        return build_fe_model(static, **kw)


def _num(path, section, key, value, *, low=None, low_open=True, unit=""):
    """A real number from the file, or CaseError naming the key, its value and the range."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise CaseError(f"{path}: [{section}] {key} must be a finite number{unit and f' [{unit}]'}"
                        f", got {value!r}")
    if low is not None and (value < low or (low_open and value == low)):
        rng = f"{'>' if low_open else '>='} {low:g}"
        raise CaseError(f"{path}: [{section}] {key} = {value!r} is out of range (allowed: {rng}"
                        f"{f' {unit}' if unit else ''})")
    return float(value)


def _plausibility(b: dict) -> dict:
    """Hints for [beam] values that are valid numbers but look like a wrong unit (SI expected).

    Works on the raw file values (before the beam is built), so the hint can also complete
    the error when the value is out of the beam's range.  Returns ``{key: message}``.
    """
    # the same hints as the Python API's (casbeam.beam.unit_hints), prefixed with the section
    from .beam import unit_hints

    hints = unit_hints(*(b.get(k) for k in ("length", "d_root", "d_tip", "E", "rho")))
    out = {k: f"[beam] {v}" for k, v in hints.items()}
    return out


def load_case(path, *, check_units: bool = True) -> Case:
    """Read and validate a TOML case file (see ``casbeam/cases/*.toml``).

    Parameters
    ----------
    path : str or Path
        The case file (SI units throughout).
    check_units : bool
        Warn (:class:`CaseWarning`) about values that look like a wrong unit: E < 1e8 Pa,
        a diameter > L/10 or > 0.5 m, a density outside 100-25000 kg/m^3.

    Returns
    -------
    Case

    Raises
    ------
    CaseError
        Unreadable file or directory, TOML syntax error, unknown section/field, or a value
        out of range (the message names the file and the field).

    Examples
    --------
    >>> from importlib import resources
    >>> from casbeam.cli import load_case
    >>> case = load_case(resources.files("casbeam").joinpath("cases", "stepped_rod.toml"))
    >>> case.mesh["n_elements"], round(case.beam.diameter(1.0), 4)    # -, [m]
    (20, 0.006)
    """
    from .beam import Cable, TaperedBeam

    path = str(path)
    if os.path.isdir(path):
        raise CaseError(f"{path}: is a directory, not a case file (see `casbeam cases`)")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise CaseError(f"{path}: no such file") from None
    except OSError as exc:
        raise CaseError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: invalid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise CaseError(f"{path}: not a text (TOML) file") from None
    for section, body in data.items():
        if section not in _SCHEMA:
            raise CaseError(f"{path}: unknown section [{section}] (allowed: {sorted(_SCHEMA)})")
        if not isinstance(body, dict):
            raise CaseError(f"{path}: [{section}] must be a table")
        unknown = set(body) - _SCHEMA[section]
        if unknown:
            raise CaseError(f"{path}: unknown field(s) {sorted(unknown)} in [{section}] "
                            f"(allowed: {sorted(_SCHEMA[section])})")
    if "beam" not in data:
        raise CaseError(f"{path}: missing section [beam]")
    b = dict(data["beam"])

    hints = _plausibility(b) if check_units else {}

    def build(section, fn):
        try:
            with warnings.catch_warnings():
                # reported below as CaseWarnings naming the file (the same texts)
                warnings.simplefilter("ignore", UnitsWarning)
                return fn()
        except (ValueError, TypeError) as exc:
            text = str(exc)
            hint = next((h for k, h in hints.items() if section == "beam" and k in text), None)
            raise CaseError(f"{path}: [{section}] {text}"
                            + (f"; {hint.split('; ')[-1]}" if hint else "")) from None

    units = {"length": "m", "d_root": "m", "d_tip": "m", "E": "Pa", "rho": "kg/m^3", "nu": "",
             "wall": "m", "d_inner_root": "m", "d_inner_tip": "m"}
    for k in set(b) & set(units):
        # a bore may close to a solid core (Di = 0); every other length is > 0
        _num(path, "beam", k, b[k], unit=units[k], low=None if k == "nu" else 0.0,
             low_open=not k.startswith("d_inner"))
    if "profile" in b:
        prof = b.pop("profile")
        if not isinstance(prof, dict) or set(prof) - {"d_inner"} != {"s", "d"}:
            raise CaseError(f"{path}: [beam] profile must be a table with arrays s and d [m] "
                            "(and optionally d_inner [m], the inner diameter of a tube)")
        cols = (prof["s"], prof["d"]) + ((prof["d_inner"],) if "d_inner" in prof else ())
        for k in ("d_root", "d_tip"):
            b.pop(k, None)
        missing = {"length", "E", "rho"} - set(b)
        if missing:
            raise CaseError(f"{path}: [beam] missing field(s) {sorted(missing)}")
        beam = build("beam", lambda: TaperedBeam.from_profile(
            b["length"], cols, b["E"], b["rho"], b.get("nu", 0.3), wall=b.get("wall"),
            d_inner_root=b.get("d_inner_root"), d_inner_tip=b.get("d_inner_tip")))
    else:
        missing = {"length", "d_root", "d_tip", "E", "rho"} - set(b)
        if missing:
            raise CaseError(f"{path}: [beam] missing field(s) {sorted(missing)}")
        beam = build("beam", lambda: TaperedBeam(**b))
    cable = None
    if "cable" in data:
        c = data["cable"]
        if "anchor" not in c or "tension" not in c:
            raise CaseError(f"{path}: [cable] needs anchor = [x, y] [m] and tension [N]")
        _num(path, "cable", "tension", c["tension"], low=0.0, low_open=False, unit="N")
        cable = build("cable", lambda: Cable(**c))
    loads = dict(data.get("loads", {}))
    if "tip_force" in loads:
        loads["tip_force"] = tuple(loads["tip_force"]) if isinstance(loads["tip_force"], list) \
            else loads["tip_force"]
    for k, unit in (("tip_mass", "kg"), ("tip_moment", "N m"), ("gravity", "m/s^2")):
        if k in loads:
            _num(path, "loads", k, loads[k], unit=unit,
                 low=None if k == "tip_moment" else 0.0, low_open=False)
    mesh = dict(data.get("mesh", {}))
    solver = {k: mesh.pop(k) for k in ("n_intervals", "degree") if k in mesh}
    solver.update(data.get("solver", {}))
    for sec, key, low in (("mesh", "n_elements", 1), ("mesh", "n_modes", 1),
                          ("solver", "n_intervals", 1), ("solver", "degree", 1),
                          ("solver", "max_iter", 1)):
        val = (mesh if sec == "mesh" else solver).get(key)
        if val is not None and (not isinstance(val, int) or isinstance(val, bool) or val < low):
            raise CaseError(f"{path}: [{sec}] {key} must be an integer >= {low}, got {val!r}")
    for key in ("tol", "max_jump", "grading", "tol_position"):
        if key in solver:
            _num(path, "solver", key, solver[key], low=0.0)
    if "prestress" in mesh and not isinstance(mesh["prestress"], bool):
        raise CaseError(f"{path}: [mesh] prestress must be true or false, got {mesh['prestress']!r}")
    control = dict(data.get("control", {}))
    _check_control(path, control)
    if check_units:
        from .beam import load_hints

        for k, msg in load_hints(beam, loads.get("tip_mass", 0.0),
                                 cable.tension if cable is not None else 0.0,
                                 loads.get("gravity", 9.81)).items():
            hints[k] = f"[{'cable' if k == 'tension' else 'loads'}] {msg}"
    for msg in hints.values():
        warnings.warn(f"{path}: {msg}", CaseWarning, stacklevel=2)
    return Case(path, beam, cable, loads, mesh, control, solver)


def _check_control(path, ctl):
    for key in ("wp_dc", "wp_crossover", "wu_hf", "wu_crossover", "noise_gain",
                "actuator_time_constant"):
        if key in ctl:
            _num(path, "control", key, ctl[key], low=0.0,
                 unit={"wp_crossover": "rad/s", "wu_crossover": "rad/s", "noise_gain": "m",
                       "actuator_time_constant": "s"}.get(key, ""))
    for key in ("sigma", "tau"):
        if key in ctl:
            _num(path, "control", key, ctl[key], low=0.0, low_open=False,
                 unit="1/s" if key == "sigma" else "s")
    if "modes" in ctl and (not isinstance(ctl["modes"], int) or isinstance(ctl["modes"], bool)
                           or ctl["modes"] < 1):
        raise CaseError(f"{path}: [control] modes must be an integer >= 1, got {ctl['modes']!r}")
    if "planes" in ctl and ctl["planes"] not in ("in-plane", "out-of-plane", "any"):
        raise CaseError(f"{path}: [control] planes must be 'in-plane', 'out-of-plane' or 'any', "
                        f"got {ctl['planes']!r}")
    if "method" in ctl and str(ctl["method"]).lower() not in ("lmi", "riccati"):
        raise CaseError(f"{path}: [control] method must be 'lmi' or 'riccati', "
                        f"got {ctl['method']!r}")
    if "disturbances" in ctl:
        d = ctl["disturbances"]
        if not (isinstance(d, list) and d and all(x in ("x", "y", "z") for x in d)):
            raise CaseError(f"{path}: [control] disturbances must be a non-empty list of "
                            f"'x', 'y', 'z', got {d!r}")


def _control_message(text: str) -> str:
    """Say the case file's key (``wp_dc``) where a lower stage named its own (``perf_dc``)."""
    import re

    def sub(m):
        name = m.group(0)
        if name in _CONTROL_KEYS:
            return f"[control] {_CONTROL_KEYS[name]}"
        return f"{name} (a DesignWeights default, not a case key)"

    names = sorted(set(_CONTROL_KEYS) | _FIXED_WEIGHTS, key=len, reverse=True)
    pattern = r"\b(" + "|".join(map(re.escape, names)) + r")\b"
    # each name once with its explanation; repeated mentions keep the short form
    seen = set()

    def once(m):
        name = m.group(0)
        if name in seen:
            return f"[control] {_CONTROL_KEYS[name]}" if name in _CONTROL_KEYS else name
        seen.add(name)
        return sub(m)

    return re.sub(pattern, once, text)


# --------------------------------------------------------------------- output helpers
def _refuse_existing(path, force: bool, what: str = "output file"):
    p = Path(path)
    if p.is_dir():
        raise CaseError(f"{p}: is a directory; give a file name for the {what}")
    if p.exists() and not force:
        raise CaseError(f"{p}: exists; refusing to overwrite it (use --force, or another name)")
    if not p.parent.is_dir():
        raise CaseError(f"{p}: folder {p.parent} does not exist")


def _g(x, digits: int = 4) -> str:
    return f"{float(x):.{digits}g}" if x is not None and np.isfinite(float(x)) else "n/a"


def _check_static(case, sol):
    """Warn about equilibria that satisfy the equations but not the model's assumptions."""
    turns = (float(np.max(sol.psi)) - float(np.min(sol.psi))) / (2 * np.pi)
    if turns > 1.0:
        # the planar elastica has no contact: a tangent turning by more than a full turn
        # means the rod passes through itself (typically E or a diameter in a wrong unit)
        warnings.warn(f"{case.path}: the rod's tangent turns {turns:.1f} times along its "
                      "length: the rod passes through itself (no contact in the model); "
                      "this is not a physical equilibrium, check the units", CaseWarning,
                      stacklevel=2)


# ------------------------------------------------------------------------------- commands
def _statics(args) -> int:
    case = load_case(args.case)
    sol = case.solve_statics()
    _check_static(case, sol)
    out = {
        "case": case.path, "tip_m": sol.tip.tolist(), "tip_angle_rad": sol.tip_angle,
        "cable_angle_rad": sol.cable_angle, "cable_length_m": sol.cable_length,
        "clamp_force_N": sol.clamp_force.tolist(), "clamp_moment_Nm": sol.clamp_moment,
        "max_bending_moment_Nm": float(np.max(np.abs(sol.moment))),
        "solver": {k: sol.stats[k] for k in ("iterations", "residual", "time", "n_unknowns")},
    }
    err = sol.error_estimate  # a posteriori discretisation error (None for other methods)
    if err is not None:
        out["error_estimate_tip_m"] = float(err.tip)
        out["error_estimate_max_m"] = float(err.max)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"case            {case.path}")
    print(f"tip position    x = {sol.tip[0]:.5f} m, y = {sol.tip[1]:.5f} m")
    print(f"tip angle       {np.degrees(sol.tip_angle):.2f} deg")
    if sol.cable is not None:
        print(f"cable angle     {np.degrees(sol.cable_angle):.2f} deg, length "
              f"{sol.cable_length:.4f} m")
    print(f"clamp reaction  F = ({sol.clamp_force[0]:.4g}, {sol.clamp_force[1]:.4g}) N, "
          f"M = {sol.clamp_moment:.4g} N m")
    print(f"max |moment|    {out['max_bending_moment_Nm']:.4g} N m")
    if err is not None:
        print(f"error estimate  {float(err.tip):.1e} m at the tip, {float(err.max):.1e} m "
              f"along the rod ({err.n_intervals} intervals)")
    print(f"solver          {sol.stats['iterations']} Newton iterations, residual "
          f"{sol.stats['residual']:.1e}, {sol.stats['time'] * 1e3:.0f} ms")
    return 0


def _modes(args) -> int:
    from .modal import modal_analysis

    case = load_case(args.case)
    static = case.solve_statics()
    _check_static(case, static)
    model = case.fe_model(static)
    res = modal_analysis(model, n_modes=case.mesh.get("n_modes", 10))
    rows = [{"mode": i + 1, "frequency_hz": float(f), "omega_rad_s": float(w), "plane": p}
            for i, (f, w, p) in enumerate(zip(res.frequencies_hz, res.omega, res.planes))]
    if args.json:
        print(json.dumps({"case": case.path, "modes": rows}, indent=2))
        return 0
    print(f"{'mode':>4}  {'f [Hz]':>10}  {'omega [rad/s]':>13}  plane")
    for r in rows:
        print(f"{r['mode']:>4}  {r['frequency_hz']:>10.4g}  {r['omega_rad_s']:>13.5g}  {r['plane']}")
    return 0


def _parse_values(text: str, what: str) -> np.ndarray:
    """``start:stop:n`` (n points, both ends included) or a comma list ``0,0.5,1``."""
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1:
                raise ValueError
            vals = np.linspace(a, b, n)
        else:
            vals = np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise CaseError(f"{what} must be START:STOP:N (N >= 1 points, both ends included) or a "
                        f"comma list, got {text!r}") from None
    if not np.all(np.isfinite(vals)):
        raise CaseError(f"{what} must be finite, got {text!r}")
    return vals


def _negative_values(argv) -> list:
    """``--tension -5:5:11`` -> ``--tension=-5:5:11``: argparse takes an argument starting with
    ``-`` for an option unless it is a plain number, and would refuse a negative range."""
    import re

    out = []
    for a in argv:
        if out and out[-1] == "--tension" and re.fullmatch(r"-\.?\d[\d.eE+:,-]*", str(a)):
            out[-1] = f"--tension={a}"
        else:
            out.append(a)
    return out


def _sweep(args) -> int:
    from .elastica._results import check_tube_parameter
    from .sensitivity import SENSITIVITY_PARAMETERS, TUBE_SENSITIVITY_PARAMETERS, parameter_study

    if args.tension is not None and args.vary is not None:
        raise CaseError("give either --tension or --vary NAME=VALUES, not both")
    if args.tension is not None:
        name, spec = "tension", args.tension
    elif args.vary is not None:
        name, _, spec = args.vary.partition("=")
        if name not in SENSITIVITY_PARAMETERS + TUBE_SENSITIVITY_PARAMETERS or not spec:
            raise CaseError(f"--vary must be NAME=VALUES with NAME one of "
                            f"{', '.join(SENSITIVITY_PARAMETERS)} (tubes also "
                            f"{', '.join(TUBE_SENSITIVITY_PARAMETERS)}), got {args.vary!r}")
    else:
        raise CaseError("say what to sweep: --tension START:STOP:N or --vary NAME=START:STOP:N")
    values = _parse_values(spec, f"--{'tension' if name == 'tension' else 'vary'}")
    if name == "tension" and np.any(values < 0.0):
        raise CaseError(f"--tension: cable tensions must be >= 0 N (a cable can only pull), "
                        f"got {spec!r} (from {values.min():g} N)")
    for p, what in ((args.out, "output file"), (args.plot, "plot file")):
        if p is not None:
            _refuse_existing(p, args.force, what)
    case = load_case(args.case)
    if name in ("tension", "anchor_x", "anchor_y", "cable_stiffness") and case.cable is None:
        raise CaseError(f"{case.path}: sweeping {name} needs a [cable] section")
    try:    # a bore parameter the case's beam does not have (a solid rod, another bore)
        check_tube_parameter(name, case.beam, "sweeping")
    except ValueError as exc:
        raise CaseError(f"{case.path}: [beam] {exc}") from None
    n_el = case.mesh.get("n_elements", 10)
    study = parameter_study(case.beam, name, values, cable=case.cable, **case.loads,
                            n_elements=n_el, n_modes=case.mesh.get("n_modes", 10),
                            static_options=dict(case.solver), progress=not args.quiet,
                            **case.fe_options())
    header, rows = _study_rows(study)
    if args.out:
        import csv

        with open(args.out, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        from .plotting import plot_frequency_branches

        fig, ax = plt.subplots(figsize=(7, 4.2))
        plot_frequency_branches(study, ax=ax)
        ax.set_title(f"{Path(case.path).name}: frequencies vs {name}")
        fig.savefig(args.plot, dpi=110, bbox_inches="tight")
        plt.close(fig)
    from ._plot import UNITS

    unit = UNITS.get(name, "SI")
    planes = study.branch_planes
    print(f"{name + f' [{unit}]':>14}  " + "  ".join(
        f"f{b + 1} [Hz] {'ip' if planes[b] == 'in-plane' else 'op'}".rjust(11)
        for b in range(study.n_branches)))
    for k, v in enumerate(study.values):
        print(f"{v:>14.4g}  " + "  ".join(f"{f:>11.4g}" for f in study.frequencies_hz[k]))
    print(f"({study.n_branches} branches tracked by MAC; ip/op: in-plane/out-of-plane; "
          f"{len(study)} points in {study.time:.1f} s"
          + (f"; wrote {args.out}" if args.out else "")
          + (f" and {args.plot}" if args.plot else "") + ")")
    return 0


def _study_rows(study):
    """Long-format rows (one per point and branch), the columns of ``to_dataframe``."""
    name = study.parameter
    n, nb = study.frequencies_hz.shape
    header = [name, "branch", "frequency_hz", "plane", "mac", "degenerate", "tip_x", "tip_y"]
    header += [f"dfd_{p}" for p in study.dfdp]
    rows = []
    for k in range(n):
        for b in range(nb):
            rows.append([repr(float(study.values[k])), b, repr(float(study.frequencies_hz[k, b])),
                         study.planes[k, b], repr(float(study.mac[k, b])),
                         bool(study.degenerate[k, b]), repr(float(study.tip[k, 0])),
                         repr(float(study.tip[k, 1]))]
                        + [repr(float(d[k, b])) for d in study.dfdp.values()])
    return header, rows


def _design(args) -> int:
    from .report import design_case

    if args.out is not None:
        if Path(args.out).suffix.lower() not in (".npz", ".json", ".mat"):
            raise CaseError(f"--out {args.out}: the controller file must end in .npz, .json "
                            "or .mat")
        _refuse_existing(args.out, args.force, "controller file")
    case = load_case(args.case)
    method = (args.method or case.control.get("method", "riccati")).lower()
    try:
        out = design_case(case, method=method, out=args.out)
    except (ValueError, TypeError) as exc:
        raise CaseError(f"{case.path}: {_control_message(str(exc).splitlines()[0])}") from None
    if args.json:
        print(json.dumps(out, indent=2, default=float))
        return 0
    _print_items(out)
    return 0


def _print_items(items: dict, indent: str = "") -> None:
    # nested results (the verification's checks) print as indented rows, not as a raw dict
    for k, v in items.items():
        label, unit = _label_unit(k)
        if isinstance(v, (dict, list, tuple)):
            print(f"{indent}{label}{'' if v else ' (none)'}")
            _print_items(v if isinstance(v, dict) else {f"- {x}": "" for x in v}, indent + "  ")
            continue
        text = (("yes" if v else "NO") if isinstance(v, (bool, np.bool_))
                else _g(v) if isinstance(v, Real) else "n/a" if v is None else str(v))
        print(f"{indent + label:<30} {text}{' ' + unit if unit and text != 'n/a' else ''}".rstrip())


def _label_unit(key: str):
    # longest first: "_rad_s" before "_s", "_m_per_N" before "_N"
    for suffix, unit in (("_m_per_N", "m/N"), ("_rad_s", "rad/s"), ("_s", "s"), ("_hz", "Hz"),
                         ("_N", "N"), ("_m", "m"), ("_db", "dB"), ("_deg", "deg")):
        if key.endswith(suffix):
            return key[: -len(suffix)].replace("_", " "), unit
    return key.replace("_", " "), ""


def _reproduce(args) -> int:
    from .report import reproduce

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CaseError(f"{out}: exists and is not a folder (the report is a folder)")
    if out.is_dir() and not args.force:
        clash = [n for n in ("report.md", "results.json") if (out / n).exists()]
        if clash:
            raise CaseError(f"{out}: already holds a report ({', '.join(clash)}); refusing to "
                            "overwrite it (use --force, or another --out)")
    reproduce(out, quick=args.quick, progress=not args.quiet)
    return 0


def _cases(args) -> int:
    files = sorted(p.name for p in resources.files("casbeam").joinpath("cases").iterdir()
                   if p.name.endswith(".toml"))
    if not args.copy:
        for name in files:
            print(name)
        return 0
    dest = Path(args.copy)
    if dest.exists() and not dest.is_dir():
        raise CaseError(f"{dest}: exists and is not a folder")
    srcs = {n: resources.files("casbeam").joinpath("cases", n).read_bytes() for n in files}
    clash = [n for n in files if (dest / n).exists() and (dest / n).read_bytes() != srcs[n]]
    if clash and not args.force:
        raise CaseError(f"{dest}: {', '.join(clash)} exist(s) and differ(s) from the shipped "
                        "case (edited?); refusing to overwrite (use --force, or another DIR)")
    dest.mkdir(parents=True, exist_ok=True)
    copied = 0
    for name in files:
        if (dest / name).exists() and (dest / name).read_bytes() == srcs[name]:
            continue
        (dest / name).write_bytes(srcs[name])
        copied += 1
    print(f"copied {copied} case file(s) to {dest}"
          + (f" ({len(files) - copied} already there, unchanged)" if copied < len(files) else ""))
    return 0


_EPILOG = "Case files are TOML in SI units (m, N, Pa, kg); see `casbeam cases`."


def _parser() -> argparse.ArgumentParser:
    from ._version import __version__

    ap = argparse.ArgumentParser(
        prog="casbeam", epilog=_EPILOG,
        description="Cable-guyed tapered rods: large-deflection statics, modes, parameter "
                    "sweeps and H-infinity vibration control, for the reference paper or your "
                    "own rod (a TOML case file). Errors print one line and exit with code 2.")
    ap.add_argument("--version", action="version", version=f"casbeam {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name, fn, help_, desc):
        p = sub.add_parser(name, help=help_, description=desc, epilog=_EPILOG)
        p.set_defaults(func=fn)
        return p

    r = add("reproduce", _reproduce, "reproduce the reference paper into a report folder",
            "Run every stage on the reference paper's data and write report.md, results.json "
            "and PNG figures into a folder (about 2-4 min; --quick: about 1 min).")
    r.add_argument("--out", default="casbeam-report", help="report folder (default: %(default)s)")
    r.add_argument("--quick", action="store_true", help="coarser sweeps and shorter simulations")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument("--force", action="store_true", help="overwrite an existing report")
    for name, fn, help_, desc in (
            ("statics", _statics, "large-deflection statics of a case file",
             "Static equilibrium of the case's rod (collocation BVP): tip position [m], angles "
             "[deg], cable length [m], clamp reactions [N, N m]."),
            ("modes", _modes, "natural frequencies of a case file",
             "Natural frequencies [Hz] and planes of the case's rod about its static shape "
             "(3D beam FE, [mesh] n_elements and n_modes)."),
            ("design", _design, "H-infinity design for a case file",
             "H-infinity vibration controller for the case's rod, actuated by its cable "
             "([control] section; without it the weights are derived from the rod's modes and "
             "the output says so). Optionally write the controller to a file.")):
        p = add(name, fn, help_, desc)
        p.add_argument("case", help="TOML case file (see `casbeam cases`)")
        p.add_argument("--json", action="store_true", help="machine-readable output")
        if name == "design":
            p.add_argument("--method", choices=("lmi", "riccati"), default=None,
                           help="synthesis method (default: [control] method, else riccati)")
            p.add_argument("--out", metavar="FILE",
                           help="write the controller (state-space matrices, frequency response "
                                "sample, design metadata) to FILE.npz, FILE.json or FILE.mat")
            p.add_argument("--force", action="store_true", help="overwrite an existing FILE")
    s = add("sweep", _sweep, "frequencies along a parameter (tension, tip mass, ...)",
            "Frequency branches (tracked by MAC through crossings) and exact d f / d p along "
            "one parameter of the case, from its value path, as a table; optionally a CSV "
            "(one row per point and branch) and a plot.")
    s.add_argument("case", help="TOML case file (see `casbeam cases`)")
    s.add_argument("--tension", metavar="START:STOP:N",
                   help="cable tensions [N], e.g. 0:5:51 (51 points from 0 to 5 N); "
                        "negative ends as --tension -5:5:11 or --tension=-5:5:11")
    s.add_argument("--vary", metavar="NAME=VALUES",
                   help="another parameter, e.g. tip_mass=0:0.03:7 [kg], E=30e9,35e9,40e9 [Pa] "
                        "or, for a tube, wall=0.5e-3:1.5e-3:5 [m]")
    s.add_argument("--out", metavar="FILE.csv", help="write the study as CSV")
    s.add_argument("--plot", metavar="FILE.png", help="write a frequency plot")
    s.add_argument("--force", action="store_true", help="overwrite existing output files")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    c = add("cases", _cases, "list the example case files (or copy them)",
            "List the example case files shipped with casbeam, or copy them into a folder to "
            "edit (files you edited are never overwritten without --force).")
    c.add_argument("--copy", metavar="DIR", help="copy the example case files into DIR")
    c.add_argument("--force", action="store_true", help="overwrite edited copies in DIR")
    return ap


def _show_warning(message, category, filename, lineno, file=None, line=None):
    text = str(message).strip().splitlines()
    kind = "warning" if issubclass(category, CasbeamWarning) else category.__name__
    print(f"casbeam: {kind}: {text[0] if text else category.__name__}", file=sys.stderr)


def main(argv=None) -> int:
    """Entry point of the ``casbeam`` command; returns the exit code.

    casbeam's work is many small dense linear-algebra problems, which a multi-threaded BLAS
    slows down (3.6x for ``reproduce`` on a busy 2-core machine); the command therefore runs
    with ``CASBEAM_BLAS_THREADS`` BLAS threads (default 1).

    Exit codes: 0 success, 2 a one-line error (bad case, bad option, file problem, solver
    failure), 130 interrupted; a closed output pipe ends quietly with 0.

    Examples
    --------
    >>> from casbeam.cli import main
    >>> main(["cases"])
    paper_config2.toml
    stepped_rod.toml
    tapered_tube.toml
    0
    """
    from ._threads import blas_threads, get_threads

    args = _parser().parse_args(_negative_values(sys.argv[1:] if argv is None else argv))
    try:
        threads = get_threads()
    except (TypeError, ValueError) as exc:
        print(f"casbeam: error: {exc}", file=sys.stderr)
        return 2
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        # the solvers' UnitsWarnings repeat the case file's own unit hints (CaseWarning,
        # with the file and section): shown once, from the file
        warnings.filterwarnings("ignore", category=UnitsWarning)
        warnings.showwarning = _show_warning
        try:
            with blas_threads(threads):
                return _run(args)
        except BrokenPipeError:
            # the reader (e.g. `| head`) has gone: stop quietly; stdout is pointed at devnull
            # so the interpreter's final flush does not raise again
            try:
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            return 0
        except KeyboardInterrupt:
            print("casbeam: interrupted", file=sys.stderr)
            return 130


def _run(args) -> int:
    where = getattr(args, "case", None)
    try:
        return args.func(args)
    except BrokenPipeError:
        raise
    except CaseError as exc:
        _error(str(exc))
    except CasbeamError as exc:
        # a solver failed on valid input: say where, what failed and the hint it carries
        _error(f"{where + ': ' if where else ''}{type(exc).__name__}: {exc}")
    except OSError as exc:
        name = exc.filename or where or ""
        _error(f"{str(name) + ': ' if name else ''}{exc.strerror or exc}")
    except (ValueError, TypeError) as exc:  # case values rejected deeper in the pipeline
        if where is None:  # not a case-file command: a genuine failure, keep the traceback
            raise
        text = str(exc) or type(exc).__name__
        first = text.split(" ", 1)[0]
        if first in _SOLVER_KEYS:  # the collocation options come from the [solver] section
            text = f"[solver] {text}"
        _error(f"{where}: {_control_message(text)}")
    return 2


def _error(text: str):
    lines = text.strip().splitlines()
    print(f"casbeam: error: {lines[0] if lines else 'failed'}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
