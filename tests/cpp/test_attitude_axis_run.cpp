// quavctl/sim/attitude_axis_run.hpp: the single-axis ARSMC loop of the bounds checks is the
// hand-written loop step() + record + rk4_step(), bit for bit, and reports faults and bad specs.
#include <quavctl/sim/attitude_axis_run.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "test_common.hpp"

using namespace quavctl;
using namespace quavctl::sim;

namespace {

template <class T>
struct Columns {
  explicit Columns(long n) : t(n), e(n), e_dot(n), eps(n), s(n), sigma(n), torque(n), dist(n), floor(n), b_hat(3 * n) {}
  std::vector<T> t, e, e_dot, eps, s, sigma, torque, dist, floor, b_hat;
  AxisRunBuffers<T> buffers() {
    AxisRunBuffers<T> b;
    b.t = t.data();
    b.e = e.data();
    b.e_dot = e_dot.data();
    b.eps = eps.data();
    b.s = s.data();
    b.sigma = sigma.data();
    b.torque = torque.data();
    b.disturbance = dist.data();
    b.floor_active = floor.data();
    b.b_hat = b_hat.data();
    return b;
  }
};

template <class T>
AttitudeArsmc<T> controller(int axis, T eta) {
  ArsmcParams<T> p;
  p.axis[axis].eta0 = p.axis[axis].eta1 = p.axis[axis].eta2 = eta;
  AttitudeArsmc<T> c;
  EXPECT_TRUE(c.set_params(p, VehicleParams<T>{}).ok());
  c.reset();
  return c;
}

/// The loop written out, as the Python harness wrote it before the C++ loop existed.
template <class T>
void hand_loop(AttitudeArsmc<T>& ctl, int axis, T target, T dt, const std::vector<T>& dist, Columns<T>& c,
               T& other_max) {
  const Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  AttitudeReference<T> ref;
  ref.angle[axis] = target;
  const T m = plant.params().mass;
  typename Plant<T>::Input u(m * plant.params().gravity, T(0), T(0), T(0));
  typename Plant<T>::Disturbance d = Plant<T>::Disturbance::Zero();
  other_max = T(0);
  for (long k = 0; k < long(dist.size()); ++k) {
    const AttitudeOutput<T> o = ctl.step(x, ref, dt);
    ASSERT_EQ(o.flags & flag::kFaultMask, 0u);
    c.t[k] = T(k) * dt;
    c.e[k] = o.e[axis];
    c.e_dot[k] = o.e_dot[axis];
    c.eps[k] = o.eps[axis];
    c.s[k] = o.s[axis];
    c.sigma[k] = o.sigma[axis];
    c.torque[k] = o.torque[axis];
    c.dist[k] = dist[k];
    c.floor[k] = (o.flags & (flag::kEdotFloorPhi << axis)) ? T(1) : T(0);
    for (int j = 0; j < 3; ++j) c.b_hat[3 * k + j] = o.b_hat(axis, j);
    for (int i = 0; i < 3; ++i)
      if (i != axis) other_max = std::max(other_max, std::abs(o.e[i]));
    u.template tail<3>() = o.torque;
    d[3 + axis] = dist[k];
    x = plant.rk4_step(x, u, m, d, dt);
  }
}

}  // namespace

template <class T>
class AxisRunTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(AxisRunTest);

TYPED_TEST(AxisRunTest, IsTheHandWrittenLoopBitForBit) {
  using T = TypeParam;
  const long n = 2000;
  const T dt = T(1e-4);
  struct Case {
    int axis;
    T target, eta;
    bool varying;
  };
  for (const Case& cs : {Case{0, T(0.2), T(20), false}, Case{2, T(0.5235987755982988), T(20), true},
                         Case{1, T(-0.2), T(0.5), false}}) {
    std::vector<T> dist(std::size_t(n), T(0));
    for (long k = 0; k < n; ++k)
      dist[std::size_t(k)] = cs.varying ? T(0.3) + T(0.2) * std::sin(T(2) * T(k) * dt) : T(-0.3);
    AttitudeArsmc<T> c1 = controller<T>(cs.axis, cs.eta), c2 = c1;
    Columns<T> ref(n), got(n);
    T other_ref;
    hand_loop(c1, cs.axis, cs.target, dt, dist, ref, other_ref);
    AxisRunSpec<T> spec;
    spec.axis = cs.axis;
    spec.target = cs.target;
    spec.dt = dt;
    spec.steps = n;
    spec.disturbance = cs.varying ? dist.data() : &dist[0];
    spec.n_disturbance = cs.varying ? n : 1;
    const AxisRunResult<T> res = run_attitude_axis(c2, Plant<T>{}, spec, got.buffers());
    ASSERT_TRUE(res.ok());
    EXPECT_EQ(res.rows, n);
    EXPECT_EQ(res.fault_step, -1);
    EXPECT_EQ(res.other_axes_max_abs_e, other_ref);
    EXPECT_EQ(res.other_axes_max_abs_e, T(0));  // the axes at zero reference stay at 0
    EXPECT_NE(res.flags_seen & (flag::kEdotFloorPhi << cs.axis), 0u);  // from rest: the floor is active first
    EXPECT_EQ(got.t, ref.t);
    EXPECT_EQ(got.e, ref.e);
    EXPECT_EQ(got.e_dot, ref.e_dot);
    EXPECT_EQ(got.eps, ref.eps);
    EXPECT_EQ(got.s, ref.s);
    EXPECT_EQ(got.sigma, ref.sigma);
    EXPECT_EQ(got.torque, ref.torque);
    EXPECT_EQ(got.dist, ref.dist);
    EXPECT_EQ(got.floor, ref.floor);
    EXPECT_EQ(got.b_hat, ref.b_hat);
    EXPECT_EQ(c2.b_hat(), c1.b_hat());  // the controller is left where the loop left it
    // eq. (13): s(0) = 0 and the motion is under way
    EXPECT_EQ(got.s[0], T(0));
    EXPECT_NEAR(got.eps[0], -cs.target, quavctl_test::tight<T>());  // yaw: e through wrap_pi
    EXPECT_LT(std::abs(got.e[std::size_t(n - 1)]), std::abs(cs.target));
  }
}

