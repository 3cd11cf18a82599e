"""Single-axis closed-loop runs of the bound C++ ARSMC (``quavctl.AttitudeArsmc``).

The controller and the plant are the library's own (pybind11 extension ``quavctl``); this
file only loops over them: at every sample ``ctl.step`` computes the torques from the
measured 12-state and a constant desired attitude, then ``Plant.rk4_step`` advances eq. (4)
with the torque held over dt (zero-order hold). Only one attitude axis has a nonzero
reference; the other two start and stay at e = e_dot = 0, so the controller gives them
zero torque (sig(0) = sign(0) = 0) and the axes do not interact (eq. (6) is decoupled).
U1 = m g holds the altitude channel; translation does not enter eq. (6).

``quavctl`` is imported lazily, so this module imports without the extension.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .formulas import FloatArray

__all__ = ["AXES", "AxisTrace", "axis_gains", "quavctl_available", "simulate_axis"]

AXES: tuple[str, ...] = ("phi", "theta", "psi")
_GAIN_FIELDS = ("lam", "alpha", "beta", "omega", "k1", "k2", "nu", "eta0", "eta1", "eta2")


def quavctl_available() -> tuple[bool, str]:
    """(True, "") when the extension imports and exposes AttitudeArsmc, else (False, reason)."""
    try:
        import quavctl

        quavctl.AttitudeArsmc  # noqa: B018 - attribute probe
    except Exception as exc:  # ImportError, AttributeError, a broken build...
        return False, f"{type(exc).__name__}: {exc}"
    return True, ""


@dataclass
class AxisTrace:
    """Samples of one closed-loop run at t = n dt (the values the controller saw at step n)."""

    axis: str
    gains: dict[str, float]
    dt: float
    e_dot_floor: float
    target: float
    t: FloatArray
    e: FloatArray
    e_dot: FloatArray
    eps: FloatArray
    s: FloatArray
    sigma: FloatArray
    b_hat: FloatArray  #: (n, 3) columns b0, b1, b2
    torque: FloatArray
    disturbance: FloatArray  #: Delta_i [rad/s^2] applied over [t, t + dt)
    floor_active: FloatArray  #: 1.0 where the controller flagged |e_dot| < delta
    other_axes_max_abs_e: float  #: max |e| seen on the two axes with zero reference
    controller_type: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def axis_gains(axis: str, overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """The axis gains of ``quavctl.ArsmcParams()`` (Table 2) with ``overrides`` applied."""
    import quavctl

    if axis not in AXES:
        raise ValueError(f"axis = {axis!r} is not one of {AXES}")
    ap = quavctl.ArsmcParams()
    axp = getattr(ap, axis)
    g = {f: float(getattr(axp, f)) for f in _GAIN_FIELDS}
    for k, v in (overrides or {}).items():
        if k not in g:
            raise ValueError(f"gain {k!r} is not one of {_GAIN_FIELDS}")
        g[k] = float(v)
    return g


def simulate_axis(
    axis: str,
    target: float,
    *,
    t_final: float,
    dt: float = 1e-4,
    gains: Mapping[str, float] | None = None,
    disturbance: float | Callable[[float], float] = 0.0,
    e_dot_floor: float | None = None,
) -> AxisTrace:
    """Run the bound ARSMC on ``axis`` from rest at 0 towards the constant angle ``target``.

    ``gains`` override the Table 2 gains of that axis (names of ``ArsmcAxisParams``);
    ``disturbance`` is Delta_i of eq. (6) in rad/s^2, constant or a function of t sampled
    once per step. Invalid gains raise the controller's own ValueError.
    """
    import quavctl

    if axis not in AXES:
        raise ValueError(f"axis = {axis!r} is not one of {AXES}")
    if not (dt > 0.0 and np.isfinite(dt)):
        raise ValueError(f"dt = {dt!r} is outside the allowed range (0, inf)")
    if not (t_final > 0.0 and np.isfinite(t_final)):
        raise ValueError(f"t_final = {t_final!r} is outside the allowed range (0, inf)")
    ai = AXES.index(axis)
    vp = quavctl.VehicleParams()
    ap = quavctl.ArsmcParams()
    axp = getattr(ap, axis)
    for k, v in (gains or {}).items():
        if k not in _GAIN_FIELDS:
            raise ValueError(f"gain {k!r} is not one of {_GAIN_FIELDS}")
        setattr(axp, k, float(v))
    setattr(ap, axis, axp)  # works whether the binding returns a reference or a copy
    if e_dot_floor is not None:
        ap.e_dot_floor = float(e_dot_floor)
    used = getattr(ap, axis)
    g = {f: float(getattr(used, f)) for f in _GAIN_FIELDS}
    for k, v in (gains or {}).items():
        if g[k] != float(v):
            raise RuntimeError(f"setting {axis}.{k} = {v} did not reach quavctl.ArsmcParams")
    floor = float(ap.e_dot_floor)
    ctl = quavctl.AttitudeArsmc(ap, vp, quavctl.PrintedForms())
    ctl.reset()
    plant = quavctl.Plant(vp)
    mass = float(vp.mass)

    n = int(round(t_final / dt))
    x = np.zeros(12)
    ref = np.zeros(3)
    ref[ai] = float(target)
    zero3 = np.zeros(3)
    u = np.zeros(4)
    u[0] = mass * float(vp.gravity)
    d = np.zeros(6)
    dist: Callable[[float], float]
    if callable(disturbance):
        dist = disturbance
    else:
        c = float(disturbance)

        def dist(_t: float) -> float:
            return c

    rec = np.empty((n, 9))
    bh = np.empty((n, 3))
    flag = quavctl.flag
    floor_bit = int((flag.EDOT_FLOOR_PHI, flag.EDOT_FLOOR_THETA, flag.EDOT_FLOOR_PSI)[ai])
    fault_mask = int(flag.FAULT_MASK)
    other = [j for j in range(3) if j != ai]
    other_max = 0.0
    step = ctl.step
    rk4 = plant.rk4_step
    for n_step in range(n):
        t = n_step * dt
        out = step(x, ref, zero3, zero3, dt)
        if int(out.flags) & fault_mask:
            raise RuntimeError(f"controller rejected step {n_step} (t = {t:.4f} s), flags = {int(out.flags):#x}")
        e = out.e
        tq = out.torque
        dk = float(dist(t))
        rec[n_step] = (
            t,
            e[ai],
            out.e_dot[ai],
            out.eps[ai],
            out.s[ai],
            out.sigma[ai],
            tq[ai],
            dk,
            1.0 if int(out.flags) & floor_bit else 0.0,
        )
        bh[n_step] = np.asarray(out.b_hat)[ai]
        other_max = max(other_max, abs(float(e[other[0]])), abs(float(e[other[1]])))
        u[1:4] = tq
        d[3 + ai] = dk
        x = rk4(x, u, mass, d, dt)
    return AxisTrace(
        axis=axis,
        gains=g,
        dt=dt,
        e_dot_floor=floor,
        target=float(target),
        t=rec[:, 0].copy(),
        e=rec[:, 1].copy(),
        e_dot=rec[:, 2].copy(),
        eps=rec[:, 3].copy(),
        s=rec[:, 4].copy(),
        sigma=rec[:, 5].copy(),
        b_hat=bh,
        torque=rec[:, 6].copy(),
        disturbance=rec[:, 7].copy(),
        floor_active=rec[:, 8].copy(),
        other_axes_max_abs_e=other_max,
        controller_type=f"{type(ctl).__module__}.{type(ctl).__qualname__}",
    )
