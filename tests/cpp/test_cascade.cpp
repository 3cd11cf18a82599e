// quavctl/cascade.hpp: the cascaded controller of Fig. 1 (TD -> ASMC -> eq. (3) -> TD -> ARSMC).
#include <quavctl/cascade.hpp>
#include <quavctl/plant.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "case1_reference.hpp"
#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::case1_reference;
using quavctl_test::nan;

namespace {

/// Eq. (49): 2 kg to 5 s, then -0.05 kg/s to 25 s, then 1 kg.
template <class T>
T case1_mass(T t) {
  return t < T(5) ? T(2) : (t < T(25) ? T(2) - T(0.05) * (t - T(5)) : T(1));
}

struct LoopResult {
  bool finite = true;
  double t_end = 0;           ///< time reached (early stop on divergence)
  double max_pos_err_after5 = 0;
  double max_pos_err = 0;
  double max_tilt = 0;        ///< max |phi|, |theta|
  double max_psi_err_after10 = 0;
  double final_psi_err = 0;
  long faults = 0;
  std::uint32_t flags = 0;
  double m_hat_end = 0;
  bool diverged = false;      ///< |position error| > 5 m or |tilt| > 1.5 rad
};

/// Paper case 1 in closed loop: plant RK4 at dt, controller stepped every plant step,
/// start at rest at p_d(0), level, psi = 0, no disturbance.
template <class T>
LoopResult run_case1(const CascadeParams<T>& params, T dt, double tend) {
  Plant<T> plant;
  CascadeController<T> ctl;
  EXPECT_TRUE(ctl.set_params(params).ok());
  typename Plant<T>::State x = Plant<T>::State::Zero();
  x.template segment<3>(idx::pos) = case1_reference<T>(T(0)).p;
  LoopResult r;
  const long n = std::lround(tend / double(dt));
  for (long k = 0; k < n; ++k) {
    const T t = T(double(k) * double(dt));
    const auto out = ctl.step(x, case1_reference(t), dt);
    r.flags |= out.flags;
    if (out.fault()) ++r.faults;
    x = plant.rk4_step(x, out.u, t, dt, [](T tt, T& m, typename Plant<T>::Disturbance& d) {
      m = case1_mass(tt);
      d.setZero();
    });
    const double tn = double(k + 1) * double(dt);
    r.t_end = tn;
    if (!x.allFinite()) {
      r.finite = false;
      r.diverged = true;
      return r;
    }
    const auto ref = case1_reference(T(tn));
    const double pe = double((x.template segment<3>(idx::pos) - ref.p).norm());
    const double tilt = std::max(std::abs(double(x[idx::phi])), std::abs(double(x[idx::theta])));
    r.max_pos_err = std::max(r.max_pos_err, pe);
    if (tn > 5) r.max_pos_err_after5 = std::max(r.max_pos_err_after5, pe);
    if (tn > 10) r.max_psi_err_after10 = std::max(r.max_psi_err_after10, std::abs(double(x[idx::psi] - ref.psi)));
    r.max_tilt = std::max(r.max_tilt, tilt);
    r.final_psi_err = std::abs(double(x[idx::psi] - ref.psi));
    if (pe > 5 || tilt > 1.5) {
      r.diverged = true;
      return r;
    }
  }
  r.m_hat_end = double(ctl.m_hat());
  return r;
}

/// The limits, the mixer, anti-windup and the yaw TD, with torque limits case 1 reaches (the
/// yaw step needs more: U4 and its re-seat bind).
template <class T>
CascadeParams<T> limited_mixed_params() {
  CascadeParams<T> p;
  p.actuator.enabled = true;
  p.actuator.torque_max << T(0.05), T(0.05), T(0.005);
  p.mixer.enabled = true;
  p.windup_scale = T(0.5);
  p.td_on_yaw = true;
  return p;
}

}  // namespace

