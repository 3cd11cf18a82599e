// quavctl/attitude_arsmc.hpp: the adaptive recursive sliding-mode attitude loop, eqs. (8)-(21).
#include <quavctl/attitude_arsmc.hpp>
#include <quavctl/plant.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::nan;
using quavctl_test::loose;
using quavctl_test::tight;

template <class T>
class ArsmcTest : public ::testing::Test {
 protected:
  using State = typename Plant<T>::State;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  VehicleParams<T> vp;
  ArsmcParams<T> p;
  AttitudeArsmc<T> c;
  void SetUp() override { ASSERT_TRUE(c.set_params(p, vp).ok()); }
  static State attitude(T phi, T theta, T psi) {
    State x = State::Zero();
    x[idx::phi] = phi;
    x[idx::theta] = theta;
    x[idx::psi] = psi;
    return x;
  }

  struct Run {
    double t_conv = -1;   ///< first time from which |e| < 1e-3 until the end
    double final_e = 0;
    double max_s_early = 0, max_s_late = 0, max_e_late = 0;
    double b0_end = 0;
    bool diverged = false;
    double t_diverged = -1;
  };
  /// Single axis of eq. (6) through the plant: J i_dd = U + sd k d i_dot + J Delta,
  /// from rest at e0, constant disturbance `dist` [rad/s^2], reference 0.
  static Run closed_loop(int axis, T e0, T dist, const PrintedForms& f, T dt, double tend, double early_end = 10,
                         double late_start = 20) {
    Plant<T> plant;
    AttitudeArsmc<T> ctl;
    EXPECT_TRUE(ctl.set_params(ArsmcParams<T>{}, VehicleParams<T>{}, f).ok());
    State x = State::Zero();
    x[idx::att + axis] = e0;
    typename Plant<T>::Disturbance d = Plant<T>::Disturbance::Zero();
    d[3 + axis] = dist;
    const AttitudeReference<T> ref;
    const T hover = plant.params().mass * plant.params().gravity;
    Run r;
    const long n = std::lround(tend / double(dt));
    for (long k = 0; k < n; ++k) {
      const auto out = ctl.step(x, ref, dt);
      const typename Plant<T>::Input u(hover, out.torque[0], out.torque[1], out.torque[2]);
      x = plant.rk4_step(x, u, plant.params().mass, d, dt);
      const double t = double(k + 1) * double(dt);
      const double e = std::abs(double(x[idx::att + axis]));
      const double s = std::abs(double(out.s[axis]));
      if (!x.allFinite() || e > 1.0) {
        r.diverged = true;
        r.t_diverged = t;
        return r;
      }
      if (e < 1e-3) {
        if (r.t_conv < 0) r.t_conv = t;
      } else {
        r.t_conv = -1;
      }
      if (t <= early_end && t > 5) r.max_s_early = std::max(r.max_s_early, s);
      if (t >= late_start) {
        r.max_s_late = std::max(r.max_s_late, s);
        r.max_e_late = std::max(r.max_e_late, e);
      }
      r.final_e = e;
    }
    r.b0_end = double(ctl.b_hat()(axis, 0));
    return r;
  }
};
QUAVCTL_TYPED_SUITE(ArsmcTest);

TYPED_TEST(ArsmcTest, ZeroErrorAtRestGivesZeroTorque) {
  using T = TypeParam;
  const auto x = TestFixture::attitude(T(0.1), T(-0.2), T(0.5));
  AttitudeReference<T> ref;
  ref.angle << T(0.1), T(-0.2), T(0.5);
  for (int k = 0; k < 100; ++k) {
    const auto out = this->c.step(x, ref, T(1e-3));
    EXPECT_EQ(out.flags & flag::kFaultMask, 0u);
    EXPECT_EQ(out.torque.norm(), T(0));
    EXPECT_EQ(out.s.norm(), T(0));
    EXPECT_EQ(out.eps.norm(), T(0));
  }
  EXPECT_EQ(this->c.sigma().norm(), T(0));
  EXPECT_EQ(this->c.b_hat().norm(), T(0)) << "no adaptation on the surface";
}

TYPED_TEST(ArsmcTest, ZeroErrorWithRateCancelsDragAndFeedsForward) {
  using T = TypeParam;
  auto x = TestFixture::attitude(T(0), T(0), T(0));
  x[idx::p] = T(2);
  x[idx::q] = T(-1);
  x[idx::r] = T(3);
  AttitudeReference<T> ref;
  ref.rate << T(2), T(-1), T(3);
  ref.accel << T(0.5), T(0), T(-0.25);
  const auto out = this->c.step(x, ref, T(1e-3));
  const auto kd = this->vp.rot_drag_gain();
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(out.torque[i], -kd[i] * ref.rate[i] + this->vp.inertia[i] * ref.accel[i], tight<T>(T(0.01))) << i;
  // eq. (18) as printed adds +d k_i i_dot whatever the plant's sign
  PrintedForms f;
  f.eq18_drag_plus = true;
  AttitudeArsmc<T> printed;
  ASSERT_TRUE(printed.set_params(this->p, this->vp, f).ok());
  const auto o2 = printed.step(x, ref, T(1e-3));
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(o2.torque[i], this->vp.arm_length * this->vp.rot_drag[i] * ref.rate[i] + this->vp.inertia[i] * ref.accel[i],
                tight<T>(T(0.01)));
  // with the damping plant (sd = -1) the two agree
  EXPECT_NEAR(o2.torque[0], out.torque[0], tight<T>(T(0.01)));
  // with the printed plant sign (+1) the consistent law flips its compensation
  VehicleParams<T> plus = this->vp;
  plus.rot_drag_sign = T(1);
  AttitudeArsmc<T> c_plus;
  ASSERT_TRUE(c_plus.set_params(this->p, plus).ok());
  const auto o3 = c_plus.step(x, ref, T(1e-3));
  EXPECT_NEAR(o3.torque[0] - this->vp.inertia[0] * ref.accel[0], -(out.torque[0] - this->vp.inertia[0] * ref.accel[0]),
              tight<T>(T(0.01)));
}

