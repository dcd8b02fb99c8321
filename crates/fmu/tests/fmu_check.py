#!/usr/bin/env python3
"""FMPy checks of the hydrohil FMUs (builds nothing).

    python3 crates/fmu/tests/fmu_check.py --fmu2 scara2.fmu --fmu3 scara3.fmu \
        --valve-input crates/model/tests/golden/valve-input.csv --run-csv out/fmu-ref/run.csv

1. fmpy.validation.validate_fmu reports no problem for either FMU.
2. Each FMU, simulated by fmpy.simulate_fmu with the valve table as input and a
   communication step equal to the internal step h (solver.step), matches the run.csv of
   `hydrohil run --valve-input` on the same table (same plant, same h) to rounding: FMPy
   interpolates the table at each communication point t = k*h and holds it over the step,
   which is what `hydrohil run` does at each internal step, so only the last bits of the
   interpolated commands may differ (numpy's and hydrohil's interpolation formulas round
   differently). Tolerance: 1e-9 of each signal's scale; modes equal.
3. With a coarse communication step H = 10 ms (20 internal steps), the FMU holds each
   command for H instead of re-interpolating it every h: the commands lag by up to H, so
   the positions may differ by up to max|velocity| * H. Velocities, accelerations and
   pressures have no such bound near end-stop impacts (an impact one step earlier or later
   changes them by their full value), so only positions are compared there.

Exits 1 on any failure, printing every failed check.
"""

import argparse
import sys

import numpy as np

import fmpy
from fmpy import read_model_description
from fmpy.validation import validate_fmu

OUTPUTS = [
    "theta1", "omega1", "alpha1", "p1a", "p1b", "xs1",
    "theta2", "omega2", "alpha2", "p2a", "p2b", "xs2",
    "xp", "vp", "ap", "p3a", "p3b", "xs3",
]
MODES = ["mode1", "mode2", "mode3"]
# Scale of each kind of signal, for the rounding-level tolerance of check 2.
SCALE = {
    "theta": 1.0, "omega": 10.0, "alpha": 1e4, "p": 140e5, "xs": 1.0,
    "xp": 1.0, "vp": 1.0, "ap": 1e3,
}
POSITIONS = [("theta1", "omega1"), ("theta2", "omega2"), ("xp", "vp")]


def scale(name):
    for prefix in sorted(SCALE, key=len, reverse=True):
        if name.startswith(prefix):
            return SCALE[prefix]
    raise KeyError(name)


def input_table(path):
    tab = np.genfromtxt(path, delimiter=",", names=True)
    names = ["time", "u1", "u2", "u3", "tau_ext1", "tau_ext2", "F_ext"]
    inp = np.zeros(len(tab), dtype=[(n, np.float64) for n in names])
    inp["time"] = tab["t"]
    for u in ("u1", "u2", "u3"):
        inp[u] = tab[u]
    return inp


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu2", required=True)
    ap.add_argument("--fmu3", required=True)
    ap.add_argument("--valve-input", required=True, help="t,u1,u2,u3 table")
    ap.add_argument("--run-csv", required=True, help="run.csv of hydrohil run --valve-input on the same table")
    ap.add_argument("--coarse-step", type=float, default=0.01)
    a = ap.parse_args()

    failures = []
    ref = np.genfromtxt(a.run_csv, delimiter=",", names=True)
    stop = float(ref["t"][-1])
    inp = input_table(a.valve_input)

    for label, path, version in [("FMI 2", a.fmu2, "2.0"), ("FMI 3", a.fmu3, "3.0")]:
        problems = validate_fmu(path)
        if problems:
            failures += [f"{label} {path}: validation: {p}" for p in problems]
            continue
        md = read_model_description(path, validate=True)
        if md.fmiVersion != version or md.coSimulation is None:
            failures.append(f"{label} {path}: expected an FMI {version} co-simulation FMU, got {md.fmiVersion}")
            continue
        h = float(next(v.start for v in md.modelVariables if v.name == "solver.step"))
        print(f"{label}: {path}: valid; {len(md.modelVariables)} variables, solver.step = {h}")

        def simulate(step):
            r = fmpy.simulate_fmu(path, stop_time=stop, output_interval=step, input=inp,
                                  output=OUTPUTS + MODES)
            # pair rows by time, on the grid of the internal step
            ti = np.round(r["time"] / h).astype(np.int64)
            tr = np.round(ref["t"] / h).astype(np.int64)
            _, ia, ib = np.intersect1d(ti, tr, return_indices=True)
            return r[ia], ref[ib]

        # 2. communication step = h: the same computation as hydrohil run
        r, q = simulate(h)
        if len(r) != len(ref):
            failures.append(f"{label}: only {len(r)} of {len(ref)} reference rows matched in time")
        worst = []
        for c in OUTPUTS:
            d = float(np.max(np.abs(r[c] - q[c])))
            tol = 1e-9 * scale(c)
            worst.append(f"{c} {d:.2g}")
            if not d <= tol:
                failures.append(f"{label}, step h: {c} differs by {d:g} (tolerance {tol:g})")
        for c in MODES:
            n = int(np.sum(r[c] != q[c]))
            if n:
                failures.append(f"{label}, step h: {c} differs in {n} rows")
        print(f"  step h = {h}: {len(r)} rows, largest differences: {', '.join(worst)}")

        # 3. coarse communication step: inputs held over H
        H = a.coarse_step
        r, q = simulate(H)
        for pos, vel in POSITIONS:
            d = float(np.max(np.abs(r[pos] - q[pos])))
            tol = float(np.max(np.abs(ref[vel]))) * H
            print(f"  step H = {H}: {pos} differs by up to {d:.3g} (bound max|{vel}|*H = {tol:.3g})")
            if not d <= tol:
                failures.append(f"{label}, step {H}: {pos} differs by {d:g} > max|{vel}|*H = {tol:g}")

    if failures:
        print("FAILED:", *failures, sep="\n  ")
        return 1
    print("fmu_check: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
