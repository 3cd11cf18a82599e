"""The RotorPy study's grid (quav_harness.studies.rotorpy) without flying RotorPy: every
scenario x gain set builds the scenario the doc describes, on the 1e-4 s grid."""

from __future__ import annotations

import pytest

from quav_harness.scenario.files import builtin_preset_path, builtin_scenario, load_partial
from quav_harness.studies import rotorpy as study


@pytest.mark.parametrize("name", study.SCENARIOS)
@pytest.mark.parametrize("rate", [1000.0, 500.0, 250.0])
def test_every_scenario_and_rate_builds(name: str, rate: float) -> None:
    sc = study.scenario(name, "paper", rate)
    assert sc.sim.dt == 1e-4 and sc.sim.control_every == round(1.0 / (rate * 1e-4))
    if name in ("case1", "case2", "case3"):
        assert sc.trajectory == builtin_scenario(int(name[-1])).trajectory
    if name.startswith("holdout_"):
        assert sc.name == name


@pytest.mark.parametrize("gains, preset", [("tuned", "paper-vehicle-tuned"), ("ideal", "paper-vehicle-ideal")])
def test_named_gains_overlay_the_shipped_presets(gains: str, preset: str) -> None:
    sc = study.scenario("case2", gains, 250.0)
    want = load_partial(builtin_preset_path(preset))["controller"]
    assert sc.controller.asmc.c1 == pytest.approx(want["asmc"]["c1"])
    assert sc.controller.actuator is not None and sc.controller.actuator.enabled
    with pytest.raises(ValueError, match="not one of"):
        study.scenario("case2", "nope", 250.0)


def test_the_table_cell_names_the_recovery_and_the_yaw_rise() -> None:
    row = {"gains": "tuned", "scenario": "case2", "plant": "rotorpy", "motor_tau_s": 0.02, "rate_hz": 250.0,
           "diverged": False, "divergence_time_s": None, "pos_err_after_5s_m": 0.0123,
           "att_err_after_5s_deg": 0.0456, "mass_err_after_5s_kg": 0.5, "mass_err_3s_after_drop_kg": 0.0678,
           "yaw_rise_s": 0.81, "rotor_clip_fraction": 0.0, "u1_at_max_fraction": 0.0}
    cell = study._cell(row)
    assert cell == "0.012 m / 0.05 deg / 0.500 kg (m 3 s after steps: 0.068 kg), yaw rise 0.81 s"
    table = study.markdown([row])
    assert "| tuned | case2 | 250 Hz | - | " + cell + " |" in table


def test_the_long_table_has_one_line_per_rotorpy_flight() -> None:
    row = {"gains": "tuned", "scenario": "case2", "plant": "rotorpy", "motor_tau_s": 0.05, "rate_hz": 500.0,
           "diverged": False, "divergence_time_s": None, "pos_err_after_5s_m": 0.05311,
           "att_err_after_5s_deg": 0.1987, "psi_err_after_5s_deg": 0.0021, "mass_err_after_5s_kg": 0.5396,
           "mass_err_3s_after_drop_kg": 0.1164, "yaw_rise_s": 0.844, "rotor_clip_fraction": 0.005,
           "u1_at_max_fraction": 0.0}
    ref = {**row, "plant": "quavctl", "motor_tau_s": 0.0}
    lines = study.long_markdown([row, ref]).splitlines()
    assert len(lines) == 3  # header, rule, the one RotorPy flight
    assert lines[2] == "| tuned | case2 | 50 | 500 | 0.0531 | 0.1987 | 0.5396 | 0.1164 | 0.844 | no | 0.5 | 0.0 |"