TYPED_TEST(ArsmcTest, Sigma0MakesSZeroOnFirstStep) {
  using T = TypeParam;
  auto x = TestFixture::attitude(T(0.3), T(-0.2), T(0.25));
  x[idx::p] = T(0.4);  // also with a rate error
  const AttitudeReference<T> ref;
  const auto out = this->c.step(x, ref, T(1e-3));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NE(out.eps[i], T(0));
    EXPECT_NEAR(out.sigma[i], -out.eps[i] / this->p.axis[i].omega, tight<T>()) << i;
    EXPECT_NEAR(out.s[i], T(0), tight<T>()) << i;
  }
  // eps of (9): e + lambda sig^alpha(e_dot)
  EXPECT_NEAR(out.eps[0], T(0.3) + this->p.axis[0].lam * sig(T(0.4), this->p.axis[0].alpha), tight<T>());
  EXPECT_NEAR(out.eps[1], T(-0.2), tight<T>());
  // s = 0 so b_hat does not move on the first step
  EXPECT_NEAR(this->c.b_hat().norm(), T(0), tight<T>());
  // sigma integrates sig^beta(eps) afterwards
  const auto out2 = this->c.step(x, ref, T(1e-3));
  EXPECT_NEAR(out2.sigma[1], out.sigma[1] + T(1e-3) * sig(out.eps[1], this->p.axis[1].beta), tight<T>());
}

TYPED_TEST(ArsmcTest, PrintedStrayOmegaGivesNonzeroS0) {
  using T = TypeParam;
  PrintedForms f;
  f.sigma0_stray_omega = true;
  ASSERT_TRUE(this->c.set_params(this->p, this->vp, f).ok());
  const auto x = TestFixture::attitude(T(0.3), T(-0.2), T(0.25));
  const auto out = this->c.step(x, AttitudeReference<T>{}, T(1e-3));
  for (int i = 0; i < 3; ++i) {
    const T w = this->p.axis[i].omega;  // 0.5, 0.5, 0.1 (Table 2)
    EXPECT_NEAR(out.sigma[i], -out.eps[i] / (w * w), tight<T>(T(10))) << i;
    EXPECT_NEAR(out.s[i], out.eps[i] * (T(1) - T(1) / w), tight<T>(T(10))) << i;
    EXPECT_GT(std::abs(out.s[i]), T(0.1)) << i;
  }
  EXPECT_GT(this->c.b_hat().norm(), T(0)) << "s(0) != 0 starts the adaptation at once";
}

TYPED_TEST(ArsmcTest, PrintedNtsmSurface) {
  using T = TypeParam;
  PrintedForms f;
  f.ntsm_e_power = true;
  AttitudeArsmc<T> printed;
  ASSERT_TRUE(printed.set_params(this->p, this->vp, f).ok());
  const T lam = this->p.axis[0].lam, a = this->p.axis[0].alpha;
  EXPECT_NEAR(this->c.surface(0, T(0.3), T(-0.1)), T(0.3) - lam * std::pow(T(0.1), a), tight<T>());
  EXPECT_NEAR(printed.surface(0, T(0.3), T(-0.1)), T(0.3) - lam * std::pow(T(0.3), a), tight<T>());
  EXPECT_EQ(printed.surface(0, T(0.3), T(0)), T(0.3));
}

TYPED_TEST(ArsmcTest, TorqueOpposesPositiveError) {
  using T = TypeParam;
  for (int i = 0; i < 3; ++i) {
    for (T e : {T(0.3), T(-0.3), T(0.01)}) {
      AttitudeArsmc<T> ctl;
      ASSERT_TRUE(ctl.set_params(this->p, this->vp).ok());
      typename TestFixture::State x = TestFixture::State::Zero();
      x[idx::att + i] = e;
      const auto out = ctl.step(x, AttitudeReference<T>{}, T(1e-3));
      EXPECT_LT(out.torque[i] * e, T(0)) << "axis " << i << " e " << e;
      for (int j = 0; j < 3; ++j)
        if (j != i) {
          EXPECT_EQ(out.torque[j], T(0));
        }
    }
    // a positive rate error alone (at e = 0) is braked too
    AttitudeArsmc<T> ctl;
    ASSERT_TRUE(ctl.set_params(this->p, this->vp).ok());
    typename TestFixture::State x = TestFixture::State::Zero();
    x[idx::rate + i] = T(0.5);
    for (int k = 0; k < 3; ++k) {
      const auto out = ctl.step(x, AttitudeReference<T>{}, T(1e-3));
      EXPECT_LT(out.torque[i], T(0)) << "axis " << i << " step " << k;
    }
  }
}

TYPED_TEST(ArsmcTest, YawErrorAcrossPlusMinusPi) {
  using T = TypeParam;
  // An attitude estimator reports psi in (-pi, pi]. Heading -pi + 0.05 and reference
  // pi - 0.05 are 0.1 rad apart (the vehicle is 0.1 rad past the reference): the yaw
  // torque must be the one for e_psi = +0.1 (negative, the short way), the same as with
  // the measurement unwrapped to pi + 0.05.
  const T pi = pi_v<T>();
  AttitudeReference<T> ref;
  ref.angle[2] = pi - T(0.05);
  AttitudeArsmc<T> wrapped, unwrapped;
  ASSERT_TRUE(wrapped.set_params(this->p, this->vp).ok());
  ASSERT_TRUE(unwrapped.set_params(this->p, this->vp).ok());
  const auto a = wrapped.step(TestFixture::attitude(T(0), T(0), -pi + T(0.05)), ref, T(1e-3));
  const auto b = unwrapped.step(TestFixture::attitude(T(0), T(0), pi + T(0.05)), ref, T(1e-3));
  ASSERT_LT(b.torque[2], T(0));
  // (regression: fixed in 02479ff, the error was psi - psi_d unwrapped, -2 pi + 0.1)
  ASSERT_LE(std::abs(a.e[2]), pi) << "yaw error not wrapped into (-pi, pi]";
  EXPECT_NEAR(a.e[2], T(0.1), quavctl_test::loose<T>());
  EXPECT_NEAR(a.torque[2], b.torque[2], quavctl_test::loose<T>(T(10)) * std::abs(b.torque[2]));
}

