"""Fuzzing the quavctl bindings with hypothesis (issue 5).

Hypothesis draws, per example, a controller configuration (parameter overrides
with NaN, infinities, huge, tiny and out-of-range values, set through the
validated setters or ``_set_unchecked``), then a regime for the inputs: the
magnitude of states and references (1e-300 .. 1e300), how often special values
(NaN, +-inf, +-1e308, 5e-324, ...; drawn by hypothesis) replace entries, how dt
is drawn (nominal, log-uniform over 1e-7 .. dt_max, or mixed with 0, negative,
NaN, inf, longer than dt_max), and a seed. Each example then runs a batch of
steps whose inputs come from that seed (hypothesis draws the regime, numpy the
per-step values, so one example is hundreds of steps).

Properties:

- parameters: either a ValueError whose message names the field that was set
  (or the field a cross-field rule ties it to), or a controller whose
  ``validate()`` is empty; NaN and inf are always rejected;
- every step: a finite output U1..U4; the input-fault flags (NON_FINITE_STATE,
  NON_FINITE_REFERENCE, BAD_DT) are set exactly when that input is invalid; a
  faulted step returns the safe output (U1 = m_hat g, within the thrust limits
  when they are on; zero torques) and moves no estimate; a step that did not
  fault respects the actuator limits and the per-motor limits, and leaves the
  estimates finite and inside their projection bounds.

The module counts the steps and asserts at least 100,000 of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

q = pytest.importorskip("quavctl")
if not hasattr(q, "CascadeController"):  # pragma: no cover
    pytest.skip("the quavctl extension is not built", allow_module_level=True)

F = q.flag
INPUT_FAULTS = F.NON_FINITE_STATE | F.NON_FINITE_REFERENCE | F.BAD_DT
STEPS_PER_EXAMPLE = 600
CASCADE_EXAMPLES = 200
MIN_TOTAL_STEPS = 100_000
STEPS = {"cascade": 0, "laws": 0}
# what the fuzzing exercised (asserted at the end: both sides of every property were reached)
SEEN = {"param_error": 0, "param_ok": 0, "input_fault": 0, "output_fault": 0, "clean": 0, "saturated": 0}

SPECIAL_VALUES = (math.nan, math.inf, -math.inf, 1e308, -1e308, 1e300, -1e300, 1e154, -1e154, 1e-300, -1e-300,
                  5e-324, -5e-324, 0.0, -0.0, 2.0**53, 1e20, -1e20)
special = st.one_of(st.sampled_from(SPECIAL_VALUES), st.floats(allow_nan=True, allow_infinity=True))
param_value = st.one_of(
    st.sampled_from(SPECIAL_VALUES),
    st.floats(-10.0, 10.0),
    st.sampled_from((0.0, 1e-9, 0.5, 1.0, 1.5, 2.0, 3.0, 100.0, -1.0)),
)

# (section, field, kind): section is a dotted path from CascadeParams ("" for itself)
SCALAR, VEC3, BOOL = "scalar", "vec3", "bool"
PARAM_FIELDS: tuple[tuple[str, str, str], ...] = (
    *(("asmc", n, SCALAR) for n in ("c1", "m_hat0", "m_hat_min", "m_hat_max", "leak_m", "leak_delta")),
    *(("asmc", n, VEC3) for n in ("r", "beta1", "beta2", "delta_hat0", "delta_hat_max")),
    *(("arsmc", n, SCALAR) for n in ("e_dot_floor", "b_hat_max", "leak_b")),
    *((f"arsmc.{a}", n, SCALAR) for a in ("phi", "theta", "psi")
      for n in ("lam", "alpha", "beta", "omega", "k1", "k2", "nu", "eta0", "eta1", "eta2")),
    *(("smc", n, VEC3) for n in ("c", "k", "eta")),
    *(("bsmc", n, VEC3) for n in ("c1", "c2", "eta")),
    ("td", "eps", SCALAR),
    *(("model", n, SCALAR) for n in ("mass", "arm_length", "gravity", "rot_drag_sign")),
    *(("model", n, VEC3) for n in ("inertia", "trans_drag", "rot_drag")),
    *(("actuator", n, SCALAR) for n in ("u1_min", "u1_max", "tilt_max")),
    ("actuator", "torque_max", VEC3),
    ("actuator", "enabled", BOOL),
    *(("mixer", n, SCALAR) for n in ("k_f", "k_m", "f_min", "f_max")),
    ("mixer", "enabled", BOOL),
    *(("", n, SCALAR) for n in ("uz_min", "windup_scale", "dt_max")),
    *(("", n, BOOL) for n in ("td_on_position", "td_on_yaw")),
)
# cross-field rules: an issue may name a partner of the field that was set
RELATED = {
    "asmc.m_hat_min": {"asmc.m_hat_max", "asmc.m_hat0"},
    "asmc.m_hat_max": {"asmc.m_hat0"},
    "asmc.m_hat0": set(),
    "model.gravity": {"asmc.m_hat_max"},  # m_hat_max * gravity must be finite (the safe hover thrust)
    "actuator.u1_min": {"actuator.u1_max"},
    "mixer.f_min": {"mixer.f_max"},
}


@dataclass(frozen=True)
class Override:
    section: str
    name: str
    kind: str
    value: Any
    unchecked: bool

    @property
    def path(self) -> str:
        return f"{self.section}.{self.name}" if self.section else self.name


@st.composite
def overrides(draw: Any) -> Override:
    section, name, kind = draw(st.sampled_from(PARAM_FIELDS))
    if kind == BOOL:
        value: Any = draw(st.booleans())
    elif kind == VEC3:
        n = draw(st.sampled_from((3, 3, 3, 3, 2, 4)))  # mostly the right shape
        value = np.array(draw(st.lists(param_value, min_size=n, max_size=n)), dtype=float)
    else:
        value = draw(param_value)
    return Override(section, name, kind, value, draw(st.booleans()))


@dataclass(frozen=True)
class Regime:
    law: str
    actuator: bool
    mixer: bool
    td_on_position: bool
    td_on_yaw: bool
    seed: int
    state_scale: float
    ref_scale: float
    p_special: float
    specials: tuple[float, ...]
    dt_mode: str


regimes = st.builds(
    Regime,
    law=st.sampled_from(("arsmc", "smc", "bsmc")),
    actuator=st.booleans(),
    mixer=st.booleans(),
    td_on_position=st.booleans(),
    td_on_yaw=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
    state_scale=st.sampled_from((1e-300, 1e-6, 1e-2, 0.3, 1.0, 10.0, 1e3, 1e8, 1e150, 1e300)),
    ref_scale=st.sampled_from((0.0, 1e-6, 1.0, 10.0, 1e6, 1e300)),
    p_special=st.sampled_from((0.0, 0.01, 0.05, 0.2, 0.6)),
    specials=st.lists(special, min_size=1, max_size=6).map(tuple),
    dt_mode=st.sampled_from(("nominal", "log-uniform", "mixed-invalid")),
)


def _obj(cp: Any, section: str) -> Any:
    obj = cp
    for part in filter(None, section.split(".")):
        obj = getattr(obj, part)
    return obj


def _issue_field(issue: str) -> str:
    """The dotted field of "<field> = <value> is outside ...", without an [i] index."""
    name = issue.split(" = ", 1)[0].strip()
    return name.split("[", 1)[0]


def apply_overrides(cp: Any, ovs: list[Override]) -> list[Override]:
    """Apply each override; a rejected setter must name its field. Returns the applied ones."""
    applied = []
    for ov in ovs:
        obj = _obj(cp, ov.section)
        try:
            if ov.unchecked:
                obj._set_unchecked(ov.name, ov.value)
            else:
                setattr(obj, ov.name, ov.value)
        except ValueError as exc:
            assert ov.name in str(exc), f"{ov.path}: {exc}"
            continue
        applied.append(ov)
    return applied


def build_controller(ovs: list[Override], r: Regime) -> tuple[Any, Any]:
    """A controller from the drawn parameters, or (after checking the error) the regime's defaults."""
    cp = q.CascadeParams()
    cp.attitude_law = getattr(q.AttitudeLaw, r.law)
    cp.td_on_position = r.td_on_position
    cp.td_on_yaw = r.td_on_yaw
    if r.actuator:
        cp.actuator = q.ActuatorLimits(enabled=True, u1_min=1.6, u1_max=39.2, torque_max=np.array([1.0, 1.0, 0.3]),
                                       tilt_max=0.6)
    if r.mixer:
        cp.mixer = q.MixerParams(enabled=True, f_min=0.4, f_max=9.8)
    default = cp.copy()
    applied = apply_overrides(cp, ovs)
    try:
        ctl = q.CascadeController(cp)
    except ValueError as exc:
        issues = list(getattr(exc, "issues", [str(exc)]))
        assert issues
        allowed = set()
        for ov in applied:
            allowed |= {ov.path} | RELATED.get(ov.path, set())
        for issue in issues:
            assert _issue_field(issue) in allowed, f"{issue!r} names none of {sorted(allowed)}"
        SEEN["param_error"] += 1
        return q.CascadeController(default), default
    assert list(cp.validate()) == []
    SEEN["param_ok"] += 1
    final = {ov.path: ov for ov in applied}  # the last value set on each field
    for ov in final.values():  # NaN and inf never pass
        if ov.kind != BOOL:
            assert np.all(np.isfinite(np.asarray(ov.value, dtype=float))), f"{ov.path} = {ov.value} accepted"
    return ctl, cp


