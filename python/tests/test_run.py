"""hydrohil.run against `hydrohil run`: the same rows bit for bit."""

import numpy as np
import pytest

import hydrohil
from conftest import ROOT, assert_bitwise_equal, cli, read_csv_exact

FIG9 = ROOT / "scenarios" / "fig9.toml"
VALVE_INPUT = ROOT / "crates" / "model" / "tests" / "golden" / "valve-input.csv"


def cli_run(binary, tmp_path, *args):
    out = tmp_path / "cli"
    cli(binary, "run", *args, "--no-plot", "--out", out)
    return read_csv_exact(out / "run.csv")


def test_figure_9_equals_the_cli_bit_for_bit(hydrohil_bin, tmp_path):
    header, ref = cli_run(hydrohil_bin, tmp_path, FIG9)
    df = hydrohil.run(FIG9)
    assert list(df.columns) == header == list(hydrohil.COLUMNS)
    assert len(df) == 3201  # 16 s at 5 ms a row, both ends
    for j, name in enumerate(header):
        assert_bitwise_equal(df[name].to_numpy(), ref[:, j], name)
    # the experiment drives θ1 onto its right stop (mode 1) and its left stop (mode −1)
    assert set(np.unique(df["mode1"])) == {-1.0, 0.0, 1.0}


def test_a_valve_input_run_equals_the_cli_from_a_path_and_from_an_array(hydrohil_bin, tmp_path):
    header, ref = cli_run(
        hydrohil_bin, tmp_path, FIG9, "--valve-input", VALVE_INPUT, "--set", "duration=10"
    )
    by_path = hydrohil.run(FIG9, set=["duration=10"], valve_input=VALVE_INPUT, as_frame=False)
    _, table = read_csv_exact(VALVE_INPUT)
    t_u = np.column_stack([table[:, 0], table[:, 1], table[:, 2], table[:, 3]])
    by_array = hydrohil.run(FIG9, set={"duration": 10}, valve_input=t_u, as_frame=False)
    assert by_path.dtype.names == tuple(header)
    for j, name in enumerate(header):
        assert_bitwise_equal(by_path[name], ref[:, j], name)
        assert_bitwise_equal(by_array[name], ref[:, j], name)


def test_faults_from_python_equal_the_cli_set_and_act_from_their_start(hydrohil_bin, tmp_path):
    fault = {"type": "sensor_stuck", "signal": "theta1", "start": 1.5, "end": 3.0, "value": 2.0}
    text = 'faults=[{type="sensor_stuck", signal="theta1", start=1.5, end=3.0, value=2.0}]'
    header, ref = cli_run(hydrohil_bin, tmp_path, FIG9, "--set", "duration=4", "--set", text)
    df = hydrohil.run(FIG9, set={"duration": 4.0}, faults=[fault])
    for j, name in enumerate(header):
        assert_bitwise_equal(df[name].to_numpy(), ref[:, j], name)
    assert [(t, s) for t, _, s in df.attrs["faults"]] == [(1.5, "on"), (3.0, "off")]
    # before the fault the run is the unfaulted one; while θ1's sensor reads 2 rad the
    # controller drives θ1 elsewhere
    clean = hydrohil.run(FIG9, set={"duration": 4.0})
    before = df["t"] <= 1.5
    assert_bitwise_equal(df.loc[before, "theta1"], clean.loc[before, "theta1"], "before")
    assert (df["theta1"] - clean["theta1"]).abs().max() > 0.05


def test_without_pandas_the_result_is_a_structured_array():
    a = hydrohil.run(FIG9, set={"duration": 0.1}, as_frame=False)
    assert isinstance(a, np.ndarray) and a.dtype.names == tuple(hydrohil.COLUMNS)
    assert a["t"][-1] == pytest.approx(0.1) and len(a) == 21