TYPED_TEST(ArsmcTest, EdotFloorFlagAndNoSingularity) {
  using T = TypeParam;
  const std::uint32_t bits[3] = {flag::kEdotFloorPhi, flag::kEdotFloorTheta, flag::kEdotFloorPsi};
  // e_dot exactly 0 with e != 0: |e_dot|^(1-alpha) would be inf
  auto x = TestFixture::attitude(T(0.2), T(-0.1), T(0.05));
  const auto out = this->c.step(x, AttitudeReference<T>{}, T(1e-3));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(out.flags & bits[i]) << i;
  EXPECT_EQ(out.flags & flag::kFaultMask, 0u);
  EXPECT_TRUE(out.torque.allFinite());
  EXPECT_TRUE(this->c.sigma().allFinite());
  EXPECT_TRUE(this->c.b_hat().allFinite());
  // with the floor the torque is bounded: J/(lambda alpha) delta^(1-alpha) ...
  EXPECT_LT(out.torque.cwiseAbs().maxCoeff(), T(1));
  // |e_dot| >= delta on one axis: only the others are flagged
  const T delta = this->p.e_dot_floor;
  x[idx::p] = T(2) * delta;
  x[idx::q] = T(0.5) * delta;
  x[idx::r] = -T(0.5) * delta;
  AttitudeArsmc<T> c2;
  ASSERT_TRUE(c2.set_params(this->p, this->vp).ok());
  const auto o2 = c2.step(x, AttitudeReference<T>{}, T(1e-3));
  EXPECT_FALSE(o2.flags & flag::kEdotFloorPhi);
  EXPECT_TRUE(o2.flags & flag::kEdotFloorTheta);
  EXPECT_TRUE(o2.flags & flag::kEdotFloorPsi);
  // the floor is continuous: the torque just below and just above delta agree closely
  auto xa = TestFixture::attitude(T(0.2), T(0), T(0));
  auto xb = xa;
  xa[idx::p] = delta * T(0.999);
  xb[idx::p] = delta * T(1.001);
  AttitudeArsmc<T> ca, cb;
  ASSERT_TRUE(ca.set_params(this->p, this->vp).ok());
  ASSERT_TRUE(cb.set_params(this->p, this->vp).ok());
  const T ta = ca.step(xa, AttitudeReference<T>{}, T(1e-3)).torque[0];
  const T tb = cb.step(xb, AttitudeReference<T>{}, T(1e-3)).torque[0];
  EXPECT_NEAR(ta, tb, T(2e-3) * std::abs(ta));
}

TYPED_TEST(ArsmcTest, BHatOnlyGrowsAndStaysZeroWhenSIsZero) {
  using T = TypeParam;
  using Mat3 = typename TestFixture::Mat3;
  // on the surface (zero error) b_hat stays at zero
  for (int k = 0; k < 100; ++k) this->c.step(TestFixture::attitude(T(0), T(0), T(0)), AttitudeReference<T>{}, T(1e-3));
  EXPECT_EQ(this->c.b_hat(), Mat3::Zero());
  // varied errors and rates: b_hat is non-decreasing entry-wise, eta*|.|*|s| >= 0
  Mat3 prev = this->c.b_hat();
  bool grew = false;
  for (int k = 0; k < 200; ++k) {
    auto x = TestFixture::attitude(T(0.3) * std::sin(T(0.1) * T(k)), T(-0.2) * std::cos(T(0.07) * T(k)), T(0.1));
    x[idx::p] = T(0.5) * std::cos(T(0.3) * T(k));
    x[idx::q] = T(-0.4) * std::sin(T(0.2) * T(k));
    const auto out = this->c.step(x, AttitudeReference<T>{}, T(1e-3));
    EXPECT_EQ(out.b_hat, prev) << "output reports b_hat used in the step";
    const Mat3 cur = this->c.b_hat();
    EXPECT_TRUE(((cur - prev).array() >= T(0)).all()) << k;
    const Mat3 expected_dot = [&] {
      Mat3 b;
      for (int i = 0; i < 3; ++i) {
        const auto& a = this->p.axis[i];
        const T as = std::abs(out.s[i]);
        b(i, 0) = a.eta0 * as;
        b(i, 1) = a.eta1 * std::abs(out.e[i]) * as;
        b(i, 2) = a.eta2 * std::abs(out.e_dot[i]) * as;
      }
      return b;
    }();
    EXPECT_LT((cur - prev - T(1e-3) * expected_dot).norm(), tight<T>(T(10)));
    if ((cur - prev).norm() > T(0)) grew = true;
    prev = cur;
  }
  EXPECT_TRUE(grew);
  // reset(b0) seeds the estimates; reset() clears them
  Mat3 seed = Mat3::Constant(T(0.25));
  this->c.reset(seed);
  EXPECT_EQ(this->c.b_hat(), seed);
  this->c.reset();
  EXPECT_EQ(this->c.b_hat(), Mat3::Zero());
}

