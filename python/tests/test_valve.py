"""hydrohil.valve.fit against `hydrohil valve fit`."""

import pytest

import hydrohil
from conftest import ROOT, cli, cli_error

FIGURES = dict(nominal_flow="4L/min@35bar", leakage="0.1L/min@100bar", pressure_gain=100)


def test_a_data_sheet_fit_equals_the_cli(hydrohil_bin, tmp_path):
    out = tmp_path / "valve.toml"
    p = cli(
        hydrohil_bin, "valve", "fit", "--nominal-flow", "4L/min@35bar",
        "--leakage", "0.1L/min@100bar", "--pressure-gain", "100", "--out", out,
    )
    f = hydrohil.valve.fit(**FIGURES)
    assert f["toml"] == out.read_text()
    assert p.stdout.startswith(f["report"])
    # the [valve.pseudo_sections] table holds the returned k1..k5 exactly
    table = f["toml"].split("[valve.pseudo_sections]\n", 1)[1]
    written = dict(line.split(" = ") for line in table.splitlines()[:5])
    assert {k: float(v) for k, v in written.items()} == {k: f[k] for k in written}
    assert sorted(written) == ["k1", "k2", "k3", "k4", "k5"] and all(f[k] > 0 for k in written)
    assert f["n_points"] == 0
    # more nominal flow at the same pressure drop: a larger open section k1
    assert hydrohil.valve.fit(**{**FIGURES, "nominal_flow": "8L/min@35bar"})["k1"] > f["k1"]


def test_bad_figures_raise_fit_error_with_the_cli_message(hydrohil_bin):
    expected = cli_error(hydrohil_bin, "valve", "fit", "--nominal-flow", "4L/min")
    with pytest.raises(hydrohil.FitError) as e:
        hydrohil.valve.fit(nominal_flow="4L/min")
    assert str(e.value) == expected
    with pytest.raises(hydrohil.FitError, match="give the data-sheet figures"):
        hydrohil.valve.fit()
    with pytest.raises(hydrohil.FitError, match="nosuch.csv"):
        hydrohil.valve.fit(points="nosuch.csv")


POINTS = ROOT / "python" / "tests" / "data" / "valve-points.csv"
TRUTH = dict(nominal_flow="12L/min@35bar", leakage="0.1L/min@100bar", pressure_gain=80)


def test_a_points_fit_equals_the_cli_and_recovers_the_valve_that_made_the_points(hydrohil_bin, tmp_path):
    # valve-points.csv: 45 static points (15 spool positions × flow at 35 bar, blocked-port
    # pressure and leakage at 140 bar) of the valve whose data sheet is TRUTH, made by
    # hydrohil_valve_id::measured::synthetic_points (noise-free; see python/tests/data/README.md).
    out = tmp_path / "valve.toml"
    cli(hydrohil_bin, "valve", "fit", "--points", POINTS, "--supply", "140bar", "--out", out)
    f = hydrohil.valve.fit(points=POINTS, supply="140bar")
    assert f["toml"] == out.read_text()
    assert f["n_points"] == 45
    truth = hydrohil.valve.fit(**TRUTH)
    for k in ("k1", "k2", "k3", "k4", "k5"):
        # noise-free points of the model's own equations: the least-squares fit returns the
        # coefficients to the solver's tolerance
        assert abs(f[k] - truth[k]) <= 1e-7 * abs(truth[k]), (k, f[k], truth[k])
    assert f["rms_relative"] < 1e-9 and f["r_squared"] > 1 - 1e-12