template <class T>
class CascadeTest : public ::testing::Test {
 protected:
  using State = typename Plant<T>::State;
  using Vec4 = Eigen::Matrix<T, 4, 1>;
  CascadeParams<T> p = CascadeParams<T>{}.resolved();  // the defaults in use
  CascadeController<T> c;
  void SetUp() override { ASSERT_TRUE(c.set_params(p).ok()); }
  /// At rest at position `pos`, level, yaw psi.
  static State rest_at(const Eigen::Matrix<T, 3, 1>& pos, T psi) {
    State x = State::Zero();
    x.template segment<3>(idx::pos) = pos;
    x[idx::psi] = psi;
    return x;
  }
};
QUAVCTL_TYPED_SUITE(CascadeTest);

TYPED_TEST(CascadeTest, HoverEquilibrium) {
  using T = TypeParam;
  for (AttitudeLaw law : {AttitudeLaw::kArsmc, AttitudeLaw::kSmc, AttitudeLaw::kBsmc}) {
    CascadeParams<T> p;
    p.attitude_law = law;
    p.asmc.m_hat0 = p.model.mass;
    CascadeController<T> c;
    ASSERT_TRUE(c.set_params(p).ok());
    Reference<T> ref;
    ref.p << T(0.5), T(-1), T(2);
    ref.psi = T(0.3);
    const auto x = TestFixture::rest_at(ref.p, ref.psi);
    const T mg = p.model.mass * p.model.gravity;
    for (int k = 0; k < 2000; ++k) {
      const auto out = c.step(x, ref, T(1e-3));
      ASSERT_FALSE(out.fault()) << std::hex << out.flags;
      EXPECT_NEAR(out.u[0], mg, quavctl_test::tight<T>(T(100)));
      EXPECT_LT(out.u.template tail<3>().cwiseAbs().maxCoeff(), quavctl_test::tight<T>()) << int(law);
      EXPECT_NEAR(out.command.phi_d, T(0), quavctl_test::tight<T>());
      EXPECT_NEAR(out.command.theta_d, T(0), quavctl_test::tight<T>());
    }
    EXPECT_EQ(c.m_hat(), p.model.mass);
  }
}

