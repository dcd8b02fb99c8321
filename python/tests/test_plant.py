"""hydrohil.Plant: one step, a command array, the state, reset."""

import numpy as np
import pytest

import hydrohil
from conftest import ROOT, assert_bitwise_equal

PLANT = ROOT / "plants" / "scara.toml"
FIG9 = ROOT / "scenarios" / "fig9.toml"


def commands(n, h=5e-4):
    t = np.arange(n) * h
    return np.column_stack([np.sin(0.7 * t), 0.5 * np.sin(1.1 * t), np.sin(0.9 * t)])


def test_simulate_is_exactly_n_calls_of_step():
    u = commands(500)
    a, b = hydrohil.Plant(PLANT), hydrohil.Plant(PLANT)
    rows = a.simulate(u, tau_ext=(1.0, -2.0), f_ext=30.0)
    assert rows.dtype.names == tuple(hydrohil.COLUMNS) and rows.shape == (500,)
    for k in range(500):
        r = b.step(*u[k], tau_ext=(1.0, -2.0), f_ext=30.0)
        assert_bitwise_equal(np.array(r.tolist()), np.array(rows[k].tolist()), f"row {k}")
    assert a.time == b.time == pytest.approx(500 * 5e-4)
    assert_bitwise_equal(np.array(a.state.tolist()), np.array(b.state.tolist()), "state")


def test_simulate_follows_the_same_model_as_a_valve_input_run():
    # open loop from a table sampled at each step's start = simulate with those commands
    n = 400
    h = 5e-4
    u = commands(n)
    table = np.column_stack([np.arange(n) * h, u])
    run = hydrohil.run(
        FIG9, set={"duration": n * h, "output.decimation": 1}, valve_input=table, as_frame=False
    )
    sim = hydrohil.Plant(PLANT).simulate(u)
    for name in ("theta1", "omega1", "p1a", "theta2", "xp", "vp", "p3b", "xs1", "xs3", "mode3"):
        # run row k+1 is the state after step k
        assert_bitwise_equal(sim[name], run[name][1:], name)


def test_a_positive_command_extends_the_cylinder_and_reset_restores_the_start():
    p = hydrohil.Plant(PLANT)
    start = p.state
    assert p.state.dtype.names == tuple(hydrohil.STATE_NAMES)
    # MODEL.md: the axes start at mid-stroke, the spools centred
    assert start["xs1"] == start["xs2"] == start["xs3"] == 0.0
    rows = p.simulate(np.tile([0.0, 0.0, 0.5], (200, 1)))
    assert rows["vp"][-1] > 0.0 and rows["xp"][-1] > start["xp"]
    assert rows["u3"][-1] == 0.5 and np.isnan(rows["xp_ref"]).all()
    p.reset()
    assert p.time == 0.0
    assert_bitwise_equal(np.array(p.state.tolist()), np.array(start.tolist()), "reset")


def test_plant_overrides_change_the_plant():
    light = hydrohil.Plant(PLANT, set={"arm.m2": 5.0})
    heavy = hydrohil.Plant(PLANT, set=["arm.m2=60"])
    u = np.tile([0.5, 0.0, 0.0], (400, 1))
    # the same command turns the lighter arm faster
    assert light.simulate(u)["omega1"][-1] > heavy.simulate(u)["omega1"][-1] > 0.0
    k = light.pseudo_sections
    assert sorted(k) == ["k1", "k2", "k3", "k4", "k5"] and all(v > 0 for v in k.values())