TYPED_TEST(ArsmcTest, NonFiniteInputLeavesStateUnchanged) {
  using T = TypeParam;
  using Vec3 = typename TestFixture::Vec3;
  using Mat3 = typename TestFixture::Mat3;
  AttitudeArsmc<T> twin;
  ASSERT_TRUE(twin.set_params(this->p, this->vp).ok());
  auto x = TestFixture::attitude(T(0.2), T(-0.1), T(0.3));
  x[idx::p] = T(0.1);
  const AttitudeReference<T> ref;
  for (int k = 0; k < 50; ++k) {
    this->c.step(x, ref, T(1e-3));
    twin.step(x, ref, T(1e-3));
  }
  const Vec3 sigma = this->c.sigma();
  const Mat3 b = this->c.b_hat();
  ASSERT_GT(b.norm(), T(0));
  auto reject = [&](const typename TestFixture::State& xs, const AttitudeReference<T>& r, T dt, std::uint32_t bit) {
    const auto out = this->c.step(xs, r, dt);
    EXPECT_TRUE(out.flags & bit) << std::hex << out.flags;
    EXPECT_EQ(out.torque, Vec3::Zero());
    EXPECT_EQ(this->c.sigma(), sigma);
    EXPECT_EQ(this->c.b_hat(), b);
  };
  for (int i = 0; i < 12; ++i) {
    auto xb = x;
    xb[i] = nan<T>();
    reject(xb, ref, T(1e-3), flag::kNonFiniteState);
  }
  for (int part = 0; part < 3; ++part) {
    AttitudeReference<T> rb;
    (part == 0 ? rb.angle : part == 1 ? rb.rate : rb.accel)[2] = quavctl_test::inf<T>();
    reject(x, rb, T(1e-3), flag::kNonFiniteReference);
  }
  for (T dt : {T(0), T(-1), nan<T>()}) reject(x, ref, dt, flag::kBadDt);
  // the next valid step is exactly the twin's
  const auto a = this->c.step(x, ref, T(1e-3));
  const auto b2 = twin.step(x, ref, T(1e-3));
  EXPECT_EQ(a.torque, b2.torque);
  EXPECT_EQ(this->c.sigma(), twin.sigma());
  EXPECT_EQ(this->c.b_hat(), twin.b_hat());
}

TYPED_TEST(ArsmcTest, FirstStepNaNKeepsEq13ForTheNextStep) {
  using T = TypeParam;
  auto bad = TestFixture::attitude(T(0.3), T(0), T(0));
  bad[idx::q] = nan<T>();
  EXPECT_TRUE(this->c.step(bad, AttitudeReference<T>{}, T(1e-3)).flags & flag::kNonFiniteState);
  const auto out = this->c.step(TestFixture::attitude(T(0.3), T(0), T(0)), AttitudeReference<T>{}, T(1e-3));
  EXPECT_NEAR(out.s[0], T(0), tight<T>()) << "sigma(0) still initialised by eq. (13)";
}

TYPED_TEST(ArsmcTest, ClosedLoopConvergesWithinPredictedTime) {
  using T = TypeParam;
  // Predicted reaching time from rest at e0: on s = 0, eps_dot = -omega sig^beta(eps), so
  // eps reaches 0 at t_eps = |eps0|^(1-beta) / (omega (1-beta)) (16), with eps0 = e0 at rest;
  // then on eps = 0, e reaches 0 within t_e = lambda^(1/alpha) |e0|^(1-1/alpha) / (1-1/alpha)
  // (the corrected (10), using |e(t_eps)| <= |e0|). Bound: t_eps + t_e, plus a margin of
  // 0.5 s for the floor delta (reduced gain while |e_dot| < delta at the start) and for the
  // 1e-3 band. Measured (dt = 1e-4): phi, theta 2.31 s (bound 3.70 s); psi 4.37 s (bound 6.06 s).
  const T e0 = T(0.3), dt = T(1e-4);
  const ArsmcParams<T> gains;
  for (int axis = 0; axis < 3; ++axis) {
    const auto& a = gains.axis[axis];
    const double beta = double(a.beta), omega = double(a.omega), lam = double(a.lam), alpha = double(a.alpha);
    const double t_eps = std::pow(double(e0), 1 - beta) / (omega * (1 - beta));
    const double t_e = std::pow(lam, 1 / alpha) * std::pow(double(e0), 1 - 1 / alpha) / (1 - 1 / alpha);
    const double bound = t_eps + t_e + 0.5;
    const auto r = TestFixture::closed_loop(axis, e0, T(0), PrintedForms{}, dt, bound + 2.0);
    ASSERT_FALSE(r.diverged) << "axis " << axis;
    ASSERT_GT(r.t_conv, 0.0) << "axis " << axis << " did not reach |e| < 1e-3 (final " << r.final_e << ")";
    EXPECT_LT(r.t_conv, bound) << "axis " << axis;
    // the reaching phase is what (16) describes: not much faster than t_eps either
    EXPECT_GT(r.t_conv, 0.8 * t_eps) << "axis " << axis;
    EXPECT_LT(r.final_e, 1e-5) << "axis " << axis;
    ::testing::Test::RecordProperty(std::string("t_conv_axis") + char('0' + axis), std::to_string(r.t_conv));
  }
}

TYPED_TEST(ArsmcTest, ClosedLoopRejectsBoundedDisturbance) {
  using T = TypeParam;
  // Delta_phi = 0.5 rad/s^2 constant: the adaptive term learns the bound and the error vanishes.
  const auto r = TestFixture::closed_loop(0, T(0.3), T(0.5), PrintedForms{}, T(1e-4), 30.0);
  ASSERT_FALSE(r.diverged);
  EXPECT_LT(r.max_e_late, 1e-4);
  EXPECT_GT(r.b0_end, 0.0);
  EXPECT_LT(r.b0_end, 0.5) << "b_hat settles (measured ~0.17)";
}

