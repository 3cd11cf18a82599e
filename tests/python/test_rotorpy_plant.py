"""Flights on RotorPy's multirotor through the adapter (the optional extra `rotorpy`).

A short hover with a 0.5 kg drop: with instant rotors it matches quavctl's own plant
(eq. 4), with 20 ms of motor lag it still flies; the adapter's vehicle against eq. (4)
at a tilted state (frames, mass, disturbance force and torque); `run --plant rotorpy`
writes the files of any run. Thresholds sit near what the flights measure (docs/rotorpy.md).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("rotorpy", reason="the optional extra rotorpy is not installed (pip install '.[rotorpy]')")

import quavctl  # noqa: E402

from quav_harness import cli  # noqa: E402
from quav_harness.flight import rotorpy_plant  # noqa: E402
from quav_harness.flight.runner import Flight, run_flight  # noqa: E402
from quav_harness.scenario.files import loads_scenario
from quav_harness.scenario.sim_config import to_sim_config

HOVER = """
name = "rotorpy-hover"
controllers = ["asmc-arsmc"]
[sim]
dt = 1e-4
control_every = 10      # 1 kHz
duration = 4.0
[trajectory.z]
offset = 1.0
[mass]
points = [[0.0, 2.0], [2.0, 2.0], [2.0, 1.5]]
[controller.actuator]
enabled = true
"""


@pytest.fixture(scope="module")
def hover():
    return loads_scenario(HOVER)


def fly(sc, tmp, plant):
    return run_flight(Flight(sc, "asmc-arsmc", tmp, "hover", 0, plant))


_CSV: dict[str, np.ndarray] = {}


def cols(outcome):
    """timeseries.csv of a flight (read once)."""
    key = str(outcome.timeseries_path)
    if key not in _CSV:
        _CSV[key] = np.genfromtxt(outcome.timeseries_path, delimiter=",", names=True)
    return _CSV[key]


@pytest.fixture(scope="module")
def flights(hover, tmp_path_factory):
    base = tmp_path_factory.mktemp("rotorpy")
    return {
        "quavctl": fly(hover, base / "quavctl", None),
        "tau0": fly(hover, base / "tau0", rotorpy_plant.RotorPyPlant(motor_tau=0.0)),
        "tau20": fly(hover, base / "tau20", rotorpy_plant.RotorPyPlant(motor_tau=0.02)),
    }


def peak(outcome, name, lo=0.0, hi=math.inf):
    d = cols(outcome)
    m = (d["t"] >= lo) & (d["t"] <= hi)
    return float(np.max(np.abs(d[name][m])))


# max |quavctl - RotorPy| over the 4 s hover with instant rotors, about twice what it measures
# (the angular Delta enter eq. (4) on the Euler axes, RotorPy's body on the body axes; the
# gyroscopic term; RK4 at 1e-4 s against RK45 at 1e-6)
AGREE = {"x": 1e-3, "y": 2e-4, "z": 3e-5, "phi": 2.5e-4, "theta": 5e-4, "psi": 1.2e-3, "m_hat": 6e-5, "U1": 1.2e-3}


def test_hover_with_instant_rotors_matches_quavctls_plant(flights):
    q, r = flights["quavctl"], flights["tau0"]
    assert not q.diverged and not r.diverged
    dq, dr = cols(q), cols(r)
    assert dq.shape == dr.shape  # the same 1 ms grid
    # Table 2's gains: z dips 0.224 m at the 0.5 kg drop, on both plants
    zq, zr = peak(q, "ez", 2.0), peak(r, "ez", 2.0)
    assert zr == pytest.approx(zq, rel=1e-3)
    assert 0.215 < zr < 0.235
    for k, tol in AGREE.items():
        assert np.max(np.abs(dq[k] - dr[k])) < tol, k
    assert r.metrics["plant"] == "rotorpy" and r.metrics["motor_tau_s"] == 0.0
    assert r.metrics["rotor_clip_fraction"] <= 0.01


def test_hover_with_20ms_motor_lag_flies_and_tracks_the_mass(flights):
    r, r0 = flights["tau20"], flights["tau0"]
    assert not r.diverged
    d = cols(r)
    # the lag deepens the dip a little (0.2255 m against 0.2237 m)
    assert peak(r0, "ez", 2.0) < peak(r, "ez", 2.0) < 0.235
    late = d["t"] >= 3.0
    assert np.max(np.abs(d["m_hat"][late] - d["m"][late])) < 0.03  # 0.025 measured
    # the motors lag their command: 0.6 rad/s per 1 ms step at most, against 10 with instant rotors
    assert np.max(np.abs(np.diff(d["rotor1"]))) < 0.1 * np.max(np.abs(np.diff(cols(r0)["rotor1"])))
    assert r.metrics["rotor_clip_fraction"] <= 0.01


def test_vehicle_derivative_agrees_with_eq4_at_a_tilted_state(hover):
    """RotorPy's derivative (mass, force and torque added by the subclass) against quavctl.Plant."""
    plant = rotorpy_plant.RotorPyPlant(motor_tau=0.0)
    params = rotorpy_plant.quad_params(hover, plant)
    m, dist = 1.7, np.array([0.3, -0.2, 0.5, 1.5, -2.0, 0.7])
    vp = hover.vehicle
    rot_gain = vp.rot_drag_sign * np.asarray(vp.rot_drag) * vp.arm_length
    veh = rotorpy_plant.vehicle_class()(params, lambda t: (m, dist), vp.gravity, np.asarray(vp.trans_drag),
                                        rot_gain, True, rotorpy_plant.INTEGRATOR)
    eta = np.array([0.2, -0.15, 0.6])
    v = np.array([0.4, -0.3, 0.2])
    u = np.array([21.0, 0.05, -0.08, 0.02])
    state = {"x": np.zeros(3), "v": v, "q": rotorpy_plant.quaternion(eta), "w": np.zeros(3),
             "wind": np.zeros(3), "rotor_speeds": np.zeros(4)}
    control = {"cmd_thrust": u[0], "cmd_moment": u[1:4]}
    cmd = veh.get_cmd_motor_speeds(state, control)
    s = np.concatenate([state["x"], v, state["q"], state["w"], np.zeros(3), cmd])
    sdot = veh._s_dot_fn(0.0, s, cmd)
    x12 = np.concatenate([np.zeros(3), v, eta, np.zeros(3)])
    ref = quavctl.Plant()
    ref.set_params(to_sim_config(hover, "asmc-arsmc").plant)
    xdot = ref.derivative(x12, u, m, dist)
    np.testing.assert_allclose(sdot[3:6], xdot[3:6], rtol=1e-9, atol=1e-9)
    # body axes: w_dot = J^-1 (U + J Delta + sd k d w - w x J w); eq. (4) puts the same terms on the
    # Euler axes, which are the body axes at level
    j = np.asarray(vp.inertia)
    np.testing.assert_allclose(sdot[10:13], u[1:4] / j + dist[3:6], rtol=1e-9)
    level = ref.derivative(np.r_[np.zeros(3), v, 0, 0, 0.6, np.zeros(3)], u, m, dist)
    np.testing.assert_allclose(sdot[10:13], level[9:12], rtol=1e-9)
    w = np.array([0.5, -0.4, 0.3])
    s[10:13] = w
    sdot = veh._s_dot_fn(0.0, s, cmd)
    expect = (u[1:4] + j * dist[3:6] + rot_gain * w - np.cross(w, j * w)) / j
    np.testing.assert_allclose(sdot[10:13], expect, rtol=1e-9)
    # the mass of the vehicle is the scenario's m(t): weight and inertia of the force
    assert veh.mass == m and veh.weight[2] == pytest.approx(-m * vp.gravity)


