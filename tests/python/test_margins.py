"""quav-harness margins (quav_harness.studies.margins): the linearised attitude loops with
delay and rotor lag that docs/robustness.md's mechanism section quotes. Thresholds sit near
the measured values (beside them)."""

from __future__ import annotations

import json
import math

import pytest

pytest.importorskip("control")

from quav_harness import cli  # noqa: E402
from quav_harness.scenario import apply_preset, builtin_scenario  # noqa: E402
from quav_harness.scenario.files import builtin_preset_path
from quav_harness.studies.margins import margins_of  # noqa: E402


def _rows(preset: str | None, delay: float, lag: float) -> dict[tuple[str, str], object]:
    sc = builtin_scenario(1) if preset is None else apply_preset(builtin_scenario(1), builtin_preset_path(preset))
    return {(r.law, r.axis): r for r in margins_of(sc, delay, lag)}


def test_the_tuned_arsmc_is_a_rate_loop_at_k1_over_alpha() -> None:
    # GIVEN the tuned preset, no lag, no delay WHEN linearised THEN the roll loop crosses over near
    # (k1 + k2 b_nu) / alpha: 154 / 1.318 = 117 rad/s plus the k2 term (measured 120.9 rad/s)
    sc = apply_preset(builtin_scenario(1), builtin_preset_path("paper-vehicle-tuned"))
    a = sc.controller.arsmc.phi
    r = {(m.law, m.axis): m for m in margins_of(sc, 0.0, 0.0)}[("asmc-arsmc", "phi")]
    assert a.k1 / a.alpha < r.crossover_rad_s < 1.05 * a.k1 / a.alpha
    assert 12.0e-3 < r.delay_margin_s < 13.0e-3  # measured 12.7 ms: the 13 ms beyond which it flew 0/60


def test_rotor_lag_leaves_the_tuned_arsmc_8_ms_and_the_comparison_laws_over_100() -> None:
    rows = _rows("paper-vehicle-tuned", 0.0, 0.02)
    assert 7.5e-3 < rows[("asmc-arsmc", "phi")].delay_margin_s < 8.5e-3  # measured 8.0 ms
    assert rows[("asmc-smc", "phi")].delay_margin_s > 0.14                 # measured 143.7 ms
    assert rows[("asmc-bsmc", "phi")].delay_margin_s > 0.19                # measured 192.0 ms
    assert rows[("asmc-arsmc", "phi")].phase_margin_deg < 33.0             # measured 32.2 deg


def test_the_pade_delay_uses_up_the_delay_margin() -> None:
    # the delay margin with delay d in the loop is the margin without it less d (5 ms here)
    free = _rows("paper-vehicle-tuned", 0.0, 0.02)[("asmc-arsmc", "phi")]
    late = _rows("paper-vehicle-tuned", 0.005, 0.02)[("asmc-arsmc", "phi")]
    assert late.delay_margin_s == pytest.approx(free.delay_margin_s - 0.005, abs=1e-9)
    # and the Pade-approximated loop's phase margin shrinks by about w_c d
    assert late.phase_margin_deg < free.phase_margin_deg - 0.8 * math.degrees(free.crossover_rad_s * 0.005)


def test_margins_json_is_pure_and_bad_input_exits_2(capsys) -> None:
    assert cli.main(["margins", "--preset", "paper-vehicle-tuned", "--delay", "0.005", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["delay_s"] == 0.005 and len(doc["rows"]) == 9
    assert {r["law"] for r in doc["rows"]} == {"asmc-arsmc", "asmc-smc", "asmc-bsmc"}
    assert cli.main(["margins", "--preset", "no-such-preset"]) == 2
    err = capsys.readouterr().err
    assert "--preset no-such-preset" in err and "Traceback" not in err
    with pytest.raises(SystemExit) as info:
        cli.main(["margins", "--delay", "-1"])
    assert info.value.code == 2