TYPED_TEST(ArsmcTest, PrintedEq19PlusSignDivergesUnderDisturbance) {
  using T = TypeParam;
  const T dist = T(0.5);
  const auto good = TestFixture::closed_loop(0, T(0.3), dist, PrintedForms{}, T(1e-4), 30.0);
  ASSERT_FALSE(good.diverged);
  // (a) the printed plus sign alone (adaptive term still scaled by J): positive feedback.
  // Measured: |s| and b_hat grow without bound: max|s| 0.05 over 5-10 s, 0.4 over 20-30 s,
  // b0_hat 1.7 at 30 s and rising, |e| up to 0.11 rad late in the run (consistent: < 1e-4,
  // with |s| settling at ~0.007 where the reaching term balances the not yet learnt bound).
  PrintedForms plus;
  plus.eq19_plus_sign = true;
  const auto bad = TestFixture::closed_loop(0, T(0.3), dist, plus, T(1e-4), 30.0);
  if (!bad.diverged) {
    EXPECT_GT(bad.max_s_late, 3.0 * bad.max_s_early) << "s keeps growing";
    EXPECT_GT(bad.max_s_late, 20.0 * good.max_s_late);  // measured 0.41 vs 0.0069
    EXPECT_GT(bad.max_e_late, 100.0 * good.max_e_late + 1e-2);
    EXPECT_GT(bad.b0_end, 3.0 * good.b0_end);
  }
  // (b) (19) fully as printed (plus sign and not scaled by J): fast divergence.
  // Measured: |phi| > 1 rad at t = 1.09 s.
  plus.eq19_no_inertia = true;
  const auto worse = TestFixture::closed_loop(0, T(0.3), dist, plus, T(1e-4), 5.0);
  EXPECT_TRUE(worse.diverged);
  EXPECT_LT(worse.t_diverged, 2.0);
  // and without a disturbance? (a) is still positive feedback once s != 0, but from
  // s(0) = 0 it stays on the surface: it converges like the consistent form.
  PrintedForms plus_only;
  plus_only.eq19_plus_sign = true;
  const auto calm = TestFixture::closed_loop(0, T(0.3), T(0), plus_only, T(1e-4), 5.0);
  EXPECT_FALSE(calm.diverged);
  EXPECT_LT(calm.final_e, 1e-3);
}

// The whole torque of eqs. (9)-(21) at a generic state, recomputed here in double from the
// equations (not from the header's code): e, e_dot, sigma and b_hat nonzero on every axis,
// e_dot above the floor delta on roll and pitch and below it on yaw, so that a slip in
// J/(lambda alpha), the floor applied to the wrong term (it belongs to g(e_dot) only, not to
// sig^(2-alpha)), a lost drag or feed-forward term, or the sign of the adaptive term fails.
TYPED_TEST(ArsmcTest, TorqueMatchesEquations9To21AtAGenericState) {
  using T = TypeParam;
  using State = typename Plant<T>::State;
  ArsmcParams<T> p = this->p;
  p.e_dot_floor = T(2e-3);
  // distinct gains per axis
  for (int i = 0; i < 3; ++i) {
    ArsmcAxisParams<T>& a = p.axis[i];
    a.lam = T(0.3 + 0.2 * i);
    a.alpha = T(1.3 + 0.1 * i);
    a.beta = T(0.4 + 0.15 * i);
    a.omega = T(0.7 + 0.3 * i);
    a.k1 = T(1.5 + i);
    a.k2 = T(0.8 + 0.4 * i);
    a.nu = T(0.6 + 0.1 * i);
  }
  AttitudeArsmc<T> c;
  ASSERT_TRUE(c.set_params(p, this->vp).ok());
  Eigen::Matrix<T, 3, 3> b0;
  b0 << T(0.2), T(0.3), T(0.4), T(0.25), T(0.35), T(0.45), T(0.1), T(0.15), T(0.05);
  EXPECT_EQ(c.reset(b0), 0u);
  // one step to leave the eq. (13) start: sigma becomes -eps/omega + dt sig^beta(eps)
  State x0 = State::Zero();
  x0.template segment<3>(idx::att) << T(0.1), T(-0.2), T(0.3);
  x0.template segment<3>(idx::rate) << T(0.05), T(0.4), T(-0.1);
  AttitudeReference<T> r0;
  const T dt = T(1e-3);
  c.step(x0, r0, dt);
  const Eigen::Matrix<T, 3, 1> sigma = c.sigma();
  const Eigen::Matrix<T, 3, 3> bh = c.b_hat();
  // the state at which the torque is checked
  State x = State::Zero();
  x.template segment<3>(idx::att) << T(0.12), T(-0.25), T(0.2);
  x.template segment<3>(idx::rate) << T(0.3), T(-0.6), T(0.051);
  AttitudeReference<T> ref;
  ref.angle << T(0.02), T(0.05), T(-0.1);
  ref.rate << T(0.1), T(-0.2), T(0.0505);  // yaw: |e_dot| = 5e-4 < delta
  ref.accel << T(0.5), T(-0.3), T(0.2);
  typename AttitudeArsmc<T>::Rates rates;
  const AttitudeOutput<T> out = c.compute(x, ref, dt, rates);
  ASSERT_FALSE(out.flags & flag::kFaultMask);
  auto sigp = [](double v, double a) { return (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0)) * std::pow(std::abs(v), a); };
  for (int i = 0; i < 3; ++i) {
    const ArsmcAxisParams<T>& a = p.axis[i];
    const double J = double(this->vp.inertia[i]), lam = double(a.lam), al = double(a.alpha);
    const double e = double(x[idx::att + i]) - double(ref.angle[i]);
    const double ed = double(x[idx::rate + i]) - double(ref.rate[i]);
    const double eps = e + lam * sigp(ed, al);                                      // (9)
    const double s = eps + double(a.omega) * double(sigma[i]);                      // (11)
    const double g = std::pow(std::max(std::abs(ed), double(p.e_dot_floor)), 1 - al);  // floored |e_dot|^(1-alpha)
    const double sd_kd = double(this->vp.rot_drag_sign) * double(this->vp.rot_drag[i]) * double(this->vp.arm_length);
    const double u_eq = J / (lam * al) * (-sigp(ed, 2 - al) - g * double(a.omega) * sigp(eps, double(a.beta))) -
                        sd_kd * double(x[idx::rate + i]) + J * double(ref.accel[i]);  // (18)
    const double bound = double(bh(i, 0)) + double(bh(i, 1)) * std::abs(e) + double(bh(i, 2)) * std::abs(ed);
    const double u_sw = -J / (lam * al) * g * (double(a.k1) * s + double(a.k2) * sigp(s, double(a.nu))) -
                        J * bound * (s > 0 ? 1.0 : (s < 0 ? -1.0 : 0.0));  // (19)
    const double u = u_eq + u_sw;                                           // (21)
    ASSERT_GT(std::abs(sigma[i]), T(1e-4)) << i;
    ASSERT_GT(bh.row(i).minCoeff(), T(0)) << i;
    EXPECT_NEAR(double(out.eps[i]), eps, double(tight<T>(T(10)))) << i;
    EXPECT_NEAR(double(out.s[i]), s, double(tight<T>(T(10)))) << i;
    EXPECT_NEAR(double(out.torque[i]), u, double(tight<T>(T(100))) * std::max(1.0, std::abs(u))) << "axis " << i;
  }
  EXPECT_TRUE(out.flags & flag::kEdotFloorPsi);
  EXPECT_FALSE(out.flags & (flag::kEdotFloorPhi | flag::kEdotFloorTheta));
}

