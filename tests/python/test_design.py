"""The scaling law of quav_harness.design.scaling and the flights of quav_harness.design.flights
(docs/vehicles.md, "Gains for a vehicle")."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest

from quav_harness.design.flights import Conditions, fly, flight_names, flight_scenario
from quav_harness.design.scaling import scale_preset, time_scales
from quav_harness.scenario.files import builtin_preset_path, builtin_scenario, load_partial
from quav_harness.scenario.overlay import apply_preset, overlay_scenario
from quav_harness.scenario.schema import VehicleSection
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.scenario.vehicle_file import apply_vehicle, load_vehicle

quavctl = pytest.importorskip("quavctl")

ROBUST = "paper-vehicle-robust"


def _preset() -> dict[str, Any]:
    return load_partial(builtin_preset_path(ROBUST))


def _paper() -> VehicleSection:
    return load_vehicle("paper-quad")[0]


def _stretched(v: VehicleSection, k: float) -> VehicleSection:
    """The vehicle with time stretched by k: J k^2, g / k^2, drag per time unit / k, same mass and torques."""
    j, td, rd = v.inertia, v.trans_drag, v.rot_drag
    return dataclasses.replace(v, inertia=(j[0] * k * k, j[1] * k * k, j[2] * k * k), gravity=v.gravity / (k * k),
                               trans_drag=(td[0] / k, td[1] / k, td[2] / k), rot_drag=(rd[0] * k, rd[1] * k, rd[2] * k))


# ---------------------------------------------------------------- the law


def test_mapping_a_vehicle_onto_itself_is_the_identity_bit_for_bit() -> None:
    # GIVEN the robust preset WHEN mapped from the paper vehicle to the paper vehicle THEN unchanged
    p = _preset()
    assert scale_preset(p, _paper(), _paper()) == p


def test_a_time_stretched_vehicle_gets_every_ratio_equal_to_the_stretch() -> None:
    k = 2.0
    act = _preset()["controller"]["actuator"]
    to_act = {**act, "u1_max": act["u1_max"] / k ** 2}
    ts = time_scales(_paper(), _stretched(_paper(), k), act, to_act, 0.02, 0.02 * k)
    assert ts.k_axis == pytest.approx((k, k, k), rel=1e-12)
    assert ts.k_pos == pytest.approx(k, rel=1e-12) and ts.mass_ratio == 1.0


def test_gains_scale_with_their_dimension() -> None:
    # GIVEN a vehicle k = 2 times slower (lag 2x, same authority) and 1.5 times heavier at the same g
    k, mu = 2.0, 1.5
    p = _preset()
    src = _paper()
    heavy = dataclasses.replace(src, mass=src.mass * mu, inertia=(src.inertia[0] * mu, src.inertia[1] * mu,
                                                                  src.inertia[2] * mu))
    to_act = {**p["controller"]["actuator"], "u1_max": p["controller"]["actuator"]["u1_max"] * mu,
              "torque_max": [t * mu for t in p["controller"]["actuator"]["torque_max"]]}
    out = scale_preset(p, src, heavy, from_motor_tau=0.02, to_motor_tau=0.02 * k, to_actuator=to_act)
    a0, a1 = p["controller"], out["controller"]
    ph0, ph1 = a0["arsmc"]["phi"], a1["arsmc"]["phi"]
    # THEN rates divide by k, lam grows as k^alpha, the adaptation rates of b0, b1 as k^-3
    assert ph1["k1"] == pytest.approx(ph0["k1"] / k) and ph1["omega"] == pytest.approx(ph0["omega"] / k)
    assert ph1["lam"] == pytest.approx(ph0["lam"] * k ** ph0["alpha"])
    assert ph1["eta0"] == pytest.approx(ph0["eta0"] / k ** 3) and ph1["eta2"] == pytest.approx(ph0["eta2"] / k)
    assert ph1["alpha"] == ph0["alpha"] and ph1["beta"] == ph0["beta"] and ph1["nu"] == ph0["nu"]
    assert a1["td"]["eps"] == pytest.approx(a0["td"]["eps"] * k)
    # AND the position loop: c1, r / k; beta1, beta2 x mu / k^2 (forces and mass carry the mass)
    assert a1["asmc"]["c1"] == pytest.approx(a0["asmc"]["c1"] / k)
    assert a1["asmc"]["beta1"] == pytest.approx([b * mu / k ** 2 for b in a0["asmc"]["beta1"]])
    assert a1["asmc"]["beta2"] == pytest.approx([b * mu / k ** 2 for b in a0["asmc"]["beta2"]])
    assert a1["actuator"]["u1_max"] == pytest.approx(a0["actuator"]["u1_max"] * mu)


def test_beta2_carries_the_square_of_gravity() -> None:
    p = _preset()
    src = _paper()
    moon = dataclasses.replace(src, gravity=src.gravity / 2)
    to_act = {**p["controller"]["actuator"], "u1_max": p["controller"]["actuator"]["u1_max"] / 2}
    out = scale_preset(p, src, moon, to_actuator=to_act)
    # same thrust-to-weight and authority: only beta2 moves, by (g_from / g_to)^2 = 4
    assert out["controller"]["asmc"]["beta2"] == pytest.approx([4 * b for b in p["controller"]["asmc"]["beta2"]])
    assert out["controller"]["asmc"]["c1"] == p["controller"]["asmc"]["c1"]


def test_a_preset_without_actuator_limits_is_an_error() -> None:
    with pytest.raises(ValueError, match="actuator"):
        scale_preset({"controller": {"asmc": {"c1": 1.0}}}, _paper(), _paper())


# ---------------------------------------------------------------- the hand scaling check


def _case1_stretched(k: float) -> tuple[Any, Any]:
    """Paper case 1 (no disturbance) with the robust preset, and its time-stretched copy with the scaled preset."""
    base = overlay_scenario(builtin_scenario(1), {"sim": {"dt": 5e-4, "duration": 15.0, "record_interval": 1e-2},
                                                  "disturbance": {"kind": "none"}})
    p = _preset()
    one = apply_preset(base, builtin_preset_path(ROBUST))
    src = _paper()
    slow = _stretched(src, k)
    act = p["controller"]["actuator"]
    scaled = scale_preset(p, src, slow, from_motor_tau=0.02, to_motor_tau=0.02 * k,
                          to_actuator={**act, "u1_max": act["u1_max"] / k ** 2})
    sc = overlay_scenario(base, scaled, "scaled")
    traj = {ax: {"terms": [[a, w / k, ph] for a, w, ph in getattr(sc.trajectory, ax).terms]}
            for ax in ("x", "y", "z", "psi")}
    two = overlay_scenario(sc, {
        "sim": {"dt": 5e-4 * k, "duration": 15.0 * k, "record_interval": 1e-2 * k},
        "vehicle": {"inertia": list(slow.inertia), "gravity": slow.gravity, "trans_drag": list(slow.trans_drag),
                    "rot_drag": list(slow.rot_drag)},
        # the U_z floor left to the vehicle-relative default (0.05 N per kg of m_hat0: 0.1 N at 2 kg) is
        # a force: it shrinks with g / k^2 like every other
        "controller": {"uz_min": (base.controller.uz_min if base.controller.uz_min is not None
                                  else 0.05 * base.vehicle.mass) / k ** 2},
        "trajectory": traj,
        "mass": {"points": [[t * k, m] for t, m in (sc.mass.points or ())]},
    }, "stretched")
    return one, two


def test_the_scaled_preset_flies_the_stretched_case_with_the_same_errors_in_scaled_units() -> None:
    # GIVEN case 1 and the same case on a vehicle whose time runs k = 2 times slower
    k = 2.0
    one, two = _case1_stretched(k)
    s1 = quavctl.simulate_batch([to_sim_config(one, "asmc-arsmc")], threads=1,
                                summary=quavctl.SummaryParams(settle_s=5.0))
    s2 = quavctl.simulate_batch([to_sim_config(two, "asmc-arsmc")], threads=1,
                                summary=quavctl.SummaryParams(settle_s=5.0 * k))
    # WHEN flown with the preset and the preset scaled by the law THEN the errors are the same:
    # position [m], attitude [rad] and mass [kg] are dimensionless under the stretch
    assert not s1["diverged"][0] and not s2["diverged"][0]
    for key in ("max_abs_pos_err_after_settle", "max_abs_att_err_after_settle", "max_abs_mass_err_after_settle"):
        assert s2[key][0] == pytest.approx(s1[key][0], rel=1e-6, abs=1e-12), key
    assert s2["t_end"][0] == pytest.approx(k * s1["t_end"][0])


# ---------------------------------------------------------------- the user vehicle


def test_the_scaled_paper_preset_flies_the_nominal_cases_on_the_user_quad() -> None:
    # GIVEN the robust preset scaled by the law (no tuning) to user-quad-1300g
    user, _ = load_vehicle("user-quad-1300g")
    p = scale_preset(_preset(), _paper(), user)
    # WHEN it flies cases 1-3 nominally: the rigid body with its 20 ms lag at 500 Hz, no noise,
    # no delay, the sensor at the CoM
    cond = Conditions(rate_hz=500.0, delay_s=0.0, noise_level=0.0, sensor_offset_m=0.0, duration=30.0)
    scores = fly([flight_scenario(f"case{c}", "user-quad-1300g", p, cond) for c in (1, 2, 3)])
    # THEN every case flies: bounded, within 0.5 m after 5 s and m_hat within 5 % 3 s after each change
    # (measured: 0.099, 0.213, 0.238 m; m_hat 3.3, 4.3, 4.4 %; no torque on its limit)
    for s in scores:
        assert s.flies and s.pos_err_m < 0.3 and s.torque_duty < 0.01, s
    assert scores[0].pos_err_m < 0.12


#: shipped vehicle -> (rotor lag [s], the measured worst error after 5 s over cases 1-3 and the drop [m])
NOMINAL = {"paper-quad": (0.02, 0.050), "rotorpy-hummingbird": (0.005, 0.242), "crazyflie-2": (0.072, 0.657),
           "quad-h-800g": (0.03, 0.288)}


@pytest.mark.parametrize("name", sorted(NOMINAL))
def test_the_law_maps_the_paper_preset_to_each_shipped_vehicle(name: str) -> None:
    # GIVEN the robust preset scaled by the law alone to a shipped vehicle and its rotor lag
    tau, worst = NOMINAL[name]
    p = scale_preset(_preset(), _paper(), load_vehicle(name)[0], to_motor_tau=tau)
    cond = Conditions(rate_hz=500.0, motor_tau=tau, delay_s=0.0, noise_level=0.0, sensor_offset_m=0.0)
    # WHEN it flies cases 1-3 and the 30 % drop nominally on the rigid body
    scores = fly([flight_scenario(n, name, p, cond) for n in flight_names()])
    # THEN none diverges, no torque sits on its limit, the errors are the measured ones, and m_hat
    # is within 7 % 3 s after each change (measured 3.2-6.8 %)
    for s in scores:
        assert not s.diverged and s.torque_duty < 0.01 and s.mass_err_share < 0.07, s
    assert max(s.pos_err_m for s in scores) < 1.1 * worst
    # AND where the law leaves the vehicle as fast as the paper's (paper, Hummingbird) every flight
    # flies; the Crazyflie's 72 ms lag makes it 3.6 times slower, which flies case 1 (0.29 m) but
    # follows case 2 and 3's 1 rad/s climb 0.64-0.66 m off: those need the trajectory scaled too
    if name != "crazyflie-2":
        assert all(s.flies for s in scores)
    else:
        assert scores[0].pos_err_m < 0.5


# ---------------------------------------------------------------- the command


def test_design_writes_a_preset_and_a_report(tmp_path: Any) -> None:
    from quav_harness import cli

    # GIVEN the paper's own vehicle and a budget that lets one candidate fly (the scaled start)
    rc = cli.main(["design", "paper-quad", "--out", str(tmp_path), "--budget-min", "0.001", "--samples", "2",
                   "--jobs", "1", "-q"])
    assert rc == 0
    # THEN the start is the robust preset itself (the law on the same vehicle is the identity)
    start = load_partial(tmp_path / "start.toml")
    assert start == _preset()
    assert load_partial(tmp_path / "preset.toml") == start
    text = (tmp_path / "report.md").read_text()
    assert "k_phi, k_theta, k_psi = 1.000, 1.000, 1.000" in text and "**chosen**" in text
    assert "Wall time" in text


def test_a_30_gram_vehicle_without_m_hat_bounds_gets_the_defaults_scaled_to_it() -> None:
    # GIVEN the Crazyflie with no controller.asmc bounds (the old 0.1-100 kg were the 2 kg quad's)
    sc, _ = apply_vehicle(builtin_scenario(1), "crazyflie-2")
    # WHEN it is configured THEN m_hat0 = 27 g is accepted and the bounds in use are relative to
    # the vehicle's mass (position_asmc.hpp: 0.05 m and 50 m)
    cfg = to_sim_config(sc, "asmc-arsmc")
    used = quavctl.CascadeController(cfg.controller).params.asmc
    assert used.m_hat0 == pytest.approx(0.027)
    assert used.m_hat_min == pytest.approx(0.05 * 0.027) and used.m_hat_max == pytest.approx(50 * 0.027)
    # AND the paper's vehicle keeps the old bounds exactly
    paper = quavctl.CascadeController(to_sim_config(builtin_scenario(1), "asmc-arsmc").controller).params.asmc
    assert paper.m_hat_min == 0.1 and paper.m_hat_max == 100.0

# ---------------------------------------------------------------- authority from the rotors


def _with_rotors(v: VehicleSection, **kw: Any) -> VehicleSection:
    return overlay_scenario(builtin_scenario(1), {"vehicle": {**{
        "mass": v.mass, "inertia": list(v.inertia), "arm_length": v.arm_length, "gravity": v.gravity}, **kw}}).vehicle


def test_a_square_x_described_by_its_rotors_gets_the_same_authority_as_before() -> None:
    # GIVEN the user quad and the same quad with its rotors described: PX4's Quad X on its arm, the
    # default rotor constants (k_m / k_f 0.016 m) of thrust-to-weight 2
    user, _ = load_vehicle("user-quad-1300g")
    rotors = _with_rotors(user, frame="quad_x")
    act = _preset()["controller"]["actuator"]
    before = scale_preset(_preset(), _paper(), user)["controller"]["actuator"]
    after = scale_preset(_preset(), _paper(), rotors)["controller"]["actuator"]
    # WHEN the law measures them THEN the limits and the time scales are those of the square-X rule
    assert after["u1_max"] == pytest.approx(before["u1_max"], rel=1e-12)
    assert after["torque_max"] == pytest.approx(before["torque_max"], rel=1e-6)
    t0 = time_scales(_paper(), user, act, before)
    t1 = time_scales(_paper(), rotors, act, after)
    assert t1.authority_to == pytest.approx(t0.authority_to, rel=1e-6)
    assert t1.k_axis == pytest.approx(t0.k_axis, rel=1e-6) and t1.k_pos == pytest.approx(t0.k_pos, rel=1e-6)


def test_a_rectangular_h_frame_has_roll_and_pitch_authority_in_its_side_ratio() -> None:
    # GIVEN the paper's quad with its rotors on a 0.22 m (front-rear) by 0.30 m (left-right) H
    h = _with_rotors(_paper(), frame="quad_h", frame_size=[0.22, 0.30])
    act = _preset()["controller"]["actuator"]
    to = scale_preset(_preset(), _paper(), h)["controller"]["actuator"]
    ts = time_scales(_paper(), h, act, to)
    # THEN roll (lever ly / 2) has 0.30 / 0.22 times pitch's (lever lx / 2) authority, each from the
    # allocation: the rotors at 1/4 of the weight each, every rotor within [0, f_max]
    assert ts.authority_to[0] / ts.authority_to[1] == pytest.approx(0.30 / 0.22, rel=1e-6)
    f_h = _paper().mass * _paper().gravity / 4
    assert to["torque_max"][0] == pytest.approx(1.0 * (4 * f_h * 0.15) / (4 * f_h * 0.25 / 2 ** 0.5), rel=1e-6)
    assert ts.k_axis[0] < ts.k_axis[1]  # the wider axis is the faster one


def test_a_hexa_counts_its_six_rotors() -> None:
    # GIVEN the paper's quad with six rotors on the same arm (Hexa X), rotors of thrust-to-weight 2
    hexa = _with_rotors(_paper(), frame="hexa_x")
    act = _preset()["controller"]["actuator"]
    to = scale_preset(_preset(), _paper(), hexa)["controller"]["actuator"]
    ts = time_scales(_paper(), hexa, act, to)
    # THEN its authority is the allocation's: roll from the rotors' y-levers (2 at 0.25 m, 4 at 0.125 m),
    # pitch from the x-levers (4 at 0.2165 m), each rotor at f_h = m g / 6 with as much headroom
    alloc = quavctl.ControlAllocator(quavctl.RotorLayout.hexa_x(0.25, quavctl.Rotor(f_max=2 * 19.6 / 6)))
    auth = alloc.authority(19.6)
    paper_auth = quavctl.ControlAllocator(quavctl.RotorLayout.paper_x(0.25, quavctl.Rotor(f_max=9.8))).authority(19.6)
    for i in range(3):
        assert to["torque_max"][i] == pytest.approx(act["torque_max"][i] * auth[i] / paper_auth[i], rel=1e-9)
        assert ts.authority_to[i] == pytest.approx(to["torque_max"][i] / _paper().inertia[i], rel=1e-9)
    # by hand: the min-norm roll share of rotor k is y_k / sum(y^2), so the rotors at +-90 deg
    # (|y| = 0.25 m) reach their limit first: f_h sum(y^2) / max|y|, sum(y^2) = 2 0.25^2 + 4 0.125^2
    f_h = 19.6 / 6
    assert auth[0] == pytest.approx(f_h * (2 * 0.25 ** 2 + 4 * 0.125 ** 2) / 0.25, rel=1e-6)
    assert auth[1] == pytest.approx(f_h * 4 * (0.25 * 3 ** 0.5 / 2), rel=1e-6)  # x_k = +-0.2165 m on 4 rotors
    assert to["u1_max"] == pytest.approx(act["u1_max"], rel=1e-12)  # the same thrust-to-weight 2


# ---------------------------------------------------------------- the judged flights fly the vehicle as it is


def test_the_judged_flights_fly_the_vehicles_realistic_limits_and_its_rotors() -> None:
    cond = Conditions(rate_hz=500.0, motor_tau=0.08)
    # GIVEN a preset with its own, looser limits (tilt 1.0, no mixer)
    p = scale_preset(_preset(), _paper(), load_vehicle("hexa-sprayer-25kg")[0], to_motor_tau=0.08)
    assert p["controller"]["actuator"]["tilt_max"] == 1.0 and "mixer" not in p["controller"]
    # WHEN the paper's quad and the sprayer fly a judged flight
    paper = flight_scenario("case1", "paper-quad", _preset(), Conditions())
    sprayer = flight_scenario("case2", "hexa-sprayer-25kg", p, cond)
    # THEN the realistic limits win, as in the robustness draws: tilt 0.6 rad and the motor mixer
    for sc in (paper, sprayer):
        assert sc.controller.actuator is not None and sc.controller.actuator.tilt_max == 0.6
        assert sc.controller.mixer is not None and sc.controller.mixer.enabled
    assert paper.controller.actuator is not None and paper.controller.actuator.torque_max == (1.0, 1.0, 0.3)
    # AND the sprayer flies its six rotors in the plant and allocates to them in the controller
    cfg = to_sim_config(sprayer, "asmc-arsmc")
    assert cfg.rigid_body.layout.count == 6 and cfg.controller.mixer.layout.count == 6
    assert sprayer.plant.k_f is None
    # AND its tank is one more judged flight: case 1's trajectory, the payload drained over 240 s
    assert flight_names("hexa-sprayer-25kg") == flight_names() + ("drain",)
    drain = flight_scenario("drain", "hexa-sprayer-25kg", p, cond)
    assert drain.mass.points == ((0.0, 25.0), (5.0, 25.0), (245.0, 15.0)) and drain.sim.duration == 255.0


def test_the_paper_quad_with_an_untold_offset_diverged_only_without_its_mixer() -> None:
    # GIVEN case 1 at 500 Hz without noise, the sensor 2 cm below the CoM and not told (paper-vehicle-robust)
    cond = Conditions(rate_hz=500.0, noise_level=0.0, sensor_offset_m=0.02)
    now = flight_scenario("case1", "paper-quad", _preset(), cond)
    # the judged flights as they were: the preset's own limits, no mixer (the plant clips each rotor)
    before = overlay_scenario(now, {"controller": {"actuator": _preset()["controller"]["actuator"],
                                                   "mixer": {"enabled": False}}})
    r = quavctl.simulate_batch([to_sim_config(sc, "asmc-arsmc") for sc in (before, now)], threads=1,
                               columns=["t", "x", "y", "z", "x_d", "y_d", "z_d", "m", "m_hat", "theta_cmd"])
    # THEN both fly the offset's limit cycle (the tilt command swings up to 0.58 rad at 2.6 Hz, both
    # measured by scripts/offset_mixer.py), but without the mixer a rotor leaves its range in most
    # steps (measured 86 %) and, near 1 kg, the vehicle diverges (measured at 26.5 s); through the
    # mixer no rotor is clipped and it stays within 0.06 m (measured 0.053 m)
    assert bool(r["diverged"][0]) and 24.0 < float(r["divergence_time"][0]) < 29.0
    assert float(r["rotor_clip_steps"][0]) > 0.5 * float(r["control_steps"][0])
    assert not bool(r["diverged"][1]) and float(r["rotor_clip_steps"][1]) == 0
    for i in (0, 1):
        d = r["data"][i][: int(r["rows"][i])]
        assert 0.4 < float(abs(d[(d[:, 0] > 5) & (d[:, 0] < 20), 9]).max()) < 0.7
    s = fly([now])[0]
    assert not s.diverged and s.pos_err_m < 0.06


def _tilt_swing(r: dict[str, Any], i: int) -> float:
    d = r["data"][i][: int(r["rows"][i])]
    w = d[(d[:, 0] > 5) & (d[:, 0] < 20)]
    return float(max(abs(w[:, 1]).max(), abs(w[:, 2]).max()))


def test_the_untold_offsets_cycle_runs_through_the_velocity_and_a_slower_position_loop_removes_it() -> None:
    # GIVEN case 1 at 500 Hz without noise, the sensor 2 cm below the CoM and not told (paper-vehicle-robust)
    cond = Conditions(rate_hz=500.0, noise_level=0.0, sensor_offset_m=0.02)
    robust = flight_scenario("case1", "paper-quad", _preset(), cond)
    offset = flight_scenario("case1", "paper-quad", load_partial(builtin_preset_path("paper-vehicle-robust-offset")),
                             cond)
    cfgs = [to_sim_config(sc, "asmc-arsmc") for sc in (robust, robust, robust, offset)]
    # WHEN the offset moves only the measured position (1) or only the measured velocity (2)
    cfgs[1].measurement.offset_channels = 1
    cfgs[2].measurement.offset_channels = 2
    r = quavctl.simulate_batch(cfgs, threads=1, columns=["t", "phi_cmd", "theta_cmd"])
    # THEN the velocity path alone carries the limit cycle (tilt command swing measured 0.58 rad with
    # both, 0.03 with the position alone, 0.60 with the velocity alone: scripts/offset_loop.py --table paths)
    swings = [_tilt_swing(r, i) for i in range(4)]
    assert swings[0] > 0.5 and swings[1] < 0.06 and swings[2] > 0.5
    # AND paper-vehicle-robust-offset (the position loop 1.5 times slower) does not cycle at 2 cm (measured
    # 0.06 rad, --pos-stretch 1.5) and flies the judged flight within 0.06 m
    assert swings[3] < 0.1
    s = fly([offset])[0]
    assert not s.diverged and s.pos_err_m < 0.06
    # AND the preset is paper-vehicle-robust with the position loop stretched by the law's table
    from quav_harness.design.command import candidate_preset
    shipped = load_partial(builtin_preset_path("paper-vehicle-robust-offset"))
    made = candidate_preset(_preset(), 1.0, 1.5, 1.0)
    for key in ("c1", "r", "beta1", "beta2"):
        assert shipped["controller"]["asmc"][key] == pytest.approx(made["controller"]["asmc"][key], rel=1e-12)
    assert shipped["controller"]["arsmc"] == _preset()["controller"]["arsmc"]
    assert shipped["controller"]["td"] == _preset()["controller"]["td"]


def test_a_rates_judged_flights_read_as_one_cell() -> None:
    # GIVEN two bounded judged flights (one within every criterion) and one that diverged
    import math

    from quav_harness.design.flights import FlightScore, judged_cell

    good = FlightScore("case1", False, 0.12, 0.04, 0.0)
    slow = FlightScore("case2", False, 0.61, 0.031, 0.0)
    lost = FlightScore("case3", True, math.inf, math.inf, 0.0)
    # THEN the cell counts what flies, gives the worst of the bounded ones and the divergences
    assert judged_cell([good, slow, lost]) == "1/3; 0.610 m; 4.0 %; 1 diverge"
    assert judged_cell([lost]) == "0/1; -; -; 1 diverge"
    assert judged_cell([good]) == "1/1; 0.120 m; 4.0 %"


def test_the_rate_filter_moves_with_the_attitude_time_scale_and_reaches_the_controller() -> None:
    from quav_harness.design.command import candidate_preset

    # GIVEN the robust preset with a 5 ms rate filter, mapped to a vehicle k = 2 times slower (its lag)
    k = 2.0
    p = _preset()
    p["controller"]["arsmc"]["rate_filter_tau"] = 0.005
    out = scale_preset(p, _paper(), _paper(), from_motor_tau=0.02, to_motor_tau=0.02 * k)
    # THEN the filter's time constant is a time: x k_rp
    assert out["controller"]["arsmc"]["rate_filter_tau"] == pytest.approx(0.005 * k)
    # AND a design candidate adds it to the start before stretching the attitude loop by k_att
    cand = candidate_preset(_preset(), 0.8, 1.0, rate_filter_tau=0.01)
    assert cand["controller"]["arsmc"]["rate_filter_tau"] == pytest.approx(0.008)
    assert "rate_filter_tau" not in candidate_preset(_preset(), 0.8, 1.0)["controller"]["arsmc"]
    assert "rate_filter_tau" not in _preset()["controller"]["arsmc"], "the start is left alone"
    cfg = to_sim_config(flight_scenario("case1", "paper-quad", cand, Conditions()), "asmc-arsmc")
    assert cfg.controller.arsmc.rate_filter_tau == pytest.approx(0.008)


def test_the_rate_filter_takes_the_rate_noise_out_of_m_hat_on_the_h_quad() -> None:
    # GIVEN the H quad's case 2 at 500 Hz with the law's scaled start (paper-vehicle-robust mapped to it, 30 ms of
    # lag) and the study's rate noise alone (0.1 rad/s; no offset, no delay): the noise that moved its m_hat most
    # (docs/vehicles.md, judged_flight_factors.py)
    p = scale_preset(_preset(), _paper(), load_vehicle("quad-h-800g")[0], to_motor_tau=0.03)
    cond = Conditions(rate_hz=500.0, motor_tau=0.03, sensor_offset_m=0.0, delay_s=0.0)

    def worst(tau: float) -> tuple[float, float]:
        q = dict(p, controller={**p["controller"], "arsmc": {**p["controller"]["arsmc"], "rate_filter_tau": tau}})
        sc = overlay_scenario(flight_scenario("case2", "quad-h-800g", q, cond),
                              {"measurement": {"pos_std": 0.0, "vel_std": 0.0, "att_std": 0.0}}, "rate noise only")
        f = fly([sc])[0]
        assert not f.diverged
        return f.mass_err_share, f.pos_err_m

    # WHEN it flies without and with the rate filter design tries (5 ms on the paper's quad x k_rp = 2.46)
    m_plain, e_plain = worst(0.0)
    m_filt, e_filt = worst(0.005 * 2.46)
    # THEN m_hat's worst error falls from 13.9 % to 4.7 % and the worst position error from 0.354 to 0.309 m
    assert m_plain > 0.12 and m_filt < 0.055
    assert e_filt < 0.33 and e_plain < 0.37


def test_the_rank_puts_flying_first_then_m_hat_and_not_the_comparison_laws() -> None:
    from quav_harness.design.command import Candidate, McScore
    from quav_harness.design.flights import FlightScore

    def cand(masses: list[float], mc: McScore, pos: float = 0.2) -> Candidate:
        fs = [FlightScore(f"f{i}", False, pos, m, 0.0) for i, m in enumerate(masses)]
        return Candidate(k_att=1.0, k_pos=1.0, rate_filter_tau=0.0, preset={}, flights={500.0: fs}, mc=[mc])

    # GIVEN a candidate whose four judged flights all fly but whose ARSMC flies 16 of 20 draws, and one with one
    # judged flight over the m_hat criterion (within 0.5 m) whose ARSMC flies 19
    all_fly = cand([0.04] * 4, McScore(500.0, 20, 16, 0, others_flies=20, any_flies=20))
    robust = cand([0.04, 0.04, 0.04, 0.07], McScore(500.0, 20, 19, 0, others_flies=17, any_flies=20))
    # THEN flying comes first: 4 of 20 draws that do not fly (0.2) against 1 of 20 (0.05), m_hat after
    assert robust.rank() < all_fly.rank()
    # AND a judged flight not within 0.5 m counts like a draw that does not fly, one that misses m_hat does not
    near = cand([0.04] * 4, McScore(500.0, 20, 20, 0, 20, 20), pos=0.6)
    assert all_fly.rank() < near.rank()
    assert cand([0.04] * 4, McScore(500.0, 20, 20, 0, 20, 20)).rank() < cand([0.06] * 4, McScore(500.0, 20, 20, 0, 20, 20)).rank()
    # AND the comparison laws are not ranked on: the same ARSMC draws rank alike whatever SMC and BSMC fly
    assert (cand([0.04] * 4, McScore(500.0, 20, 18, 0, others_flies=20, any_flies=20)).rank()
            == cand([0.04] * 4, McScore(500.0, 20, 18, 0, others_flies=5, any_flies=18)).rank())
    # AND among candidates that fail alike the one nearer the criteria wins (its margin: 1.4 < 1.8)
    a = cand([0.07] * 4, McScore(500.0, 20, 20, 0, 20, 20))
    b = cand([0.09] * 4, McScore(500.0, 20, 20, 0, 20, 20))
    assert a.rank() < b.rank()
    # AND a divergence in the draws outranks everything
    c = cand([0.5] * 4, McScore(500.0, 20, 10, 0, 20, 20), pos=0.9)
    d = cand([0.01] * 4, McScore(500.0, 20, 20, 1, 20, 20), pos=0.1)
    assert c.rank() < d.rank()
