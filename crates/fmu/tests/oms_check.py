#!/usr/bin/env python3
"""OMSimulator checks of the hydrohil FMUs (builds nothing): the strict importer.

    python3 crates/fmu/tests/oms_check.py --omsimulator ../shared/tools/omsimulator \
        --fmu2 scara2.fmu --fmu3 scara3.fmu \
        --valve-input crates/model/tests/golden/valve-input.csv --run-csv out/fmu-ref/run.csv

OMSimulator (OpenModelica's FMI co-simulation master) treats any status other than OK
from exitInitializationMode or doStep as a failure, where FMPy goes on. For each FMU
(FMI 2 and FMI 3; this OMSimulator imports both):

1. Simulated in an OMSimulator weakly coupled system with a fixed step equal to the
   internal step h (solver.step), the valve table interpolated at each communication
   point t = k*h and set before the step (as FMPy does and as `hydrohil run --valve-input`
   does at each internal step): every status is OK and the outputs match the run.csv of
   `hydrohil run --valve-input` to rounding (1e-9 of each signal's scale, modes equal: the
   tolerances of fmu_check.py, whose reasoning holds here too).
2. With solver.step = 2 ms (above the RK4 stability estimate, ~0.78 ms for the shipped
   plant) set after instantiation, oms_initialize fails and the FMU's logged error names
   the largest stable step and solver.force.
3. The same with solver.force = true: oms_initialize succeeds and 100 steps of 2 ms return
   OK.

Exits 1 on any failure, printing every failed check.
"""

import argparse
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fmu_check import MODES, OUTPUTS, scale  # noqa: E402  (shared tolerances)


def load_omsimulator(folder):
    lib = os.path.join(folder, "libOMSimulator.so")
    if not os.path.isfile(lib):
        sys.exit(f"oms_check: no OMSimulator at {folder} (expected {lib})")
    sys.dont_write_bytecode = True  # the shared folder is read-only
    sys.path.insert(0, folder)
    from OMSimulator import Capi  # noqa: E402

    return Capi


class Model:
    """One FMU as `m.root.scara` in a weakly coupled system with a fixed step."""

    def __init__(self, oms, fmu, step, stop, name="m"):
        self.oms, self.name = oms, name
        self.sub = f"{name}.root.scara"
        ok = oms.newModel(name).value == 0
        ok &= oms.addSystem(f"{name}.root", 1).value == 0  # 1: oms_system_wc
        ok &= oms.addSubModel(self.sub, os.path.abspath(fmu)).value == 0
        ok &= oms.setFixedStepSize(f"{name}.root", step).value == 0
        # the model's stop time: OMSimulator shortens the step that would pass it
        ok &= oms.setStopTime(name, stop).value == 0
        ok &= oms.setResultFile(name, "").value == 0
        if not ok:
            raise RuntimeError(f"cannot build an OMSimulator model of {fmu}")

    def status(self, s):
        return s.name if hasattr(s, "name") else str(s)

    def instantiate(self):
        return self.status(self.oms.instantiate(self.name))

    def initialize(self):
        return self.status(self.oms.initialize(self.name))

    def set(self, var, v):
        return self.status(self.oms.setReal(f"{self.sub}.{var}", v))

    def set_bool(self, var, v):
        return self.status(self.oms.setBoolean(f"{self.sub}.{var}", v))

    def get(self, var):
        v, s = self.oms.getReal(f"{self.sub}.{var}")
        if s.value != 0:
            raise RuntimeError(f"getReal {var}: {s}")
        return v

    def get_int(self, var):
        v, s = self.oms.getInteger(f"{self.sub}.{var}")
        if s.value != 0:
            raise RuntimeError(f"getInteger {var}: {s}")
        return v

    def step(self, k, h):
        """Communication step k, from k*h to (k+1)*h. OMSimulator's master steps while its
        time, a sum of steps, is below the target, so a target of exactly (k+1)*h can
        take an extra step when the sum rounds below it; half a step before it takes
        exactly one."""
        return self.status(self.oms.stepUntil(self.name, (k + 0.5) * h))

    def close(self):
        self.oms.terminate(self.name)
        self.oms.delete(self.name)


