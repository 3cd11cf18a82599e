"""Scenario files: parsing, validation messages, the shipped cases, disturbances."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from quav_harness.scenario import disturbances as D
from quav_harness.scenario.files import builtin_scenario, builtin_scenario_path, load_scenario, loads_scenario
from quav_harness.scenario.schema import (
    CONTROLLERS,
    ArsmcAxisSection,
    ControllerSection,
    Scenario,
    ScenarioError,
    SimSection,
    VehicleSection,
    schema_keys,
)
from quav_harness.scenario.sim_config import printed_forms_used, to_sim_config

DOCS = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"


def series(s, t):
    t = np.asarray(t, dtype=float)
    f = s.offset + s.rate * t
    for a, w, p in s.terms:
        f = f + a * np.sin(w * t + p)
    return f


def mass_at(points, t):
    """Piecewise linear through (t_k, m_k); equal times make a step (the later value applies)."""
    out = []
    for tt in np.atleast_1d(t):
        if tt < points[0][0]:
            out.append(points[0][1])
            continue
        i = max(k for k in range(len(points)) if points[k][0] <= tt)
        if i == len(points) - 1:
            out.append(points[-1][1])
        else:
            (t0, m0), (t1, m1) = points[i], points[i + 1]
            out.append(m0 + (m1 - m0) * (tt - t0) / (t1 - t0))
    return np.array(out)


def err(text: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        loads_scenario(text, "test.toml")
    return info.value


# ----------------------------------------------------------------- shipped cases

@pytest.mark.parametrize("case", [1, 2, 3])
def test_builtin_cases_load_and_name_themselves(case):
    path = builtin_scenario_path(case)
    assert path.is_file() and path.name == f"case{case}.toml"
    sc = builtin_scenario(case)
    assert sc.name == f"case{case}" and sc.case == case
    assert sc.controller.variant == "consistent"
    assert sc.sim == SimSection(dt=1e-4, duration=30.0, control_every=1, record_interval=1e-3)
    assert sc.disturbance.kind == "sines" and sc.disturbance.scale == 1.0
    assert sc.initial.at_reference is True
    expected = set(CONTROLLERS) if case == 3 else {"asmc-arsmc"}
    assert set(sc.controllers) == expected


@pytest.mark.parametrize("case", [1, 2, 3])
def test_builtin_cases_write_out_table1_and_table2(case):
    sc = builtin_scenario(case)
    # the files spell out the values; they must equal the paper's (= the schema defaults)
    assert sc.vehicle == VehicleSection()
    assert sc.vehicle.inertia == (4e-3, 4e-3, 8e-3) and sc.vehicle.gravity == 9.8
    a = sc.controller.asmc
    assert (a.c1, a.r, a.beta1, a.beta2) == (6.0, (0.005, 0.005, 0.1), (0.5,) * 3, (0.25,) * 3)
    ar = sc.controller.arsmc
    assert ar.phi == ar.theta == ArsmcAxisSection(0.5, 1.4, 0.5, 0.5, 0.5, 0.5, 0.8, 0.5, 0.5, 0.5)
    assert ar.psi == ArsmcAxisSection(0.9, 1.4, 0.1, 0.1, 0.5, 0.5, 0.8, 0.1, 0.1, 0.1)
    assert sc.controller.td.eps == 0.04
    assert sc.controller == ControllerSection()


def test_builtin_trajectories_are_eqs_50_52_54():
    t = np.linspace(0, 30, 3001)
    tr = builtin_scenario(1).trajectory
    np.testing.assert_allclose(series(tr.x, t), 0.2 * np.cos(t / 4), atol=1e-12)
    np.testing.assert_allclose(series(tr.y, t), 0.2 * np.sin(t / 8), atol=1e-12)
    np.testing.assert_allclose(series(tr.z, t), 0.5 + 0.4 * np.sin(t), atol=1e-12)
    tr = builtin_scenario(2).trajectory
    np.testing.assert_allclose(series(tr.x, t), 0.5 * np.sin(np.pi * t / 4), atol=1e-12)
    np.testing.assert_allclose(series(tr.y, t), 0.5 * np.sin(np.pi * t / 8), atol=1e-12)
    np.testing.assert_allclose(series(tr.z, t), 0.25, atol=1e-12)
    tr = builtin_scenario(3).trajectory
    np.testing.assert_allclose(series(tr.x, t), 0.5 * np.sin(t / 2), atol=1e-12)
    np.testing.assert_allclose(series(tr.y, t), 0.5 * np.cos(t / 2), atol=1e-12)
    np.testing.assert_allclose(series(tr.z, t), 0.5 * t, atol=1e-12)
    for case in (1, 2, 3):
        np.testing.assert_allclose(series(builtin_scenario(case).trajectory.psi, t), np.pi / 6, atol=1e-15)


def test_builtin_mass_profiles_are_eqs_49_51_53():
    t = np.linspace(0, 30, 30001)
    eq49 = np.where(t < 5, 2.0, np.where(t < 25, 2 - 0.05 * (t - 5), 1.0))
    eq51 = np.where(t < 10, 2.0, np.where(t < 20, 1.5, 1.0))
    eq53 = np.where(t < 10, 2.0, np.where(t < 20, 1.5 - t / 40, 1.0))
    for case, expected in ((1, eq49), (2, eq51), (3, eq53)):
        pts = builtin_scenario(case).mass.points
        np.testing.assert_allclose(mass_at(pts, t), expected, atol=1e-12, err_msg=f"case {case}")


def test_docs_describe_every_key():
    text = DOCS.read_text(encoding="utf-8")
    missing = []
    for key in schema_keys():
        parts = key.split(".")
        leaf = parts[-1]
        if f"`{leaf}`" not in text:
            missing.append(key)
    assert not missing, f"docs/scenarios.md does not describe: {missing}"
    for section in ("[sim]", "[vehicle]", "[controller]", "[controller.printed]", "[controller.asmc]",
                    "[controller.arsmc]", "[controller.smc]", "[controller.bsmc]", "[controller.td]",
                    "[trajectory.x]", "[mass]", "[disturbance]", "[initial]", "[limits]", "[measurement]"):
        assert section in text, section


# ----------------------------------------------------------------- parsing

def test_empty_file_is_the_default_scenario():
    sc = loads_scenario("")
    assert sc == dataclasses.replace(Scenario(), source="")
    assert sc.controllers == ("asmc-arsmc",)
    assert sc.trajectory.psi.offset == pytest.approx(math.pi / 6)


def test_multiples_of_pi():
    sc = loads_scenario('[trajectory.x]\noffset = "-pi/6"\nterms = [[1, "pi", "2*pi"], [1, "0.5pi/3", "pi/2"]]')
    assert sc.trajectory.x.offset == pytest.approx(-math.pi / 6)
    assert sc.trajectory.x.terms[0] == pytest.approx((1.0, math.pi, 2 * math.pi))
    assert sc.trajectory.x.terms[1] == pytest.approx((1.0, 0.5 * math.pi / 3, math.pi / 2))


def test_unknown_key_lists_the_allowed_ones():
    e = err("[controller.arsmc.phi]\nalph = 1.5")
    assert e.field == "controller.arsmc.phi.alph"
    assert "unknown key" in str(e)
    assert "allowed keys: lam, alpha, beta, omega, k1, k2, nu, eta0, eta1, eta2" in str(e)
    e = err("nme = 'x'")
    assert e.field == "nme" and "allowed keys: name, description," in str(e)


@pytest.mark.parametrize(
    "text, field, fragment",
    [
        ("[sim]\ndt = 'fast'", "sim.dt", "expected a number"),
        ("[sim]\ndt = true", "sim.dt", "wrong type (boolean)"),
        ("[sim]\ncontrol_every = 1.5", "sim.control_every", "expected an integer"),
        ("[controller]\ntd_on_yaw = 1", "controller.td_on_yaw", "expected true or false"),
        ("[controller]\nvariant = 'printed'", "controller.variant", "'consistent', 'as-printed'"),
        ("vehicle = 3", "vehicle", "expected a table"),
        ("[vehicle]\ninertia = [1, 2]", "vehicle.inertia", "expected exactly 3"),
        ("[vehicle]\ninertia = 0.1", "vehicle.inertia", "an array of"),
        ("[trajectory.x]\nterms = [[1, 2]]", "trajectory.x.terms[0]", "expected exactly 3"),
        ("[trajectory.x]\nterms = " + repr([[1, 1, 0]] * 9), "trajectory.x.terms", "at most 8"),
        ("controllers = ['asmc-pid']", "controllers[0]", "'asmc-smc', 'asmc-bsmc', 'asmc-arsmc'"),
        ("controllers = []", "controllers", "at least one"),
        ("controllers = ['asmc-smc', 'asmc-smc']", "controllers", "twice"),
        ("case = 4", "case", "[0, 3]"),
        ("name = 'a/b'", "name", "letters, digits"),
        ("[mass]\npreset = 'case4'", "mass.preset", "'case3_text'"),
        ("[mass]\npreset = 'case1'\npoints = [[0, 1]]", "mass.points", "exclusive"),
        ("[mass]\npreset = 'case1'\nvalue = 1.0", "mass.value", "constant"),
        ("[mass]\npoints = []", "mass.points", "1 to 32"),
        ("[controller.asmc]\nscale_rates_by_mass = 1", "controller.asmc.scale_rates_by_mass", "true or false"),
        ("[disturbance]\nkind = 'gusts'", "disturbance.kind", "'random'"),
        ("[disturbance]\nscale = -1", "disturbance.scale", "[0, inf)"),
        ("[disturbance]\nband = [5, 1]", "disturbance.band", "0 < lo < hi"),
        ("[disturbance]\nrms = [1, 2]", "disturbance.rms", "exactly 6"),
        ("[disturbance]\nrms = -0.1", "disturbance.rms[0]", "[0, inf)"),
        ("[disturbance]\nn_sines = 9", "disturbance.n_sines", "[1, 8]"),
        ("[disturbance]\nseed = -1", "disturbance.seed", "outside the allowed range"),
        ("[disturbance.x]\noffset = 1", "disturbance.x", "kind = \"custom\""),
        ("[initial]\nstate = [0, 0, 0]", "initial.state", "exactly 12"),
        ("[initial]\nstate = 0", "initial.state", "an array of 12 numbers"),
        ("[initial]\nat_reference = false", "initial.state", "12 numbers"),
        ("[initial]\nat_reference = true\nstate = " + repr([0.0] * 12), "initial.state", "at_reference"),
    ],
)
def test_malformed_values_name_the_field(text, field, fragment):
    e = err(text)
    assert e.field == field
    assert str(e).startswith(field)
    assert fragment in str(e)
    assert "\n" not in str(e)


def test_toml_syntax_error_is_a_scenario_error():
    e = err("[sim\ndt = 1")
    assert "TOML syntax error" in str(e) and "test.toml" in str(e) and "line 1" in str(e)


def test_initial_state_alone_means_start_there():
    sc = loads_scenario("[initial]\nstate = " + repr([0.0, 0, 1, 0, 0, 0, 0.1, 0, 0, 0, 0, 0]))
    assert sc.initial.at_reference is False and sc.initial.state[6] == pytest.approx(0.1)


def test_load_scenario_from_file_and_missing_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('name = "mine"\n[disturbance]\nkind = "none"\n')
    sc = load_scenario(p)
    assert sc.name == "mine" and sc.disturbance.kind == "none" and sc.source == str(p)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "nope.toml")


def test_printed_forms_follow_variant_and_overrides():
    assert printed_forms_used(loads_scenario("")) == []
    allp = printed_forms_used(loads_scenario("[controller]\nvariant = 'as-printed'"))
    assert len(allp) == 10 and "eq19_plus_sign" in allp
    one = loads_scenario("[controller.printed]\neq19_plus_sign = true")
    assert printed_forms_used(one) == ["eq19_plus_sign"]
    most = loads_scenario("[controller]\nvariant = 'as-printed'\n[controller.printed]\ntd_eps_cubed = false")
    assert "td_eps_cubed" not in printed_forms_used(most) and len(printed_forms_used(most)) == 9


# ----------------------------------------------------------------- disturbances

def test_random_disturbance_is_seeded_band_limited_and_normalised():
    a = D.random_channels(7, band=(0.5, 5.0), rms=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    b = D.random_channels(7, band=(0.5, 5.0), rms=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    c = D.random_channels(8, band=(0.5, 5.0), rms=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert a == b and a != c
    assert len(a) == 6 and all(len(ch.terms) == 8 for ch in a)
    for ch in a:
        w = np.array([w for _, w, _ in ch.terms])
        p = np.array([p for _, _, p in ch.terms])
        assert np.all((w >= 0.5) & (w <= 5.0)) and np.all((p >= 0) & (p < 2 * np.pi))
    # the RMS over a long window approaches the target (distinct frequencies)
    t = np.arange(0, 4000, 0.01)
    vals = D.evaluate(a, t)
    rms = np.sqrt(np.mean(vals**2, axis=0))
    np.testing.assert_allclose(rms, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], rtol=0.03)
    np.testing.assert_allclose([D.rms_of(ch) for ch in a], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], rtol=1e-12)


def test_random_disturbance_scalar_rms_and_bad_input():
    ch = D.random_channels(0, rms=0.25, n_sines=3)
    assert all(len(c.terms) == 3 for c in ch)
    np.testing.assert_allclose([D.rms_of(c) for c in ch], 0.25)
    with pytest.raises(ValueError, match="band"):
        D.random_channels(0, band=(2.0, 1.0))
    with pytest.raises(ValueError, match="seed"):
        D.random_channels(-3)
    with pytest.raises(ValueError, match="n_sines"):
        D.random_channels(0, n_sines=0)
    with pytest.raises(ValueError, match="rms"):
        D.random_channels(0, rms=[1, 2, 3])


def test_presets_match_their_definition():
    s = D.preset_channels("sines")
    assert [len(c.terms) for c in s] == [2] * 6
    assert s[3].terms[0] == (0.5, 1.3, 0.0)
    b = D.preset_channels("bias_sines")
    assert [c.offset for c in b] == [0.1, -0.1, 0.2, 0.2, -0.2, 0.1]
    assert b[3].terms[0] == (0.25, 1.3, 0.0)
    assert all(c.terms == () and c.offset == 0 for c in D.preset_channels("none"))
    with pytest.raises(ValueError, match="preset"):
        D.preset_channels("gusts")


# ----------------------------------------------------------------- with the extension

try:
    import quavctl

    HAVE_EXT = hasattr(quavctl, "simulate")
except ImportError:  # pragma: no cover - before the extension is built
    quavctl = None  # type: ignore[assignment]
    HAVE_EXT = False
needs_ext = pytest.mark.skipif(not HAVE_EXT, reason="the quavctl extension is not built")


@needs_ext
@pytest.mark.parametrize("case", [1, 2, 3])
def test_case_configs_validate_and_match_the_simulator_presets(case):
    sc = builtin_scenario(case)
    for ctl in sc.controllers:
        cfg = to_sim_config(sc, ctl)
        assert list(cfg.validate()) == []
    cfg = to_sim_config(sc, sc.controllers[0])
    traj = getattr(quavctl.Trajectory, f"case{case}")()
    mass = getattr(quavctl.MassProfile, f"case{case}")()
    for t in np.linspace(0, 30, 301):
        for ax in ("x", "y", "z", "psi"):
            assert getattr(cfg.trajectory, ax).value(t) == pytest.approx(getattr(traj, ax).value(t), abs=1e-12)
        assert cfg.mass(t) == pytest.approx(mass(t), abs=1e-12)
    assert cfg.dt == pytest.approx(1e-4) and cfg.x0_at_reference
    assert not cfg.controller.printed.any()


@needs_ext
def test_controller_names_select_the_attitude_law():
    sc = builtin_scenario(3)
    cfgs = {ctl: to_sim_config(sc, ctl) for ctl in sc.controllers}
    laws = {ctl: c.controller.attitude_law for ctl, c in cfgs.items() if ctl != "pid"}
    assert laws == {"asmc-arsmc": quavctl.AttitudeLaw.arsmc, "asmc-smc": quavctl.AttitudeLaw.smc,
                    "asmc-bsmc": quavctl.AttitudeLaw.bsmc}
    kinds = {ctl: c.controller_kind for ctl, c in cfgs.items()}
    assert kinds == {"asmc-arsmc": quavctl.ControllerKind.cascade, "asmc-smc": quavctl.ControllerKind.cascade,
                     "asmc-bsmc": quavctl.ControllerKind.cascade, "pid": quavctl.ControllerKind.pid}
    # the baseline flies the cascade's model, limits and mixer, and starts at the model's hover thrust
    pid = cfgs["pid"].pid
    assert pid.model == cfgs["pid"].controller.model and pid.actuator == cfgs["pid"].controller.actuator
    assert pid.hte.hover_thrust0 == pytest.approx(sc.vehicle.mass * sc.vehicle.gravity)


@needs_ext
def test_robust_arsmc_options_reach_the_controller():
    """GIVEN the robustification keys of [controller.arsmc] WHEN the file is mapped THEN the
    C++ parameters carry them; absent, they are the paper's law (0 / false) but for the
    default bound on sigma (10), which the as-printed variant drops (the paper's (12))."""
    off = to_sim_config(loads_scenario(""), "asmc-arsmc").controller.arsmc
    assert (off.sigma_max, off.adapt_dead_zone, off.phi.s_layer, off.psi.s_layer) == (10.0, False, 0.0, 0.0)
    printed = to_sim_config(loads_scenario('[controller]\nvariant = "as-printed"'), "asmc-arsmc").controller.arsmc
    assert printed.sigma_max == 0.0
    sc = loads_scenario("[controller.arsmc]\nsigma_max = 1.5\nadapt_dead_zone = true\n"
                        "[controller.arsmc.psi]\ns_layer = 0.05")
    on = to_sim_config(sc, "asmc-arsmc").controller.arsmc
    assert (on.sigma_max, on.adapt_dead_zone, on.phi.s_layer, on.psi.s_layer) == (1.5, True, 0.0, 0.05)


@needs_ext
def test_as_printed_variant_sets_every_switch():
    sc = loads_scenario("[controller]\nvariant = 'as-printed'\n[controller.printed]\neq3_measured_theta = false")
    pf = to_sim_config(sc, "asmc-arsmc").controller.printed
    assert pf.td_eps_cubed and pf.eq19_plus_sign and pf.asmc_k_for_r and not pf.eq3_measured_theta


@needs_ext
@pytest.mark.parametrize(
    "text, message",
    [
        ("[controller.arsmc.phi]\nalpha = 2.5", "controller.arsmc.phi.alpha = 2.5 is outside the allowed range (1, 2)"),
        ("[controller.arsmc.psi]\nbeta = 1.0", "controller.arsmc.psi.beta = 1 is outside the allowed range (0, 1)"),
        ("[controller.asmc]\nc1 = -6", "controller.asmc.c1 = -6 is outside the allowed range (0, inf)"),
        ("[sim]\ndt = 0.1", "sim.dt = 0.1 is outside the allowed range (0, 0.01]"),
        ("[sim]\nduration = 0", "sim.duration = 0 is outside the allowed range (0, 36000]"),
        ("[vehicle]\ngravity = 0", "vehicle.gravity = 0 is outside the allowed range (0, inf)"),
        ("[controller.td]\neps = 0", "controller.td.eps = 0 is outside the allowed range (0, inf)"),
        ("[limits]\nmax_tilt = -1", "limits.max_tilt = -1 is outside the allowed range (0, inf)"),
        ("[controller.arsmc.theta]\ns_layer = -0.1",
         "controller.arsmc.theta.s_layer = -0.1 is outside the allowed range [0, inf)"),
        ("[controller.arsmc]\nsigma_max = -1", "controller.arsmc.sigma_max = -1 is outside the allowed range [0, inf)"),
    ],
)
def test_out_of_range_values_from_the_cxx_validation(text, message):
    sc = loads_scenario(text)
    with pytest.raises(ScenarioError) as info:
        to_sim_config(sc, "asmc-arsmc")
    assert str(info.value).startswith(message), str(info.value)
    assert info.value.field == message.split(" = ")[0]


@needs_ext
def test_vector_and_mass_ranges_name_the_element():
    with pytest.raises(ScenarioError) as info:
        to_sim_config(loads_scenario("[vehicle]\ninertia = [4e-3, -1, 8e-3]"), "asmc-arsmc")
    assert info.value.field == "vehicle.inertia[1]"
    assert str(info.value) == "vehicle.inertia[1] = -1 is outside the allowed range (0, inf)"
    with pytest.raises(ScenarioError) as info:
        to_sim_config(loads_scenario("[sim]\nrecord_interval = 1.5e-4"), "asmc-arsmc")
    assert info.value.field == "sim.record_interval" and "whole multiple of dt" in str(info.value)
    with pytest.raises(ScenarioError) as info:
        to_sim_config(loads_scenario("[mass]\npoints = [[0, 2], [5, -1]]"), "asmc-arsmc")
    assert info.value.field == "mass.points[1]" and "(0, inf)" in str(info.value)
    with pytest.raises(ScenarioError) as info:
        to_sim_config(loads_scenario("[mass]\npoints = [[5, 2], [1, 1]]"), "asmc-arsmc")
    assert info.value.field == "mass.points[1]" and "non-decreasing" in str(info.value)


@needs_ext
def test_sim_disturbance_presets_equal_the_python_tables():
    t = np.linspace(0, 20, 201)
    for kind in ("sines", "bias_sines", "none"):
        sc = loads_scenario(f"[disturbance]\nkind = '{kind}'\nscale = 1.5")
        d = to_sim_config(sc, "asmc-arsmc").disturbance
        py = D.evaluate(D.preset_channels(kind), t, scale=1.5)
        sim = np.array([np.asarray(d(tt)) for tt in t])
        np.testing.assert_allclose(sim, py, atol=1e-12, err_msg=kind)


@needs_ext
def test_sim_random_disturbance_equals_numpy_evaluation():
    sc = loads_scenario("[disturbance]\nkind = 'random'\nseed = 42\nband = [1, 3]\nrms = 0.2\nscale = 0.5")
    d = to_sim_config(sc, "asmc-arsmc").disturbance
    t = np.linspace(0, 10, 101)
    py = D.evaluate(D.random_channels(42, (1.0, 3.0), 0.2), t, scale=0.5)
    sim = np.array([np.asarray(d(tt)) for tt in t])
    np.testing.assert_allclose(sim, py, atol=1e-12)


@needs_ext
def test_custom_disturbance_and_initial_state():
    sc = loads_scenario(
        "[disturbance]\nkind = 'custom'\n[disturbance.z]\noffset = -0.5\nterms = [[0.2, 3.0, 0.0]]\n"
        "[initial]\nstate = " + repr([0.1, 0, 1, 0, 0, 0, 0, 0, 0.2, 0, 0, 0]))
    cfg = to_sim_config(sc, "asmc-arsmc")
    v = np.asarray(cfg.disturbance(1.0))
    assert v[2] == pytest.approx(-0.5 + 0.2 * math.sin(3.0)) and np.all(v[[0, 1, 3, 4, 5]] == 0)
    assert not cfg.x0_at_reference
    np.testing.assert_allclose(np.asarray(cfg.x0)[[0, 2, 8]], [0.1, 1.0, 0.2])


@needs_ext
def test_run_flights_validates_every_flight_before_flying(tmp_path):
    from quav_harness.flight.runner import plan_flights, run_flights

    bad = loads_scenario("name = 'bad'\ncontrollers = ['asmc-arsmc', 'asmc-smc']\n[controller.smc]\nc = [1, 1, -1]")
    flights = plan_flights(bad, tmp_path / "bad")
    with pytest.raises(ScenarioError) as info:
        run_flights(flights)
    assert re.match(r"controller\.smc\.c(\[2\])?", info.value.field)
    assert not (tmp_path / "bad" / "asmc-arsmc" / "timeseries.csv").exists()


@needs_ext
def test_features_beyond_the_paper_apply_or_fail_clearly():
    text = ("[controller]\nwindup_scale = 0.5\n[controller.actuator]\ntilt_max = 0.6\n"
            "[controller.asmc]\nm_hat_min = 0.5\n[measurement]\ndelay = 2\n")
    sc = loads_scenario(text)
    if hasattr(quavctl.CascadeParams(), "actuator") and hasattr(quavctl.SimConfig(), "measurement"):
        cfg = to_sim_config(sc, "asmc-arsmc")
        assert cfg.controller.actuator.enabled and cfg.controller.actuator.tilt_max == pytest.approx(0.6)
        assert cfg.controller.windup_scale == pytest.approx(0.5)
        assert cfg.controller.asmc.m_hat_min == pytest.approx(0.5)
        assert cfg.measurement.delay == 2
    else:  # an extension built before these existed
        with pytest.raises(ScenarioError, match="not supported by the installed quavctl"):
            to_sim_config(sc, "asmc-arsmc")
    # absent sections leave the simulator defaults alone, whatever the build
    assert list(to_sim_config(loads_scenario(""), "asmc-arsmc").validate()) == []


def test_mass_scaled_adaptation_reaches_the_controller():
    pytest.importorskip("quavctl")
    off = to_sim_config(loads_scenario(""), "asmc-arsmc").controller.asmc
    on = to_sim_config(loads_scenario("[controller.asmc]\nscale_rates_by_mass = true\n"), "asmc-arsmc").controller.asmc
    assert off.scale_rates_by_mass is False and on.scale_rates_by_mass is True


def test_scenario_files_written_back_read_as_the_same_scenario() -> None:
    import tomllib

    from quav_harness.scenario import load_scenario, loads_scenario
    from quav_harness.scenario.writer import dumps_toml, scenario_toml

    cases = Path(__file__).resolve().parents[2] / "python" / "quav_harness" / "scenario" / "cases"
    for path in sorted(cases.glob("*.toml")):
        sc = load_scenario(path)
        assert loads_scenario(scenario_toml(sc, ["a header"])) == sc, path.name
    data = {"s": 'say "hi"\n\\', "t": True, "i": 3, "f": 0.1 + 0.2, "big": 1e300, "neg": -2.5e-7,
            "arr": [[1.0, 2], [3.0, 4]], "tab": {"x": 1.0, "sub": {"y": [0.5]}, "none": None}}
    back = tomllib.loads(dumps_toml(data))
    assert back == {**data, "tab": {"x": 1.0, "sub": {"y": [0.5]}}}  # None: the key is left out
    assert isinstance(back["i"], int) and isinstance(back["f"], float)
    with pytest.raises(TypeError, match="obj: cannot write a object"):
        dumps_toml({"obj": object()})


def test_every_shipped_toml_file_written_back_parses_to_the_same_document() -> None:
    # GIVEN every shipped scenario, preset and vehicle file, and values as the harness builds them
    # (numpy scalars, tuples, None and tables that set nothing) WHEN dumps_toml (tomli_w) writes
    # them THEN tomllib reads back the same document: None and empty tables left out, numbers exact
    import tomllib

    from quav_harness.scenario.writer import dumps_toml

    root = Path(__file__).resolve().parents[2] / "python" / "quav_harness" / "scenario"
    files = sorted(f for kind in ("cases", "presets", "vehicles") for f in (root / kind).glob("*.toml"))
    assert len(files) > 10
    for f in files:
        doc = tomllib.loads(f.read_text(encoding="utf-8"))
        assert tomllib.loads(dumps_toml(doc, ["written back"])) == doc, f.name
    built = {"f": np.float64(0.1) + np.float64(0.2), "i": np.int64(7), "t": (np.float32(0.5), 2), "inf": np.inf,
             "tab": {"gone": None, "empty": {"x": None}, "kept": {"y": -2.5e-300}}}
    back = tomllib.loads(dumps_toml(built))
    assert back == {"f": 0.30000000000000004, "i": 7, "t": [0.5, 2], "inf": math.inf,
                    "tab": {"kept": {"y": -2.5e-300}}}
    assert isinstance(back["i"], int)
    assert dumps_toml({}) == "\n" and dumps_toml({"a": 1}, ["h", ""]) == "# h\n#\n\na = 1\n"


def test_resolve_preset_takes_a_file_or_a_shipped_name(tmp_path: Path) -> None:
    from quav_harness.scenario.files import builtin_preset_path, resolve_preset

    shipped = builtin_preset_path("paper-vehicle-robust")
    assert resolve_preset("paper-vehicle-robust") == shipped == resolve_preset("paper-vehicle-robust.toml")
    own = tmp_path / "mine.toml"
    own.write_text("[controller.td]\neps = 0.05\n")
    assert resolve_preset(own) == own
    with pytest.raises(ScenarioError, match="no-such-preset: neither a file nor a shipped preset; the shipped "
                                            "presets are: .*paper-vehicle-ideal, paper-vehicle-robust"):
        resolve_preset("no-such-preset")
