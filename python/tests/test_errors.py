"""Bad input raises Python exceptions with the command line's messages."""

import numpy as np
import pytest

import hydrohil
from conftest import ROOT, cli_error

FIG9 = ROOT / "scenarios" / "fig9.toml"
PLANT = ROOT / "plants" / "scara.toml"


@pytest.mark.parametrize(
    "key_value",
    [
        "arm.nosuch=1",  # unknown plant key
        "arm.m2=-5",  # out of range
        "solver.step=1",  # out of the step's range
        "nosuchtable.x=1",  # unknown top-level key
        "noequals",  # malformed override
    ],
)
def test_a_refused_override_raises_config_error_with_the_cli_message(hydrohil_bin, key_value):
    expected = cli_error(hydrohil_bin, "check", FIG9, "--set", key_value)
    with pytest.raises(hydrohil.ConfigError) as e:
        hydrohil.run(FIG9, set=[key_value])
    assert str(e.value) == expected
    assert isinstance(e.value, ValueError)


def test_dict_overrides_keep_their_python_types_and_are_checked_alike(hydrohil_bin):
    expected = cli_error(hydrohil_bin, "check", FIG9, "--set", "arm.m2=-5")
    with pytest.raises(hydrohil.ConfigError) as e:
        hydrohil.run(FIG9, set={"arm.m2": -5})
    assert str(e.value) == expected
    with pytest.raises(hydrohil.ConfigError, match="valve.spool.enabled"):
        hydrohil.run(FIG9, set={"valve.spool.enabled": "maybe"})


def test_a_missing_file_names_the_file(hydrohil_bin, tmp_path):
    missing = tmp_path / "nosuch.toml"
    expected = cli_error(hydrohil_bin, "check", missing)
    with pytest.raises(hydrohil.ConfigError) as e:
        hydrohil.run(missing)
    assert str(e.value) == expected and str(missing) in str(e.value)
    with pytest.raises(hydrohil.ConfigError, match="nosuch.toml: cannot read"):
        hydrohil.Plant(missing)


def test_a_refused_fault_names_its_key_value_and_rule():
    with pytest.raises(hydrohil.ConfigError) as e:
        hydrohil.run(FIG9, faults=[{"type": "sensor_stuck", "signal": "nosuch", "start": 1.0}])
    assert "faults[0].signal = \"nosuch\": for sensor_stuck must be one of" in str(e.value)
    with pytest.raises(hydrohil.ConfigError, match=r"faults\[0\].start = 99: must be a time in \[0, 16\] s"):
        hydrohil.run(FIG9, faults=[{"type": "sensor_stuck", "signal": "theta1", "start": 99.0}])
    with pytest.raises(ValueError, match="faults: give a list of dicts"):
        hydrohil.run(FIG9, faults={"type": "sensor_stuck"})


def test_arrays_of_the_wrong_shape_are_refused():
    with pytest.raises(ValueError, match=r"valve_input \(columns t, u1, u2, u3\): must have shape \(n, 4\); got \[3, 3\]"):
        hydrohil.run(FIG9, valve_input=np.zeros((3, 3)))
    with pytest.raises(hydrohil.ConfigError, match="valve_input: row 2: t = 0 must be greater"):
        hydrohil.run(FIG9, valve_input=np.zeros((2, 4)))
    p = hydrohil.Plant(PLANT)
    with pytest.raises(ValueError, match=r"u: must have shape \(n, 3\); got \[5\]"):
        p.simulate(np.zeros(5))
    with pytest.raises(ValueError, match="u: not an array of numbers"):
        p.simulate([["a", "b", "c"]])


def test_a_plant_refuses_scenario_keys_and_bad_plant_keys(hydrohil_bin):
    with pytest.raises(hydrohil.ConfigError, match="`solver.step` is a scenario key"):
        hydrohil.Plant(PLANT, set={"solver.step": 1e-4})
    expected = cli_error(hydrohil_bin, "check", FIG9, "--set", "arm.nosuch=1")
    with pytest.raises(hydrohil.ConfigError) as e:
        hydrohil.Plant(PLANT, set=["arm.nosuch=1"])
    # the CLI names the plant file the scenario points to (../plants/scara.toml)
    assert str(e.value).split(": ", 1)[1] == expected.split(": ", 1)[1]
    with pytest.raises(hydrohil.ConfigError, match="solver step -1 must be a finite number > 0"):
        hydrohil.Plant(PLANT, step=-1.0)


def test_a_step_beyond_the_stability_limit_is_refused_and_a_non_finite_state_raises(hydrohil_bin):
    expected = cli_error(hydrohil_bin, "check", FIG9, "--set", "solver.step=6e-3")
    with pytest.raises(hydrohil.ConfigError) as e:
        hydrohil.run(FIG9, set=["solver.step=6e-3"])
    assert str(e.value) == expected and "--force" in str(e.value)
    # a dict's value is named in its TOML form
    with pytest.raises(hydrohil.ConfigError, match=r"^--set solver.step=0.006: solver.step = 0.006 s: too large"):
        hydrohil.run(FIG9, set={"solver.step": 6e-3})
    p = hydrohil.Plant(PLANT)
    with pytest.raises(hydrohil.SimulationError, match="state xp became non-finite at t = 0.0005 s"):
        p.step(0.0, 0.0, 0.0, f_ext=float("nan"))
    p.reset()
    with pytest.raises(hydrohil.SimulationError, match=r"\(at row 0 of u\)"):
        p.simulate(np.zeros((3, 3)), f_ext=float("inf"))
