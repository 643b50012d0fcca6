"""The ``casbeam`` command.

``casbeam reproduce [--out DIR]``
    The reference paper end to end, written as a report (Markdown + PNG figures +
    ``results.json``).
``casbeam statics CASE.toml``, ``casbeam modes CASE.toml``, ``casbeam design CASE.toml``
    A user's own rod from a TOML case file; a table on stdout or ``--json``.
``casbeam cases``
    List (or ``--copy DIR``) the example case files shipped with casbeam.

Mistakes in a case file or on the command line print one line naming the file
and the field and exit with code 2; they never print a traceback.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

__all__ = ["main", "load_case", "Case", "CaseError"]


class CaseError(ValueError):
    """A problem in a TOML case file (message names the file and the field)."""


_SCHEMA = {
    "beam": {"length", "d_root", "d_tip", "E", "rho", "nu", "profile"},
    "cable": {"anchor", "tension", "stiffness"},
    "loads": {"tip_mass", "tip_force", "tip_moment", "gravity"},
    "mesh": {"n_elements", "n_modes", "prestress", "cable_ground", "n_intervals", "degree"},
    "control": {"modes", "planes", "method", "sigma", "tau", "actuator_time_constant",
                "wp_dc", "wp_crossover", "wu_hf", "wu_crossover", "noise_gain", "disturbances"},
}


@dataclass(frozen=True)
class Case:
    """A parsed case file: model objects plus the mesh and control options."""

    path: str
    beam: object
    cable: object | None
    loads: dict
    mesh: dict = field(default_factory=dict)
    control: dict = field(default_factory=dict)

    def solve_statics(self):
        from .elastica import solve_elastica

        opts = {k: self.mesh[k] for k in ("n_intervals", "degree") if k in self.mesh}
        return solve_elastica(self.beam, cable=self.cable, **self.loads, **opts)

    def fe_model(self, static=None):
        from .fem import build_fe_model

        static = static or self.solve_statics()
        kw = {k: self.mesh[k] for k in ("n_elements", "prestress", "cable_ground") if k in self.mesh}
        if isinstance(kw.get("cable_ground"), list):
            kw["cable_ground"] = tuple(kw["cable_ground"])
        return build_fe_model(static, **kw)


def load_case(path) -> Case:
    """Read and validate a TOML case file (see ``casbeam/cases/*.toml``).

    Raises
    ------
    CaseError
        Unreadable file, TOML syntax error, unknown section/field, or a value out of
        range (the message names the file and the field).
    """
    from .beam import Cable, TaperedBeam

    path = str(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise CaseError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: invalid TOML: {exc}") from None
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

    def build(section, fn):
        try:
            return fn()
        except (ValueError, TypeError) as exc:
            raise CaseError(f"{path}: [{section}] {exc}") from None

    if "profile" in b:
        prof = b.pop("profile")
        if not isinstance(prof, dict) or set(prof) != {"s", "d"}:
            raise CaseError(f"{path}: [beam] profile must be a table with arrays s and d [m]")
        for k in ("d_root", "d_tip"):
            b.pop(k, None)
        missing = {"length", "E", "rho"} - set(b)
        if missing:
            raise CaseError(f"{path}: [beam] missing field(s) {sorted(missing)}")
        beam = build("beam", lambda: TaperedBeam.from_profile(b["length"], (prof["s"], prof["d"]),
                                                            b["E"], b["rho"], b.get("nu", 0.3)))
    else:
        missing = {"length", "d_root", "d_tip", "E", "rho"} - set(b)
        if missing:
            raise CaseError(f"{path}: [beam] missing field(s) {sorted(missing)}")
        beam = build("beam", lambda: TaperedBeam(**b))
    cable = None
    if "cable" in data:
        c = data["cable"]
        if "anchor" not in c or "tension" not in c:
            raise CaseError(f"{path}: [cable] needs anchor = [x, y] and tension")
        cable = build("cable", lambda: Cable(**c))
    loads = dict(data.get("loads", {}))
    if "tip_force" in loads:
        loads["tip_force"] = tuple(loads["tip_force"]) if isinstance(loads["tip_force"], list) \
            else loads["tip_force"]
    mesh = dict(data.get("mesh", {}))
    for key, low in (("n_elements", 1), ("n_modes", 1), ("n_intervals", 1), ("degree", 1)):
        if key in mesh and (not isinstance(mesh[key], int) or isinstance(mesh[key], bool)
                            or mesh[key] < low):
            raise CaseError(f"{path}: [mesh] {key} must be an integer >= {low}, got {mesh[key]!r}")
    if "prestress" in mesh and not isinstance(mesh["prestress"], bool):
        raise CaseError(f"{path}: [mesh] prestress must be true or false, got {mesh['prestress']!r}")
    return Case(path, beam, cable, loads, mesh, dict(data.get("control", {})))


# ------------------------------------------------------------------------------- commands
def _statics(args) -> int:
    case = load_case(args.case)
    sol = case.solve_statics()
    out = {
        "case": case.path, "tip_m": sol.tip.tolist(), "tip_angle_rad": sol.tip_angle,
        "cable_angle_rad": sol.cable_angle, "cable_length_m": sol.cable_length,
        "clamp_force_N": sol.clamp_force.tolist(), "clamp_moment_Nm": sol.clamp_moment,
        "max_bending_moment_Nm": float(np.max(np.abs(sol.moment))),
        "solver": {k: sol.stats[k] for k in ("iterations", "residual", "time", "n_unknowns")},
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"case            {case.path}")
    print(f"tip position    x = {sol.tip[0]:.6f} m, y = {sol.tip[1]:.6f} m")
    print(f"tip angle       {np.degrees(sol.tip_angle):.3f} deg")
    if sol.cable is not None:
        print(f"cable angle     {np.degrees(sol.cable_angle):.3f} deg, length {sol.cable_length:.4f} m")
    print(f"clamp reaction  F = ({sol.clamp_force[0]:.4f}, {sol.clamp_force[1]:.4f}) N, "
          f"M = {sol.clamp_moment:.5f} N m")
    print(f"solver          {sol.stats['iterations']} Newton iterations, residual "
          f"{sol.stats['residual']:.1e}, {sol.stats['time'] * 1e3:.1f} ms")
    return 0


def _modes(args) -> int:
    from .modal import modal_analysis

    case = load_case(args.case)
    model = case.fe_model()
    res = modal_analysis(model, n_modes=case.mesh.get("n_modes", 10))
    rows = [{"mode": i + 1, "frequency_hz": float(f), "omega_rad_s": float(w), "plane": p}
            for i, (f, w, p) in enumerate(zip(res.frequencies_hz, res.omega, res.planes))]
    if args.json:
        print(json.dumps({"case": case.path, "modes": rows}, indent=2))
        return 0
    print(f"{'mode':>4}  {'f [Hz]':>10}  {'omega [rad/s]':>13}  plane")
    for r in rows:
        print(f"{r['mode']:>4}  {r['frequency_hz']:>10.3f}  {r['omega_rad_s']:>13.2f}  {r['plane']}")
    return 0


def _design(args) -> int:
    from .report import design_case

    case = load_case(args.case)
    out = design_case(case, method=args.method)
    if args.json:
        print(json.dumps(out, indent=2, default=float))
        return 0
    for k, v in out.items():
        print(f"{k:<28} {v}")
    return 0


def _reproduce(args) -> int:
    from .report import reproduce

    reproduce(args.out, quick=args.quick, progress=not args.quiet)
    return 0


def _cases(args) -> int:
    files = sorted(p.name for p in resources.files("casbeam").joinpath("cases").iterdir()
                   if p.name.endswith(".toml"))
    if args.copy:
        dest = Path(args.copy)
        dest.mkdir(parents=True, exist_ok=True)
        for name in files:
            with resources.as_file(resources.files("casbeam").joinpath("cases", name)) as src:
                shutil.copy(src, dest / name)
        print(f"copied {len(files)} case files to {dest}")
    else:
        for name in files:
            print(name)
    return 0


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="casbeam", description="Cable-guyed tapered beams: statics, "
                                 "modes and H-infinity vibration control.")
    from . import __version__

    ap.add_argument("--version", action="version", version=f"casbeam {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("reproduce", help="reproduce the reference paper into a report folder")
    r.add_argument("--out", default="casbeam-report", help="report folder (default: %(default)s)")
    r.add_argument("--quick", action="store_true", help="coarser sweeps and shorter simulations")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.set_defaults(func=_reproduce)
    for name, fn, help_ in (("statics", _statics, "large-deflection statics of a case file"),
                            ("modes", _modes, "natural frequencies of a case file"),
                            ("design", _design, "H-infinity design for a case file")):
        p = sub.add_parser(name, help=help_)
        p.add_argument("case", help="TOML case file (see `casbeam cases`)")
        p.add_argument("--json", action="store_true", help="machine-readable output")
        if name == "design":
            p.add_argument("--method", choices=("lmi", "riccati"), default="riccati")
        p.set_defaults(func=fn)
    c = sub.add_parser("cases", help="list the example case files (or copy them)")
    c.add_argument("--copy", metavar="DIR", help="copy the example case files into DIR")
    c.set_defaults(func=_cases)
    return ap


def main(argv=None) -> int:
    """Entry point of the ``casbeam`` command; returns the exit code.

    casbeam's work is many small dense linear-algebra problems, which a multi-threaded BLAS
    slows down (3.6x for ``reproduce`` on a busy 2-core machine); the command therefore runs
    with ``CASBEAM_BLAS_THREADS`` BLAS threads (default 1).
    """
    from ._threads import blas_threads, get_threads

    args = _parser().parse_args(argv)
    try:
        threads = get_threads()
    except (TypeError, ValueError) as exc:
        print(f"casbeam: error: {exc}", file=sys.stderr)
        return 2
    with blas_threads(threads):
        return _run(args)


def _run(args) -> int:
    try:
        return args.func(args)
    except CaseError as exc:
        print(f"casbeam: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError) as exc:  # case values rejected deeper in the pipeline
        where = getattr(args, "case", None)
        if where is None:  # not a case-file command: a genuine failure, keep the traceback
            raise
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"casbeam: error: {where + ': ' if where else ''}{msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
