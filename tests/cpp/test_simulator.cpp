// Tests of the closed-loop simulator (sim/): signals, mass profiles, measurement
// noise and delay, recording, divergence stop. Double only: the simulator is
// simulation code, not flight code (float instantiation is compiled in one test).
#include <quavctl/sim/sim.hpp>

#include <cstring>

#include "test_common.hpp"

namespace {

using namespace quavctl;
using namespace quavctl::sim;

TEST(SineSeries, DerivativesMatchFiniteDifferences) {
  SineSeries<double> s;
  s.offset = 0.3;
  s.rate = -0.2;
  s.add(0.5, 1.7, 0.4);
  s.add(-0.1, 5.0, 2.0);
  const double t = 1.234, h = 1e-5;
  double f, fd, fdd;
  s.eval(t, f, fd, fdd);
  EXPECT_NEAR(f, s.value(t), 1e-15);
  EXPECT_NEAR(fd, (s.value(t + h) - s.value(t - h)) / (2 * h), 1e-8);
  EXPECT_NEAR(fdd, (s.value(t + h) - 2 * s.value(t) + s.value(t - h)) / (h * h), 1e-4);
  EXPECT_EQ(s.n_terms, 2);
  for (int k = 2; k < SineSeries<double>::kMaxTerms; ++k) EXPECT_TRUE(s.add(0, 0, 0));
  EXPECT_FALSE(s.add(1, 1, 1));  // full
}

TEST(Trajectory, PaperCases) {
  const auto r1 = Trajectory<double>::case1()(2.0);
  EXPECT_NEAR(r1.p[0], 0.2 * std::cos(0.5), 1e-15);
  EXPECT_NEAR(r1.p[1], 0.2 * std::sin(0.25), 1e-15);
  EXPECT_NEAR(r1.p[2], 0.5 + 0.4 * std::sin(2.0), 1e-15);
  EXPECT_NEAR(r1.v[0], -0.05 * std::sin(0.5), 1e-15);
  EXPECT_NEAR(r1.psi, M_PI / 6, 1e-15);
  const auto r3 = Trajectory<double>::case3()(4.0);
  EXPECT_NEAR(r3.p[2], 2.0, 1e-15);
  EXPECT_NEAR(r3.v[2], 0.5, 1e-15);
  EXPECT_NEAR(r3.p[1], 0.5 * std::cos(2.0), 1e-15);
}

TEST(MassProfile, PaperProfiles) {
  const auto m1 = MassProfile<double>::case1();
  EXPECT_DOUBLE_EQ(m1(0), 2);
  EXPECT_DOUBLE_EQ(m1(4.999), 2);
  EXPECT_NEAR(m1(15), 1.5, 1e-15);
  EXPECT_DOUBLE_EQ(m1(25), 1);
  EXPECT_DOUBLE_EQ(m1(100), 1);
  const auto m2 = MassProfile<double>::case2();
  EXPECT_DOUBLE_EQ(m2(9.9999), 2);
  EXPECT_DOUBLE_EQ(m2(10), 1.5);  // the step takes effect at t = 10
  EXPECT_DOUBLE_EQ(m2(19.9999), 1.5);
  EXPECT_DOUBLE_EQ(m2(20), 1);
  const auto m3 = MassProfile<double>::case3();
  EXPECT_DOUBLE_EQ(m3(9.99), 2);
  EXPECT_DOUBLE_EQ(m3(10), 1.25);  // eq. (53): 1.5 - 10/40
  EXPECT_NEAR(m3(15), 1.5 - 15.0 / 40, 1e-15);
  EXPECT_DOUBLE_EQ(m3(20), 1);
  const auto mt = MassProfile<double>::case3_text();
  EXPECT_NEAR(mt(12.5), 1.5, 1e-15);
}

TEST(MassProfile, Validation) {
  MassProfile<double> m;
  m.clear();
  EXPECT_FALSE(m.validate().ok());
  m.add(0, 2);
  m.add(5, -1);
  m.add(4, 1);
  const auto r = m.validate();
  ASSERT_EQ(r.size(), 2u);
  EXPECT_STREQ(r[0].field, "mass.m[1]");
  EXPECT_STREQ(r[1].field, "mass.t[2]");
  EXPECT_STREQ(r[1].range, "non-decreasing");
}

TEST(Measurement, NoiseIsSeededWithTheRightSpread) {
  MeasurementParams<double> p;
  p.pos_std = 0.01;
  p.rate_std = 0.5;
  p.seed = 42;
  Measurement<double> a(p), b(p);
  Plant<double>::State x = Plant<double>::State::Zero();
  double sum2_pos = 0, sum2_rate = 0, sum_pos = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const auto ma = a(x), mb = b(x);
    ASSERT_EQ(ma, mb);  // same seed, same noise
    sum_pos += ma[0];
    sum2_pos += ma[0] * ma[0];
    sum2_rate += ma[idx::q] * ma[idx::q];
    ASSERT_EQ(ma[idx::vx], 0.0);  // vel_std = 0: no noise there
  }
  EXPECT_NEAR(std::sqrt(sum2_pos / n), 0.01, 0.0005);
  EXPECT_NEAR(std::sqrt(sum2_rate / n), 0.5, 0.025);
  EXPECT_NEAR(sum_pos / n, 0.0, 0.0005);
  Measurement<double> first42(p);
  p.seed = 43;
  Measurement<double> first43(p);
  EXPECT_NE(first42(x), first43(x));  // another seed, other noise
}