// ---- Robustifications beyond the paper (s_layer, adapt_dead_zone, sigma_max) ----

// GIVEN the dead zone switched on but no boundary layer (s_layer = 0)
// WHEN the loop runs over varied errors and rates
// THEN every output and state is the paper law's, bit for bit (the options are off).
TYPED_TEST(ArsmcTest, RobustOptionsWithoutALayerAreThePaperLawBitForBit) {
  using T = TypeParam;
  ArsmcParams<T> q = this->p;
  q.adapt_dead_zone = true;
  AttitudeArsmc<T> c;
  ASSERT_TRUE(c.set_params(q, this->vp).ok());
  for (int k = 0; k < 300; ++k) {
    auto x = TestFixture::attitude(T(0.3) * std::sin(T(0.1) * T(k)), T(-0.2) * std::cos(T(0.07) * T(k)), T(0.1));
    x[idx::p] = T(0.5) * std::cos(T(0.3) * T(k));
    x[idx::q] = T(-0.4) * std::sin(T(0.2) * T(k));
    const auto a = this->c.step(x, AttitudeReference<T>{}, T(1e-3));
    const auto b = c.step(x, AttitudeReference<T>{}, T(1e-3));
    ASSERT_EQ(a.torque, b.torque) << k;
    ASSERT_EQ(a.s, b.s) << k;
    ASSERT_EQ(a.flags, b.flags) << k;
  }
  EXPECT_EQ(this->c.sigma(), c.sigma());
  EXPECT_EQ(this->c.b_hat(), c.b_hat());
}

// GIVEN seeded b_hat and a state one step after eq. (13), so |s| is small but not zero
// WHEN a boundary layer wider than |s| is set
// THEN sign(s) is replaced by s/phi and sig^nu(s) by phi^(nu-1) s (the torque matches the
//      formula), the switching torque still opposes s, and it is continuous through s = 0.
TYPED_TEST(ArsmcTest, BoundaryLayerMakesTheSwitchingTermsLinearInsideIt) {
  using T = TypeParam;
  using State = typename Plant<T>::State;
  const T phi_s = T(0.05), dt = T(1e-3);
  ArsmcParams<T> lay = this->p, none = this->p;
  for (auto& a : lay.axis) a.s_layer = phi_s;
  AttitudeArsmc<T> cl, cn;
  ASSERT_TRUE(cl.set_params(lay, this->vp).ok());
  ASSERT_TRUE(cn.set_params(none, this->vp).ok());
  const Eigen::Matrix<T, 3, 3> b0 = Eigen::Matrix<T, 3, 3>::Constant(T(2));
  cl.reset(b0);
  cn.reset(b0);
  State x = State::Zero();
  x.template segment<3>(idx::att) << T(0.1), T(-0.2), T(0.05);
  x.template segment<3>(idx::rate) << T(0.2), T(-0.3), T(0.1);
  const AttitudeReference<T> ref;
  cl.step(x, ref, dt);
  cn.step(x, ref, dt);
  typename AttitudeArsmc<T>::Rates rl, rn;
  const auto ol = cl.compute(x, ref, dt, rl);
  const auto on = cn.compute(x, ref, dt, rn);
  for (int i = 0; i < 3; ++i) {
    const ArsmcAxisParams<T>& a = lay.axis[i];
    const double s = double(ol.s[i]);
    ASSERT_GT(std::abs(s), 1e-6) << i;
    ASSERT_LT(std::abs(s), double(phi_s)) << i;
    ASSERT_EQ(ol.s[i], on.s[i]);
    const double J = double(this->vp.inertia[i]), lam = double(a.lam), al = double(a.alpha);
    const double ed = double(ol.e_dot[i]);
    const double g = std::pow(std::max(std::abs(ed), double(lay.e_dot_floor)), 1 - al);
    const double bound = double(b0(i, 0)) + double(b0(i, 1)) * std::abs(double(ol.e[i])) + double(b0(i, 2)) * std::abs(ed);
    const double sg = s > 0 ? 1.0 : -1.0, nu = double(a.nu), ph = double(phi_s);
    // the two laws differ only in the switching terms of (19)
    const double expected = -J / (lam * al) * g * double(a.k2) * (std::pow(ph, nu - 1) * s - sg * std::pow(std::abs(s), nu)) -
                            J * bound * (s / ph - sg);
    EXPECT_NEAR(double(ol.torque[i]) - double(on.torque[i]), expected, double(loose<T>()) * std::abs(expected) + 1e-9)
        << "axis " << i;
    // inside the layer the layer's switching torque is smaller in magnitude and of the same sign
    const double sw_layer = -J * bound * s / ph, sw_sign = -J * bound * sg;
    EXPECT_LT(std::abs(sw_layer), std::abs(sw_sign));
    EXPECT_GT(sw_layer * sw_sign, 0.0);
  }
  // continuity through s = 0: with the layer, flipping the sign of a tiny s changes the
  // torque by O(s); without it, by 2 J b0 (the sign function's jump)
  ArsmcParams<T> one = lay;
  AttitudeArsmc<T> c1, c0;
  ASSERT_TRUE(c1.set_params(one, this->vp).ok());
  ASSERT_TRUE(c0.set_params(none, this->vp).ok());
  auto torque_at = [&](AttitudeArsmc<T>& c, T e) {
    c.reset(b0);
    typename AttitudeArsmc<T>::Rates r;
    State y = State::Zero();
    y[idx::phi] = e;
    c.step(y, ref, dt);  // eq. (13): s = 0, then sigma moves by dt sig^beta(eps)
    return c.compute(y, ref, dt, r).torque[0];
  };
  const T jump_layer = std::abs(torque_at(c1, T(1e-6)) - torque_at(c1, T(-1e-6)));
  const T jump_sign = std::abs(torque_at(c0, T(1e-6)) - torque_at(c0, T(-1e-6)));
  EXPECT_GT(double(jump_sign), 1.9 * double(this->vp.inertia[0]) * 2.0) << "sign(s) jumps by ~2 J b0";
  EXPECT_LT(double(jump_layer), 0.05 * double(jump_sign));
}