TYPED_TEST(CascadeTest, FaultsGiveSafeOutputAndLeaveStateUntouched) {
  using T = TypeParam;
  CascadeController<T> twin;
  ASSERT_TRUE(twin.set_params(this->p).ok());
  Plant<T> plant;
  const T dt = T(1e-3);
  typename TestFixture::State x = Plant<T>::State::Zero();
  x.template segment<3>(idx::pos) = case1_reference<T>(T(0)).p;
  // fly 2 s of case 1 so that every internal state (TDs, m_hat, Delta_hat, sigma, b_hat) moved
  for (int k = 0; k < 2000; ++k) {
    const T t = T(k) * dt;
    const auto a = this->c.step(x, case1_reference(t), dt);
    const auto b = twin.step(x, case1_reference(t), dt);
    ASSERT_EQ(a.u, b.u);
    x = plant.rk4_step(x, a.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
  ASSERT_NE(this->c.m_hat(), this->p.asmc.m_hat0);
  const T t = T(2);
  const Reference<T> ref = case1_reference(t);
  const T m_hat = this->c.m_hat();
  auto expect_safe = [&](const CascadeOutput<T>& out, std::uint32_t bit) {
    EXPECT_TRUE(out.fault());
    EXPECT_TRUE(out.flags & bit) << std::hex << out.flags;
    EXPECT_EQ(out.u[0], m_hat * this->p.model.gravity);
    EXPECT_EQ(out.u[1], T(0));
    EXPECT_EQ(out.u[2], T(0));
    EXPECT_EQ(out.u[3], T(0));
    EXPECT_EQ(this->c.m_hat(), m_hat);
  };
  for (int i = 0; i < 12; ++i) {
    auto xb = x;
    xb[i] = nan<T>();
    expect_safe(this->c.step(xb, ref, dt), flag::kNonFiniteState);
    xb[i] = -quavctl_test::inf<T>();
    expect_safe(this->c.step(xb, ref, dt), flag::kNonFiniteState);
  }
  for (int f = 0; f < 6; ++f) {
    Reference<T> rb = ref;
    switch (f) {
      case 0: rb.p[0] = nan<T>(); break;
      case 1: rb.v[1] = nan<T>(); break;
      case 2: rb.a[2] = quavctl_test::inf<T>(); break;
      case 3: rb.psi = nan<T>(); break;
      case 4: rb.psi_dot = nan<T>(); break;
      default: rb.psi_ddot = nan<T>(); break;
    }
    expect_safe(this->c.step(x, rb, dt), flag::kNonFiniteReference);
  }
  for (T bad : {T(0), T(-dt), nan<T>(), quavctl_test::inf<T>()}) expect_safe(this->c.step(x, ref, bad), flag::kBadDt);
  // within dt_max (0.1 s) but above the TD's bound td.eps / 4 = 10 ms (tracking_differentiator.hpp):
  // 30 ms and 50 ms are where the TD cycled at +-300 rad/s^2 and the cascade sent 33.8 N m
  const T td_bound = td_dt_max(CascadeParams<T>().td.eps);
  for (T bad : {std::nextafter(td_bound, T(1)), T(0.03), T(0.05)}) expect_safe(this->c.step(x, ref, bad), flag::kBadDt);
  {  // all three at once
    auto xb = x;
    xb[0] = nan<T>();
    Reference<T> rb = ref;
    rb.p[2] = nan<T>();
    const auto out = this->c.step(xb, rb, nan<T>());
    expect_safe(out, flag::kNonFiniteState);
    EXPECT_TRUE(out.flags & flag::kNonFiniteReference);
    EXPECT_TRUE(out.flags & flag::kBadDt);
  }
  // internal overflow: a finite but absurd reference makes U_z overflow to -inf (kNonFiniteOutput)
  {
    Reference<T> rb = ref;
    rb.p[2] = std::numeric_limits<T>::max();
    const auto out = this->c.step(x, rb, dt);
    expect_safe(out, flag::kNonFiniteOutput);
  }
  // the next valid steps are bit-identical to the twin that never saw the bad steps
  for (int k = 0; k < 500; ++k) {
    const T tk = t + T(k) * dt;
    const auto a = this->c.step(x, case1_reference(tk), dt);
    const auto b = twin.step(x, case1_reference(tk), dt);
    ASSERT_FALSE(a.fault());
    ASSERT_EQ(a.u, b.u) << "step " << k;
    ASSERT_EQ(a.flags, b.flags);
    x = plant.rk4_step(x, a.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
  EXPECT_EQ(this->c.m_hat(), twin.m_hat());
}

TYPED_TEST(CascadeTest, ResetMatchesFreshController) {
  using T = TypeParam;
  const auto x = TestFixture::rest_at(Eigen::Matrix<T, 3, 1>(T(0.1), T(0.2), T(0.3)), T(0.1));
  for (int k = 0; k < 300; ++k) this->c.step(x, case1_reference(T(k) * T(1e-3)), T(1e-3));
  this->c.reset();
  CascadeController<T> fresh;
  ASSERT_TRUE(fresh.set_params(this->p).ok());
  for (int k = 0; k < 50; ++k) {
    const auto a = this->c.step(x, case1_reference(T(k) * T(1e-3)), T(1e-3));
    const auto b = fresh.step(x, case1_reference(T(k) * T(1e-3)), T(1e-3));
    ASSERT_EQ(a.u, b.u) << k;
  }
}

TYPED_TEST(CascadeTest, UzGuardIsFlaggedNotAFault) {
  using T = TypeParam;
  Reference<T> ref;
  ref.p << T(0), T(0), T(1);
  ref.a << T(1), T(0), T(-30);  // demand more than free fall
  const auto out = this->c.step(TestFixture::rest_at(ref.p, T(0)), ref, T(1e-3));
  EXPECT_TRUE(out.flags & flag::kUzGuard);
  EXPECT_FALSE(out.fault());
  EXPECT_TRUE(out.u.allFinite());
  EXPECT_GT(out.u[0], T(0));
  EXPECT_NEAR(out.command.u1 * std::cos(out.command.theta_d) * std::cos(out.command.phi_d), this->p.uz_min,
              quavctl_test::loose<T>());
}

TYPED_TEST(CascadeTest, TiltLimitKeepsTheUzGuard) {
  using T = TypeParam;
  // A demand for more than free fall (U_z < uz_min, kUzGuard) that also tilts past the
  // tilt limit (kTiltLimit). Eq. (3) raises U_z to uz_min; the tilt limit then keeps U_z
  // and recomputes U1 = U_z / (cos theta_d cos phi_d) for the limited angles. So the
  // command must be U1 = uz_min / (cos theta_d cos phi_d) > 0, and U1 must not be clamped.
  CascadeParams<T> p;
  p.actuator.enabled = true;
  p.actuator.tilt_max = T(0.3);
  ASSERT_TRUE(this->c.set_params(p).ok());
  Reference<T> ref;
  ref.p << T(1), T(0), T(1);
  ref.a << T(0), T(0), T(-30);
  const auto out = this->c.step(TestFixture::rest_at(Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1)), T(0)), ref, T(1e-3));
  ASSERT_TRUE(out.flags & flag::kUzGuard);
  ASSERT_TRUE(out.flags & flag::kTiltLimit);
  ASSERT_FALSE(out.fault());
  EXPECT_NEAR(out.command.theta_d, T(0.3), quavctl_test::tight<T>());
  // (regression: fixed in 02479ff, U1 came from the unguarded U_z: -42 N, clamped to 0)
  ASSERT_GT(out.command.u1, T(0)) << "tilt-limited U1 from the unguarded U_z = " << out.position.force[2];
  const T expected = p.uz_floor() / (std::cos(out.command.theta_d) * std::cos(out.command.phi_d));
  EXPECT_NEAR(out.command.u1, expected, quavctl_test::loose<T>());
  EXPECT_NEAR(out.u[0], expected, quavctl_test::loose<T>());
  EXPECT_FALSE(out.flags & flag::kSatU1) << "U1 within [u1_min, u1_max] needs no clamp";
}

TYPED_TEST(CascadeTest, SignsOfTheOuterLoop) {
  using T = TypeParam;
  // vehicle behind the reference in +x (at psi = 0): pitch forward (theta_d > 0); to the
  // right of it in -y: roll with phi_d < 0 (eq. 4); below it: more thrust than weight.
  Reference<T> ref;
  ref.p << T(1), T(0), T(1);
  const auto behind = this->c.step(TestFixture::rest_at(Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1)), T(0)), ref, T(1e-3));
  EXPECT_GT(behind.command.theta_d, T(0));
  EXPECT_GT(behind.position.force[0], T(0));
  this->c.reset();
  ref.p << T(0), T(1), T(1);
  const auto right = this->c.step(TestFixture::rest_at(Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1)), T(0)), ref, T(1e-3));
  EXPECT_LT(right.command.phi_d, T(0));
  this->c.reset();
  ref.p << T(0), T(0), T(2);
  const auto below = this->c.step(TestFixture::rest_at(Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1)), T(0)), ref, T(1e-3));
  EXPECT_GT(below.u[0], this->p.model.mass * this->p.model.gravity);
}