def _draw_dt(rng: np.random.Generator, mode: str, dt_max: float) -> float:
    if mode == "nominal":
        return 1e-3
    hi = min(dt_max, 1.0)
    top = math.log10(hi)
    valid = float(10 ** rng.uniform(min(-7.0, top), top))  # validation accepts dt_max below 1e-7 too
    if mode == "log-uniform" or rng.random() < 0.6:
        return valid
    return float(rng.choice([0.0, -1e-3, -math.inf, math.nan, math.inf, 2 * dt_max if dt_max < 1e307 else math.inf,
                             5e-324]))


def _inject(rng: np.random.Generator, v: np.ndarray, r: Regime) -> None:
    if r.p_special and rng.random() < r.p_special:
        k = int(rng.integers(1, 4))
        idx = rng.integers(0, v.size, k)
        v[idx] = rng.choice(np.asarray(r.specials, dtype=float), k)


def run_steps(ctl: Any, cp: Any, r: Regime, n: int) -> int:
    rng = np.random.default_rng(r.seed)
    act, mix, arsmc = cp.actuator, cp.mixer, cp.arsmc
    asmc = ctl.params.asmc  # the bounds in use (0 in cp: relative to the vehicle mass)
    g = cp.model.gravity
    ref = q.Reference()
    with np.errstate(all="ignore"):
        for _ in range(n):
            x = r.state_scale * rng.normal(size=12)
            refv = r.ref_scale * rng.normal(size=12)
            _inject(rng, x, r)
            _inject(rng, refv, r)
            ref.p, ref.v, ref.a = refv[0:3], refv[3:6], refv[6:9]
            ref.psi, ref.psi_dot, ref.psi_ddot = float(refv[9]), float(refv[10]), float(refv[11])
            dt = _draw_dt(rng, r.dt_mode, cp.dt_max)
            m_before = ctl.m_hat
            out = ctl.step(x, ref, dt)
            u = np.asarray(out.u)
            assert u.shape == (4,) and np.all(np.isfinite(u)), (u, out.flags)
            expected = 0
            if not np.all(np.isfinite(x)):
                expected |= F.NON_FINITE_STATE
            if not np.all(np.isfinite(refv)):
                expected |= F.NON_FINITE_REFERENCE
            # dt_max and the TD's step bound td.eps / 4 (tracking_differentiator.hpp, td_dt_max)
            if not (math.isfinite(dt) and 0 < dt <= cp.dt_max and dt <= 0.25 * cp.td.eps):
                expected |= F.BAD_DT
            assert out.flags & INPUT_FAULTS == expected, (q.flag.names(out.flags), expected)
            m_after = ctl.m_hat
            assert math.isfinite(m_after) and asmc.m_hat_min <= m_after <= asmc.m_hat_max
            if out.fault:
                SEEN["input_fault" if expected else "output_fault"] += 1
                # hover thrust from the estimate, through the same limits and mixer as any output
                u1 = m_before * g
                if act.enabled:
                    u1 = min(max(u1, act.u1_min), act.u1_max)
                if mix.enabled:
                    u1 = min(max(u1, 4 * mix.f_min), 4 * mix.f_max)
                assert u[0] == pytest.approx(u1, rel=1e-12) and np.all(u[1:] == 0.0), (u, m_before)
                assert m_after == m_before
                continue
            SEEN["clean"] += 1
            if out.flags & (F.SAT_MASK | F.MOTOR_SAT | F.TILT_LIMIT):
                SEEN["saturated"] += 1
            if act.enabled and not mix.enabled:
                assert act.u1_min <= u[0] <= act.u1_max
                assert np.all(np.abs(u[1:]) <= np.asarray(act.torque_max))
            if mix.enabled:
                f = np.asarray(out.motor_thrust)
                tol = 1e-9 * max(1.0, mix.f_max)
                assert np.all(f >= mix.f_min - tol) and np.all(f <= mix.f_max + tol), f
            b = np.asarray(out.attitude.b_hat)
            assert np.all(np.isfinite(b)) and np.all(b >= 0.0) and np.all(b <= arsmc.b_hat_max)
    return n


