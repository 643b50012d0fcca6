"""Cost of exact frequency sensitivities vs a forward evaluation and vs finite differences,
and a tension study serial vs 2 processes.

Usage: python benchmarks/bench_sensitivity.py [--quick]
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from _common import median_time, plot, table, write_json

import casbeam as cb
from casbeam import paper
from casbeam.sensitivity.studies import _chunk_size


def main(quick: bool):
    beam, cable = paper.TABLE1_BEAM, paper.cable(2)
    base = cb.solve_elastica(beam, cable=cable, tip_mass=paper.TIP_MASS)

    def forward(P=cable.tension, initial=base):
        st = cb.solve_elastica(beam, cable=cable.replace(tension=P), tip_mass=paper.TIP_MASS,
                               initial=initial)
        return st, cb.modal_analysis(cb.build_fe_model(st), 10)

    def exact():
        st, modal = forward()
        return cb.frequency_sensitivity(st, "tension", modal=modal)

    h = 1e-4
    def central_fd():
        fp = forward(cable.tension + h)[1].frequencies_hz
        fm = forward(cable.tension - h)[1].frequencies_hz
        return (fp - fm) / (2 * h)

    t_fwd = median_time(forward)
    t_exact = median_time(exact)  # includes its own forward evaluation
    t_fd = median_time(central_fd)
    t_sens_only = t_exact - t_fwd
    d_exact = np.asarray(exact())
    d_fd = central_fd()
    fd_err = float(np.max(np.abs(d_fd - d_exact) / np.abs(d_exact)))
    rows = [("forward (statics+FE+10 modes)", f"{1e3 * t_fwd:.2f}", "1.00"),
            ("10 exact df/dP (sensitivity part)", f"{1e3 * t_sens_only:.2f}",
             f"{t_sens_only / t_fwd:.2f}"),
            ("forward + exact df/dP", f"{1e3 * t_exact:.2f}", f"{t_exact / t_fwd:.2f}"),
            ("central FD (2 forward)", f"{1e3 * t_fd:.2f}", f"{t_fd / t_fwd:.2f}")]
    print(table(rows, ["task", "ms", "x forward"]))
    print(f"central FD (h = {h} N) max relative deviation from exact: {fd_err:.2e}")

    n = 100 if quick else 1000
    P = np.linspace(0.0, 6.0, n)
    with ProcessPoolExecutor(2) as ex:
        # chunk size from the 2 workers ("auto"); the serial run uses the same chunks so the
        # results can be compared bit for bit
        chunk = _chunk_size("auto", n, ex)
        cb.tension_sweep(beam, P[:8], cable=cable, tip_mass=paper.TIP_MASS, executor=ex,
                         chunk_size=2)  # start and warm both workers
        t0 = time.perf_counter()
        par = cb.tension_sweep(beam, P, cable=cable, tip_mass=paper.TIP_MASS, executor=ex)
        t_par = time.perf_counter() - t0
    t0 = time.perf_counter()
    serial = cb.tension_sweep(beam, P, cable=cable, tip_mass=paper.TIP_MASS, chunk_size=chunk)
    t_serial = time.perf_counter() - t0
    same = bool(np.array_equal(serial.frequencies_hz, par.frequencies_hz)
                and np.array_equal(serial.dfdp["tension"], par.dfdp["tension"]))
    rows = [("serial", f"{t_serial:.2f}", "1.00"),
            ("2 processes", f"{t_par:.2f}", f"{t_serial / t_par:.2f}")]
    print(f"\n{n}-point tension study (with df/dP, chunks of {chunk}), identical results: "
          f"{same}")
    print(table(rows, ["run", "s", "speed-up"]))
    path = write_json("bench_sensitivity", {
        "forward_s": t_fwd, "exact_total_s": t_exact, "sensitivity_only_s": t_sens_only,
        "ratio_exact_total_to_forward": t_exact / t_fwd,
        "ratio_sensitivity_to_forward": t_sens_only / t_fwd, "central_fd_s": t_fd,
        "speedup_exact_vs_fd": t_fd / t_exact, "fd_max_rel_error": fd_err,
        "study_points": n, "study_serial_s": t_serial, "study_2proc_s": t_par,
        "study_speedup": t_serial / t_par, "study_identical": same})
    print(f"\nwrote {path}")
    fig = plot("bench_sensitivity", {"forward\n(statics+FE+modes)": t_fwd,
                                     "forward + 10 exact df/dP": t_exact,
                                     "central FD\n(1 parameter)": t_fd},
               xlabel="", ylabel="time [s]", kind="bar", logy=False,
               title="cost of frequency sensitivities (config 2)")
    print(f"wrote {fig}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    main(ap.parse_args().quick)
