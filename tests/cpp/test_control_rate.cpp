// Control-rate sensitivity (docs/rates.md): the TD's acceleration reference is the mean
// of x3 over the step (TdParams::step_mean_accel), which makes the loop insensitive to
// the control rate between 1 kHz and 100 Hz; the raw x3 (the paper's reading) is what
// made Table 2's gains rate-sensitive and non-monotonic.
#include <quavctl/quavctl.hpp>
#include <quavctl/sim/sim.hpp>

#include <algorithm>
#include <cmath>

#include "test_common.hpp"

using namespace quavctl;

template <class T>
class TdStepMeanTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(TdStepMeanTest);

TYPED_TEST(TdStepMeanTest, ReferenceAccelIsTheRateIncrementOverDt) {
  using T = TypeParam;
  TdParams<T> p;
  TrackingDifferentiator<T> td;
  ASSERT_TRUE(td.set_params(p).ok());
  EXPECT_EQ(td.reference_accel(), T(0));
  td.reset(T(0));
  const T dt = T(2e-3);
  for (int k = 0; k < 500; ++k) {
    const T x2 = td.rate();
    td.step(T(0.05) * std::sin(T(k) * dt), dt);
    ASSERT_NEAR(td.mean_accel(), (td.rate() - x2) / dt, quavctl_test::tight<T>(T(1e3)));
    ASSERT_EQ(td.reference_accel(), td.mean_accel());
  }
  td.reset(T(1));
  EXPECT_EQ(td.mean_accel(), T(0));
  p.step_mean_accel = false;  // the paper's reading: x3
  TrackingDifferentiator<T> raw;
  ASSERT_TRUE(raw.set_params(p).ok());
  raw.step(T(1), dt);
  raw.step(T(1), dt);
  EXPECT_EQ(raw.reference_accel(), raw.accel());
}

// The TD alone on v = 0.05 sin(t) at a 2 ms step: the sampled x3 sits on an offset of up to
// 0.8 rad/s^2 (16 times the signal's 0.05 rad/s^2) that lasts for seconds; the step mean
// has brief spikes but no lasting offset: compare rms and 20 ms window means after 2 s.
TEST(TdStepMean, RemovesTheSampledX3Offset) {
  TrackingDifferentiatord td;
  const double dt = 2e-3;
  const int window = 10;  // 20 ms
  double ss3 = 0, ssm = 0, w3 = 0, wm = 0, lf3 = 0, lfm = 0;
  int n = 0, nw = 0;
  for (int k = 0; k < int(20 / dt); ++k) {
    const double t = k * dt;
    if (t > 2) {  // the reference used at t: the TD state at t (use, then advance)
      const double a = -0.05 * std::sin(t), d3 = td.accel() - a, dm = td.mean_accel() - a;
      ss3 += d3 * d3;
      ssm += dm * dm;
      ++n;
      w3 += d3;
      wm += dm;
      if (++nw == window) {
        lf3 = std::max(lf3, std::abs(w3 / window));
        lfm = std::max(lfm, std::abs(wm / window));
        w3 = wm = 0;
        nw = 0;
      }
    }
    td.step(0.05 * std::sin(t), dt);
  }
  EXPECT_GT(std::sqrt(ss3 / n), 0.5);   // measured 0.665 rad/s^2
  EXPECT_LT(std::sqrt(ssm / n), 0.05);  // measured 0.034
  EXPECT_GT(lf3, 0.6);                  // measured 0.807
  EXPECT_LT(lfm, 0.04);                 // measured 0.024
}

namespace {

/// Case 1 (or 2) with Table 2's gains, the controller every `every` plant steps of 1e-4 s;
/// max |p - p_d| after 5 s, or a negative value when the flight diverged.
double max_error_after_5s(int every, bool step_mean, int which_case = 1) {
  sim::SimConfig<double> c;
  if (which_case == 2) {
    c.trajectory = sim::Trajectory<double>::case2();
    c.mass = sim::MassProfile<double>::case2();
  }
  c.control_every = every;
  c.controller.td.step_mean_accel = step_mean;
  c.record_interval = 1e-2;
  sim::Simulator<double> s;
  EXPECT_TRUE(s.configure(c).ok());
  const sim::SimResult<double> r = s.run();
  if (r.diverged) return -1;
  std::size_t nc = 0;
  sim::column_names(nc);
  double worst = 0;
  for (std::size_t k = 0; k < r.rows(); ++k) {
    const double* row = &r.data[k * nc];
    if (row[0] <= 5) continue;
    double e2 = 0;
    for (int j = 0; j < 3; ++j) e2 += (row[1 + j] - row[13 + j]) * (row[1 + j] - row[13 + j]);  // x..z, x_d..z_d
    worst = std::max(worst, std::sqrt(e2));
  }
  return worst;
}

}  // namespace

// Measured (docs/rates.md): 0.196 m at 1 kHz, 500, 400, 333, 250 Hz and 0.194 m at 100 Hz.
TEST(ControlRate, Case1TableTwoGainsFlatFrom1kHzTo100Hz) {
  for (int every : {10, 20, 25, 30, 40, 100}) {
    const double e = max_error_after_5s(every, true);
    EXPECT_GT(e, 0.0) << "diverged at " << 1e4 / every << " Hz";
    EXPECT_LT(e, 0.205) << 1e4 / every << " Hz";
  }
}

// The paper's reading (x3 fed forward) at 400 Hz: 1.35 m, at 250 Hz: 0.196 m.
TEST(ControlRate, RawX3IsTheNonMonotonicMechanism) {
  EXPECT_GT(max_error_after_5s(25, false), 1.0);
  EXPECT_LT(max_error_after_5s(40, false), 0.205);
}

// Case 2 diverged at 250 Hz with x3; with the step mean: 0.335 m.
TEST(ControlRate, Case2At250HzNoLongerDiverges) {
  EXPECT_LT(max_error_after_5s(40, false, 2), 0.0);  // diverges (tilt above the limit at t = 2.0 s)
  const double e = max_error_after_5s(40, true, 2);
  EXPECT_GT(e, 0.0);
  EXPECT_LT(e, 0.35);
}