// GIVEN the dead zone and a layer phi
// WHEN |s| <= phi THEN (20) is zero (b_hat held); WHEN |s| > phi THEN (20) as printed.
TYPED_TEST(ArsmcTest, DeadZoneHoldsBHatInsideTheLayerOnly) {
  using T = TypeParam;
  using Mat3 = typename TestFixture::Mat3;
  ArsmcParams<T> q = this->p;
  for (auto& a : q.axis) a.s_layer = T(0.05);
  q.adapt_dead_zone = true;
  AttitudeArsmc<T> c;
  ASSERT_TRUE(c.set_params(q, this->vp).ok());
  const auto x = TestFixture::attitude(T(0.2), T(-0.1), T(0.3));
  typename AttitudeArsmc<T>::Rates r;
  // first steps: s starts at 0 (eq. 13) and moves by dt omega sig^beta(eps) a step, inside the layer
  for (int k = 0; k < 20; ++k) {
    const auto out = c.step(x, AttitudeReference<T>{}, T(1e-3));
    ASSERT_LT(out.s.cwiseAbs().maxCoeff(), T(0.05));
  }
  EXPECT_EQ(c.b_hat(), Mat3::Zero()) << "no growth on |s| <= s_layer";
  // far outside the layer: the rates of (20)
  auto y = x;
  y[idx::p] = T(3);
  const auto out = c.compute(y, AttitudeReference<T>{}, T(1e-3), r);
  ASSERT_GT(std::abs(out.s[0]), T(0.05));
  const T as = std::abs(out.s[0]);
  EXPECT_NEAR(r.b_hat_dot(0, 0), q.axis[0].eta0 * as, tight<T>(T(10)));
  EXPECT_NEAR(r.b_hat_dot(0, 2), q.axis[0].eta2 * std::abs(out.e_dot[0]) * as, tight<T>(T(10)));
}

// GIVEN a held error (eps constant, so sigma' = sig^beta(eps) never stops)
// WHEN sigma_max is set THEN |sigma| stays within it and kAdaptClamp reports the binding;
// WITHOUT it sigma grows past that bound (the paper's unbounded integral).
TYPED_TEST(ArsmcTest, SigmaMaxProjectsTheRecursiveIntegral) {
  using T = TypeParam;
  ArsmcParams<T> q = this->p, unbounded = this->p;
  q.sigma_max = T(0.5);
  unbounded.sigma_max = T(0);
  AttitudeArsmc<T> bounded, free;
  ASSERT_TRUE(bounded.set_params(q, this->vp).ok());
  ASSERT_TRUE(free.set_params(unbounded, this->vp).ok());
  const auto x = TestFixture::attitude(T(0.05), T(0), T(0));
  bool clamped = false;
  for (int k = 0; k < 5000; ++k) {
    const auto out = bounded.step(x, AttitudeReference<T>{}, T(1e-3));
    clamped = clamped || (out.flags & flag::kAdaptClamp);
    free.step(x, AttitudeReference<T>{}, T(1e-3));
    ASSERT_LE(bounded.sigma().cwiseAbs().maxCoeff(), T(0.5)) << k;
  }
  EXPECT_TRUE(clamped);
  EXPECT_EQ(bounded.sigma()[0], T(0.5));
  EXPECT_GT(free.sigma()[0], T(0.9)) << "-0.1 + 5 s x 0.05^0.5: the unbounded integral";
}

// GIVEN the default parameters (the paper's gains) and an error held for a minute (an axis
// that cannot follow) WHEN the recursive integral winds up THEN it stops at the default
// bound 10, which lies above the paper's largest |sigma| (5.24, the yaw seat pi/6 / 0.1 of (13)).
TYPED_TEST(ArsmcTest, DefaultSigmaBoundStopsAMinuteOfWindup) {
  using T = TypeParam;
  EXPECT_EQ(ArsmcParams<T>{}.sigma_max, T(10));
  AttitudeArsmc<T> c;
  ASSERT_TRUE(c.set_params(ArsmcParams<T>{}, this->vp).ok());
  const auto x = TestFixture::attitude(T(0), T(0), T(0.5));
  AttitudeReference<T> seat;  // yaw 0.5 rad off: seat -0.5 / 0.1 = -5, inside the bound
  const auto first = c.step(x, seat, T(1e-3));
  EXPECT_FALSE(first.flags & flag::kAdaptClamp);
  EXPECT_NEAR(std::abs(c.sigma()[2]), T(5), T(2e-3));
  bool clamped = false;
  for (int k = 0; k < 60000; ++k) clamped = (c.step(x, seat, T(1e-3)).flags & flag::kAdaptClamp) || clamped;
  EXPECT_TRUE(clamped);
  EXPECT_EQ(std::abs(c.sigma()[2]), T(10));
}

