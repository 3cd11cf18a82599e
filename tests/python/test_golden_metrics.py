"""Golden metrics: the shipped cases 1-3, with Table 2's gains and with the tuned preset.

Every number of each flight's ``metrics.json`` (positions, attitude and mass errors, peaks,
the yaw rise time, flags seen, ...) is compared with ``golden/metrics.json`` at
``REL`` = 1e-3 relative, so a 0.2 % change of any of them fails. The sensitivity tests
change one gain of a shipped case by 10 % and require the comparison to fail, so the
check is known to catch such a change.

After a deliberate change of the controller or the simulator, regenerate with

    .venv/bin/python tests/python/test_golden_metrics.py --update

and say why in the commit message.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import pytest

from quav_harness.flight.runner import plan_flights, run_flights
from quav_harness.scenario import Scenario, apply_preset, builtin_preset_path, builtin_scenario
from quav_harness.scenario.overlay import overlay_scenario

GOLDEN = Path(__file__).with_name("golden") / "metrics.json"
REL = 1e-3
ABS = 1e-12  # numbers this small are zero for the comparison
#: settings and timings, not results
SKIP = {"wall_time_s", "total_time_s", "scenario_source", "quavctl_version"}
GAINS = ("paper", "tuned")

pytestmark = pytest.mark.slow


def _scenario(case: int, gains: str) -> Scenario:
    sc = builtin_scenario(case)
    return apply_preset(sc, builtin_preset_path("paper-vehicle-tuned")) if gains == "tuned" else sc


def _fly(scenarios: dict[str, Scenario], out: Path) -> dict[str, dict[str, Any]]:
    flights = [f for key, sc in scenarios.items() for f in plan_flights(sc, out / key, label_prefix=key)]
    outcomes = run_flights(flights)
    return {o.flight.label: {k: v for k, v in o.metrics.items() if k not in SKIP} for o in outcomes}


def _flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    if isinstance(obj, list):
        out = {}
        for i, v in enumerate(obj):
            out.update(_flatten(v, f"{prefix}[{i}]"))
        return out
    return {prefix: obj}


def mismatches(got: dict[str, Any], want: dict[str, Any]) -> list[str]:
    """Every leaf that differs: numbers by more than REL relative, anything else at all."""
    g, w = _flatten(json.loads(json.dumps(got))), _flatten(want)
    bad = [f"{k}: missing" for k in w if k not in g] + [f"{k}: not in the golden file" for k in g if k not in w]
    for k in w.keys() & g.keys():
        a, b = g[k], w[k]
        if isinstance(b, float) and isinstance(a, (int, float)) and not isinstance(a, bool):
            if not (math.isclose(a, b, rel_tol=REL, abs_tol=ABS)):
                bad.append(f"{k}: {a!r} against {b!r} (rel {abs(a - b) / max(abs(b), 1e-300):.2e})")
        elif a != b:
            bad.append(f"{k}: {a!r} against {b!r}")
    return sorted(bad)


def _all_scenarios() -> dict[str, Scenario]:
    return {f"{gains}/case{case}": _scenario(case, gains) for gains in GAINS for case in (1, 2, 3)}


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, Any]]:
    return _fly(_all_scenarios(), tmp_path_factory.mktemp("golden"))


@pytest.fixture(scope="module")
def golden() -> dict[str, dict[str, Any]]:
    data: dict[str, dict[str, Any]] = json.loads(GOLDEN.read_text(encoding="utf-8"))
    return data


def _labels() -> list[str]:
    return [f"{key}/{ctl}" for key, sc in _all_scenarios().items() for ctl in sc.controllers]


@pytest.mark.parametrize("label", _labels())
def test_metrics_match_the_golden_values(flown: dict[str, dict[str, Any]], golden: dict[str, dict[str, Any]],
                                         label: str) -> None:
    assert label in golden, f"{label} has no golden values (regenerate: see the module doc)"
    assert mismatches(flown[label], golden[label]) == []


#: one gain of each loop and axis kind; (case, dotted key, where the key's list index is, if any)
PERTURBED = [
    (1, "controller.asmc.c1", None),
    (1, "controller.asmc.beta1", 2),
    (1, "controller.asmc.r", 0),
    (1, "controller.arsmc.phi.k1", None),
    (1, "controller.arsmc.theta.lam", None),
    (3, "controller.arsmc.psi.omega", None),
    (3, "controller.smc.k", 0),
]


def _controller(key: str) -> str:
    """The law whose gain ``key`` is: the SMC law for smc.*, else ASMC + ARSMC."""
    return "asmc-smc" if ".smc." in key else "asmc-arsmc"


def _perturbed(case: int, key: str, index: int | None, factor: float = 1.1) -> Scenario:
    sc = builtin_scenario(case)
    node: Any = sc
    for part in key.split("."):
        node = getattr(node, part)
    value = [*node] if index is not None else node
    if index is not None:
        value[index] *= factor
    else:
        value *= factor
    overlay: dict[str, Any] = {"controllers": [_controller(key)]}
    cur = overlay
    parts = key.split(".")
    for part in parts[:-1]:
        cur = cur.setdefault(part, {})
    cur[parts[-1]] = value
    return overlay_scenario(sc, overlay, f"{key} x {factor}")


@pytest.mark.parametrize(("case", "key", "index"), PERTURBED, ids=[f"{k}{'' if i is None else f'[{i}]'}"
                                                                   for _, k, i in PERTURBED])
def test_a_gain_changed_by_10_percent_fails_the_comparison(tmp_path: Path, golden: dict[str, dict[str, Any]],
                                                          case: int, key: str, index: int | None) -> None:
    sc = _perturbed(case, key, index)
    got = _fly({f"paper/case{case}": sc}, tmp_path)
    assert got, "nothing flew"
    label = f"paper/case{case}/{_controller(key)}"
    assert mismatches(got[label], golden[label]) != [], f"{key} x 1.1 passes the golden comparison"


def _update() -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        data = _fly(_all_scenarios(), Path(tmp))
    GOLDEN.parent.mkdir(parents=True, exist_ok=True)
    GOLDEN.write_text(json.dumps(data, indent=1, sort_keys=True, allow_nan=False) + "\n", encoding="utf-8")
    print(f"wrote {GOLDEN} ({len(data)} flights)")


if __name__ == "__main__":
    if sys.argv[1:] == ["--update"]:
        _update()
    else:
        print(__doc__)
