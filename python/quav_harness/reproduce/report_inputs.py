"""What the report reads: the runs of a case (recorded or from their files), the effective scenario, the gains."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from . import paper_values as pv
from .explanations import Gains
from .report_format import _fnum
from quav_harness.flight.series import Recorded, Run, controllers_in, load_run, nested_get


#: Columns the report reads from each timeseries.csv (others are not parsed).
REPORT_COLUMNS: tuple[str, ...] = (
    "t", "x", "y", "z", "vx", "vy", "vz", "x_d", "y_d", "z_d", "vx_d", "vy_d", "vz_d", "ax_d", "ay_d", "az_d",
    "phi", "theta", "psi", "psi_d", "phi_cmd", "theta_cmd", "phi_ref", "theta_ref", "psi_ref",
    "m", "m_hat", "dhat_z", "s_x", "s_y", "s_z", "eps_psi", "s_phi", "s_theta", "s_psi",
    "dist_x", "dist_y", "dist_z", "dist_phi", "dist_theta", "dist_psi",
    "ex", "ey", "ez", "e_phi_cmd", "e_theta_cmd", "e_psi_cmd",
    "e_phi", "e_theta", "e_psi", "edot_phi", "edot_theta", "edot_psi", "U2", "U3", "U4", "flags",
    "b0_phi", "b1_phi", "b2_phi", "b0_theta", "b1_theta", "b2_theta", "b0_psi", "b1_psi", "b2_psi",
)


CASE_CONTROLLERS: dict[int, tuple[str, ...]] = {1: ("asmc-arsmc",), 2: ("asmc-arsmc",),
                                                3: (*pv.CONTROLLERS, pv.BASELINE)}


def load_case_runs(out_dir: Path, case: int, recorded: Recorded | None = None) -> dict[str, Run]:
    case_dir = out_dir / f"case{case}"
    order = CASE_CONTROLLERS.get(case, pv.CONTROLLERS)
    return {c: load_run(case_dir, c, REPORT_COLUMNS, recorded) for c in controllers_in(case_dir, order, recorded)}


def load_scenario_dict(out_dir: Path, case: int) -> tuple[dict[str, Any] | None, str]:
    """The effective scenario of a case: ``case<N>/scenario.json``, else the shipped TOML."""
    p = out_dir / f"case{case}" / "scenario.json"
    if p.is_file():
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
            if isinstance(d, dict):
                return d, f"case{case}/scenario.json"
        except (OSError, ValueError):
            pass
    if case in (1, 2, 3):
        try:
            from quav_harness.scenario.files import builtin_scenario
            from quav_harness.scenario.schema import scenario_to_dict

            return scenario_to_dict(builtin_scenario(case)), f"the shipped scenarios/case{case}.toml"
        except Exception:  # noqa: BLE001 - fall back to Table 2 below
            pass
    return None, ""


def gains_from_scenario(d: Mapping[str, Any] | None, source: str) -> Gains:
    """The explanation gains; Table 2 for anything the scenario does not say."""
    t2 = pv.TABLE2

    def get(*keys: str) -> Any:
        return nested_get(d, *keys) if d is not None else None

    def pick(value: Any, default: float) -> float:
        f = _fnum(value)
        return default if f is None else f

    def axes(key: str, default: tuple[float, float, float]) -> tuple[float, float, float]:
        return (pick(get("controller", "arsmc", "phi", key), default[0]),
                pick(get("controller", "arsmc", "theta", key), default[1]),
                pick(get("controller", "arsmc", "psi", key), default[2]))

    r = get("controller", "asmc", "r") or [None, None, None]
    b1 = get("controller", "asmc", "beta1") or [None, None, None]
    b2 = get("controller", "asmc", "beta2") or [None, None, None]
    model_g = get("controller", "model", "gravity")
    return Gains(
        g=pick(model_g if model_g is not None else get("vehicle", "gravity"), pv.GRAVITY),
        c1=pick(get("controller", "asmc", "c1"), t2.c1),
        r_x=pick(r[0], t2.r_x), r_y=pick(r[1], t2.r_y), r_z=pick(r[2], t2.r_z),
        beta_z1=pick(b1[2], t2.beta_z1), beta_z2=pick(b2[2], t2.beta_z2),
        lambda_psi=pick(get("controller", "arsmc", "psi", "lam"), t2.lambda_psi),
        alpha_psi=pick(get("controller", "arsmc", "psi", "alpha"), t2.alpha_psi),
        beta_psi=pick(get("controller", "arsmc", "psi", "beta"), t2.beta_psi),
        omega_psi=pick(get("controller", "arsmc", "psi", "omega"), t2.omega_psi),
        source=source or "Table 2 of the paper (no scenario found)",
        eta0=axes("eta0", (0.5, 0.5, 0.1)),
        k1=axes("k1", (0.5, 0.5, 0.5)),
        k2=axes("k2", (0.5, 0.5, 0.5)),
    )