TEST(CascadeCase1, DoubleDt1e4StaysBoundedFor30s) {
  // The acceptance run: paper case 1 (eqs. 49, 50), RK4 plant and controller at 1e-4 s.
  // Measured: max |p - p_d| = 0.177 m (the z lag of the mass ramp, NOTES: ~0.204 m
  // predicted), max tilt 0.005 rad, no faults, m_hat -> 1.02 kg at 30 s (true 1 kg).
  CascadeParamsd p;
  const LoopResult r = run_case1<double>(p, 1e-4, 30.0);
  ASSERT_TRUE(r.finite) << "t = " << r.t_end;
  ASSERT_FALSE(r.diverged) << "t = " << r.t_end;
  EXPECT_EQ(r.faults, 0);
  EXPECT_LT(r.max_pos_err_after5, 0.5);
  EXPECT_LT(r.max_pos_err_after5, 0.25) << "tighter: the predicted mass-ramp lag is 0.204 m";
  EXPECT_LT(r.max_tilt, 0.5);
  EXPECT_LT(r.max_psi_err_after10, 1e-2);
  EXPECT_NEAR(r.m_hat_end, 1.0, 0.1) << "the mass estimate follows the load";
  ::testing::Test::RecordProperty("max_pos_err", std::to_string(r.max_pos_err));
  ::testing::Test::RecordProperty("max_tilt", std::to_string(r.max_tilt));
}

