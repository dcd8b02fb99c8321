"""Shared fixtures: the repository's root and the `hydrohil` binary (the CLI the package
must agree with)."""

import csv
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _find_binary():
    env = os.environ.get("HYDROHIL_BIN")
    if env:
        return Path(env)
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "hydrohil"
        if p.is_file():
            return p
    found = shutil.which("hydrohil")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def hydrohil_bin():
    """The `hydrohil` binary: $HYDROHIL_BIN, target/{release,debug}/hydrohil, or built."""
    b = _find_binary()
    if b is None:
        subprocess.run(["cargo", "build", "-q", "-p", "hydrohil"], cwd=ROOT, check=True)
        b = ROOT / "target" / "debug" / "hydrohil"
    assert b.is_file(), f"no hydrohil binary at {b}"
    return b


def cli(binary, *args, check=True):
    """Runs the CLI from the repository's root; returns the CompletedProcess."""
    p = subprocess.run([str(binary), *map(str, args)], cwd=ROOT, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"hydrohil {' '.join(map(str, args))} failed:\n{p.stderr}")
    return p


def cli_error(binary, *args):
    """The message of a refused CLI command: stderr without `error: `, exit code 2."""
    p = cli(binary, *args, check=False)
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("error: "), p.stderr
    return p.stderr[len("error: ") :].rstrip("\n")


def read_csv_exact(path):
    """A CSV of numbers as (header, float64 array), each value parsed exactly."""
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        rows = [[float(v) for v in row] for row in r]
    return header, np.array(rows, dtype=np.float64)


def assert_bitwise_equal(a, b, what=""):
    """Equal bit for bit (NaN where the other has NaN)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} != {b.shape}"
    same = (a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))
    if not same.all():
        i = tuple(np.argwhere(~same)[0])
        raise AssertionError(f"{what}: first difference at {i}: {a[i]!r} != {b[i]!r}")


__all__ = ["ROOT", "cli", "cli_error", "read_csv_exact", "assert_bitwise_equal", "math"]
