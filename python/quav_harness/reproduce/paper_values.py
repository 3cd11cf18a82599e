"""The numbers the paper states in Section IV, and the Table 1/2 constants they rest on.

Everything here is transcribed from paper.txt (Section IV, Tables 1-4); nothing is
measured. The report puts each of these beside the value our run produced.
Controllers are named as in the harness: ``asmc-smc`` is the paper's controller 1,
``asmc-bsmc`` controller 2 and ``asmc-arsmc`` (the paper's own) controller 3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

CONTROLLERS: Final[tuple[str, ...]] = ("asmc-smc", "asmc-bsmc", "asmc-arsmc")
"""Case-3 controllers in the paper's order (controller 1, 2, 3)."""

CONTROLLER_NUMBER: Final[dict[str, int]] = {"asmc-smc": 1, "asmc-bsmc": 2, "asmc-arsmc": 3, "pid": 4}

CONTROLLER_LABEL: Final[dict[str, str]] = {
    "asmc-smc": "controller 1 (ASMC + SMC)",
    "asmc-bsmc": "controller 2 (ASMC + BSMC)",
    "asmc-arsmc": "controller 3 (ASMC + ARSMC)",
    "pid": "PID baseline (PX4-style, beyond the paper)",
}

BASELINE: Final[str] = "pid"
"""The PX4-style cascaded PID baseline (include/quavctl/pid_baseline.hpp): not in the paper."""


def controller_label(controller: str) -> str:
    """Human-readable name; unknown controllers are shown by their harness name."""
    return CONTROLLER_LABEL.get(controller, controller)


# --- Case 1 (text after Fig. 3): errors once the vehicle tracks the trajectory --------
CASE1_MAX_POS_ERR_M: Final = 0.02
"""'the maximum position tracking error is only 0.02 m'."""
CASE1_MAX_ATT_ERR_DEG: Final = 0.03
"""'the maximum angle tracking error is only 0.03 deg'."""
CASE1_MASS_ERR_BOUND_KG: Final = 0.08
"""'the estimating error is less than 0.08 kg' (the paper calls it 8% of the mass; it is 4% of 2 kg)."""

# --- Case 2 (text after Fig. 11) ----------------------------------------------------
CASE2_MAX_Z_ERR_M: Final = 0.14
"""'the maximum position tracking error in z-axis direction reaches 0.14 m' (at the 10 s and 20 s drops)."""
CASE2_DROP_KG: Final = 0.5
"""Each drop of eq. (51): 2 -> 1.5 kg at 10 s, 1.5 -> 1 kg at 20 s."""
CASE2_DROP_TIMES_S: Final[tuple[float, float]] = (10.0, 20.0)


# --- Table 3: "mean absolute errors" of x, y, z in case 3 ---------------------------------
@dataclass(frozen=True)
class Table3Row:
    x_bar: float
    y_bar: float
    z_bar: float

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.x_bar, self.y_bar, self.z_bar)


TABLE3: Final[dict[str, Table3Row]] = {
    "asmc-smc": Table3Row(0.3247, 0.3009, 7.512),
    "asmc-bsmc": Table3Row(0.3223, 0.3021, 7.534),
    "asmc-arsmc": Table3Row(0.3203, 0.3000, 7.512),
}

TRAJ54_MEAN_ABS_0_30: Final[tuple[float, float, float]] = (0.3253, 0.3117, 7.5000)
"""NOTES.md: mean |x_d|, |y_d|, |z_d| of trajectory (54) over 0-30 s (the report recomputes it from the CSV)."""


# --- Table 4: responses in case 3 (angles in rad, t_psi in s) ------------------------------
@dataclass(frozen=True)
class Table4Row:
    t_psi: float
    theta_max: float
    theta_min: float
    phi_max: float
    phi_min: float


TABLE4: Final[dict[str, Table4Row]] = {
    "asmc-smc": Table4Row(2.99, 0.8825, -0.9382, 0.8168, -0.6736),
    "asmc-bsmc": Table4Row(5.25, 0.7368, -0.7370, 0.6218, -0.6793),
    "asmc-arsmc": Table4Row(0.17, 0.4946, -0.2097, 0.2060, -0.4597),
}

# --- Table 1 / Table 2 constants used by the report's predictions ------------------------------
# These are fall-backs: the report reads the gains of the scenario that actually ran
# (scenario TOML or quavctl defaults) and says which source it used.
GRAVITY: Final = 9.8
PSI_D: Final = math.pi / 6
"""The desired yaw of all three cases."""


@dataclass(frozen=True)
class Table2Gains:
    c1: float = 6.0
    r_x: float = 0.005
    r_y: float = 0.005
    r_z: float = 0.1
    beta_z1: float = 0.5
    beta_z2: float = 0.25
    lambda_psi: float = 0.9
    alpha_psi: float = 7.0 / 5.0
    beta_psi: float = 0.1
    omega_psi: float = 0.1


TABLE2: Final = Table2Gains()

# --- Where each paper figure sits (for figure titles) -----------------------------------------
FIGURE_NUMBERS: Final[dict[int, dict[str, int]]] = {
    1: {"trajectory3d": 4, "pos_err": 5, "att_err": 6, "mass_err": 7},
    2: {"trajectory3d": 8, "pos_err": 9, "att_err": 10, "mass_err": 11},
    3: {"trajectory3d": 12, "trajectory_xy": 12, "pos_err": 13, "att_err": 14},
}


def figure_number(case: int, kind: str) -> int | None:
    """The paper's figure number for a plot kind in a case, None when the paper has none."""
    return FIGURE_NUMBERS.get(case, {}).get(kind)
