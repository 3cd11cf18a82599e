"""The shipped tuned preset (paper-vehicle-tuned.toml, tuned with motor lag in the loop) on the
rigid-body plant, as docs/rigid-body.md prints it: case 1 meets the paper's claims with 20 ms
of rotor lag at 250, 500 and 1000 Hz; it flies with 50 ms; a payload step is recovered; the
instant-actuator preset (paper-vehicle-ideal.toml) diverges with 20 ms. Thresholds sit a few
percent above the measured values (beside them), so a regression fails."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

quavctl = pytest.importorskip("quavctl")

from quav_harness.scenario import apply_preset, builtin_preset_path, builtin_scenario, to_sim_config  # noqa: E402
from quav_harness.scenario.schema import PlantSection  # noqa: E402
from quav_harness.studies.rigid_body import Flight, fly  # noqa: E402

#: the paper's case-1 claims (after 5 s): position [m], attitude [deg], mass [kg]
CLAIMS = (0.02, 0.03, 0.08)


def _fly(gains: str, case: int, tau: float, rate: float) -> dict[str, Any]:
    """One flight of docs/rigid-body.md's study (plant step 1e-4 s, the case file's length)."""
    return fly(Flight(gains, str(case), "rigid_body", tau, rate), 1e-4, None)


@pytest.mark.parametrize(
    "rate, pos_max, att_max, mass_max",
    [
        (250.0, 0.0163, 0.0300, 0.0800),   # measured 0.0157 m, 0.0297 deg, 0.0793 kg
        (500.0, 0.0163, 0.0280, 0.0800),   # measured 0.0157 m, 0.0271 deg, 0.0792 kg
        (1000.0, 0.0163, 0.0267, 0.0800),  # measured 0.0157 m, 0.0259 deg, 0.0792 kg
    ],
)
def test_tuned_preset_meets_the_case1_claims_with_20ms_of_motor_lag(rate: float, pos_max: float, att_max: float,
                                                                    mass_max: float) -> None:
    f = _fly("tuned", 1, 0.02, rate)
    assert f["div"] is None and f["clip"] == 0.0 and f["u1_lim"] == 0.0
    assert f["pos"] <= CLAIMS[0] and f["att"] <= CLAIMS[1] and f["mass"] <= CLAIMS[2]
    assert f["pos"] < pos_max and f["att"] < att_max and f["mass"] < mass_max


@pytest.mark.parametrize(
    "case, rate, pos_max, att_max, mass_after_max",
    [
        (1, 250.0, 0.0180, 1.22, None),     # measured 0.0174 m, 1.183 deg
        (2, 250.0, 0.0555, 1.63, 0.197),    # measured 0.0535 m, 1.587 deg, m_hat 0.191 kg off 3 s after the drops
    ],
)
def test_tuned_preset_flies_with_50ms_of_motor_lag(case: int, rate: float, pos_max: float, att_max: float,
                                                   mass_after_max: float | None) -> None:
    f = _fly("tuned", case, 0.05, rate)
    # not pinned: U1 on its 39.2 N limit in under 0.1 % of the samples (measured: never, in both flights)
    assert f["div"] is None and f["clip"] < 0.5 and f["u1_lim"] < 0.1  # both in %
    assert f["pos"] < pos_max and f["att"] < att_max
    if mass_after_max is not None:  # m_hat back within 0.3 kg of the truth 3 s after each drop (issue 9)
        assert f["mass_rec"] is not None and f["mass_rec"] < min(mass_after_max, 0.3)


def test_instant_actuator_preset_diverges_with_20ms_of_lag() -> None:
    assert _fly("ideal", 1, 0.02, 1000.0)["div"] is not None


@pytest.mark.parametrize("scaled", [True, False])
def test_mass_scaled_rates_carry_the_preset_through_a_1kg_drop_with_50ms_of_lag(scaled: bool) -> None:
    # case 1's path with half the vehicle's mass dropped at 5 s (2 -> 1 kg), 50 ms of rotor lag, 250 Hz
    # (plant step 1 ms): with fixed adaptation rates the loop gain of m_hat doubles after the drop and the
    # flight diverges (measured at 5.85 s); with scale_rates_by_mass (the preset's) it flies, m_hat within
    # 0.093 kg of the truth from 10 s on (docs/rigid-body.md)
    from quav_harness.scenario.schema import MassSection

    sc = apply_preset(builtin_scenario(1), builtin_preset_path("paper-vehicle-tuned"))
    assert sc.controller.asmc.scale_rates_by_mass
    sc = dataclasses.replace(
        sc, sim=dataclasses.replace(sc.sim, dt=1e-3, control_every=4),
        plant=PlantSection(model="rigid_body", motor_tau=0.05),
        mass=MassSection(points=((0.0, 2.0), (5.0, 2.0), (5.0, 1.0), (30.0, 1.0))),
        controller=dataclasses.replace(sc.controller,
                                       asmc=dataclasses.replace(sc.controller.asmc, scale_rates_by_mass=scaled)))
    res = quavctl.simulate(to_sim_config(sc, "asmc-arsmc"))
    if not scaled:
        assert res.diverged and 5.5 < res.divergence_time < 6.5
        return
    assert not res.diverged
    t, m, m_hat = (np.asarray(res.column(c), dtype=float) for c in ("t", "m", "m_hat"))
    assert float(np.max(np.abs(m_hat - m)[t >= 10.0])) < 0.096  # measured 0.0926 kg