TYPED_TEST(ArsmcTest, RobustOptionsAreValidatedByName) {
  using T = TypeParam;
  ArsmcParams<T> q = this->p;
  q.axis[1].s_layer = T(-0.1);
  q.sigma_max = std::numeric_limits<T>::quiet_NaN();
  const ValidationReport r = q.validate();
  ASSERT_EQ(r.size(), 2u);
  EXPECT_STREQ(r[0].field, "arsmc.theta.s_layer");
  EXPECT_STREQ(r[0].range, "[0, inf)");
  EXPECT_STREQ(r[1].field, "arsmc.sigma_max");
  AttitudeArsmc<T> c;
  ASSERT_TRUE(c.set_params(this->p, this->vp).ok());
  EXPECT_FALSE(c.set_params(q, this->vp).ok());
  EXPECT_EQ(c.params().axis[1].s_layer, T(0)) << "a rejected set keeps the old parameters";
}

// GIVEN the rate filter (rate_filter_tau = 20 ms) and the attitude on its reference WHEN the
// measured roll rate steps from 0 to 1 rad/s THEN the law's e_dot follows 1 - exp(-t / tau)
// exactly (low_pass.hpp), pitch and yaw see no rate; a step held by the cascade's freeze (dt 0
// to integrate(), adapt scale 0) still advances the filter; a faulted step does not; reset()
// restarts it at the next measurement.
TYPED_TEST(ArsmcTest, RateFilterFiltersTheLawsRate) {
  using T = TypeParam;
  using Vec3 = typename TestFixture::Vec3;
  ArsmcParams<T> q = this->p;
  q.rate_filter_tau = T(0.02);
  AttitudeArsmc<T> c;
  ASSERT_TRUE(c.set_params(q, this->vp).ok());
  auto x = TestFixture::attitude(T(0), T(0), T(0));
  const AttitudeReference<T> ref;
  const T dt = T(2e-3);
  typename AttitudeArsmc<T>::Rates rates;
  c.compute(x, ref, dt, rates);  // the first measurement (0) starts the filter
  c.integrate(rates, dt);
  x[idx::p] = T(1);
  for (int k = 1; k <= 50; ++k) {
    const AttitudeOutput<T> out = c.compute(x, ref, dt, rates);
    ASSERT_FALSE(out.flags & flag::kFaultMask);
    ASSERT_NEAR(out.e_dot[0], T(1) - std::exp(-T(k) * dt / T(0.02)), loose<T>()) << k;
    ASSERT_EQ(out.e_dot[1], T(0));
    ASSERT_EQ(out.e_dot[2], T(0));
    if (k > 25)
      c.integrate(rates, T(0), Vec3::Zero());  // frozen: sigma and b_hat held, the filter goes on
    else
      c.integrate(rates, dt);
  }
  const T held = c.filtered_rate()[0];
  auto bad = x;
  bad[idx::q] = quavctl_test::nan<T>();
  EXPECT_TRUE(c.step(bad, ref, dt).flags & flag::kFaultMask);
  EXPECT_EQ(c.filtered_rate()[0], held) << "a faulted step leaves the filter";
  c.reset();
  EXPECT_EQ(c.compute(x, ref, dt, rates).e_dot[0], T(1)) << "restarts at the measurement";
}

// GIVEN white noise of 0.1 rad/s on the measured rates at 500 Hz, the attitude on its reference
// WHEN the law reads them unfiltered (the paper's law, rate_filter_tau = 0, the default) or
// through the 10 ms filter THEN the torque's spread falls to about half: the filter passes
// sqrt(a / (2 - a)) = 0.316 of white noise' sd (a = 1 - exp(-dt / tau)), and at zero error
// the torque goes as sig^(2-alpha)(e_dot) of (18), so by 0.316^0.6 = 0.50.
TYPED_TEST(ArsmcTest, RateFilterCutsTheTorqueNoiseOfRateNoise) {
  using T = TypeParam;
  EXPECT_EQ(ArsmcParams<T>{}.rate_filter_tau, T(0));
  ArsmcParams<T> q = this->p;
  q.rate_filter_tau = T(0.01);
  AttitudeArsmc<T> plain, filtered;
  ASSERT_TRUE(plain.set_params(this->p, this->vp).ok());
  ASSERT_TRUE(filtered.set_params(q, this->vp).ok());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  double sum_p = 0, sq_p = 0, sum_f = 0, sq_f = 0;
  const int n = 5000;
  for (int k = 0; k < n; ++k) {
    auto x = TestFixture::attitude(T(0), T(0), T(0));
    for (int i = 0; i < 3; ++i) x[idx::p + i] = T(noise(rng));
    const double up = double(plain.step(x, AttitudeReference<T>{}, T(2e-3)).torque[0]);
    const double uf = double(filtered.step(x, AttitudeReference<T>{}, T(2e-3)).torque[0]);
    if (k < 500) continue;  // the filter's start
    sum_p += up, sq_p += up * up, sum_f += uf, sq_f += uf * uf;
  }
  const double m = n - 500;
  const double sd_p = std::sqrt(sq_p / m - (sum_p / m) * (sum_p / m));
  const double sd_f = std::sqrt(sq_f / m - (sum_f / m) * (sum_f / m));
  EXPECT_GT(sd_p, 0.0);
  EXPECT_GT(sd_f, 0.45 * sd_p) << sd_f << " vs " << sd_p;
  EXPECT_LT(sd_f, 0.58 * sd_p) << sd_f << " vs " << sd_p;
  q.rate_filter_tau = T(-0.01);
  const ValidationReport r = q.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "arsmc.rate_filter_tau");
}
