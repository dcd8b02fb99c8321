"""Benchmark: Plant.simulate per step against the Rust step (`hydrohil bench`).

    python python/benches/simulate.py [--steps N] [--bin target/release/hydrohil]

Both drive the plant of plants/scara.toml with the same slowly varying open-loop command
(u = sin 0.7t, 0.5 sin 1.1t, sin 0.9t, as `hydrohil bench` does) and report ns per step; the
ratio is the cost of the Python layer (the GIL released, one row of 28 float64 written per
step). Build both in release (`pip install ./python`, `cargo build --release`). Wall-clock
figures: run on an idle machine and take the best of --repeat.
"""

import argparse
import re
import subprocess
import time
from pathlib import Path

import numpy as np

import hydrohil

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "hydrohil"))
    a = ap.parse_args()

    h = 5e-4
    warm = max(a.steps // 10, 1000)
    t = (warm + np.arange(a.steps)) * h
    u = np.column_stack([np.sin(0.7 * t), 0.5 * np.sin(1.1 * t), np.sin(0.9 * t)])
    tw = np.arange(warm) * h
    uw = np.column_stack([np.sin(0.7 * tw), 0.5 * np.sin(1.1 * tw), np.sin(0.9 * tw)])
    best = float("inf")
    for _ in range(a.repeat):
        p = hydrohil.Plant(ROOT / "plants" / "scara.toml", step=h)
        p.simulate(uw)
        t0 = time.perf_counter()
        p.simulate(u)
        best = min(best, (time.perf_counter() - t0) * 1e9 / a.steps)
    print(f"python Plant.simulate: {best:.1f} ns/step over {a.steps} steps (best of {a.repeat})")

    rust = float("inf")
    for _ in range(a.repeat):
        out = subprocess.run(
            [a.bin, "bench", str(ROOT / "scenarios" / "fig9.toml"), "--steps", str(a.steps)],
            capture_output=True, text=True, check=True,
        ).stdout
        rust = min(rust, float(re.search(r"([0-9.]+) ns/step", out).group(1)))
    print(f"rust hydrohil bench:   {rust:.1f} ns/step over {a.steps} steps (best of {a.repeat})")
    print(f"ratio: {best / rust:.2f}x (target: at most 2x)")


if __name__ == "__main__":
    main()