TYPED_TEST(AxisRunTest, NullBuffersSkipColumns) {
  using T = TypeParam;
  const long n = 300;
  const T d0 = T(0.5);
  AttitudeArsmc<T> c1 = controller<T>(0, T(20)), c2 = c1;
  Columns<T> all(n);
  AxisRunSpec<T> spec;
  spec.target = T(0.2);
  spec.steps = n;
  spec.disturbance = &d0;
  spec.n_disturbance = 1;
  ASSERT_TRUE(run_attitude_axis(c1, Plant<T>{}, spec, all.buffers()).ok());
  std::vector<T> s(std::size_t(n), T(-1));
  AxisRunBuffers<T> only_s;
  only_s.s = s.data();
  const AxisRunResult<T> res = run_attitude_axis(c2, Plant<T>{}, spec, only_s);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(s, all.s);
  EXPECT_EQ(all.dist, std::vector<T>(std::size_t(n), d0));
}

TYPED_TEST(AxisRunTest, AFaultStopsTheRunAndNamesTheStep) {
  using T = TypeParam;
  const long n = 100;
  // a finite but overflowing disturbance: the RK4 step leaves an infinite rate, the next
  // controller step rejects the state
  std::vector<T> dist(std::size_t(n), T(0));
  dist[3] = std::numeric_limits<T>::max();
  AttitudeArsmc<T> c = controller<T>(1, T(0.5));
  Columns<T> cols(n);
  AxisRunSpec<T> spec;
  spec.axis = 1;
  spec.target = T(0.1);
  spec.steps = n;
  spec.disturbance = dist.data();
  spec.n_disturbance = n;
  ASSERT_TRUE(spec.validate().ok());
  const AxisRunResult<T> res = run_attitude_axis(c, Plant<T>{}, spec, cols.buffers());
  EXPECT_EQ(res.status, AxisRunStatus::kFault);
  EXPECT_FALSE(res.ok());
  EXPECT_EQ(res.fault_step, 4);
  EXPECT_EQ(res.rows, 4);
  EXPECT_NE(res.fault_flags & flag::kNonFiniteState, 0u);
  EXPECT_EQ(res.flags_seen & flag::kFaultMask, 0u);  // the recorded steps were clean
}

TYPED_TEST(AxisRunTest, BadSpecsAreNamedAndNothingRuns) {
  using T = TypeParam;
  const T d[2] = {T(0), quavctl_test::nan<T>()};
  AxisRunSpec<T> spec;
  spec.axis = 3;
  spec.target = quavctl_test::inf<T>();
  spec.dt = T(0);
  spec.steps = 0;
  spec.disturbance = d;
  spec.n_disturbance = 2;
  ValidationReport r = spec.validate();
  ASSERT_EQ(r.size(), 5u);
  EXPECT_STREQ(r[0].field, "axis");
  EXPECT_STREQ(r[1].field, "target");
  EXPECT_STREQ(r[2].field, "dt");
  EXPECT_STREQ(r[3].field, "steps");
  EXPECT_STREQ(r[4].field, "len(disturbance)");
  spec = AxisRunSpec<T>{};
  spec.steps = 2;
  spec.disturbance = d;
  spec.n_disturbance = 2;
  r = spec.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "disturbance[1]");
  AttitudeArsmc<T> c = controller<T>(0, T(0.5));
  T s[2] = {T(-7), T(-7)};
  AxisRunBuffers<T> b;
  b.s = s;
  const AxisRunResult<T> res = run_attitude_axis(c, Plant<T>{}, spec, b);
  EXPECT_EQ(res.status, AxisRunStatus::kBadSpec);
  EXPECT_EQ(res.rows, 0);
  EXPECT_EQ(s[0], T(-7));
  spec.disturbance = nullptr;
  EXPECT_STREQ(spec.validate()[0].field, "len(disturbance)");
}