TEST(CascadeCase1, FloatDt1e3StaysBoundedFor30s) {
  // Float at a 1 ms step works too. Measured: max |p - p_d| = 0.177 m, max tilt 0.006 rad.
  CascadeParamsf p;
  const LoopResult r = run_case1<float>(p, 1e-3f, 30.0);
  ASSERT_TRUE(r.finite) << "t = " << r.t_end;
  ASSERT_FALSE(r.diverged) << "t = " << r.t_end;
  EXPECT_EQ(r.faults, 0);
  EXPECT_LT(r.max_pos_err_after5, 0.5);
  EXPECT_LT(r.max_tilt, 0.5);
  EXPECT_NEAR(r.m_hat_end, 1.0, 0.1);
}

TYPED_TEST(CascadeTest, ComparisonLawsAndTdOptionsFlyCase1) {
  using T = TypeParam;
  // 10 s of case 1 with the SMC and BSMC attitude laws (dt = 1e-3), and with the TD options
  // (position derivatives and yaw rate from TDs, dt = 1e-4): all stay bounded.
  // Measured max |p - p_d| after 5 s: SMC 0.102 m, BSMC 0.103 m, TD options 0.098 m.
  // The TD options need the fine step: at dt = 1e-3 the TD's second-derivative estimate x3
  // is biased (mean error 0.35 m/s^2 on x_d = 0.2 cos(t/4), whose true acceleration is at
  // most 0.0125 m/s^2), and with r_x = r_y = 0.005 the vehicle drifts: 0.58 m at 10 s.
  struct Variant {
    AttitudeLaw law;
    bool td_pos, td_yaw;
    T dt;
  };
  for (const Variant v : {Variant{AttitudeLaw::kSmc, false, false, T(1e-3)},
                          Variant{AttitudeLaw::kBsmc, false, false, T(1e-3)},
                          Variant{AttitudeLaw::kArsmc, true, true, T(1e-4)}}) {
    CascadeParams<T> p;
    p.attitude_law = v.law;
    p.td_on_position = v.td_pos;
    p.td_on_yaw = v.td_yaw;
    const LoopResult r = run_case1<T>(p, v.dt, 10.0);
    const int id = int(v.law) + (v.td_pos ? 10 : 0);
    EXPECT_FALSE(r.diverged) << id << " t " << r.t_end;
    EXPECT_EQ(r.faults, 0) << id;
    EXPECT_LT(r.max_pos_err_after5, 0.2) << id;
    EXPECT_LT(r.max_tilt, 0.1) << id;
    EXPECT_LT(r.final_psi_err, 0.01) << id;
  }
}

