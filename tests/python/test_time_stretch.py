"""scenario.time_stretch: a case in a slower vehicle's time (docs/vehicles.md, "The paper's cases in the vehicle's time")."""

from __future__ import annotations

import math

import pytest

from quav_harness.design.flights import Conditions, flight_scenario, score_columns
from quav_harness.scenario.files import builtin_preset_path, builtin_scenario, load_partial
from quav_harness.scenario.schema import SeriesSection
from quav_harness.scenario.time_stretch import stretch_in_time


def _at(s: SeriesSection, t: float) -> float:
    return s.offset + s.rate * t + sum(a * math.sin(w * t + ph) for a, w, ph in s.terms)


@pytest.mark.parametrize("case", [1, 2, 3])
def test_a_stretched_case_is_the_same_path_k_times_slower(case: int) -> None:
    # GIVEN a paper case and the same case stretched by k = 3.5
    k = 3.5
    sc = builtin_scenario(case)
    slow = stretch_in_time(sc, k)
    # THEN every reference axis at k t is the original at t, the masses change k times later, the flight is k times longer
    for ax in ("x", "y", "z", "psi"):
        for t in (0.0, 0.37, 4.0, 11.2, 29.0):
            assert _at(getattr(slow.trajectory, ax), k * t) == pytest.approx(_at(getattr(sc.trajectory, ax), t), abs=1e-12)
    assert slow.sim.duration == pytest.approx(k * sc.sim.duration)
    if sc.mass.points is not None:
        assert slow.mass.points == tuple((k * t, m) for t, m in sc.mass.points)
    # AND the environment is not the mission's: the disturbance, the noise and the step size are kept
    assert slow.disturbance == sc.disturbance and slow.measurement == sc.measurement and slow.sim.dt == sc.sim.dt


def test_no_stretch_is_the_scenario_and_a_faster_one_is_refused() -> None:
    sc = builtin_scenario(1)
    assert stretch_in_time(sc, 1.0) is sc
    for bad in (0.5, 0.0, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"time stretch k = .* is outside the allowed range \[1, inf\)"):
            stretch_in_time(sc, bad)


def test_a_judged_flight_in_the_vehicles_time_is_judged_after_its_own_start_transient() -> None:
    # GIVEN the judged flights of the sprayer in its own time (k = 5.54, the law's k_pos)
    preset = load_partial(builtin_preset_path("hexa-sprayer-25kg-designed"))
    k = 5.54
    cond = Conditions(motor_tau=0.08, time_scale=k)
    one = flight_scenario("drop30", "hexa-sprayer-25kg", preset, Conditions(motor_tau=0.08))
    slow = flight_scenario("drop30", "hexa-sprayer-25kg", preset, cond)
    # THEN the drop comes k times later, the flight is k times longer and its start is judged over k x 5 s
    assert one.mass.points is not None and slow.mass.points is not None
    assert [t for t, _ in slow.mass.points] == pytest.approx([k * t for t, _ in one.mass.points])
    assert slow.sim.duration == pytest.approx(k * one.sim.duration)
    assert cond.settle_s == pytest.approx(5.0 * k) and Conditions().settle_s == 5.0
    # AND the drain keeps the vehicle's own tank (already in its time): drained from 5 s over 240 s
    drain = flight_scenario("drain", "hexa-sprayer-25kg", preset, cond)
    assert drain.mass.points == ((0.0, 25.0), (5.0, 25.0), (245.0, 15.0))
    assert drain.sim.duration == pytest.approx(max(30.0 * k, 255.0))
    # AND the position error before the settle time is not judged, after it is
    rows = [[t, 1.0 if t < 20.0 else 0.1, 0, 0, 0, 0, 0, 2.0, 2.0] for t in (0.0, 10.0, 19.0, 21.0, 40.0)]
    assert score_columns("x", rows, False, 0.0, settle_s=5.0).pos_err_m == 1.0
    assert score_columns("x", rows, False, 0.0, settle_s=cond.settle_s).pos_err_m == pytest.approx(0.1)