def test_run_plant_rotorpy_writes_the_files_of_a_run(tmp_path):
    f = tmp_path / "h.toml"
    f.write_text(HOVER.replace("duration = 4.0", "duration = 1.0") + "\n[plant]\nmodel = \"rigid_body\"\nmotor_tau = 0.03\n")
    rc = cli.main(["run", str(f), "--plant", "rotorpy", "--out", str(tmp_path / "out"), "--quiet",
                   "--duration", "0.5"])
    assert rc == 0
    d = tmp_path / "out" / "rotorpy-hover" / "asmc-arsmc"
    m = json.loads((d / "metrics.json").read_text())
    assert m["plant"] == "rotorpy" and m["motor_tau_s"] == 0.03 and m["duration_s"] == 0.5
    assert m["t_end_s"] == pytest.approx(0.5) and not m["diverged"]
    header = (d / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[: len(quavctl.column_names())] == list(quavctl.column_names())
    assert "rotor1" in header and "ex" in header
    assert list((tmp_path / "out" / "rotorpy-hover").glob("*.png"))  # figures as any run
    # the command line overrides the table; a bad value names the field
    rc = cli.main(["run", str(f), "--plant", "rotorpy", "--out", str(tmp_path / "o2"), "--quiet",
                   "--no-figures", "--duration", "0.1", "--motor-tau", "0"])
    assert rc == 0
    assert json.loads((tmp_path / "o2" / "rotorpy-hover" / "asmc-arsmc" / "metrics.json").read_text())[
        "motor_tau_s"] == 0.0
    f.write_text(HOVER + "\n[plant]\nmodel = \"rigid_body\"\nmotor_tau = -1\n")
    assert cli.main(["run", str(f), "--plant", "rotorpy", "--out", str(tmp_path / "o3"), "--quiet"]) == 2
