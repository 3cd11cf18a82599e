"""The one palette of every figure: a colour per controller, per axis and per outcome.

Plain matplotlib colour names, so this module imports nothing (the figures import
matplotlib themselves, when they draw).
"""

from __future__ import annotations

__all__ = ["CONTROLLER_COLORS", "AXIS_COLORS", "OUTCOME_COLORS", "REFERENCE_COLOR", "controller_color"]

#: Each controller's colour in every figure (reproduce's Figs. 2-10, the robustness study).
CONTROLLER_COLORS: dict[str, str] = {"asmc-smc": "tab:blue", "asmc-bsmc": "tab:green", "asmc-arsmc": "tab:red",
                                     "pid": "black"}
#: Colours of controllers (or variants) not listed above, in turn.
FALLBACK_COLORS: tuple[str, ...] = ("tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")
#: x / phi, y / theta, z / psi.
AXIS_COLORS: dict[str, str] = {"x": "tab:red", "y": "tab:blue", "z": "tab:green",
                               "phi": "tab:red", "theta": "tab:blue", "psi": "tab:green"}
#: The robustness study's outcomes.
OUTCOME_COLORS: dict[str, str] = {"flies": "tab:green", "degraded": "tab:orange", "diverges": "tab:red"}
#: References, commands and true values drawn under the flights.
REFERENCE_COLOR = "black"


def controller_color(name: str, index: int = 0) -> str:
    """The colour of controller ``name``; an unlisted one gets the ``index``-th fallback colour."""
    return CONTROLLER_COLORS.get(name, FALLBACK_COLORS[index % len(FALLBACK_COLORS)])
