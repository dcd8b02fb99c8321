"""hydrohil.sweep: the CLI's results table, locally and on a Dask LocalCluster."""

import csv

import distributed

import numpy as np
import pandas as pd
import pytest

import hydrohil
from conftest import ROOT, assert_bitwise_equal, cli

TINY = ROOT / "crates" / "sweep" / "tests" / "data" / "tiny.toml"


@pytest.fixture(scope="module")
def local():
    return hydrohil.sweep(TINY)


def test_a_local_sweep_equals_the_cli_results_csv(hydrohil_bin, tmp_path, local):
    out = tmp_path / "cli"
    cli(hydrohil_bin, "sweep", TINY, "--out", out, "--no-plot")
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert list(local.columns) == header
    assert len(local) == len(body) == 8
    assert list(local["index"]) == list(range(8))
    for j, name in enumerate(header):
        ref = [r[j] for r in body]
        if name in ("status", "message"):
            assert list(local[name]) == ref, name
        else:
            assert_bitwise_equal(local[name].to_numpy(dtype=np.float64), [float(v) for v in ref], name)
    assert set(local["status"]) == {"ok"}
    # the grid axis: 4 draws of each payload, in case order
    assert list(local["arm.m2"]) == [25.0] * 4 + [45.0] * 4


def test_a_dict_spec_is_the_same_sweep(local):
    spec = {
        "sweep": {
            "scenario": str(ROOT / "scenarios" / "fig9.toml"),
            "samples": 4,
            "seed": 42,
            "set": {"duration": 1.0},
            "param": [
                {"key": "arm.m2", "values": [25, 45]},
                {"key": "loads.f_ext", "dist": "normal", "mean": 0.0, "sd": 80.0},
                {"key": "axis.xp.controller.kp", "dist": "lognormal", "mean": 150.0,
                 "sd": 15.0, "min": 120.0, "max": 180.0},
            ],
            "metric": [
                {"name": "theta1_err", "signal": "theta1", "metric": "max_abs_error",
                 "window": [0.5, 1.0]},
                {"name": "xp_rms", "signal": "xp", "metric": "rms_error", "window": [0.0, 1.0]},
            ],
        }
    }
    pd.testing.assert_frame_equal(hydrohil.sweep(spec, jobs=1), local, check_exact=True)


def test_a_sweep_on_a_dask_local_cluster_of_2_worker_processes_equals_the_local_one(local):
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        # chunks of 3 cases: 3 tasks spread over both workers, gathered in case order
        remote = hydrohil.sweep(TINY, client=client, chunk=3)
        workers = {w["id"] for w in client.scheduler_info()["workers"].values()}
    assert len(workers) == 2
    pd.testing.assert_frame_equal(remote, local, check_exact=True)


def test_without_pandas_a_structured_array_and_bad_specs_raise():
    a = hydrohil.sweep(TINY, as_frame=False, jobs=1)
    assert a.dtype.names[0] == "index" and a.dtype.names[-2:] == ("status", "message")
    assert list(a["status"]) == ["ok"] * 8
    with pytest.raises(hydrohil.ConfigError, match="sweep.samples"):
        hydrohil.sweep({"sweep": {"scenario": str(ROOT / "scenarios" / "fig9.toml"), "samples": -1}})
    with pytest.raises(hydrohil.ConfigError, match="cannot read"):
        hydrohil.sweep(ROOT / "nosuch.toml")