TYPED_TEST(CascadeTest, AllAsPrintedFailsWhereConsistentFlies) {
  using T = TypeParam;
  // The paper's printed laws, all at once: the TD of eq. (5) with eps^3 diverges and the
  // yaw loop runs away (s(0) != 0 through (14), positive feedback of (19)). Measured
  // (double, dt = 1e-4): psi ~1e182 rad and |p - p_d| ~ 9 m at t = 2 s; the cascade
  // returns its safe output (kNonFiniteOutput) from then on. The consistent forms fly
  // the same 5 s with |p - p_d| < 0.05 m.
  const T dt = quavctl_test::is_float<T>() ? T(1e-3) : T(1e-4);
  CascadeParams<T> printed;
  printed.printed = PrintedForms::all_as_printed();
  const LoopResult bad = run_case1<T>(printed, dt, 5.0);
  const LoopResult good = run_case1<T>(CascadeParams<T>{}, dt, 5.0);
  EXPECT_FALSE(good.diverged);
  EXPECT_EQ(good.faults, 0);
  EXPECT_LT(good.max_pos_err, 0.05);
  EXPECT_TRUE(bad.diverged || bad.faults > 0) << "printed forms flew: max err " << bad.max_pos_err;
  EXPECT_TRUE(bad.diverged || bad.max_pos_err > 1.0);
}

// td_on_yaw: a reference that wraps from +pi to -pi reaches the yaw TD unwrapped, so the
// TD's output moves on smoothly instead of taking a 2 pi step (and a yaw torque spike).
TYPED_TEST(CascadeTest, YawTdTakesTheReferenceUnwrapped) {
  using T = TypeParam;
  CascadeParams<T> p;
  p.td_on_yaw = true;
  CascadeController<T> ctl;
  ASSERT_TRUE(ctl.set_params(p).ok());
  typename CascadeController<T>::State x = CascadeController<T>::State::Zero();
  x[idx::z] = T(0.5);
  Reference<T> ref;
  ref.p << T(0), T(0), T(0.5);
  const T pi = pi_v<T>();
  const T dt = T(1e-3);
  T prev = T(0);
  for (int k = 0; k < 400; ++k) {  // psi_d = pi - 0.2 + 0.001 k: crosses +pi at k = 200
    ref.psi = wrap_pi(pi - T(0.2) + T(0.001) * T(k));
    x[idx::psi] = ref.psi;
    const auto out = ctl.step(x, ref, dt);
    ASSERT_FALSE(out.fault()) << k;
    if (k > 0) {
      EXPECT_LT(std::abs(out.attitude_ref.angle[2] - prev), T(0.01)) << "step " << k;
    }
    prev = out.attitude_ref.angle[2];
    EXPECT_LT(std::abs(out.attitude.e[2]), T(0.05)) << "step " << k;  // the TD lag on a 1 rad/s ramp
  }
  EXPECT_GT(prev, pi) << "the TD's yaw went on past pi";
}


