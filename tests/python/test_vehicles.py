"""The vehicle description (docs/vehicles.md): m_hat0 from the vehicle, the inertia tensor, the
sensor point and its correction, vehicle files with --vehicle, relative robustness draws, and
the PID design for a vehicle."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from quav_harness.scenario.files import builtin_scenario, loads_scenario
from quav_harness.scenario.overlay import apply_preset, overlay_scenario
from quav_harness.scenario.schema import Scenario, ScenarioError
from quav_harness.scenario.sim_config import scenario_warnings, to_sim_config
from quav_harness.scenario.vehicle import inertia_tensor, model_inertia, scale_limits
from quav_harness.scenario.vehicle_file import apply_vehicle, load_vehicle, shipped_vehicles

quavctl = pytest.importorskip("quavctl")


# ---------------------------------------------------------------- m_hat0 follows the vehicle

def test_a_file_with_only_the_mass_flies_that_mass_with_m_hat0_equal_to_it() -> None:
    # GIVEN a scenario that says only vehicle.mass = 1.3
    sc = loads_scenario("[vehicle]\nmass = 1.3\n")
    cfg = to_sim_config(sc, "asmc-arsmc")
    # THEN the plant, the controller's model and m_hat0 all carry 1.3 kg, and the flown mass is 1.3 kg
    assert cfg.plant.mass == 1.3
    assert cfg.controller.model.mass == 1.3
    assert cfg.controller.asmc.m_hat0 == 1.3
    assert cfg.mass(0.0) == 1.3 and cfg.mass(20.0) == 1.3
    assert scenario_warnings(sc) == []


def test_m_hat0_follows_the_controller_model_and_an_explicit_value_wins() -> None:
    sc = loads_scenario("[vehicle]\nmass = 1.3\n[controller.model]\nmass = 1.5\n")
    assert to_sim_config(sc, "asmc-arsmc").controller.asmc.m_hat0 == 1.5
    sc = loads_scenario("[vehicle]\nmass = 1.3\n[controller.asmc]\nm_hat0 = 1.1\n")
    assert to_sim_config(sc, "asmc-arsmc").controller.asmc.m_hat0 == 1.1


def test_a_mass_profile_that_starts_elsewhere_warns_once() -> None:
    sc = loads_scenario("[vehicle]\nmass = 1.3\n[mass]\npoints = [[0, 2.0], [10, 1.0]]\n")
    (w,) = scenario_warnings(sc)
    assert "controller.asmc.m_hat0" in w and "1.3" in w and "2 kg" in w
    # an explicit m_hat0 is the author's choice: no warning
    sc = loads_scenario("[vehicle]\nmass = 1.3\n[controller.asmc]\nm_hat0 = 2.0\n[mass]\npoints = [[0, 2.0]]\n")
    assert scenario_warnings(sc) == []


def test_the_paper_cases_keep_m_hat0_two_kilograms() -> None:
    for case in (1, 2, 3):
        sc = builtin_scenario(case)
        assert sc.controller.asmc.m_hat0 is None  # the case files no longer repeat the vehicle's mass
        assert to_sim_config(sc, "asmc-arsmc").controller.asmc.m_hat0 == 2.0
        assert scenario_warnings(sc) == []


# ---------------------------------------------------------------- the inertia tensor

def _vehicle(**kw: object) -> Scenario:
    return overlay_scenario(Scenario(), {"vehicle": kw})


def test_products_of_inertia_make_the_full_tensor_and_the_model_takes_its_diagonal() -> None:
    sc = _vehicle(inertia=[0.012, 0.009, 0.018], inertia_products=[1e-4, -2e-4, 3e-4])
    t = inertia_tensor(sc.vehicle)
    assert np.allclose(t, [[0.012, 1e-4, -2e-4], [1e-4, 0.009, 3e-4], [-2e-4, 3e-4, 0.018]], rtol=0, atol=1e-15)
    assert model_inertia(sc.vehicle) == (0.012, 0.009, 0.018)
    assert np.allclose(to_sim_config(sc, "asmc-arsmc").controller.model.inertia, [0.012, 0.009, 0.018])


def test_principal_moments_rotated_into_the_body_frame() -> None:
    # GIVEN principal moments (1, 2, 2.5) e-2 with axes yawed 90 deg from the body's
    sc = _vehicle(inertia=[0.01, 0.02, 0.025], principal_axes=[0.0, 0.0, math.pi / 2])
    t = inertia_tensor(sc.vehicle)
    # THEN the body x axis is the principal y axis and vice versa; eigenvalues are kept
    assert np.allclose(np.diag(t), [0.02, 0.01, 0.025], atol=1e-15)
    assert np.allclose(np.linalg.eigvalsh(t), [0.01, 0.02, 0.025], atol=1e-15)
    # and a 30 deg roll of the principal axes couples y and z
    t = inertia_tensor(_vehicle(inertia=[0.01, 0.02, 0.025], principal_axes=[math.pi / 6, 0.0, 0.0]).vehicle)
    assert t[1, 2] == pytest.approx((0.02 - 0.025) * math.sin(math.pi / 6) * math.cos(math.pi / 6), abs=1e-15)


@pytest.mark.parametrize(("kw", "field", "words"), [
    ({"inertia": [0.01, 0.01, 0.01], "inertia_products": [0.02, 0, 0]}, "vehicle.inertia_products",
     "not positive definite"),
    ({"inertia": [0.01, 0.01, 0.05]}, "vehicle.inertia", "no rigid body"),
    ({"inertia": [0.01, 0.01, 0.01], "inertia_products": [0, 0, 0], "principal_axes": [0, 0, 0]},
     "vehicle.principal_axes", "exclusive"),
])
def test_an_impossible_inertia_is_an_error_naming_the_field(kw: dict[str, object], field: str, words: str) -> None:
    sc = _vehicle(**kw)
    with pytest.raises(ScenarioError) as ei:
        to_sim_config(sc, "asmc-arsmc")
    assert ei.value.field == field and words in str(ei.value)


# ---------------------------------------------------------------- the sensor point

def _tuned_case1_on_rotors(offset: float, correction: float) -> dict[str, float]:
    sc = apply_preset(builtin_scenario(1), "paper-vehicle-tuned.toml")
    sc = overlay_scenario(sc, {
        "sim": {"duration": 15.0, "dt": 2e-4, "control_every": 10, "record_interval": 0.01},  # 500 Hz
        "plant": {"model": "rigid_body", "motor_tau": 0.02},
        "vehicle": {"sensor_offset": [0.0, 0.0, offset]},
        "measurement": {"offset_correction": [0.0, 0.0, correction], "vel_std": 0.02, "rate_std": 0.02,
                        "delay_s": 0.005},
    })
    s = quavctl.simulate_batch([to_sim_config(sc, "asmc-arsmc")], threads=1,
                               summary=quavctl.SummaryParams(settle_s=5.0))
    return {"diverged": float(s["diverged"][0]), "torque_share": float(s["torque_sat_steps"][0] / s["control_steps"][0])}


def test_a_sensor_below_the_com_chatters_the_tuned_cascade_and_the_correction_removes_it() -> None:
    # GIVEN the tuned preset on the rigid body (20 ms lag, 500 Hz, 5 ms delay, noise)
    at_com = _tuned_case1_on_rotors(0.0, 0.0)
    below = _tuned_case1_on_rotors(-0.02, 0.0)
    corrected = _tuned_case1_on_rotors(-0.02, -0.02)
    # WHEN the IMU is 2 cm below the CoM and the autopilot is not told THEN the lever-arm velocity
    # drives the torques onto their limits most of the flight (measured 63 %, against 1 % at the CoM)
    assert not at_com["diverged"] and at_com["torque_share"] < 0.03
    assert below["torque_share"] > 0.4
    # WHEN it is told (EKF2_IMU_POS) THEN the flight is the at-CoM one again (measured 1.2 %)
    assert not corrected["diverged"] and corrected["torque_share"] < 0.03


def test_delay_in_seconds_reaches_the_simulator_and_excludes_periods() -> None:
    sc = loads_scenario("[measurement]\ndelay_s = 0.005\n[sim]\ncontrol_every = 5\n")
    cfg = to_sim_config(sc, "asmc-arsmc")
    assert cfg.measurement.delay_s == 0.005
    with pytest.raises(ScenarioError) as ei:
        to_sim_config(loads_scenario("[measurement]\ndelay_s = 0.005\ndelay = 2\n"), "asmc-arsmc")
    assert ei.value.field == "measurement.delay_s"
    with pytest.raises(ScenarioError) as ei:  # 0.1 s is 1000 periods of 0.1 ms: more than 64
        to_sim_config(loads_scenario("[measurement]\ndelay_s = 0.1\n"), "asmc-arsmc")
    assert ei.value.field == "measurement.delay_s" and "64" in str(ei.value)


# ---------------------------------------------------------------- vehicle files

def test_shipped_vehicles_load_by_name() -> None:
    assert {"paper-quad", "user-quad-1300g"} <= set(shipped_vehicles())
    v, path = load_vehicle("user-quad-1300g")
    assert v.mass == 1.3 and v.sensor_offset == (0.0, 0.0, -0.02) and path.name == "user-quad-1300g.toml"
    # the paper's vehicle file is the schema's default vehicle
    assert load_vehicle("paper-quad.toml")[0] == Scenario().vehicle


def test_a_vehicle_file_holds_only_a_vehicle(tmp_path: Path) -> None:
    f = tmp_path / "v.toml"
    f.write_text("[vehicle]\nmass = 1.0\n[controller.asmc]\nc1 = 3\n")
    with pytest.raises(ScenarioError) as ei:
        load_vehicle(f)
    assert ei.value.field == "controller"
    with pytest.raises(ScenarioError) as ei:
        load_vehicle("no-such-vehicle")
    assert "paper-quad" in str(ei.value)  # the error lists the shipped ones


@pytest.mark.parametrize("body, field", [("mass = -1.3", "vehicle.mass"), ("mass = 1.3\narm_length = 0", "vehicle.arm_length")])
def test_a_vehicle_out_of_the_models_range_is_one_line_for_every_command(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                                      body: str, field: str) -> None:
    from quav_harness import cli

    # GIVEN a vehicle file whose mass or arm the model cannot take
    f = tmp_path / "v.toml"
    f.write_text(f"[vehicle]\n{body}\n")
    # WHEN it is loaded, THEN the error names the file and the field (design used to say "math domain error")
    with pytest.raises(ScenarioError) as ei:
        load_vehicle(f)
    assert ei.value.field == field and str(f) in str(ei.value) and "allowed range" in str(ei.value)
    # AND design, which scales gains by it before anything flies, gives that one line and exit 2
    rc = cli.main(["design", str(f), "--out", str(tmp_path / "out"), "--samples", "0", "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and field in err and err.count("\n") == 1, err


def test_apply_vehicle_scales_the_mass_profile_and_replaces_the_model() -> None:
    sc = builtin_scenario(1)  # 2 kg, sowing 2 -> 1 kg
    out, notes = apply_vehicle(sc, "user-quad-1300g")
    cfg = to_sim_config(out, "asmc-arsmc")
    k = 1.3 / 2.0
    for t in (0.0, 10.0, 30.0):
        assert cfg.mass(t) == pytest.approx(k * to_sim_config(sc, "asmc-arsmc").mass(t), rel=1e-12)
    assert cfg.controller.asmc.m_hat0 == 1.3 and cfg.controller.model.mass == 1.3
    assert np.allclose(cfg.measurement.sensor_offset, [0, 0, -0.02])
    assert any("scaled by 0.65" in n for n in notes)
    assert scenario_warnings(out) == []


# ---------------------------------------------------------------- robustness relative to the vehicle

def test_realistic_limits_are_the_paper_ones_for_the_paper_vehicle_and_scale_with_weight_and_arm() -> None:
    from quav_harness.scenario.files import builtin_preset_path, load_partial

    lim = load_partial(builtin_preset_path("realistic-vehicle"))
    assert scale_limits(lim, Scenario().vehicle) == lim
    v = load_vehicle("user-quad-1300g")[0]
    out = scale_limits(lim, v)
    w = 1.3 * 9.81 / (2 * 9.8)
    act, mix = out["controller"]["actuator"], out["controller"]["mixer"]
    assert act["u1_max"] == pytest.approx(39.2 * w)
    assert act["torque_max"] == pytest.approx([w * 0.225 / 0.25, w * 0.225 / 0.25, 0.3 * w])
    assert mix["f_max"] == pytest.approx(9.8 * w) and act["tilt_max"] == lim["controller"]["actuator"]["tilt_max"]


def test_robustness_draws_masses_relative_to_the_vehicle_and_the_sensor_offset() -> None:
    from quav_harness.studies.robustness import StudySettings, draw_sample, sample_config

    base = draw_sample(2024, 3)
    scaled = draw_sample(2024, 3, mass_scale=0.65, sensor_offset_max=0.03)
    # masses scale with the vehicle; every other draw is the same sample's
    assert [m for _, m in scaled.mass_points] == pytest.approx([0.65 * m for _, m in base.mass_points], rel=1e-15)
    assert dataclasses.replace(scaled, mass_points=base.mass_points, sensor_offset=None) == base
    assert base.sensor_offset is None and scaled.sensor_offset is not None
    offsets = [draw_sample(2024, k, sensor_offset_max=0.03).sensor_offset for k in range(200)]
    dist = np.array([math.hypot(*o) for o in offsets if o is not None])
    assert dist.max() <= 0.03 and dist.min() < 0.003 and dist.max() > 0.027  # uniform in [0, 3 cm]
    # the study with --vehicle flies that vehicle with the drawn masses and the drawn offset
    st = StudySettings(vehicle=str(load_vehicle("user-quad-1300g")[1]), sensor_offset_max=0.03)
    s = draw_sample(st.seed, 3, **st.draw_args())
    cfg = sample_config(s, "asmc-arsmc", st)
    assert cfg.plant.mass == 1.3 and cfg.controller.asmc.m_hat0 == 1.3
    assert cfg.mass(0.0) == pytest.approx(s.mass_points[0][1])
    assert np.allclose(cfg.measurement.sensor_offset, s.sensor_offset)
    assert cfg.controller.actuator.u1_max == pytest.approx(39.2 * 1.3 * 9.81 / 19.6)


def test_the_study_flies_a_vehicle_that_describes_its_rotors_on_them() -> None:
    # GIVEN the H quad (a rotor description) and the study's rotor-lag draws
    from quav_harness.scenario.vehicle_limits import rotor_capability, vehicle_limits
    from quav_harness.studies.robustness import StudySettings, draw_sample, sample_config

    v, path = load_vehicle("quad-h-800g")
    st = StudySettings(vehicle=str(path), motor_tau_max=0.05)
    s = draw_sample(st.seed, 1, **st.draw_args())
    assert s.motor_tau is not None
    # WHEN a draw becomes a flight THEN the rigid body flies the described rotors (no [plant] rotor
    # keys, which such a vehicle refuses) and the controller the limits its rotors give
    cfg = sample_config(s, "asmc-arsmc", st)
    assert cfg.plant_model == quavctl.PlantModel.rigid_body
    rotors = cfg.rigid_body.layout.rotors
    assert len(rotors) == 4 and all(r.motor_tau == pytest.approx(s.motor_tau) for r in rotors)
    assert {(round(abs(r.position[0]), 6), round(abs(r.position[1]), 6)) for r in rotors} == {(0.11, 0.15)}  # the H: 0.22 x 0.30 m
    act = vehicle_limits(v)["controller"]["actuator"]
    assert cfg.controller.actuator.u1_max == pytest.approx(act["u1_max"])
    assert list(cfg.controller.actuator.torque_max) == pytest.approx(act["torque_max"])
    paper = rotor_capability(load_vehicle("paper-quad")[0])
    ratio = [b / a for a, b in zip(paper.authority, rotor_capability(v).authority)]
    assert list(cfg.controller.actuator.torque_max) == pytest.approx([1.0 * ratio[0], 1.0 * ratio[1], 0.3 * ratio[2]])
    assert ratio[0] != pytest.approx(ratio[1], rel=0.05)  # roll and pitch differ on an H frame


def test_the_paper_study_is_unchanged_by_the_new_factors() -> None:
    from quav_harness.studies.robustness import StudySettings, sample_config

    st = StudySettings()
    assert st.draw_args() == {"motor_tau_max": 0.0, "mass_scale": 1.0, "sensor_offset_max": 0.0}
    from quav_harness.studies.robustness import draw_sample
    cfg = sample_config(draw_sample(st.seed, 0), "asmc-arsmc", st)
    assert np.all(np.asarray(cfg.measurement.sensor_offset) == 0.0) and cfg.controller.asmc.m_hat0 == 2.0


# ---------------------------------------------------------------- the rotors in the description

@pytest.mark.parametrize(("text", "field", "words"), [
    ("[[vehicle.rotors]]\nposition = [0.1, 0, 0]\nspin = 'ccw'\n", "vehicle.rotors", "4 to 8"),
    ("[vehicle]\nframe = 'quad_h'\n", "vehicle.frame_size", "needs"),
    ("[vehicle]\nframe_size = [0.3, 0.2]\n", "vehicle.frame_size", "only used"),
    ("[vehicle]\nframe = 'tri'\n", "vehicle.frame", "choose one of"),
    ("".join("[[vehicle.rotors]]\nposition = [0.1, 0, 0]\n" for _ in range(4)), "vehicle.rotors[0].spin", "missing"),
    ("".join("[[vehicle.rotors]]\nposition = [0, 0, 0]\nspin = 'cw'\n" for _ in range(4))
     + "".join("[[vehicle.px4_rotors]]\n" for _ in range(4)), "vehicle.px4_rotors", "exclusive"),
    ("".join("[[vehicle.rotors]]\nposition = [0, 0, 0]\nspin = 'up'\n" for _ in range(4)), "vehicle.rotors[0].spin",
     "choose one of"),
])
def test_a_bad_rotor_description_names_the_key(text: str, field: str, words: str) -> None:
    with pytest.raises(ScenarioError) as ei:
        loads_scenario(text)
    assert ei.value.field == field and words in str(ei.value), str(ei.value)


def _layout_of(text: str) -> object:
    cfg = to_sim_config(loads_scenario(text + "\n[plant]\nmodel = 'rigid_body'\n"), "asmc-arsmc")
    return cfg.rigid_body.layout


def test_the_described_rotors_reach_the_plant_and_the_mixer() -> None:
    # GIVEN a hexa of 2 kg: THEN the rigid body flies six rotors of thrust-to-weight 2 (2 m g / 6 each)
    lay = _layout_of("[vehicle]\nframe = 'hexa_x'\n[vehicle.rotor]\nmotor_tau = 0.03\n")
    assert lay.count == 6
    assert [r.f_max for r in lay.rotors] == pytest.approx([2 * 2.0 * 9.8 / 6] * 6)
    assert all(r.motor_tau == 0.03 for r in lay.rotors)
    # [plant] motor_tau is every rotor's lag (the studies draw it)
    cfg = to_sim_config(loads_scenario("[vehicle]\nframe = 'hexa_x'\n[plant]\nmodel = 'rigid_body'\n"
                                       "motor_tau = 0.01\n"), "asmc-arsmc")
    assert all(r.motor_tau == 0.01 for r in cfg.rigid_body.layout.rotors)
    # the controller's mixer allocates to the rotors of the controller's vehicle
    cfg = to_sim_config(loads_scenario("[vehicle]\nframe = 'hexa_x'\n[controller.mixer]\nenabled = true\n"),
                        "asmc-arsmc")
    assert cfg.controller.mixer.layout.count == 6
    # rotor constants in [plant] are refused when [vehicle] describes its rotors
    with pytest.raises(ScenarioError) as ei:
        to_sim_config(loads_scenario("[vehicle]\nframe = 'hexa_x'\n[plant]\nmodel = 'rigid_body'\nk_f = 2e-5\n"),
                      "asmc-arsmc")
    assert ei.value.field == "plant.k_f"


def test_px4_parameters_copied_over_give_the_named_quad_x() -> None:
    # GIVEN PX4's Quad X CA_ROTORn_* (FRD, KM > 0 counter-clockwise) for arm 0.25 m
    a = 0.25 / math.sqrt(2)
    px4 = [(a, a, 0.05), (-a, -a, 0.05), (a, -a, -0.05), (-a, a, -0.05)]  # 1 FR ccw, 2 RL ccw, 3 FL cw, 4 RR cw
    text = "[vehicle]\n[vehicle.rotor]\nk_m = 5e-7\n" + "".join(
        f"[[vehicle.px4_rotors]]\npx = {x}\npy = {y}\nkm = {km}\nct = 9.8\n" for x, y, km in px4)
    lay = _layout_of(text)
    named = quavctl.RotorLayout.quad_x(0.25, quavctl.Rotor(k_f=1e-5, k_m=5e-7, f_max=9.8))
    assert np.allclose(lay.effectiveness(), named.effectiveness(), atol=1e-12)


RECT_CASE1_ERR_M = 1.0  # measured below; set near it


def test_a_rectangular_quad_flies_case_1_on_the_rigid_body() -> None:
    # GIVEN a 2 kg quad whose rotors form a 0.40 x 0.28 m rectangle, 20 ms lag, the realistic limits
    sc = apply_preset(builtin_scenario(1), "paper-vehicle-tuned.toml")
    sc = overlay_scenario(sc, {"vehicle": {"frame": "quad_rectangle", "frame_size": [0.40, 0.28]},
                               "plant": {"model": "rigid_body", "motor_tau": 0.02},
                               "controller": {"mixer": {"enabled": True}},
                               "sim": {"duration": 15.0, "dt": 2e-4, "control_every": 5, "record_interval": 0.01}})
    s = quavctl.simulate_batch([to_sim_config(sc, "asmc-arsmc")], threads=1,
                               summary=quavctl.SummaryParams(settle_s=5.0))
    assert not bool(s["diverged"][0])
    err = float(s["max_err_norm_after_settle"][0])
    assert err < RECT_CASE1_ERR_M, err


def test_the_tuning_objective_torque_limits_follow_the_vehicle(tmp_path: Path) -> None:
    from quav_harness.tune.objective import ObjectiveError, for_vehicle, load_objective

    paper = Scenario().vehicle
    user = load_vehicle("user-quad-1300g")[0]
    obj = load_objective(None)
    assert for_vehicle(obj, [paper, paper]) == obj  # the paper's vehicle: the limits as they were
    w = 1.3 * 9.81 / 19.6
    assert for_vehicle(obj, [user]).constraints.torque_max == pytest.approx((w * 0.9, w * 0.9, 0.3 * w))
    with pytest.raises(ObjectiveError, match="constraints.torque_max"):
        for_vehicle(obj, [paper, user])
    f = tmp_path / "o.toml"
    f.write_text("[constraints]\ntorque_max = [2.0, 2.0, 0.5]\n")
    given = load_objective(f)
    assert for_vehicle(given, [user]).constraints.torque_max == (2.0, 2.0, 0.5)  # given: used as given


# ---------------------------------------------------------------- the H quad and the sprayer


def test_the_h_quad_and_the_sprayer_fly_their_described_rotors() -> None:
    from quav_harness.scenario.vehicle_limits import rotor_capability

    h, _ = load_vehicle("quad-h-800g")
    sprayer, _ = load_vehicle("hexa-sprayer-25kg")
    ch, cs = rotor_capability(h), rotor_capability(sprayer)
    # the H's roll lever (0.15 m) over its pitch lever (0.11 m); thrust-to-weight 3.6 from 4 x 7 N
    assert ch.authority[0] / ch.authority[1] == pytest.approx(0.30 / 0.22, rel=1e-9)
    assert ch.max_thrust / (h.mass * h.gravity) == pytest.approx(28.0 / (0.8 * 9.81))
    # the sprayer: 6 x 78 N at 25 kg, thrust-to-weight 1.91 with the tank full
    assert cs.max_thrust == pytest.approx(6 * 78.0) and 1.8 < cs.max_thrust / (sprayer.mass * sprayer.gravity) < 2.0
    # each reaches the plant and the controller's mixer as its layout
    for name, n in (("quad-h-800g", 4), ("hexa-sprayer-25kg", 6)):
        sc, _ = apply_vehicle(apply_preset(builtin_scenario(1), "realistic-vehicle.toml"), name)
        sc = overlay_scenario(sc, {"plant": {"model": "rigid_body"}})
        cfg = to_sim_config(sc, "asmc-arsmc")
        assert cfg.rigid_body.layout.count == n and cfg.controller.mixer.layout.count == n


def test_the_sprayer_payload_is_its_tank_and_a_bad_payload_names_the_key(tmp_path: Path) -> None:
    from quav_harness.scenario.vehicle_file import load_payload, payload_mass_points

    p = load_payload("hexa-sprayer-25kg")
    assert p is not None and p.mass == 10.0 and p.drain_s == 240.0
    assert payload_mass_points(25.0, p, 5.0) == [[0.0, 25.0], [5.0, 25.0], [245.0, 15.0]]
    assert load_payload("paper-quad") is None
    for text, field in (("mass = 3.0\ndrain_s = 10", "payload.mass"), ("mass = 0.5\ndrain_s = 0", "payload.drain_s"),
                        ("mass = 0.5\ndrain_s = 10\nflow = 1", "payload.flow")):
        f = tmp_path / "v.toml"
        f.write_text(f"[vehicle]\nmass = 2.0\n[payload]\n{text}\n")
        with pytest.raises(ScenarioError) as ei:
            load_payload(f)
        assert ei.value.field == field
