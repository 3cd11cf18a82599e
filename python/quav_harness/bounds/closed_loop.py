"""Single-axis closed-loop runs of the bound C++ ARSMC (``quavctl.AttitudeArsmc``).

The controller and the plant are the library's own (pybind11 extension ``quavctl``), and so
is the loop over them, ``quavctl.run_attitude_axis`` (C++: quavctl/sim/attitude_axis_run.hpp,
the GIL released): at every sample ``AttitudeArsmc::step`` computes the torques from the
measured 12-state and a constant desired attitude, then ``Plant::rk4_step`` advances eq. (4)
with the torque held over dt (zero-order hold). Only one attitude axis has a nonzero
reference; the other two start and stay at e = e_dot = 0, so the controller gives them
zero torque (sig(0) = sign(0) = 0) and the axes do not interact (eq. (6) is decoupled).
U1 = m g holds the altitude channel; translation does not enter eq. (6).

``quavctl`` is imported lazily, so this module imports without the extension.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .formulas import FloatArray

__all__ = ["AXES", "AxisTrace", "axis_gains", "quavctl_available", "sample_disturbance", "simulate_axis"]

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


def sample_disturbance(
    disturbance: float | Callable[[float], float] | FloatArray, n: int, dt: float
) -> float | FloatArray:
    """Delta_i at t = k dt, k = 0..n-1, as the C++ loop takes it: a number, or an (n,) array.

    A callable is first called once on the whole time array (a vectorised function returns
    an (n,) array); if that raises or returns anything else it is called once per step with
    a float, as the Python loop used to. An array must already have length n.
    """
    if callable(disturbance):
        t = np.arange(n) * dt  # k * dt exactly as a Python float product
        try:
            vec = np.asarray(disturbance(t), dtype=np.float64)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            vec = None
        if vec is not None and vec.shape == (n,):
            return vec
        return np.fromiter((float(disturbance(float(tk))) for tk in t), dtype=np.float64, count=n)
    if isinstance(disturbance, np.ndarray):
        arr = np.asarray(disturbance, dtype=np.float64)
        if arr.shape != (n,):
            raise ValueError(f"disturbance has shape {arr.shape}; an array needs one value per step, shape ({n},)")
        return arr
    return float(disturbance)


def simulate_axis(
    axis: str,
    target: float,
    *,
    t_final: float,
    dt: float = 1e-4,
    gains: Mapping[str, float] | None = None,
    disturbance: float | Callable[[float], float] | FloatArray = 0.0,
    e_dot_floor: float | None = None,
    printed: Sequence[str] = (),
) -> AxisTrace:
    """Run the bound ARSMC on ``axis`` from rest at 0 towards the constant angle ``target``.

    ``gains`` override the Table 2 gains of that axis (names of ``ArsmcAxisParams``);
    ``disturbance`` is Delta_i of eq. (6) in rad/s^2: constant, a function of t sampled
    once per step (:func:`sample_disturbance`) or an array with one value per step.
    The loop is ``quavctl.run_attitude_axis`` (C++, quavctl/sim/attitude_axis_run.hpp):
    controller step, record, RK4 step with the torque held, n = round(t_final / dt) times.
    ``printed`` names ``quavctl.PrintedForms`` switches to turn on (the paper's printed
    forms, e.g. ``"eq19_plus_sign"``: a deliberately broken law for the tests).
    Invalid gains raise the controller's own ValueError; a controller fault a RuntimeError.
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
    forms = quavctl.PrintedForms()
    for name in printed:
        if name not in forms.fields():
            raise ValueError(f"printed form {name!r} is not one of {tuple(forms.fields())}")
        setattr(forms, name, True)
    n = int(round(t_final / dt))
    run = quavctl.run_attitude_axis(ap, vp, ai, float(target), dt, n, sample_disturbance(disturbance, n, dt), forms)
    return AxisTrace(
        axis=axis,
        gains=g,
        dt=dt,
        e_dot_floor=float(ap.e_dot_floor),
        target=float(target),
        t=run.t,
        e=run.e,
        e_dot=run.e_dot,
        eps=run.eps,
        s=run.s,
        sigma=run.sigma,
        b_hat=run.b_hat,
        torque=run.torque,
        disturbance=run.disturbance,
        floor_active=run.floor_active,
        other_axes_max_abs_e=float(run.other_axes_max_abs_e),
        controller_type=f"{quavctl.AttitudeArsmc.__module__}.AttitudeArsmc in {quavctl.run_attitude_axis.__module__}.run_attitude_axis",
    )
