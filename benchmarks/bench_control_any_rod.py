"""Automatic control design on 20 random rods, and the robust design on the paper's rod.

For 20 seeded random guyed rods (length 0.5-3 m, GFRP or carbon, tip mass 0-0.1 kg, tension
0.5-10 N, anchor below and behind the tip) the default ``design_controller(plant)``:

* passes the verification gate on the full-order plant, or refuses with a ``DesignError``
  (its reason is recorded);
* its efficiency against the full-order LQG at the same actuator force (``efficiency``: 1 is as
  good as any linear controller with that force);
* its design time (CPU s, this process).

Then ``robust_controller`` on the paper's rod ("as reproduced", six tensions 0.98-5 N, order 4,
automatic weights) and on the rod as Table 1 states it (15 g tip; refused: the pretension is
the limit), each timed in CPU s.

Writes benchmarks/results/bench_control_any_rod.json and .png.

Run:  nice env OPENBLAS_NUM_THREADS=1 python benchmarks/bench_control_any_rod.py [--quick]
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import table, write_json  # noqa: E402

from casbeam import design_controller, paper, rod_plant  # noqa: E402
from casbeam.beam import Cable, TaperedBeam  # noqa: E402
from casbeam.control.robust import robust_controller  # noqa: E402
from casbeam.errors import CasbeamError, DesignError  # noqa: E402

QUICK = "--quick" in sys.argv
N_RODS = 6 if QUICK else 20
MATERIALS = {"GFRP": (40e9, 1900.0), "carbon": (135e9, 1550.0)}


def random_rod(rng):
    L = float(rng.uniform(0.5, 3.0))
    mat = str(rng.choice(list(MATERIALS)))
    E, rho = MATERIALS[mat]
    d_root = float(rng.uniform(0.006, 0.020)) * max(1.0, L / 1.5)
    d_tip = d_root * float(rng.uniform(0.3, 0.8))
    beam = TaperedBeam(length=L, d_root=d_root, d_tip=d_tip, E=E, rho=rho)
    # anchor below and behind the tip: x in 0.1-0.6 L along the rod, y 0.1-0.5 L below
    anchor = (float(rng.uniform(0.1, 0.6)) * L, -float(rng.uniform(0.1, 0.5)) * L)
    T = float(rng.uniform(0.5, 10.0))
    cable = Cable(anchor=anchor, tension=T, stiffness=float(rng.uniform(500.0, 5000.0)))
    tip = float(rng.uniform(0.0, 0.1))
    return {"length_m": L, "material": mat, "d_root_m": d_root, "d_tip_m": d_tip,
            "anchor_m": list(anchor), "tension_N": T, "stiffness_N_m": cable.stiffness,
            "tip_mass_kg": tip}, beam, cable


def one_rod(i, rng):
    desc, beam, cable = random_rod(rng)
    row = {"rod": i, **desc}
    try:
        G = rod_plant(beam, cable, tip_mass=desc["tip_mass_kg"])
    except CasbeamError as exc:
        row.update(outcome="no plant", reason=str(exc)[:300])
        return row
    t0 = time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            d = design_controller(G)
        v = d.verification
        row.update(outcome="passed" if d.passed else "FAILED gate", rms_ratio=v.rms_ratio,
                   modulus_margin=v.modulus_margin, force_rms_N=v.force_rms_N,
                   efficiency=d.efficiency, order=v.controller_order,
                   n_modes=d.settings.get("n_modes"))
    except DesignError as exc:
        row.update(outcome="refused", reason=str(exc)[:400])
    except CasbeamError as exc:
        row.update(outcome="error", reason=f"{type(exc).__name__}: {str(exc)[:300]}")
    row["design_cpu_s"] = time.process_time() - t0
    return row


def robust_case(name, **kw):
    t0 = time.process_time()
    out = {"case": name}
    try:
        r = robust_controller(paper.TABLE1_BEAM, paper.cable(2), np.linspace(0.98, 5.0, 6),
                              progress=False, **kw)
        out.update(outcome="passed" if r.passed else "failed", **r.trade_off)
    except DesignError as exc:
        out.update(outcome="refused", reason=str(exc)[:600])
    out["cpu_s"] = time.process_time() - t0
    return out


def main():
    rng = np.random.default_rng(19)
    rows = []
    for i in range(N_RODS):
        rows.append(one_rod(i, rng))
        r = rows[-1]
        cpu = f" ({r['design_cpu_s']:.1f} CPU s)" if "design_cpu_s" in r else ""
        print(f"rod {i:2d}: {r['material']:6s} L={r['length_m']:.2f} m T={r['tension_N']:.2f} N "
              f"tip={r['tip_mass_kg']:.3f} kg -> {r['outcome']}{cpu}", flush=True)
    fe = {"tip_mass": paper.REPRODUCED_TIP_MASS, "cable_ground": paper.REPRODUCED_CABLE_GROUND}
    rob = [robust_case("paper as reproduced (automatic)", tip_mass=paper.TIP_MASS,
                       fe_options=fe),
           robust_case("paper as stated (15 g tip)", tip_mass=paper.TIP_MASS)]
    designed = [r for r in rows if "design_cpu_s" in r]
    passed = [r for r in designed if r["outcome"] == "passed"]
    refused = [r for r in designed if r["outcome"] == "refused"]
    eff = [r["efficiency"] for r in passed if np.isfinite(r.get("efficiency", np.nan))]
    summary = {
        "rods": len(rows), "designed": len(designed), "passed": len(passed),
        "refused": len(refused),
        "other": len(designed) - len(passed) - len(refused),
        "pass_fraction": len(passed) / max(len(designed), 1),
        "pass_or_refused_fraction": (len(passed) + len(refused)) / max(len(designed), 1),
        "median_efficiency": float(np.median(eff)) if eff else float("nan"),
        "max_efficiency": float(np.max(eff)) if eff else float("nan"),
        "median_design_cpu_s": float(np.median([r["design_cpu_s"] for r in designed])),
        "max_design_cpu_s": float(np.max([r["design_cpu_s"] for r in designed])),
        "robust_cpu_s": {r["case"]: r["cpu_s"] for r in rob},
    }
    hdr = ["rod", "mat", "L [m]", "T [N]", "tip [kg]", "outcome", "RMS", "eff", "CPU s"]
    tab = [[r["rod"], r["material"], f"{r['length_m']:.2f}", f"{r['tension_N']:.2f}",
            f"{r['tip_mass_kg']:.3f}", r["outcome"],
            f"{r['rms_ratio']:.3f}" if "rms_ratio" in r else "-",
            f"{r['efficiency']:.3f}" if "efficiency" in r else "-",
            f"{r.get('design_cpu_s', float('nan')):.1f}"] for r in rows]
    print(table(tab, hdr))
    for r in rows:
        if "reason" in r:
            print(f"  rod {r['rod']}: {r['reason'][:300]}")
    for r in rob:
        print(f"robust_controller, {r['case']}: {r['outcome']} in {r['cpu_s']:.2f} CPU s"
              + (f", worst RMS ratio {r['worst_rms_ratio']:.3f}" if "worst_rms_ratio" in r
                 else f": {r.get('reason', '')[:200]}"))
    print({k: v for k, v in summary.items()})
    path = write_json("bench_control_any_rod", {"summary": summary, "rods": rows,
                                                "robust": rob, "quick": QUICK})
    print("wrote", path)
    _plot(rows)


def _plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from _common import RESULTS

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    col = {"passed": "tab:green", "refused": "tab:orange"}
    for r in rows:
        c = col.get(r["outcome"], "tab:red")
        a1.scatter(r["tension_N"], r["length_m"], color=c, s=40)
        if "efficiency" in r and np.isfinite(r["efficiency"]):
            a2.scatter(r["rms_ratio"], r["efficiency"], color=c, s=40)
    a1.set_xlabel("pretension [N]")
    a1.set_ylabel("rod length [m]")
    a1.set_title("default design: green passed, orange refused, red other")
    a2.set_xlabel("RMS ratio closed/open")
    a2.set_ylabel("efficiency vs LQG at equal force")
    a2.axhline(1.3, color="k", ls=":", lw=1)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    RESULTS.mkdir(exist_ok=True)
    fig.savefig(RESULTS / "bench_control_any_rod.png", dpi=110, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
