"""Tests of the quavctl._core bindings: defaults, validation, shapes, control laws, simulator."""

from __future__ import annotations

import copy
import importlib.metadata
import math
import pickle
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import quavctl as q

NAN = float("nan")


# ---------------------------------------------------------------- module surface


def test_version_matches_the_distribution():
    # the extension's QUAVCTL_VERSION_STRING and the wheel's metadata (tests/python/test_version.py)
    assert importlib.metadata.version("quavctl") == q.__version__


def test_all_lists_every_public_name_of_the_extension():
    public = {n for n in dir(q._core) if not n.startswith("_")}
    assert public <= set(q.__all__)
    for name in q.__all__:
        assert hasattr(q, name)


def test_flag_constants_match_flags_hpp():
    f = q.flag
    assert [f.NON_FINITE_STATE, f.NON_FINITE_REFERENCE, f.BAD_DT, f.UZ_GUARD] == [1, 2, 4, 8]
    assert [f.EDOT_FLOOR_PHI, f.EDOT_FLOOR_THETA, f.EDOT_FLOOR_PSI, f.NON_FINITE_OUTPUT] == [16, 32, 64, 128]
    assert [f.SAT_U1, f.SAT_U2, f.SAT_U3, f.SAT_U4] == [256, 512, 1024, 2048]
    assert [f.TILT_LIMIT, f.ADAPT_CLAMP, f.MOTOR_SAT] == [4096, 8192, 16384]
    assert f.FAULT_MASK == f.NON_FINITE_STATE | f.NON_FINITE_REFERENCE | f.BAD_DT | f.NON_FINITE_OUTPUT
    assert f.SAT_MASK == f.SAT_U1 | f.SAT_U2 | f.SAT_U3 | f.SAT_U4
    assert f.names(f.BAD_DT | f.UZ_GUARD | f.MOTOR_SAT) == ["BAD_DT", "UZ_GUARD", "MOTOR_SAT"]


# ---------------------------------------------------------------- defaults (Table 1, Table 2)


def test_vehicle_defaults_are_table_1():
    v = q.VehicleParams()
    assert v.mass == 2.0
    np.testing.assert_array_equal(v.inertia, [4e-3, 4e-3, 8e-3])
    assert v.arm_length == 0.25
    np.testing.assert_array_equal(v.trans_drag, [5e-4, 5e-4, 6e-4])
    np.testing.assert_array_equal(v.rot_drag, [5e-4, 5e-4, 6e-4])
    assert v.gravity == 9.8
    assert v.rot_drag_sign == -1.0
    np.testing.assert_allclose(v.rot_drag_gain(), -0.25 * np.array([5e-4, 5e-4, 6e-4]))
    assert v.validate() == []