// ArsmcCascadeController (attitude_loop.hpp): the cascade that stores the ARSMC only flies
// exactly the selectable cascade's ARSMC, with limits, mixer and anti-windup on, and refuses
// the comparison laws by name.
TYPED_TEST(CascadeTest, ArsmcOnlyCascadeFliesTheSameBitsAndStoresLess) {
  using T = TypeParam;
  static_assert(sizeof(ArsmcCascadeController<T>) + 2 * sizeof(AttitudeSmc<T>) <= sizeof(CascadeController<T>),
                "the ARSMC-only cascade stores no comparison law");
  const CascadeParams<T> p = limited_mixed_params<T>();
  CascadeController<T> all;
  ArsmcCascadeController<T> lean;
  ASSERT_TRUE(all.set_params(p).ok());
  ASSERT_TRUE(lean.set_params(p).ok());
  Plant<T> plant;
  typename TestFixture::State x = TestFixture::rest_at(case1_reference(T(0)).p, T(0));
  const T dt = T(1e-3);
  std::uint32_t seen = 0;
  for (int k = 0; k < 3000; ++k) {
    const T t = T(k) * dt;
    const auto& a = all.step(x, case1_reference(t), dt);
    const auto& b = lean.step(x, case1_reference(t), dt);
    ASSERT_EQ(a.u, b.u) << k;
    ASSERT_EQ(a.flags, b.flags) << k;
    ASSERT_EQ(a.attitude.sigma, b.attitude.sigma) << k;
    ASSERT_EQ(a.attitude.b_hat, b.attitude.b_hat) << k;
    seen |= a.flags;
    x = plant.rk4_step(x, a.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
  EXPECT_TRUE(seen & flag::kSatU4) << "the torque limit never bound: the anti-windup path went untested; flags " << seen;
  // it still flies: 0.0133 m from the reference at 3 s (float and double)
  EXPECT_LT(double((x.template segment<3>(idx::pos) - case1_reference(T(3)).p).norm()), 0.02);

  // a comparison law: an issue naming attitude_law, and the controller keeps its parameters
  CascadeParams<T> smc = p;
  smc.attitude_law = AttitudeLaw::kSmc;
  const ValidationReport r = lean.set_params(smc);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "attitude_law");
  EXPECT_NE(std::string(r[0].range).find("ARSMC only"), std::string::npos) << r[0].range;
  EXPECT_EQ(lean.params().attitude_law, AttitudeLaw::kArsmc);
  EXPECT_TRUE(all.set_params(smc).ok());
}

// A default-constructed controller is the one set_params(CascadeParams<T>{}) makes (its
// constructor holds no report or parameter copy on the stack), for both attitude loops.
template <class Controller, class T>
void expect_default_is_set_params_of_defaults() {
  Controller fresh;
  Controller set;
  ASSERT_TRUE(set.set_params(CascadeParams<T>{}).ok());
  Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  x.template segment<3>(idx::pos) = case1_reference(T(0)).p;
  x[idx::phi] = T(0.1);  // off the reference: every state moves
  const T dt = T(1e-3);
  for (int k = 0; k < 2000; ++k) {
    const auto& a = fresh.step(x, case1_reference(T(k) * dt), dt);
    const auto& b = set.step(x, case1_reference(T(k) * dt), dt);
    ASSERT_EQ(a.u, b.u) << k;
    ASSERT_EQ(a.flags, b.flags) << k;
    ASSERT_EQ(a.position.m_hat, b.position.m_hat) << k;
    ASSERT_EQ(a.attitude.b_hat, b.attitude.b_hat) << k;
    ASSERT_EQ(a.attitude_ref.accel, b.attitude_ref.accel) << k;
    x = plant.rk4_step(x, a.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
}

TYPED_TEST(CascadeTest, DefaultConstructedIsSetParamsOfTheDefaults) {
  using T = TypeParam;
  expect_default_is_set_params_of_defaults<CascadeController<T>, T>();
  expect_default_is_set_params_of_defaults<ArsmcCascadeController<T>, T>();
}

// The lean step (step_lean: U1..U4, motor thrusts and flags, no copy of the diagnostics) is
// the full step: the same bits every step, through limits, mixer, anti-windup, the
// autopilot's status and every kind of rejected step, without and with the ARSMC's rate filter
// (whose state a rejected step leaves and a frozen one advances); the diagnostics it does not
// copy are the tasks' (position_task().last(), attitude_task().last()).
TYPED_TEST(CascadeTest, LeanStepIsTheFullStepWithoutTheDiagnostics) {
  using T = TypeParam;
  for (const T tau : {T(0), T(0.01)}) {
  SCOPED_TRACE(testing::Message() << "rate_filter_tau " << double(tau));
  // GIVEN two controllers with the limits, the mixer, anti-windup and the yaw TD
  CascadeParams<T> p = limited_mixed_params<T>();
  p.arsmc.rate_filter_tau = tau;
  CascadeController<T> full, lean;
  ASSERT_TRUE(full.set_params(p).ok());
  ASSERT_TRUE(lean.set_params(p).ok());
  Plant<T> plant;
  typename TestFixture::State x = TestFixture::rest_at(case1_reference(T(0)).p, T(0));
  const T dt = T(1e-3);
  std::uint32_t seen = 0;
  int rejected = 0;
  for (int k = 0; k < 3000; ++k) {
    const T t = T(k) * dt;
    // WHEN both fly case 1 with a NaN state, a zero and a too long dt, a fault from the state
    // conversion, a saturated allocator and a landed stretch along the way
    typename TestFixture::State xs = x;
    if (k == 500) xs[idx::q] = nan<T>();
    const T dts = k == 700 ? T(0) : (k == 900 ? T(1) : dt);
    const std::uint32_t state_flags = k == 1100 ? flag::kNonFiniteState : (k == 1300 ? flag::kEulerSingular : 0u);
    AutopilotStatus st;
    if (k >= 1500 && k < 1600) st.saturation = flag::kSatU1 | flag::kSatU3;
    st.frozen = k >= 2000 && k < 2100;
    const auto& a = full.step(xs, case1_reference(t), dts, st, state_flags);
    const auto& b = lean.step_lean(xs, case1_reference(t), dts, st, state_flags);
    // THEN the command, the motor thrusts and the flags are the same bits
    ASSERT_EQ(a.u, b.u) << k;
    ASSERT_EQ(a.motor_thrust, b.motor_thrust) << k;
    ASSERT_EQ(a.flags, b.flags) << k;
    if (b.fault()) {
      ++rejected;
    } else {
      // AND the diagnostics are there, in the tasks
      ASSERT_EQ(a.position.s, lean.position_task().last().position.s) << k;
      ASSERT_EQ(a.position.m_hat, lean.position_task().last().position.m_hat) << k;
      ASSERT_EQ(a.command.phi_d, lean.position_task().last().desired.phi_d) << k;
      ASSERT_EQ(a.attitude.sigma, lean.attitude_task().last().attitude.sigma) << k;
      ASSERT_EQ(a.attitude_ref.accel, lean.attitude_task().last().attitude_ref.accel) << k;
    }
    seen |= a.flags;
    x = plant.rk4_step(x, a.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
  EXPECT_EQ(rejected, 4) << "the NaN state, the two bad dt and the state conversion's fault";
  EXPECT_TRUE(seen & flag::kSatU4) << "the torque limit never bound; flags " << seen;
  EXPECT_TRUE(seen & flag::kEulerSingular);
  EXPECT_EQ(full.m_hat(), lean.m_hat());
  EXPECT_EQ(full.delta_hat(), lean.delta_hat());
  // it flew: 0.0139 m from the reference at 3 s, with and without the filter (float and double)
  EXPECT_LT(double((x.template segment<3>(idx::pos) - case1_reference(T(3)).p).norm()), 0.016);
  }
}

// output_lean() changes no state, as output() does: calling it twice before update() gives
// the same command, and output() after it the same as well.
TYPED_TEST(CascadeTest, OutputLeanChangesNoState) {
  using T = TypeParam;
  const auto x = TestFixture::rest_at(case1_reference(T(0)).p + Eigen::Matrix<T, 3, 1>(T(0.1), T(0), T(0)), T(0.2));
  const auto ref = case1_reference(T(0));
  const T dt = T(1e-3);
  for (int k = 0; k < 10; ++k) this->c.step(x, ref, dt);
  // GIVEN a controller mid-flight; WHEN output_lean() is called twice, then output()
  const typename TestFixture::Vec4 u1 = this->c.output_lean(x, ref, dt).u;
  const typename TestFixture::Vec4 u2 = this->c.output_lean(x, ref, dt).u;
  const auto& full = this->c.output(x, ref, dt);
  // THEN all three are the same command: a torque that corrects the 0.1 m and 0.2 rad errors
  EXPECT_EQ(u1, u2);
  EXPECT_EQ(u1, full.u);
  EXPECT_GT(double(u1.template tail<3>().norm()), 0.0);
  // AND update() after the lean output advances the estimates as after output()
  CascadeController<T> other;
  ASSERT_TRUE(other.set_params(this->p).ok());
  for (int k = 0; k < 10; ++k) other.step(x, ref, dt);
  other.output(x, ref, dt);
  EXPECT_EQ(other.update(), this->c.update());
  EXPECT_EQ(other.m_hat(), this->c.m_hat());
}
