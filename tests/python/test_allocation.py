"""Tests of the allocation bindings: Rotor, Px4Rotor, RotorLayout, ControlAllocator,
MixerParams.layout and the rigid body's rotor list and inertia tensor."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import quavctl as q

C = 1.6e-7 / 1e-5  # k_m / k_f of the default rotor [m]


def test_quad_x_effectiveness_follows_px4_numbering() -> None:
    layout = q.RotorLayout.quad_x(0.25)
    a = 0.25 / np.sqrt(2.0)
    want = np.array([[1, 1, 1, 1], [-a, a, a, -a], [-a, a, -a, a], [-C, -C, C, C]])
    assert layout.count == 4
    np.testing.assert_allclose(layout.effectiveness(), want, atol=1e-15)
    assert layout.validate() == []
    assert [r.spin for r in layout.rotors] == [1, 1, -1, -1]
    assert [r.spin for r in q.RotorLayout.paper_x(0.25).rotors] == [-1, -1, 1, 1]


def test_hexa_allocator_pseudo_inverse_and_desaturation_order() -> None:
    alloc = q.ControlAllocator(q.RotorLayout.hexa_x(0.3, q.Rotor(f_max=6.0)))
    assert alloc.count == 6
    np.testing.assert_allclose(alloc.effectiveness() @ alloc.pseudo_inverse(), np.eye(4), atol=1e-12)
    assert alloc.max_thrust() == pytest.approx(36.0)
    np.testing.assert_allclose(alloc.authority(18.0), [3 * 3 * 0.3, 3 * 3 * 0.3 * 2 / np.sqrt(3), 3 * 6 * C])
    u, f, flags = alloc.allocate([18.0, 0.1, 0.0, 5.0])  # yaw far beyond the rotors' drag
    assert flags == q.flag.SAT_U4 | q.flag.MOTOR_SAT
    assert f.shape == (6,)
    assert u[1] == pytest.approx(0.1) and u[0] == pytest.approx(18.0) and 0.0 < u[3] < 5.0
    np.testing.assert_allclose(alloc.to_inputs(f), u, atol=1e-12)
    limits = alloc.actuator_limits(18.0, 0.6)
    assert limits.enabled and limits.u1_max == pytest.approx(36.0) and limits.tilt_max == 0.6


def test_px4_parameters_copy_over() -> None:
    # PX4's x500 (4001_gz_x500): CA_ROTORn_PX / PY / KM
    px = [(0.13, 0.22, 0.05), (-0.13, -0.20, 0.05), (0.13, -0.22, -0.05), (-0.13, 0.20, -0.05)]
    layout = q.RotorLayout.from_px4([q.Px4Rotor(px=x, py=y, km=km, ct=6.5) for x, y, km in px], k_f=2e-5)
    b = layout.effectiveness()
    np.testing.assert_allclose(b[1], [-0.22, 0.20, 0.22, -0.20])  # roll: y in FLU = -PY
    np.testing.assert_allclose(b[2], [-0.13, 0.13, -0.13, 0.13])  # pitch: -x
    np.testing.assert_allclose(b[3], [-0.05, -0.05, 0.05, 0.05])  # yaw: -sign(KM) |KM|
    assert layout.rotors[0].f_max == 6.5 and layout.rotors[0].k_m == pytest.approx(1e-6)


def test_rank_and_authority_errors_name_the_axis() -> None:
    layout = q.RotorLayout.quad_x(0.25)
    rotors = layout.rotors
    for r, s in zip(rotors, [1, -1, -1, 1]):  # spins follow the side: yaw locked to roll
        r.spin = s
    layout.rotors = rotors
    assert len(layout.validate()) == 1 and layout.validate()[0].startswith("yaw = ")
    with pytest.raises(q.ParamError, match=r"layout\.yaw"):
        q.ControlAllocator(layout)
    ok = q.RotorLayout.quad_x(0.25)
    ok.hover_thrust = 19.6
    ok.min_authority = [30.0, 1.0, 1.0, 0.5]
    msgs = ok.validate()
    assert len(msgs) == 1 and msgs[0].startswith("authority.yaw = ")
    with pytest.raises(q.ParamError, match=r"rotors"):
        ok.rotors = ok.rotors[:3]


def test_mixer_layout_flies_in_the_cascade() -> None:
    cp = q.CascadeParams()
    cp.mixer = q.MixerParams(enabled=True, layout=q.RotorLayout.octo_x(0.35, q.Rotor(f_max=5.0)))
    ctl = q.CascadeController(cp)
    ref = q.Reference()
    out = ctl.step(np.zeros(12), ref, 2e-3)
    assert not out.fault and np.asarray(out.motor_thrust).shape == (8,)
    mm = q.MotorMixer(cp.mixer)
    assert mm.count == 8
    np.testing.assert_allclose(mm.to_inputs(out.motor_thrust), out.u, atol=1e-9)
    assert pickle.loads(pickle.dumps(cp.mixer)) == cp.mixer
    with pytest.raises(q.ParamError, match=r"k_f = -1"):
        q.Rotor(k_f=-1.0)  # a rotor checks its own fields
    bad = cp.mixer.layout.copy()
    rotor = q.Rotor()
    rotor._set_unchecked("k_f", -1.0)
    bad.rotors = [rotor] + bad.rotors[1:]
    with pytest.raises(q.ParamError, match=r"layout\.rotors\[0\]\.k_f"):
        cp.mixer.layout = bad


def test_rigid_body_flies_a_rectangle_with_a_full_tensor() -> None:
    cfg = q.SimConfig()
    cfg.plant_model = q.PlantModel.rigid_body
    cfg.duration = 2.0
    cfg.rigid_body.layout = q.RotorLayout.quad_rectangle(0.30, 0.45, q.Rotor(f_max=9.8))
    j = np.diag(cfg.plant.inertia) + np.array([[0, 1e-4, 0], [1e-4, 0, 0], [0, 0, 0]])
    cfg.rigid_body.inertia = j
    np.testing.assert_array_equal(cfg.rigid_body.inertia, j)
    res = q.simulate(cfg)
    assert not res.diverged and res.rotor_clip_steps == 0
    with pytest.raises(q.ParamError, match=r"inertia"):
        cfg.rigid_body.inertia = np.diag([0.004, -0.004, 0.008])