TEST(Measurement, DelayInControllerPeriods) {
  MeasurementParams<double> p;
  p.delay = 3;
  Measurement<double> m(p);
  Plant<double>::State x = Plant<double>::State::Zero();
  for (int k = 0; k < 10; ++k) {
    x[0] = k;
    const auto seen = m(x);
    EXPECT_EQ(seen[0], double(std::max(0, k - 3)));
  }
  p.delay = 65;
  EXPECT_FALSE(p.validate().ok());
}


// GIVEN a delay in seconds that is 2.5 controller periods WHEN a ramp is measured THEN the
// controller sees the ramp 2.5 periods late (interpolated), and the first state until then.
TEST(Measurement, DelayInSecondsIsInterpolatedBetweenPeriods) {
  MeasurementParams<double> p;
  p.delay_s = 5e-3;
  Measurement<double> m(p, 2e-3);  // 500 Hz: 2.5 periods
  Plant<double>::State x = Plant<double>::State::Zero();
  for (int k = 0; k < 10; ++k) {
    x[0] = k;
    EXPECT_NEAR(m(x)[0], std::max(0.0, k - 2.5), 1e-12) << "k = " << k;
  }
  // a whole number of periods in seconds is the integer delay exactly
  p.delay_s = 6e-3;
  Measurement<double> whole(p, 2e-3);
  p.delay_s = 0;
  p.delay = 3;
  Measurement<double> periods(p, 2e-3);
  for (int k = 0; k < 10; ++k) {
    x[0] = k;
    EXPECT_NEAR(whole(x)[0], periods(x)[0], 1e-12);
  }
}

// GIVEN both delay forms, or a negative one THEN validation names delay_s.
TEST(Measurement, DelayFormsAreExclusive) {
  MeasurementParams<double> p;
  p.delay = 2;
  p.delay_s = 1e-3;
  ASSERT_EQ(p.validate().size(), 1u);
  EXPECT_STREQ(p.validate()[0].field, "measurement.delay_s");
  p.delay = 0;
  p.delay_s = -1e-3;
  EXPECT_FALSE(p.validate().ok());
  // longer than 64 controller periods: the simulator's validation rejects it
  SimConfig<double> cfg;
  cfg.measurement.delay_s = 65 * cfg.dt * cfg.control_every;
  const ValidationReport r = cfg.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "measurement.delay_s");
  cfg.measurement.delay_s = 64 * cfg.dt * cfg.control_every;
  EXPECT_TRUE(cfg.validate().ok());
}

// GIVEN a sensor 2 cm below the CoM of a rolling vehicle WHEN the autopilot is not told
// THEN it sees the lever-arm velocity; told the offset THEN it sees the CoM state.
TEST(Measurement, SensorOffsetAndItsCorrection) {
  MeasurementParams<double> p;
  p.sensor_offset = Eigen::Vector3d(0, 0, -0.02);
  Plant<double>::State x = Plant<double>::State::Zero();
  x[idx::p] = 3.0;  // roll rate 3 rad/s at level attitude
  Measurement<double> raw(p);
  EXPECT_NEAR(raw(x)[idx::vy], 0.06, 1e-15);  // w x r = (0, 0.06, 0)
  EXPECT_NEAR(raw(x)[idx::z], -0.02, 1e-15);
  p.offset_correction = p.sensor_offset;
  Measurement<double> corrected(p);
  EXPECT_NEAR((corrected(x) - x).norm(), 0.0, 1e-15);
}