def test_asmc_defaults_are_table_2():
    a = q.AsmcParams()
    assert a.c1 == 6.0
    np.testing.assert_array_equal(a.r, [0.005, 0.005, 0.1])
    np.testing.assert_array_equal(a.beta1, [0.5, 0.5, 0.5])
    np.testing.assert_array_equal(a.beta2, [0.25, 0.25, 0.25])
    # m_hat0 and the bounds: 0 = relative to the vehicle's mass (m, 0.05 m, 50 m, 500 m N)
    assert (a.m_hat0, a.m_hat_min, a.m_hat_max, a.leak_m, a.leak_delta) == (0.0, 0.0, 0.0, 0.0, 0.0)
    np.testing.assert_array_equal(a.delta_hat0, [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(a.delta_hat_max, [0.0, 0.0, 0.0])
    # in use with the paper's 2 kg vehicle: Table 2's m_hat0 and bounds that never bind in its cases
    used = q.CascadeController().params.asmc
    assert (used.m_hat0, used.m_hat_min, used.m_hat_max) == (2.0, 0.1, 100.0)
    np.testing.assert_array_equal(used.delta_hat_max, [1000.0, 1000.0, 1000.0])


def test_arsmc_defaults_are_table_2():
    p = q.ArsmcParams()
    roll_pitch = dict(lam=0.5, alpha=1.4, beta=0.5, omega=0.5, k1=0.5, k2=0.5, nu=0.8, eta0=0.5, eta1=0.5, eta2=0.5)
    yaw = dict(lam=0.9, alpha=1.4, beta=0.1, omega=0.1, k1=0.5, k2=0.5, nu=0.8, eta0=0.1, eta1=0.1, eta2=0.1)
    for axis, want in ((p.phi, roll_pitch), (p.theta, roll_pitch), (p.psi, yaw)):
        assert {k: getattr(axis, k) for k in want} == want
    assert p.e_dot_floor == 1e-3
    assert (p.b_hat_max, p.leak_b) == (1000.0, 0.0)
    assert p.axis(2) == p.psi


def test_other_defaults():
    assert q.TdParams().eps == 0.04
    smc, bsmc = q.SmcParams(), q.BsmcParams()
    np.testing.assert_array_equal(smc.c, [4, 4, 2])
    np.testing.assert_array_equal(smc.k, [4, 4, 2])
    np.testing.assert_array_equal(smc.eta, [1, 1, 0.5])
    np.testing.assert_array_equal(bsmc.c1, [3, 3, 1.5])
    np.testing.assert_array_equal(bsmc.c2, [3, 3, 1.5])
    np.testing.assert_array_equal(bsmc.eta, [1, 1, 0.5])
    cp = q.CascadeParams()
    assert cp.attitude_law == q.AttitudeLaw.arsmc
    assert (cp.td_on_position, cp.td_on_yaw, cp.uz_min) == (False, False, 0.0)  # uz_min 0: 0.05 model.mass
    assert cp.model == q.VehicleParams() and cp.arsmc == q.ArsmcParams()
    assert (cp.windup_scale, cp.dt_max) == (0.0, 0.1)
    act, mix = cp.actuator, cp.mixer  # limits beyond the paper: off by default
    assert not act.enabled and (act.u1_min, act.u1_max, act.tilt_max) == (0.0, 39.2, 1.0)
    np.testing.assert_array_equal(act.torque_max, [1.0, 1.0, 0.3])
    assert not mix.enabled and (mix.k_f, mix.k_m, mix.f_min, mix.f_max) == (1e-5, 1.6e-7, 0.0, 9.8)
    meas = q.SimConfig().measurement
    assert (meas.pos_std, meas.vel_std, meas.att_std, meas.rate_std, meas.seed, meas.delay) == (0, 0, 0, 0, 1, 0)
    lim = q.DivergenceLimits()
    assert (lim.max_pos_err, lim.max_tilt, lim.max_rate) == (10.0, 1.5, 100.0)
    cfg = q.SimConfig()
    assert (cfg.dt, cfg.control_every, cfg.duration, cfg.record_interval) == (1e-4, 1, 30.0, 1e-3)
    assert cfg.x0_at_reference and cfg.trajectory == q.Trajectory.case1() and cfg.mass == q.MassProfile.case1()
    assert cfg.disturbance == q.Disturbance.sines()


def test_printed_forms():
    names = q.PrintedForms.fields()
    assert names == [
        "td_eps_cubed", "ntsm_e_power", "sigma0_stray_omega", "eq18_drag_plus", "eq19_plus_sign",
        "eq19_no_inertia", "eq38_abs_s", "eq38_xy_swap", "asmc_k_for_r", "eq3_measured_theta",
    ]  # fmt: skip
    none, every = q.PrintedForms(), q.PrintedForms.all_as_printed()
    assert not none.any() and every.any()
    assert all(getattr(every, n) for n in names) and not any(getattr(none, n) for n in names)
    one = q.PrintedForms(eq19_plus_sign=True)
    assert one.any() and one.eq19_plus_sign


def test_attitude_law_enum():
    assert [int(v) for v in (q.AttitudeLaw.arsmc, q.AttitudeLaw.smc, q.AttitudeLaw.bsmc)] == [0, 1, 2]
    cp = q.CascadeParams(attitude_law=q.AttitudeLaw.bsmc)
    assert cp.attitude_law is q.AttitudeLaw.bsmc


# ---------------------------------------------------------------- struct behaviour


def test_repr_names_every_field():
    text = repr(q.VehicleParams())
    assert text.startswith("VehicleParams(mass=2.0, inertia=[0.004, 0.004, 0.008]")
    assert "attitude_law=AttitudeLaw.arsmc" in repr(q.CascadeParams())


def test_copy_is_independent_and_eq_compares_fields():
    a = q.CascadeParams()
    for b in (a.copy(), copy.copy(a), copy.deepcopy(a)):
        assert b == a
        b.arsmc.phi.alpha = 1.5
        assert b != a and a.arsmc.phi.alpha == 1.4


def test_pickle_round_trip():
    cfg = q.SimConfig()
    cfg.controller.arsmc.theta.k1 = 0.7
    cfg.mass = q.MassProfile.case3()
    cfg.disturbance.scale = 0.5
    back = pickle.loads(pickle.dumps(cfg))
    assert back == cfg and back is not cfg
    assert back.controller.arsmc.theta.k1 == 0.7 and back.disturbance.scale == 0.5


def test_nested_structs_are_returned_by_reference():
    p = q.ArsmcParams()
    p.phi.alpha = 1.5
    assert p.phi.alpha == 1.5 and p.theta.alpha == 1.4
    cfg = q.SimConfig()
    cfg.controller.asmc.c1 = 3.0
    cfg.trajectory.z.offset = 1.0
    assert cfg.controller.asmc.c1 == 3.0 and cfg.trajectory.z.offset == 1.0
    inner = cfg.controller.model
    del cfg  # the reference keeps its parent alive
    assert inner.mass == 2.0


def test_array_fields_are_readonly_snapshots():
    v = q.VehicleParams()
    arr = v.inertia
    assert arr.dtype == np.float64 and arr.shape == (3,)
    with pytest.raises(ValueError):
        arr[0] = 1.0  # read-only: assign the whole field instead
    v.inertia = (1e-2, 2e-2, 3e-2)
    np.testing.assert_array_equal(v.inertia, [1e-2, 2e-2, 3e-2])
    v.trans_drag = np.array([0, 0, 1], dtype=np.int32)
    np.testing.assert_array_equal(v.trans_drag, [0.0, 0.0, 1.0])


def test_keyword_construction_validates_and_rejects_unknown_fields():
    v = q.VehicleParams(mass=1.5, inertia=[1e-3, 1e-3, 2e-3])
    assert v.mass == 1.5
    with pytest.raises(TypeError, match="unexpected keyword argument 'masss'"):
        q.VehicleParams(masss=1.0)
    with pytest.raises(ValueError, match=r"mass = -1 is outside the allowed range \(0, inf\)"):
        q.VehicleParams(mass=-1)


# ---------------------------------------------------------------- validation on set

BAD_FIELDS = [
    # (factory, path to the struct, field, bad value, exact message)
    (q.VehicleParams, "", "mass", -1.0, "mass = -1 is outside the allowed range (0, inf)"),
    (q.VehicleParams, "", "mass", NAN, "mass = nan is outside the allowed range (0, inf)"),
    (q.VehicleParams, "", "inertia", [4e-3, 0.0, 8e-3], "inertia[1] = 0 is outside the allowed range (0, inf)"),
    (q.VehicleParams, "", "trans_drag", [-1, 0, 0], "trans_drag[0] = -1 is outside the allowed range [0, inf)"),
    (q.VehicleParams, "", "rot_drag_sign", 0.5, "rot_drag_sign = 0.5 is outside the allowed range {-1, +1}"),
    (q.AsmcParams, "", "delta_hat0", [0, math.inf, 0], "delta_hat0[1] = inf is outside the allowed range finite"),
    (q.AsmcParams, "", "beta2", [0.25, 0.25, -0.1], "beta2[2] = -0.1 is outside the allowed range [0, inf)"),
    (q.ArsmcParams, "phi", "alpha", 2.5, "alpha = 2.5 is outside the allowed range (1, 2)"),
    (q.ArsmcParams, "psi", "nu", 1.0, "nu = 1 is outside the allowed range (0, 1)"),
    (q.ArsmcParams, "theta", "eta1", -0.5, "eta1 = -0.5 is outside the allowed range [0, inf)"),
    (q.ArsmcParams, "", "e_dot_floor", 0.0, "e_dot_floor = 0 is outside the allowed range (0, inf)"),
    (q.SmcParams, "", "c", [4, 4, NAN], "c[2] = nan is outside the allowed range (0, inf)"),
    (q.BsmcParams, "", "eta", [-1, 1, 1], "eta[0] = -1 is outside the allowed range [0, inf)"),
    (q.TdParams, "", "eps", -0.04, "eps = -0.04 is outside the allowed range (0, inf)"),
    (q.CascadeParams, "", "uz_min", -0.1, "uz_min = -0.1 is outside the allowed range [0, inf) (0: 0.05 model.mass)"),
    (q.CascadeParams, "model", "gravity", NAN, "gravity = nan is outside the allowed range (0, inf)"),
    (q.CascadeParams, "", "windup_scale", 1.5, "windup_scale = 1.5 is outside the allowed range [0, 1]"),
    (q.CascadeParams, "", "dt_max", -0.1, "dt_max = -0.1 is outside the allowed range (0, inf)"),
    (q.CascadeParams, "actuator", "tilt_max", 1.6, "tilt_max = 1.6 is outside the allowed range (0, pi/2)"),
    (q.CascadeParams, "actuator", "u1_max", -1.0, "u1_max = -1 is outside the allowed range (u1_min, inf)"),
    (q.CascadeParams, "mixer", "f_min", -1.0, "f_min = -1 is outside the allowed range [0, inf)"),
    (q.AsmcParams, "", "leak_m", -1.0, "leak_m = -1 is outside the allowed range [0, inf)"),
    (q.AsmcParams, "", "m_hat_max", -1.0, "m_hat_max = -1 is outside the allowed range (m_hat_min, inf) (0: 50 model.mass)"),
    (q.ArsmcParams, "", "b_hat_max", 0.0, "b_hat_max = 0 is outside the allowed range (0, inf)"),
    (q.SimConfig, "measurement", "delay", 65, "delay = 65 is outside the allowed range [0, 64]"),
    (q.SimConfig, "measurement", "att_std", -0.1, "att_std = -0.1 is outside the allowed range [0, inf)"),
    (q.SimConfig, "", "dt", 0.02, "dt = 0.02 is outside the allowed range (0, 0.01]"),
    (q.SimConfig, "", "control_every", 0, "control_every = 0 is outside the allowed range [1, 1000]"),
    (q.SimConfig, "", "duration", math.inf, "duration = inf is outside the allowed range (0, 36000]"),
    (q.SimConfig, "", "x0", [0.0] * 11 + [NAN], "x0 = nan is outside the allowed range finite"),
    (q.SimConfig, "limits", "max_tilt", -1.0, "max_tilt = -1 is outside the allowed range (0, inf)"),
    (q.SineSeries, "", "offset", math.inf, "offset = inf is outside the allowed range finite"),
    (q.Disturbance, "", "scale", NAN, "scale = nan is outside the allowed range finite"),
]


@pytest.mark.parametrize("factory, path, field, bad, message", BAD_FIELDS, ids=lambda v: str(v)[:24])
def test_bad_field_raises_and_keeps_the_old_value(factory, path, field, bad, message):
    obj = factory()
    target = getattr(obj, path) if path else obj
    before = copy.deepcopy(obj)
    with pytest.raises(ValueError) as exc:
        setattr(target, field, bad)
    assert str(exc.value) == message
    assert isinstance(exc.value, q.ParamError) and exc.value.issues == [message]
    assert obj == before  # restored
    assert target.validate() == []


@pytest.mark.parametrize("bad", [[1.0, 2.0], [1.0, 2.0, 3.0, 4.0], [[1.0, 2.0, 3.0]], 5.0])
def test_vector_field_of_wrong_length_names_the_field(bad):
    v = q.VehicleParams()
    with pytest.raises(ValueError, match=r"^inertia must be a sequence of 3 numbers"):
        v.inertia = bad
    np.testing.assert_array_equal(v.inertia, [4e-3, 4e-3, 8e-3])


def test_sine_series_terms_are_checked():
    s = q.SineSeries(0.5, 0.1, [(1.0, 2.0, 0.0)])
    with pytest.raises(ValueError, match=r"^len\(terms\) = 9 is outside the allowed range \[0, 8\]$"):
        s.terms = [(1.0, 1.0, 0.0)] * 9
    with pytest.raises(ValueError, match=r"^terms\[0\] = nan is outside the allowed range finite amp, omega, phase$"):
        s.terms = [(NAN, 1.0, 0.0)]
    assert s.terms == [(1.0, 2.0, 0.0)]
    for _ in range(7):
        s.add(0.1, 1.0)
    with pytest.raises(ValueError, match="len"):
        s.add(0.1, 1.0)
    with pytest.raises(ValueError, match="len"):
        q.SineSeries(terms=[(0.0, 0.0, 0.0)] * 9)
    with pytest.raises(ValueError, match="rate = nan"):
        q.SineSeries(rate=NAN)


@pytest.mark.parametrize(
    "points, message",
    [
        ([[0.0, 2.0], [1.0, -1.0]], "points[1, 1] = -1 is outside the allowed range (0, inf)"),
        ([[1.0, 2.0], [0.5, 2.0]], "points[1, 0] = 0.5 is outside the allowed range non-decreasing"),
        ([[-1.0, 2.0]], "points[0, 0] = -1 is outside the allowed range [0, inf)"),
        (np.zeros((0, 2)), "len(points) = 0 is outside the allowed range [1, 32]"),
        (np.tile([[0.0, 2.0]], (33, 1)), "len(points) = 33 is outside the allowed range [1, 32]"),
        ([0.0, 2.0], "points must have shape (n, 2) of (t, m) rows, got shape (2,)"),
    ],
)
def test_mass_profile_points_are_checked(points, message):
    mp = q.MassProfile.case2()
    before = mp.points.copy()
    with pytest.raises(ValueError) as exc:
        mp.points = points
    assert str(exc.value) == message
    np.testing.assert_array_equal(mp.points, before)
    with pytest.raises(ValueError, match="points"):
        q.MassProfile.constant(0.0)


def test_cross_field_issue_is_reported_by_validate_and_simulate():
    cfg = q.SimConfig()
    cfg.dt = 3e-4  # allowed: the issue names record_interval, not dt
    assert cfg.validate() == ["record_interval = 0.001 is outside the allowed range a whole multiple of dt"]
    with pytest.raises(ValueError, match="record_interval = 0.001"):
        q.simulate(cfg)


def test_cross_field_bounds_of_the_mass_estimate():
    a = q.AsmcParams(m_hat0=2.0, m_hat_max=100.0)
    a.m_hat_min = 3.0  # accepted: the violated range is m_hat0's
    assert a.validate() == ["m_hat0 = 2 is outside the allowed range [m_hat_min, m_hat_max]"]
    with pytest.raises(ValueError, match=r"asmc\.m_hat0 = 2 is outside the allowed range \[m_hat_min, m_hat_max\]"):
        q.PositionAsmc(a)
    with pytest.raises(ValueError, match="m_hat0 = 2.5"):
        a.m_hat0 = 2.5
    a.m_hat0 = 4.0
    assert a.validate() == []


def test_assigning_an_invalid_nested_struct_is_rejected():
    cfg = q.SimConfig()
    bad = q.CascadeParams()
    bad.arsmc.phi._set_unchecked("alpha", 2.5)
    with pytest.raises(ValueError, match=r"^controller\.arsmc\.phi\.alpha = 2\.5"):
        cfg.controller = bad  # names are paths from the struct being assigned into
    assert cfg.controller.arsmc.phi.alpha == 1.4
    cp = q.CascadeParams()
    with pytest.raises(ValueError, match=r"^arsmc\.phi\.alpha = 2\.5"):
        cp.arsmc = bad.arsmc
    assert cp == q.CascadeParams()


def test_constructors_list_every_issue_with_its_dotted_path():
    cp = q.CascadeParams()
    cp.arsmc.phi._set_unchecked("alpha", 2.5)
    cp.model._set_unchecked("mass", -1.0)
    cp._set_unchecked("uz_min", NAN)
    expected = [
        "model.mass = -1 is outside the allowed range (0, inf)",
        "arsmc.phi.alpha = 2.5 is outside the allowed range (1, 2)",
        "uz_min = nan is outside the allowed range [0, inf) (0: 0.05 model.mass)",
    ]
    assert cp.validate() == expected
    with pytest.raises(q.ParamError) as exc:
        q.CascadeController(cp)
    assert exc.value.issues == expected
    assert str(exc.value) == "invalid CascadeParams: " + "; ".join(expected)
    ctl = q.CascadeController()
    with pytest.raises(ValueError, match="arsmc.phi.alpha = 2.5"):
        ctl.set_params(cp)
    assert ctl.params == q.CascadeController().params  # unchanged (the defaults in use)

    ap = q.ArsmcParams()
    ap.psi._set_unchecked("beta", 1.0)
    model = q.VehicleParams()
    model._set_unchecked("inertia", [0.0, 1.0, 1.0])
    with pytest.raises(ValueError) as exc:
        q.AttitudeArsmc(ap, model)
    assert exc.value.issues == [
        "arsmc.psi.beta = 1 is outside the allowed range (0, 1)",
        "model.inertia[0] = 0 is outside the allowed range (0, inf)",
    ]
    for cls, params, field, bad, msg in [
        (q.PositionAsmc, q.AsmcParams(), "c1", 0.0, "asmc.c1 = 0"),
        (q.AttitudeSmc, q.SmcParams(), "k", [1, 1, -1], "smc.k[2] = -1"),
        (q.AttitudeBsmc, q.BsmcParams(), "c2", [0, 1, 1], "bsmc.c2[0] = 0"),
        (q.TrackingDifferentiator, q.TdParams(), "eps", 0.0, "td.eps = 0"),
    ]:
        params._set_unchecked(field, bad)
        with pytest.raises(ValueError, match=msg.replace("[", r"\[").replace("]", r"\]")):
            cls(params)
    bad_vehicle = q.VehicleParams()
    bad_vehicle._set_unchecked("arm_length", -0.25)
    with pytest.raises(ValueError, match=r"vehicle\.arm_length = -0\.25"):
        q.Plant(bad_vehicle)


def test_simulate_lists_every_issue_with_its_path_from_the_config():
    cfg = q.SimConfig()
    cfg.controller.arsmc.theta._set_unchecked("lam", -1.0)
    cfg.plant._set_unchecked("mass", 0.0)
    cfg.trajectory.x._set_unchecked("offset", NAN)
    with pytest.raises(q.ParamError) as exc:
        q.simulate(cfg)
    assert exc.value.issues == [
        "plant.mass = 0 is outside the allowed range (0, inf)",
        "controller.arsmc.theta.lam = -1 is outside the allowed range (0, inf)",
        "trajectory.x.offset = nan is outside the allowed range finite",
    ]
    sim = q.Simulator()
    with pytest.raises(ValueError, match="controller.arsmc.theta.lam"):
        sim.configure(cfg)
    assert not sim.configured
    with pytest.raises(RuntimeError, match="configure"):
        sim.run()


# ---------------------------------------------------------------- shapes and dtypes


def test_plant_derivative_and_rk4_shapes_and_dtypes():
    plant = q.Plant()
    x = np.zeros(12)
    u = np.array([19.6, 0.0, 0.0, 0.0])  # hover thrust for m = 2, g = 9.8
    d = np.zeros(6)
    dx = plant.derivative(x, u, 2.0, d)
    assert dx.dtype == np.float64 and dx.shape == (12,)
    np.testing.assert_allclose(dx, 0.0, atol=1e-15)
    x1 = plant.rk4_step(x, u, 2.0, d, 0.01)
    assert x1.shape == (12,) and x1.dtype == np.float64
    np.testing.assert_allclose(x1, 0.0, atol=1e-15)
    # lists, int arrays and strided views are accepted
    strided = np.zeros((12, 2))[:, 1]
    np.testing.assert_allclose(plant.derivative(strided, [0, 0, 0, 0], 2, np.zeros(6, dtype=int))[5], -9.8)
    # free fall with a disturbance on z and a torque on phi
    dx = plant.derivative(x, [0.0, 4e-3, 0.0, 0.0], 2.0, [0, 0, 1.0, 0, 0, 0])
    assert dx[5] == pytest.approx(-9.8 + 1.0) and dx[9] == pytest.approx(1.0)


@pytest.mark.parametrize(
    "which, shape, name",
    [(0, (11,), "x"), (0, (3, 4), "x"), (1, (3,), "u"), (1, (4, 4), "u"), (3, (7,), "d")],
)
def test_plant_wrong_shapes_name_the_argument(which, shape, name):
    args = [np.zeros(12), np.zeros(4), 2.0, np.zeros(6), 1e-3]
    args[which] = np.zeros(shape)
    with pytest.raises(ValueError, match=rf"^{name} must have shape"):
        q.Plant().rk4_step(*args)
    with pytest.raises(ValueError, match=rf"^{name} must have shape"):
        q.Plant().derivative(*args[:4])


def test_controller_wrong_shapes_name_the_argument():
    with pytest.raises(ValueError, match=r"^x must have shape \(12,\), got shape \(6,\)"):
        q.CascadeController().step(np.zeros(6), q.Reference(), 1e-3)
    with pytest.raises(ValueError, match=r"^rate must have shape \(3,\)"):
        q.AttitudeArsmc().step(np.zeros(12), np.zeros(3), np.zeros(2), np.zeros(3), 1e-3)
    with pytest.raises(ValueError, match=r"^a must have shape \(3,\)"):
        q.PositionAsmc().step(np.zeros(12), np.zeros(3), np.zeros(3), np.zeros(4), 1e-3)
    with pytest.raises(ValueError, match=r"^b_hat0 must have shape \(3, 3\), got shape \(3, 2\)"):
        q.AttitudeArsmc().reset(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"^p must be a sequence of 3 numbers"):
        q.Reference(p=[0.0, 1.0])


# ---------------------------------------------------------------- control laws


def _at_rest(p=(0.0, 0.0, 1.0), psi=0.0):
    x = np.zeros(12)
    x[0:3] = p
    x[8] = psi
    return x, q.Reference(p=list(p), psi=psi)


def test_cascade_hover_thrust_on_the_first_step():
    x, ref = _at_rest()
    out = q.CascadeController().step(x, ref, 1e-3)
    assert out.u.shape == (4,) and out.u.dtype == np.float64
    assert out.u[0] == pytest.approx(2 * 9.8, rel=1e-6)
    np.testing.assert_allclose(out.u[1:], 0.0, atol=1e-12)
    assert not out.fault and out.flags & q.flag.FAULT_MASK == 0
    assert out.command.u1 == pytest.approx(19.6, rel=1e-6) and out.position.m_hat == 2.0
    np.testing.assert_allclose(out.position.force, [0.0, 0.0, 19.6], rtol=1e-12)
    assert out.attitude.b_hat.shape == (3, 3) and out.position_ref.p.shape == (3,)
    np.testing.assert_array_equal(out.position_ref.p, [0, 0, 1])
    assert out.attitude_ref.angle.shape == (3,)


def test_cascade_faults_return_the_safe_output():
    ctl = q.CascadeController()
    x, ref = _at_rest()
    x[7] = NAN
    out = ctl.step(x, ref, 1e-3)
    assert out.fault and out.flags & q.flag.FAULT_MASK and out.flags & q.flag.NON_FINITE_STATE
    assert np.all(np.isfinite(out.u))
    np.testing.assert_allclose(out.u, [19.6, 0.0, 0.0, 0.0])
    x, ref = _at_rest()
    ref.psi_dot = math.inf
    out = ctl.step(x, ref, 1e-3)
    assert out.fault and out.flags & q.flag.NON_FINITE_REFERENCE and np.all(np.isfinite(out.u))
    out = ctl.step(_at_rest()[0], _at_rest()[1], 0.0)
    assert out.fault and out.flags & q.flag.BAD_DT
    assert ctl.m_hat == 2.0  # no fault step moved the estimate


def test_cascade_rejects_a_step_longer_than_dt_max():
    x, ref = _at_rest()
    out = q.CascadeController().step(x, ref, 0.2)
    assert out.fault and out.flags & q.flag.BAD_DT
    # within dt_max (0.1 s) but above the TD's step bound td.eps / 4 = 10 ms: rejected too
    assert q.CascadeController().step(x, ref, 0.05).flags & q.flag.BAD_DT
    assert not q.CascadeController().step(x, ref, 0.01).fault


def test_actuator_limits_clamp_and_flag():
    cp = q.CascadeParams()
    cp.actuator.enabled = True
    cp.actuator.torque_max = [1e-3, 1e-3, 1e-3]
    ctl = q.CascadeController(cp)
    x, ref = _at_rest()
    x[6] = 0.3  # rolled: the roll torque demand exceeds 1e-3 N m
    out = ctl.step(x, ref, 1e-3)
    assert out.flags & q.flag.SAT_U2 and not out.fault
    assert out.u[1] == pytest.approx(-1e-3) and out.u_unlimited[1] < -1e-3
    np.testing.assert_array_equal(out.motor_thrust, 0.0)  # mixer off
    u, flags = cp.actuator.apply([100.0, 0.0, 0.0, -1.0])
    assert flags == q.flag.SAT_U1 | q.flag.SAT_U4
    np.testing.assert_allclose(u, [39.2, 0.0, 0.0, -1e-3])


def test_motor_mixer():
    mm = q.MotorMixer()
    u = np.array([19.6, 0.05, -0.02, 0.001])
    f = mm.to_thrusts(u)
    assert f.shape == (4,)
    np.testing.assert_allclose(mm.to_inputs(f), u, atol=1e-12)
    got, thrusts, flags = mm.mix(u)
    assert flags == 0
    np.testing.assert_allclose(got, u, atol=1e-12)
    np.testing.assert_allclose(thrusts, f, atol=1e-12)
    got, thrusts, flags = mm.mix([60.0, 0.0, 0.0, 0.0])  # more than 4 f_max
    assert flags & q.flag.SAT_U1 and flags & q.flag.MOTOR_SAT
    np.testing.assert_allclose(thrusts, 9.8)
    with pytest.raises(ValueError, match=r"arm_length = 0 is outside"):
        q.MotorMixer(q.MixerParams(), 0.0)


def test_measurement_delay_and_noise():
    meas = q.Measurement(q.MeasurementParams(delay=2))
    seen = [meas(np.full(12, float(k)))[0] for k in range(5)]
    assert seen == [0.0, 0.0, 0.0, 1.0, 2.0]  # two periods late, the first state until filled
    noisy = q.Measurement(q.MeasurementParams(pos_std=0.1, seed=7))
    again = q.Measurement(q.MeasurementParams(pos_std=0.1, seed=7))
    a, b = noisy(np.zeros(12)), again(np.zeros(12))
    np.testing.assert_array_equal(a, b)  # seeded
    assert np.all(a[:3] != 0.0) and np.all(a[3:] == 0.0)


def test_cascade_params_round_trip_and_law_switch():
    # explicit mass and bounds: params reports the values in use, here the given ones
    asmc = q.AsmcParams(m_hat0=2.0, m_hat_min=0.1, m_hat_max=100.0, delta_hat_max=np.full(3, 1000.0))
    cp = q.CascadeParams(attitude_law=q.AttitudeLaw.smc, uz_min=0.2, asmc=asmc)
    ctl = q.CascadeController(cp)
    assert ctl.params == cp and ctl.params.attitude_law is q.AttitudeLaw.smc
    x, ref = _at_rest()
    x[6] = 0.1  # rolled: the SMC law answers with a negative roll torque
    out = ctl.step(x, ref, 1e-3)
    assert out.u[1] < 0 and np.all(out.attitude.eps == 0.0)


def test_desired_attitude_eq3():
    d = q.desired_attitude(0.0, 0.0, 19.6, 0.0, 0.0, 0.1)
    assert (d.phi_d, d.theta_d, d.u1, d.uz, d.flags) == (0.0, 0.0, 19.6, 19.6, 0)
    ux, uy, uz, psi = 1.0, -2.0, 15.0, 0.3
    d = q.desired_attitude(ux, uy, uz, psi, 0.0, 0.1)
    theta = math.atan((ux * math.cos(psi) + uy * math.sin(psi)) / uz)
    phi = math.atan(math.cos(theta) * (ux * math.sin(psi) - uy * math.cos(psi)) / uz)
    assert d.theta_d == pytest.approx(theta) and d.phi_d == pytest.approx(phi)
    assert d.u1 == pytest.approx(uz / (math.cos(theta) * math.cos(phi)))
    guard = q.desired_attitude(0.0, 0.0, -5.0, 0.0, 0.0, 0.1)
    assert guard.flags == q.flag.UZ_GUARD and guard.u1 == pytest.approx(0.1) and guard.uz == 0.1


def test_tracking_differentiator():
    td = q.TrackingDifferentiator()
    assert not td.initialized and td.params.eps == 0.04
    td.reset(2.0)
    np.testing.assert_array_equal(td.state, [2.0, 0.0, 0.0])
    for _ in range(2000):
        out = td.step(1.0, 1e-3)
    assert out.shape == (3,) and td.initialized
    assert out[0] == pytest.approx(1.0, abs=1e-3) and abs(out[1]) < 1e-2
    td.reset()
    assert not td.initialized
    np.testing.assert_allclose(td.step(5.0, 1e-3), [5.0, 0.0, 0.0])  # starts at its input


def test_position_asmc_at_rest_commands_hover():
    asmc = q.PositionAsmc()
    x, _ = _at_rest()
    out = asmc.step(x, [0, 0, 1], [0, 0, 0], [0, 0, 0], 1e-3)
    np.testing.assert_allclose(out.force, [0.0, 0.0, 19.6])
    np.testing.assert_array_equal(out.s, 0.0)
    assert out.m_hat == 2.0 and asmc.m_hat == 2.0
    out = asmc.step(x, [0, 0, 1.1], [0, 0, 0], [0, 0, 0], 1e-3)  # below the reference: push up
    assert out.force[2] > 19.6 and out.s[2] < 0 and asmc.m_hat > 2.0
    assert asmc.delta_hat.shape == (3,)
    asmc.reset()
    assert asmc.m_hat == 2.0


def test_arsmc_initial_sigma_makes_s_zero_and_b_hat_adapts():
    ctl = q.AttitudeArsmc()
    x = np.zeros(12)
    x[6] = 0.1
    out = ctl.step(x, np.zeros(3), np.zeros(3), np.zeros(3), 1e-3)
    np.testing.assert_allclose(out.s, 0.0, atol=1e-15)  # eq. (13)
    assert out.sigma[0] == pytest.approx(-0.1 / 0.5)
    assert out.eps[0] == pytest.approx(ctl.surface(0, 0.1, 0.0))
    assert out.torque[0] < 0 and out.flags & q.flag.EDOT_FLOOR_PHI
    b0 = np.full((3, 3), 0.5)
    ctl.reset(b0)
    np.testing.assert_array_equal(ctl.b_hat, b0)
    with pytest.raises(IndexError):
        ctl.surface(3, 0.0, 0.0)


# ---------------------------------------------------------------- simulator inputs


def test_mass_profiles_match_numpy_interpolation():
    t = np.linspace(-1.0, 35.0, 721)
    for mp in (q.MassProfile.case1(), q.MassProfile.case3_text(), q.MassProfile.constant(1.7)):
        pts = mp.points
        assert pts.shape[1] == 2 and pts.dtype == np.float64
        np.testing.assert_allclose(mp(t), np.interp(t, pts[:, 0], pts[:, 1]), rtol=0, atol=1e-12)
    case1 = q.MassProfile.case1()
    np.testing.assert_allclose(case1(np.array([0.0, 5.0, 15.0, 25.0, 30.0])), [2.0, 2.0, 1.5, 1.0, 1.0])
    case2 = q.MassProfile.case2()  # steps: the value after the step is the second breakpoint
    assert case2(9.999) == 2.0 and case2(10.0) == 1.5 and case2(20.0) == 1.0
    assert isinstance(case2(3.0), float) and case2(np.array([[1.0, 11.0]])).shape == (1, 2)
    np.testing.assert_allclose(q.MassProfile.case3()(np.array([10.0, 15.0, 20.0])), [1.25, 1.125, 1.0])


@settings(max_examples=50, deadline=None)
@given(
    offset=st.floats(-10, 10),
    rate=st.floats(-2, 2),
    terms=st.lists(st.tuples(st.floats(-3, 3), st.floats(0, 10), st.floats(-4, 4)), max_size=8),
)
def test_sine_series_matches_its_formula(offset, rate, terms):
    s = q.SineSeries(offset, rate, terms)
    t = np.linspace(0.0, 10.0, 11)
    amp, w, ph = (np.array([term[i] for term in terms]).reshape(-1, 1) for i in range(3))
    arg = w * t + ph
    f = offset + rate * t + (amp * np.sin(arg)).sum(axis=0)
    fd = rate + (amp * w * np.cos(arg)).sum(axis=0)
    fdd = -(amp * w * w * np.sin(arg)).sum(axis=0)
    np.testing.assert_allclose(s.value(t), f, atol=1e-9)
    got = s.eval(t)
    for g, want in zip(got, (f, fd, fdd)):
        np.testing.assert_allclose(g, want, atol=1e-9)
    assert s.value(float(t[3])) == pytest.approx(f[3], abs=1e-9)
    assert s.eval(2.0) == pytest.approx(tuple(x[2] for x in (f, fd, fdd)), abs=1e-9)


def test_trajectories_match_the_paper():
    t = np.linspace(0, 30, 7)
    for ti in t:
        r = q.Trajectory.case1()(ti)  # eq. (50)
        np.testing.assert_allclose(r.p, [math.cos(ti / 4) / 5, math.sin(ti / 8) / 5, 0.5 + 0.4 * math.sin(ti)])
        np.testing.assert_allclose(r.v, [-math.sin(ti / 4) / 20, math.cos(ti / 8) / 40, 0.4 * math.cos(ti)], atol=1e-15)
        np.testing.assert_allclose(r.a[2], -0.4 * math.sin(ti), atol=1e-15)
        assert r.psi == pytest.approx(math.pi / 6) and r.psi_dot == 0.0
        r = q.Trajectory.case2()(ti)  # eq. (52)
        np.testing.assert_allclose(r.p, [math.sin(math.pi * ti / 4) / 2, math.sin(math.pi * ti / 8) / 2, 0.25], atol=1e-15)
        r = q.Trajectory.case3()(ti)  # eq. (54)
        np.testing.assert_allclose(r.p, [math.sin(ti / 2) / 2, math.cos(ti / 2) / 2, ti / 2], atol=1e-15)


def test_disturbance_channels_and_evaluation():
    d = q.Disturbance.sines()
    chans = list(d.channels)
    assert len(d.channels) == 6 and chans[0] == d.x and chans[5] == d.psi
    t = np.linspace(0, 5, 11)
    want = np.stack([c.value(t) for c in chans], axis=1)
    np.testing.assert_allclose(d(t), want)
    d.scale = 0.5
    np.testing.assert_allclose(d(1.2), 0.5 * want[0] * 0 + 0.5 * np.array([c.value(1.2) for c in chans]))
    d.channels[2].offset = 0.3  # by reference
    assert d.z.offset == 0.3
    d.channels[1] = q.SineSeries(offset=1.0)
    assert d(0.0)[1] == 0.5
    d.channels = [q.SineSeries(float(i)) for i in range(6)]
    np.testing.assert_array_equal(d(7.0), 0.5 * np.arange(6))
    with pytest.raises(ValueError, match="6 SineSeries"):
        d.channels = [q.SineSeries()] * 5
    with pytest.raises(IndexError):
        d.channels[6]
    np.testing.assert_array_equal(q.Disturbance.none()(3.0), np.zeros(6))
    biased = q.Disturbance.bias_sines()
    assert biased.x.offset == 0.1 and biased.x.terms[0][0] == pytest.approx(0.1)


# ---------------------------------------------------------------- simulate()


@pytest.fixture(scope="module")
def default_flight():
    return q.simulate(q.SimConfig())


def test_default_flight_case1_tracks(default_flight):
    r = default_flight
    assert r.rows == 30001 and r.data.shape == (30001, len(r.columns))
    assert r.data.dtype == np.float64 and r.data.flags.c_contiguous
    assert not r.data.flags.owndata  # the C++ buffer, handed over without a copy
    assert r.columns == q.column_names()
    assert r.columns[:4] == ["t", "x", "y", "z"] and r.columns[-1] == "flags"
    for name in ("x_d", "U1", "m", "m_hat", "s_z", "sigma_phi", "b2_psi", "dist_psi", "phi_cmd", "psi_ref_dot"):
        assert name in r.columns
    assert not r.diverged and r.divergence_time is None and r.divergence_reason == ""
    assert r.fault_steps == 0 and r.flags_seen & q.flag.FAULT_MASK == 0
    cols = r.as_dict()
    assert set(cols) == set(r.columns)
    t = cols["t"]
    np.testing.assert_allclose(t[[0, 1, -1]], [0.0, 1e-3, 30.0])
    after = t > 5.0
    err = np.abs(np.stack([cols[a] - cols[a + "_d"] for a in "xyz"]))[:, after]
    assert err.max() < 0.5
    np.testing.assert_allclose(cols["m"], q.MassProfile.case1()(t))
    np.testing.assert_array_equal(r.column("z"), r.data[:, r.columns.index("z")])
    with pytest.raises(ValueError, match="unknown column 'nope'"):
        r.column("nope")


def test_all_as_printed_diverges_early():
    cfg = q.SimConfig()
    cfg.controller.printed = q.PrintedForms.all_as_printed()
    r = q.simulate(cfg)
    assert r.diverged and r.divergence_time is not None and r.divergence_time < 2.0
    assert r.divergence_reason
    assert r.rows < 2001 and r.data[-1, 0] == pytest.approx(r.divergence_time)


def test_simulator_object_and_config_copy():
    cfg = q.SimConfig()
    cfg.duration = 1.0
    cfg.disturbance = q.Disturbance.none()
    sim = q.Simulator()
    sim.configure(cfg)
    cfg.duration = 2.0  # the simulator kept its own copy
    assert sim.configured and sim.config.duration == 1.0
    r = sim.run()
    assert r.rows == 1001 and not r.diverged


def test_simulate_in_two_threads(default_flight):
    cfg = q.SimConfig()
    cfg.duration = 10.0
    serial = q.simulate(cfg)
    results: list = [None, None]
    errors: list = []

    def fly(i):
        try:
            results[i] = q.simulate(cfg)
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=fly, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=120)
    assert not errors and all(not th.is_alive() for th in threads)
    for r in results:
        assert r.rows == 10001
        np.testing.assert_array_equal(r.data, serial.data)
    np.testing.assert_array_equal(serial.data, default_flight.data[:10001])


def test_write_csv_writes_the_bytes_of_savetxt(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    data = rng.standard_normal((500, 7)) * 10.0 ** rng.integers(-12, 12, (500, 7))
    data[0, :] = [np.nan, np.inf, -np.inf, -0.0, 0.0, 5e-324, 1.7976931348623157e308]
    data[1, :] = [123456789.0, 1e16, 0.1, -2.5e-7, 1.0, 100.0, 1234567890123.0]
    cols = ["t", "x", "y", "z", "a", "b", "c"]
    ref, out = tmp_path / "ref.csv", tmp_path / "out.csv"
    np.savetxt(ref, data, fmt="%.9g", delimiter=",", header=",".join(cols), comments="")
    q.write_csv(str(out), cols, data)
    assert out.read_bytes() == ref.read_bytes()
    assert not (tmp_path / "out.csv.tmp").exists()
    q.write_csv(str(out), cols, data[:0])  # no rows: the header alone
    assert out.read_text() == ",".join(cols) + "\n"
    with pytest.raises(ValueError, match=r"data of shape \(500, 7\) does not match 6 columns"):
        q.write_csv(str(out), cols[:6], data)
    with pytest.raises(OSError, match="no-such-dir"):
        q.write_csv(str(tmp_path / "no-such-dir" / "x.csv"), cols, data)
