"""A :class:`~quav_harness.scenario.schema.Scenario` -> ``quavctl.SimConfig`` (and its parts).

Every value goes through a setter of the extension; its errors, and those of the C++
validation of the whole configuration, name the scenario's dotted key
(:mod:`quav_harness.scenario.relabel`).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any

from quav_harness.scenario.relabel import _get, _named_bounds, _relabel, _Setter, _show
from quav_harness.scenario.schema import (
    _LAW_NAMES,
    AXES6,
    CONTROLLERS,
    MAX_TERMS,
    PRINTED_FORM_NAMES,
    ArsmcAxisSection,
    MeasurementSection,
    MixerSection,
    PidAttitudeSection,
    PidPositionSection,
    PidSection,
    PlantSection,
    Scenario,
    ScenarioError,
    SeriesSection,
    VehicleSection,
)

__all__ = [
    "to_sim_config",
    "printed_forms_used",
    "mass_at_start",
    "scenario_warnings",
    "vehicle_params",
]


def _quavctl() -> Any:
    try:
        import quavctl
    except ImportError as exc:  # pragma: no cover - depends on the build
        raise RuntimeError(
            "the quavctl extension is not importable (build it with `pip install -e .` in the repository): "
            f"{exc}") from exc
    return quavctl


def printed_forms_used(sc: Scenario) -> list[str]:
    """Names of the printed-form switches that are on for this scenario."""
    base = sc.controller.variant == "as-printed"
    out = []
    for name in PRINTED_FORM_NAMES:
        override = getattr(sc.controller.printed, name)
        on = base if override is None else override
        if on:
            out.append(name)
    return out


def _vec(values: typing.Sequence[float]) -> Any:
    import numpy as np

    return np.asarray(values, dtype=float)


def _apply_vehicle(q: Any, put: _Setter, vp: Any, v: VehicleSection, path: str) -> None:
    from quav_harness.scenario.vehicle import VehicleError, model_inertia

    put(vp, "mass", v.mass, f"{path}.mass")
    try:
        inertia = model_inertia(v, path)
    except VehicleError as exc:
        raise ScenarioError(exc.field, str(exc)) from None
    put(vp, "inertia", _vec(inertia), f"{path}.inertia")
    put(vp, "arm_length", v.arm_length, f"{path}.arm_length")
    put(vp, "trans_drag", _vec(v.trans_drag), f"{path}.trans_drag")
    put(vp, "rot_drag", _vec(v.rot_drag), f"{path}.rot_drag")
    put(vp, "gravity", v.gravity, f"{path}.gravity")
    put(vp, "rot_drag_sign", v.rot_drag_sign, f"{path}.rot_drag_sign")


def vehicle_params(v: VehicleSection) -> Any:
    """The ``quavctl.VehicleParams`` (the model of eq. 4) of a ``[vehicle]`` table; ScenarioError if invalid."""
    q = _quavctl()
    vp = q.VehicleParams()
    _apply_vehicle(q, _Setter(Scenario(vehicle=v)), vp, v, "vehicle")
    return vp


def _apply_plant(q: Any, put: _Setter, cfg: Any, pl: PlantSection, v: VehicleSection) -> None:
    """[plant] and the rotors of [vehicle] -> SimConfig.plant_model and SimConfig.rigid_body.

    A vehicle that describes its rotors flies them (their layout, constants and lags; [plant]
    motor_tau, if given, is every rotor's lag) with its full inertia tensor; one that does not
    flies the paper's X of arm_length with [plant]'s rotor constants, and rotors of
    thrust-to-weight 2 for its own weight unless plant.w_max says otherwise.
    """
    from quav_harness.scenario.vehicle import default_f_max, has_rotor_description, inertia_tensor, rotor_layout

    if pl.model == "paper":
        return
    rb = _get(cfg, "rigid_body", "plant")
    if has_rotor_description(v):
        given = [n for n in ("w_max", "w_min", "k_f", "k_m") if getattr(pl, n) is not None]
        if given:
            raise ScenarioError(f"plant.{given[0]}", f"plant.{given[0]} is not used when [vehicle] describes its "
                                                     "rotors: give the rotor constants in [vehicle.rotor]")
        put(rb, "layout", rotor_layout(q, v, pl.motor_tau), "vehicle.rotors")
        if pl.drag is not None:
            put(rb, "drag", pl.drag, "plant.drag")
    else:
        # w_max before w_min: each setter checks w_min < w_max against the other's current value
        k_f = pl.k_f if pl.k_f is not None else float(rb.k_f)
        f_max = default_f_max(v)
        if pl.w_max is None and k_f > 0 and math.isfinite(k_f) and f_max > 0 and math.isfinite(f_max):
            put(rb, "w_max", math.sqrt(f_max / k_f), "vehicle.mass")  # a bad k_f is named below
        for name in ("w_max", "w_min", "motor_tau", "k_f", "k_m", "drag"):
            value = getattr(pl, name)
            if value is not None:
                put(rb, name, value, f"plant.{name}")
    if v.inertia_products is not None or v.principal_axes is not None:
        try:
            put(rb, "inertia", inertia_tensor(v), "vehicle.inertia")
        except ScenarioError:
            raise
        except Exception as exc:  # a VehicleError: the same check as the model's diagonal
            raise ScenarioError(getattr(exc, "field", "vehicle.inertia"), str(exc)) from None
    issues = list(rb.validate())  # cross-field: w_min < w_max
    if issues:
        path, msg = _relabel("rigid_body." + str(issues[0]))
        raise ScenarioError(path, msg)
    put(cfg, "rigid_body", rb, "plant")
    put(cfg, "plant_model", _get(q, "PlantModel", "plant.model").rigid_body, "plant.model")


def make_series(q: Any, s: SeriesSection, path: str) -> Any:
    """A quavctl.SineSeries from a series section."""
    if len(s.terms) > MAX_TERMS:
        raise ScenarioError(f"{path}.terms", f"{path}.terms has {len(s.terms)} elements: at most {MAX_TERMS} allowed")
    for i, t in enumerate(s.terms):
        if not all(math.isfinite(x) for x in t):
            raise ScenarioError(f"{path}.terms[{i}]", f"{path}.terms[{i}] = {_show(list(t))} must be finite")
    for k in ("offset", "rate"):
        if not math.isfinite(getattr(s, k)):
            raise ScenarioError(f"{path}.{k}", f"{path}.{k} = {getattr(s, k):g} must be finite")
    try:
        return q.SineSeries(offset=s.offset, rate=s.rate, terms=[tuple(t) for t in s.terms])
    except (ValueError, TypeError) as exc:
        raise ScenarioError(path, f"{path}: {exc}") from None


def make_mass_profile(q: Any, sc: Scenario) -> Any:
    m = sc.mass
    if m.preset is None and m.points is None:
        return q.MassProfile.constant(sc.vehicle.mass)
    if m.preset is not None:
        if m.preset == "constant":
            value = sc.vehicle.mass if m.value is None else m.value
            if not (math.isfinite(value) and value > 0):
                raise ScenarioError("mass.value", f"mass.value = {value:g} is outside the allowed range (0, inf)")
            return q.MassProfile.constant(value)
        return getattr(q.MassProfile, m.preset)()
    import numpy as np

    assert m.points is not None
    pts = np.asarray(m.points, dtype=float).reshape(-1, 2)
    for k in range(pts.shape[0]):
        t, mk = pts[k]
        if not (math.isfinite(t) and t >= 0):
            raise ScenarioError(f"mass.points[{k}]", f"mass.points[{k}] time = {t:g} is outside the allowed range [0, inf)")
        if not (math.isfinite(mk) and mk > 0):
            raise ScenarioError(f"mass.points[{k}]", f"mass.points[{k}] mass = {mk:g} is outside the allowed range (0, inf)")
        if k > 0 and t < pts[k - 1, 0]:
            raise ScenarioError(f"mass.points[{k}]", f"mass.points[{k}] time = {t:g} is before the previous point's: "
                                                     "times must be non-decreasing")
    prof = q.MassProfile()
    try:
        prof.points = pts
    except (ValueError, TypeError) as exc:
        raise ScenarioError("mass.points", f"mass.points: {exc}") from None
    return prof


def mass_at_start(sc: Scenario) -> float:
    """The true mass at t = 0 [kg] of the scenario's mass profile."""
    m = sc.mass
    if m.points is not None and m.points:
        return float(m.points[0][1])
    if m.preset is None:
        return float(sc.vehicle.mass)
    if m.preset == "constant":
        return float(sc.vehicle.mass if m.value is None else m.value)
    q = _quavctl()
    return float(getattr(q.MassProfile, m.preset)()(0.0))


def scenario_warnings(sc: Scenario) -> list[str]:
    """What in a valid scenario is likely not what its author meant (one line each)."""
    out: list[str] = []
    model = sc.controller.model if sc.controller.model is not None else sc.vehicle
    where = "controller.model.mass" if sc.controller.model is not None else "vehicle.mass"
    m0 = mass_at_start(sc)
    if sc.controller.asmc.m_hat0 is None and model.mass > 0 and m0 > 0 and abs(m0 - model.mass) > 0.01 * model.mass:
        out.append(f"controller.asmc.m_hat0 defaults to {where} = {model.mass:g} kg but the mass profile starts at "
                   f"{m0:g} kg: set controller.asmc.m_hat0 (or {where}) if the controller should know")
    return out


def make_disturbance(q: Any, sc: Scenario) -> Any:
    from quav_harness.scenario import disturbances
    d = sc.disturbance
    if d.kind == "custom":
        chans = []
        for a in AXES6:
            s = getattr(d, a)
            chans.append(make_series(q, s if s is not None else SeriesSection(), f"disturbance.{a}"))
        dist = q.Disturbance()
        dist.channels = chans
        dist.scale = d.scale
        return dist
    return disturbances.make(d.kind, scale=d.scale, seed=d.seed, band=d.band, rms=d.rms, n_sines=d.n_sines)


def _apply_pid(q: Any, put: _Setter, cfg: Any, sec: PidSection, model: VehicleSection) -> None:
    """Fly the PID baseline: its gains from [controller.pid], and the cascade's model, limits and mixer."""
    pp = _get(cfg, "pid", "controller.pid")
    cp = cfg.controller
    put(pp, "model", cp.model, "controller.model")
    put(pp, "actuator", cp.actuator, "controller.actuator")
    put(pp, "mixer", cp.mixer, "controller.mixer")
    for half, cls in (("position", PidPositionSection), ("attitude", PidAttitudeSection)):
        src = getattr(sec, half)
        dst = getattr(pp, half)
        for f in dataclasses.fields(cls):
            v = getattr(src, f.name)
            if v is not None:
                put(dst, f.name, _vec(v) if isinstance(v, tuple) else v, f"controller.pid.{half}.{f.name}")
        put(pp, half, dst, f"controller.pid.{half}")
    hte = pp.hte
    th0 = sec.hte.hover_thrust0 if sec.hte.hover_thrust0 is not None else model.mass * model.gravity
    put(hte, "hover_thrust0", th0, "controller.pid.hte.hover_thrust0")
    for name in ("std0", "process_std", "accel_std"):
        if getattr(sec.hte, name) is not None:
            put(hte, name, getattr(sec.hte, name), f"controller.pid.hte.{name}")
    put(pp, "hte", hte, "controller.pid.hte")
    put(pp, "hte_enabled", sec.hte.enabled, "controller.pid.hte.enabled")
    for name in ("accel_lpf_hz", "dterm_lpf_hz"):
        if getattr(sec, name) is not None:
            put(pp, name, getattr(sec, name), f"controller.pid.{name}")
    put(pp, "dt_max", cp.dt_max, "controller.dt_max")
    put(cfg, "pid", pp, "controller.pid")
    put(cfg, "controller_kind", q.ControllerKind.pid, "controllers")


def to_sim_config(sc: Scenario, controller: str) -> Any:
    """The ``quavctl.SimConfig`` of a scenario flown with one attitude law.

    Raises :class:`~quav_harness.scenario.schema.ScenarioError` (dotted scenario path) on any out-of-range value.
    """
    if controller not in CONTROLLERS:
        raise ScenarioError("controllers", f"controller {controller!r} is not allowed: choose one of "
                                           + ", ".join(repr(c) for c in CONTROLLERS))
    q = _quavctl()
    put = _Setter(sc)
    cfg = q.SimConfig()

    _apply_vehicle(q, put, cfg.plant, sc.vehicle, "vehicle")

    c = sc.controller
    cp = cfg.controller
    model = c.model if c.model is not None else sc.vehicle
    _apply_vehicle(q, put, cp.model, model, "controller.model" if c.model is not None else "vehicle")

    a = c.asmc
    put(cp.asmc, "c1", a.c1, "controller.asmc.c1")
    # m_hat0 and the bounds left out are the simulator's, relative to the controller's vehicle
    # (m, 0.05 m, 50 m: include/quavctl/position_asmc.hpp); m_hat0 is the model's mass
    for name in ("m_hat_max", "m_hat_min"):
        if getattr(a, name) is not None:
            put(cp.asmc, name, getattr(a, name), f"controller.asmc.{name}")
    put(cp.asmc, "m_hat0", model.mass if a.m_hat0 is None else a.m_hat0, "controller.asmc.m_hat0")
    for name in ("r", "beta1", "beta2", "delta_hat0"):
        put(cp.asmc, name, _vec(getattr(a, name)), f"controller.asmc.{name}")
    for name in ("leak_m", "leak_delta"):
        if getattr(a, name) is not None:
            put(cp.asmc, name, getattr(a, name), f"controller.asmc.{name}")
    if a.delta_hat_max is not None:
        put(cp.asmc, "delta_hat_max", _vec(a.delta_hat_max), "controller.asmc.delta_hat_max")
    put(cp.asmc, "scale_rates_by_mass", bool(a.scale_rates_by_mass), "controller.asmc.scale_rates_by_mass")

    for axis in ("phi", "theta", "psi"):
        src: ArsmcAxisSection = getattr(c.arsmc, axis)
        dst = getattr(cp.arsmc, axis)
        for f in dataclasses.fields(ArsmcAxisSection):
            put(dst, f.name, getattr(src, f.name), f"controller.arsmc.{axis}.{f.name}")
        put(cp.arsmc, axis, dst, f"controller.arsmc.{axis}")  # harmless if returned by reference
    put(cp.arsmc, "e_dot_floor", c.arsmc.e_dot_floor, "controller.arsmc.e_dot_floor")
    if c.variant == "as-printed":  # the paper's (12) is unbounded: no default bound on sigma
        put(cp.arsmc, "sigma_max", 0.0, "controller.arsmc.sigma_max")
    for name in ("b_hat_max", "leak_b", "adapt_dead_zone", "sigma_max", "rate_filter_tau"):
        if getattr(c.arsmc, name) is not None:
            put(cp.arsmc, name, getattr(c.arsmc, name), f"controller.arsmc.{name}")

    for name in ("c", "k", "eta"):
        put(cp.smc, name, _vec(getattr(c.smc, name)), f"controller.smc.{name}")
    for name in ("c1", "c2", "eta"):
        put(cp.bsmc, name, _vec(getattr(c.bsmc, name)), f"controller.bsmc.{name}")
    put(cp.td, "eps", c.td.eps, "controller.td.eps")
    put(cp.td, "step_mean_accel", bool(c.td.step_mean_accel), "controller.td.step_mean_accel")

    pf = q.PrintedForms.all_as_printed() if c.variant == "as-printed" else q.PrintedForms()
    for name in PRINTED_FORM_NAMES:
        override = getattr(c.printed, name)
        if override is not None:
            put(pf, name, bool(override), f"controller.printed.{name}")
    cp.printed = pf
    if controller in _LAW_NAMES:
        cp.attitude_law = getattr(q.AttitudeLaw, _LAW_NAMES[controller])
    put(cp, "td_on_position", c.td_on_position, "controller.td_on_position")
    put(cp, "td_on_yaw", c.td_on_yaw, "controller.td_on_yaw")
    if c.uz_min is not None:
        put(cp, "uz_min", c.uz_min, "controller.uz_min")
    if c.windup_scale is not None:
        put(cp, "windup_scale", c.windup_scale, "controller.windup_scale")
    if c.actuator is not None:
        act = _get(cp, "actuator", "controller.actuator")
        put(act, "u1_max", c.actuator.u1_max, "controller.actuator.u1_max")
        put(act, "u1_min", c.actuator.u1_min, "controller.actuator.u1_min")
        put(act, "torque_max", _vec(c.actuator.torque_max), "controller.actuator.torque_max")
        put(act, "tilt_max", c.actuator.tilt_max, "controller.actuator.tilt_max")
        put(act, "enabled", c.actuator.enabled, "controller.actuator.enabled")
        put(cp, "actuator", act, "controller.actuator")
    if c.mixer is not None:
        mix = _get(cp, "mixer", "controller.mixer")
        for f in dataclasses.fields(MixerSection):
            if f.name != "enabled":
                put(mix, f.name, getattr(c.mixer, f.name), f"controller.mixer.{f.name}")
        from quav_harness.scenario.vehicle import has_rotor_description, rotor_layout

        if has_rotor_description(model):  # the controller allocates to the rotors it knows
            put(mix, "layout", rotor_layout(q, model), "controller.mixer.layout")
        put(mix, "enabled", c.mixer.enabled, "controller.mixer.enabled")
        put(cp, "mixer", mix, "controller.mixer")
    if controller == "pid":
        _apply_pid(q, put, cfg, c.pid, model)

    tr = q.Trajectory()
    for axis in ("x", "y", "z", "psi"):
        tr_series = make_series(q, getattr(sc.trajectory, axis), f"trajectory.{axis}")
        setattr(tr, axis, tr_series)
    cfg.trajectory = tr
    cfg.mass = make_mass_profile(q, sc)
    cfg.disturbance = make_disturbance(q, sc)

    s = sc.sim
    put(cfg, "dt", s.dt, "sim.dt")
    put(cfg, "control_every", s.control_every, "sim.control_every")
    put(cfg, "duration", s.duration, "sim.duration")
    put(cfg, "record_interval", s.record_interval, "sim.record_interval")
    put(cfg, "x0_at_reference", sc.initial.at_reference, "initial.at_reference")
    if sc.initial.state is not None:
        put(cfg, "x0", _vec(sc.initial.state), "initial.state")
    meas = _get(cfg, "measurement", "measurement")
    if sc.measurement is not None:
        for f in dataclasses.fields(MeasurementSection):
            value = getattr(sc.measurement, f.name)
            put(meas, f.name, _vec(value) if isinstance(value, tuple) else value, f"measurement.{f.name}")
    put(meas, "sensor_offset", _vec(sc.vehicle.sensor_offset), "vehicle.sensor_offset")
    put(cfg, "measurement", meas, "measurement")
    lim = sc.limits
    for name in ("max_pos_err", "max_tilt", "max_rate"):
        put(cfg.limits, name, getattr(lim, name), f"limits.{name}")
    _apply_plant(q, put, cfg, sc.plant, sc.vehicle)

    issues = list(cfg.validate())
    if issues:
        path, msg = _relabel(str(issues[0]), sc)
        msg = _named_bounds(msg, cp.asmc, float(cp.model.mass))
        more = f" (and {len(issues) - 1} more issue{'s' if len(issues) > 2 else ''})" if len(issues) > 1 else ""
        raise ScenarioError(path, msg + more)
    return cfg