// GIVEN the same rolling vehicle WHEN offset_channels moves only the position (1) or only the
// velocity (2) THEN the other channel is the CoM's (the loop-breaking diagnostic of
// scripts/offset_loop.py); a value outside {1, 2, 3} is named by validation.
TEST(Measurement, OffsetChannelsMoveOnePathOnly) {
  MeasurementParams<double> p;
  p.sensor_offset = Eigen::Vector3d(0, 0, -0.02);
  Plant<double>::State x = Plant<double>::State::Zero();
  x[idx::p] = 3.0;
  p.offset_channels = 1;
  Measurement<double> pos_only(p);
  const auto a = pos_only(x);
  EXPECT_NEAR(a[idx::z], -0.02, 1e-15);
  EXPECT_EQ(a[idx::vy], 0.0);
  p.offset_channels = 2;
  Measurement<double> vel_only(p);
  const auto b = vel_only(x);
  EXPECT_EQ(b[idx::z], 0.0);
  EXPECT_NEAR(b[idx::vy], 0.06, 1e-15);
  p.offset_channels = 0;
  const ValidationReport r = p.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "measurement.offset_channels");
}

TEST(Simulator, RecordsOnTheGridAndFlies) {
  SimConfig<double> cfg;
  cfg.duration = 2.0;
  Simulator<double> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  const auto res = sim.run();
  std::size_t n = 0;
  column_names(n);
  EXPECT_EQ(res.n_cols, n);
  ASSERT_EQ(res.rows(), 2001u);
  EXPECT_FALSE(res.diverged);
  for (std::size_t r = 0; r < res.rows(); ++r) EXPECT_NEAR(res.data[r * n], 0.001 * double(r), 1e-12);
  // starts at rest at the reference
  EXPECT_DOUBLE_EQ(res.data[1], Trajectory<double>::case1()(0).p[0]);
  EXPECT_DOUBLE_EQ(res.data[4], 0.0);
}

TEST(Simulator, AsPrintedDivergesAndStops) {
  SimConfig<double> cfg;
  cfg.controller.printed = PrintedForms::all_as_printed();
  Simulator<double> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  const auto res = sim.run();
  EXPECT_TRUE(res.diverged);
  EXPECT_GT(res.divergence_time, 0.0);
  EXPECT_LT(res.divergence_time, 2.0);
  EXPECT_GT(std::strlen(res.divergence_reason), 0u);
  EXPECT_LT(res.rows(), 2100u);  // stopped, not run to 30 s
}

TEST(Simulator, NoiseAndDelayStillFly) {
  SimConfig<double> cfg;
  cfg.duration = 10.0;
  cfg.measurement.pos_std = 0.002;
  cfg.measurement.att_std = 0.001;
  cfg.measurement.delay = 2;
  Simulator<double> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  const auto res = sim.run();
  EXPECT_FALSE(res.diverged) << res.divergence_reason;
}

TEST(Simulator, InvalidConfigNamesFields) {
  SimConfig<double> cfg;
  cfg.dt = -1;
  cfg.control_every = 0;
  cfg.controller.arsmc.axis[1].beta = 1.5;
  Simulator<double> sim;
  const auto r = sim.configure(cfg);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_STREQ(r[0].field, "controller.arsmc.theta.beta");
  EXPECT_STREQ(r[1].field, "dt");
  EXPECT_STREQ(r[2].field, "control_every");
  EXPECT_TRUE(sim.run().diverged);  // never configured: refuses to run
}

TEST(Simulator, FloatInstantiates) {
  SimConfig<float> cfg;
  cfg.duration = 0.1f;
  cfg.dt = 1e-3f;
  cfg.record_interval = 1e-3f;
  Simulator<float> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  EXPECT_EQ(sim.run().rows(), 101u);
}

}  // namespace

namespace {

TEST(Simulator, ControllerPeriodAboveDtMaxRejected) {
  SimConfig<double> cfg;
  cfg.dt = 0.01;
  cfg.record_interval = 0.01;
  cfg.control_every = 11;  // 0.11 s > dt_max = 0.1 s: every controller step would fault
  Simulator<double> sim;
  const auto r = sim.configure(cfg);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "control_every");
  EXPECT_STREQ(r[0].range, "control_every * dt <= controller.dt_max");
}

TEST(Simulator, FlagsColumnIsTheOrSinceThePreviousRow) {
  SimConfig<double> cfg;
  cfg.duration = 3.0;
  cfg.record_interval = 0.02;  // 200 plant steps a row
  cfg.disturbance.scale = 2.0;
  cfg.controller.actuator.enabled = true;
  cfg.controller.actuator.torque_max << 0.003, 0.003, 0.3;  // binds now and then
  Simulator<double> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  const auto res = sim.run();
  ASSERT_FALSE(res.diverged) << res.divergence_reason;
  std::size_t n = 0;
  column_names(n);
  std::uint32_t ored = 0;
  for (std::size_t r = 0; r < res.rows(); ++r) ored |= std::uint32_t(res.data[r * n + n - 1]);
  EXPECT_TRUE(res.flags_seen & (flag::kSatU2 | flag::kSatU3));
  EXPECT_EQ(ored, res.flags_seen);  // nothing seen between rows is lost
}

}  // namespace