def read_log(path):
    with open(path, errors="replace") as f:
        return f.read()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--omsimulator", required=True, help="folder with libOMSimulator.so and OMSimulator/")
    ap.add_argument("--fmu2", required=True)
    ap.add_argument("--fmu3", required=True)
    ap.add_argument("--valve-input", required=True, help="t,u1,u2,u3 table")
    ap.add_argument("--run-csv", required=True, help="run.csv of hydrohil run --valve-input on the same table")
    a = ap.parse_args()

    oms = load_omsimulator(a.omsimulator)
    print(f"oms_check: {oms.getVersion()}")
    work = tempfile.mkdtemp(prefix="oms_check-")
    oms.setTempDirectory(os.path.join(work, "tmp"))
    log = os.path.join(work, "oms.log")
    oms.setLogFile(log)

    ref = np.genfromtxt(a.run_csv, delimiter=",", names=True)
    tab = np.genfromtxt(a.valve_input, delimiter=",", names=True)
    h = 5e-4  # the FMUs' solver.step start value (the shipped plant, `hydrohil fmu` default)
    n = int(round(float(ref["t"][-1]) / h))
    want = {int(round(t / h)): i for i, t in enumerate(ref["t"])}
    failures = []

    for label, path in [("FMI 2", a.fmu2), ("FMI 3", a.fmu3)]:
        # 1. the golden valve table, communication step h
        m = Model(oms, path, h, n * h)
        s = (m.instantiate(), m.initialize())
        if s != ("ok", "ok"):
            failures.append(f"{label}: instantiate/initialize returned {s}; log:\n{read_log(log)[-2000:]}")
            m.close()
            continue
        worst = {c: 0.0 for c in OUTPUTS}
        mode_diffs = {c: 0 for c in MODES}
        rows, bad = 0, None
        for k in range(n + 1):
            if k in want:
                q = ref[want[k]]
                for c in OUTPUTS:
                    worst[c] = max(worst[c], abs(m.get(c) - float(q[c])))
                for c in MODES:
                    mode_diffs[c] += int(m.get_int(c) != int(q[c]))
                rows += 1
            if k == n:
                break
            t = k * h
            for u in ("u1", "u2", "u3"):
                m.set(u, float(np.interp(t, tab["t"], tab[u])))
            st = m.step(k, h)
            if st != "ok":
                bad = f"the step from t = {t} returned {st}"
                break
            if abs(m.get("time") - (k + 1) * h) > 1e-9:
                bad = f"the step from t = {t} ended at t = {m.get('time')}"
                break
        t_end = m.get("time")
        m.close()
        if bad:
            failures.append(f"{label}: {bad}")
            continue
        if rows != len(ref):
            failures.append(f"{label}: compared {rows} of {len(ref)} reference rows")
        if abs(t_end - n * h) > 1e-9:
            failures.append(f"{label}: the FMU ended at t = {t_end}, not {n * h}")
        for c in OUTPUTS:
            if not worst[c] <= 1e-9 * scale(c):
                failures.append(f"{label}: {c} differs by {worst[c]:g} (tolerance {1e-9 * scale(c):g})")
        for c in MODES:
            if mode_diffs[c]:
                failures.append(f"{label}: {c} differs in {mode_diffs[c]} rows")
        print(f"{label}: {path}: {n} steps of {h} s in OMSimulator, all OK; {rows} rows against run.csv, "
              f"largest differences: " + ", ".join(f"{c} {worst[c]:.2g}" for c in OUTPUTS))

        # 2. a step above the stability estimate: initialisation fails with the message
        before = len(read_log(log))
        m = Model(oms, path, 2e-3, 0.2)
        s = [m.instantiate(), m.set("solver.step", 2e-3), m.initialize()]
        m.close()
        text = read_log(log)[before:]
        if s[:2] != ["ok", "ok"] or s[2] == "ok":
            failures.append(f"{label}: with solver.step = 2e-3, instantiate/set/initialize gave {s}")
        for needle in ["solver.step = 0.002 s: too large for explicit RK4", "largest stable step",
                       "set solver.force = true"]:
            if needle not in text:
                failures.append(f"{label}: the OMSimulator log lacks {needle!r}; it has:\n{text[-2000:]}")
        print(f"{label}: solver.step = 2 ms: initialize -> {s[2]}")

        # 3. forced: initialises and steps with OK
        m = Model(oms, path, 2e-3, 0.2)
        s = [m.instantiate(), m.set("solver.step", 2e-3), m.set_bool("solver.force", True), m.initialize()]
        m.set("u1", 0.2)
        steps = [m.step(k, 2e-3) for k in range(100)]
        th = m.get("theta1")
        m.close()
        if s != ["ok"] * 4 or any(x != "ok" for x in steps) or not np.isfinite(th):
            failures.append(f"{label}: with solver.force = true: {s}, steps {sorted(set(steps))}, theta1 {th}")
        print(f"{label}: solver.step = 2 ms, solver.force = true: initialize -> {s[3]}, "
              f"100 steps -> {sorted(set(steps))}, theta1 = {th:.6f}")

    if failures:
        print("FAILED:", *failures, sep="\n  ")
        return 1
    print("oms_check: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
