"""The motor-lag preset (paper-vehicle-lag.toml) on the rigid-body plant: it flies case 1
with 20 and 50 ms of rotor lag at 250 Hz and 1 kHz with the errors docs/rigid-body.md
prints (thresholds a few percent above them), where the instant-actuator preset diverges."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

quavctl = pytest.importorskip("quavctl")

from quav_harness.reproduce.metrics import compute_metrics, derived_errors  # noqa: E402
from quav_harness.scenario import apply_preset, builtin_preset_path, builtin_scenario, to_sim_config  # noqa: E402
from quav_harness.scenario.schema import PlantSection  # noqa: E402


def _fly(preset: str, tau: float, rate: float) -> tuple[bool, float, float, float, float]:
    sc = apply_preset(builtin_scenario(1), builtin_preset_path(preset))
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, control_every=int(round(1.0 / (rate * sc.sim.dt)))),
                             plant=PlantSection(model="rigid_body", motor_tau=tau))
    res = quavctl.simulate(to_sim_config(sc, "asmc-arsmc"))
    cols = {c: np.asarray(res.column(c), dtype=float) for c in res.columns}
    m = compute_metrics({**cols, **derived_errors(cols)}, duration=sc.sim.duration, diverged=bool(res.diverged),
                        divergence_time=res.divergence_time)
    pos = max(v for v in m["max_abs_pos_err_after_5s_m"].values() if v is not None)
    att = max(v for v in m["max_abs_att_err_after_5s_deg"].values() if v is not None)
    clip = res.rotor_clip_steps / max(res.plant_steps, 1)
    return bool(res.diverged), pos, att, float(m["max_abs_mass_err_after_5s_kg"]), clip


@pytest.mark.parametrize(
    "tau, rate, pos_max, att_max, mass_max",
    [
        (0.02, 250.0, 0.0410, 0.0740, 0.0980),   # measured 0.0399 m, 0.0716 deg, 0.0954 kg
        (0.02, 1000.0, 0.0410, 0.0700, 0.0980),  # measured 0.0398 m, 0.0679 deg, 0.0952 kg
        (0.05, 250.0, 0.0416, 0.2590, 0.0960),   # measured 0.0404 m, 0.2511 deg, 0.0933 kg
        (0.05, 1000.0, 0.0410, 0.1240, 0.0960),  # measured 0.0398 m, 0.1201 deg, 0.0932 kg
    ],
)
def test_lag_preset_flies_case1_with_motor_lag(tau: float, rate: float, pos_max: float, att_max: float,
                                               mass_max: float) -> None:
    diverged, pos, att, mass, clip = _fly("paper-vehicle-lag", tau, rate)
    assert not diverged
    assert pos < pos_max and att < att_max and mass < mass_max
    assert clip == 0.0


def test_instant_actuator_preset_diverges_with_20ms_of_lag() -> None:
    diverged, *_ = _fly("paper-vehicle-tuned", 0.02, 1000.0)
    assert diverged
