"""The [plant] section of a scenario and the rigid-body plant through the bindings."""

from __future__ import annotations

import math

import pytest

import quavctl as q
from quav_harness.scenario import ScenarioError, loads_scenario, to_sim_config


def test_default_plant_is_eq4():
    sc = loads_scenario("")
    assert sc.plant.model == "paper"
    cfg = to_sim_config(sc, "asmc-arsmc")
    assert cfg.plant_model == q.PlantModel.paper
    assert cfg.rigid_body == q.RigidBodyParams()


def test_rigid_body_section_reaches_the_sim_config():
    sc = loads_scenario('[plant]\nmodel = "rigid_body"\nmotor_tau = 0.05\nw_min = 100\nw_max = 1200\n'
                        "k_f = 8e-6\nk_m = 1.2e-7\ndrag = false\n[sim]\ncontrol_every = 40")
    cfg = to_sim_config(sc, "asmc-arsmc")
    assert cfg.plant_model == q.PlantModel.rigid_body
    rb = cfg.rigid_body
    assert (rb.motor_tau, rb.w_min, rb.w_max, rb.k_f, rb.k_m, rb.drag) == (0.05, 100.0, 1200.0, 8e-6, 1.2e-7, False)
    assert cfg.control_every == 40
    # only the model given: the simulator's defaults (thrust-to-weight 2, 20 ms)
    cfg = to_sim_config(loads_scenario('[plant]\nmodel = "rigid_body"'), "asmc-arsmc")
    assert cfg.rigid_body == q.RigidBodyParams()
    assert 4 * cfg.rigid_body.max_rotor_thrust() == pytest.approx(2 * 2.0 * 9.8, rel=1e-12)
    assert cfg.rigid_body.motor_tau == 0.02


@pytest.mark.parametrize(
    "text, field, fragment",
    [
        ('[plant]\nmodel = "rotor"', "plant.model", "choose one of 'paper', 'rigid_body'"),
        ("[plant]\nmotor_tau = 0.02", "plant.motor_tau", 'only used with model = "rigid_body"'),
        ('[plant]\nmodel = "rigid_body"\nmotor_tau = -0.01', "plant.motor_tau",
         "plant.motor_tau = -0.01 is outside the allowed range [0, 1]"),
        ('[plant]\nmodel = "rigid_body"\nk_f = 0', "plant.k_f", "plant.k_f = 0 is outside the allowed range (0, inf)"),
        ('[plant]\nmodel = "rigid_body"\nw_min = 2000', "plant.w_max", "is outside the allowed range (w_min, inf)"),
        ('[plant]\nmodel = "rigid_body"\ndrag = 1', "plant.drag", "true or false"),
        ('[plant]\nmodel = "rigid_body"\ntau = 0.02', "plant.tau", "allowed keys: model, motor_tau"),
    ],
)
def test_bad_plant_keys_name_the_field(text, field, fragment):
    with pytest.raises(ScenarioError) as info:
        to_sim_config(loads_scenario(text), "asmc-arsmc")
    assert info.value.field == field
    assert fragment in str(info.value), str(info.value)


def test_rigid_body_params_setters_validate():
    rb = q.RigidBodyParams()
    with pytest.raises(ValueError, match=r"^motor_tau = -1 is outside the allowed range \[0, 1\]$"):
        rb.motor_tau = -1.0
    with pytest.raises(ValueError, match=r"^k_m = nan is outside the allowed range \(0, inf\)$"):
        rb.k_m = math.nan
    assert rb == q.RigidBodyParams()
    cfg = q.SimConfig()
    with pytest.raises(ValueError, match="motor_tau"):
        cfg.rigid_body.motor_tau = 2.0
    cfg.rigid_body.motor_tau = 0.05  # by reference
    assert cfg.rigid_body.motor_tau == 0.05


def test_rigid_body_flight_counts_clipped_rotor_steps():
    cfg = to_sim_config(loads_scenario('[plant]\nmodel = "rigid_body"\n[sim]\nduration = 1\ncontrol_every = 10'),
                        "asmc-arsmc")
    res = q.simulate(cfg)
    assert not res.diverged
    assert res.plant_steps == 10000 and res.rotor_clip_steps == 0
    cfg.rigid_body.w_max = 705.0  # 4 k_f w_max^2 = 19.9 N: the 19.6 N hover leaves no room to steer
    res = q.simulate(cfg)
    assert 0 < res.rotor_clip_steps <= res.plant_steps
    assert q.simulate(q.SimConfig(duration=0.5)).rotor_clip_steps == 0  # eq. (4) has no rotors