@settings(max_examples=CASCADE_EXAMPLES, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(ovs=st.lists(overrides(), max_size=4), regime=regimes)
def _fuzz_cascade(ovs: list[Override], regime: Regime) -> None:
    ctl, cp = build_controller(ovs, regime)
    STEPS["cascade"] += run_steps(ctl, cp, regime, STEPS_PER_EXAMPLE)


@pytest.mark.slow
def test_fuzz_cascade_controller() -> None:
    before = STEPS["cascade"]
    _fuzz_cascade()
    assert STEPS["cascade"] - before >= CASCADE_EXAMPLES * STEPS_PER_EXAMPLE * 0.9


# ------------------------------------------------------------ the loops on their own

LAW_STEPS = 200


@settings(max_examples=60, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(regime=regimes, which=st.sampled_from(("arsmc", "smc", "bsmc", "asmc")))
def _fuzz_laws(regime: Regime, which: str) -> None:
    rng = np.random.default_rng(regime.seed)
    law: Any = {"arsmc": q.AttitudeArsmc, "smc": q.AttitudeSmc, "bsmc": q.AttitudeBsmc,
                "asmc": q.PositionAsmc}[which]()
    with np.errstate(all="ignore"):
        for _ in range(LAW_STEPS):
            x = regime.state_scale * rng.normal(size=12)
            r3 = regime.ref_scale * rng.normal(size=9)
            _inject(rng, x, regime)
            _inject(rng, r3, regime)
            dt = _draw_dt(rng, regime.dt_mode, 0.1)
            bad_dt = not (math.isfinite(dt) and dt > 0)
            bad = (not np.all(np.isfinite(x))) or (not np.all(np.isfinite(r3))) or bad_dt
            if which == "asmc":
                m0 = law.m_hat
                out = law.step(x, r3[0:3], r3[3:6], r3[6:9], dt)
                vals = np.asarray(out.force)
                if bad:
                    assert out.flags & INPUT_FAULTS and law.m_hat == m0
            else:
                out = law.step(x, r3[0:3], r3[3:6], r3[6:9], dt)
                vals = np.asarray(out.torque)
                if bad:
                    assert out.flags & INPUT_FAULTS and np.all(vals == 0.0)
            assert np.all(np.isfinite(vals)), (which, vals, q.flag.names(out.flags))
            if which == "arsmc":
                assert np.all(np.isfinite(np.asarray(law.b_hat))) and np.all(np.isfinite(np.asarray(law.sigma)))
    STEPS["laws"] += LAW_STEPS


def test_fuzz_attitude_and_position_laws() -> None:
    before = STEPS["laws"]
    _fuzz_laws()
    assert STEPS["laws"] > before


def test_fuzzed_at_least_100k_steps() -> None:
    if STEPS["cascade"] == 0:  # run on its own (-k): fuzz here
        test_fuzz_cascade_controller()
    total = STEPS["cascade"] + STEPS["laws"]
    assert total >= MIN_TOTAL_STEPS, f"only {total} fuzzed steps"
    assert all(v > 0 for v in SEEN.values()), SEEN
