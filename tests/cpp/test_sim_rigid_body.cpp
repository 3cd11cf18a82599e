// Closed loop on the rigid-body plant (sim/rigid_body.hpp through sim/simulator.hpp):
// Table 2's gains (the default CascadeParams) fly case 1 at 1 kHz for each motor lag.
#include <quavctl/math.hpp>
#include <quavctl/sim/simulator.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

using namespace quavctl;
using namespace quavctl::sim;

namespace {

struct Errors {
  double pos = 0, att_deg = 0, mass = 0;  // max after 5 s: any axis, any angle, |m_hat - m|
};

int col(const char* name) {
  std::size_t n = 0;
  const char* const* names = column_names(n);
  for (std::size_t j = 0; j < n; ++j)
    if (std::strcmp(names[j], name) == 0) return int(j);
  return -1;
}

Errors errors_after_5s(const SimResult<double>& r) {
  Errors e;
  const int t = col("t"), x = col("x"), xd = col("x_d"), phi = col("phi"), phic = col("phi_cmd"),
            theta = col("theta"), thetac = col("theta_cmd"), psi = col("psi"), psid = col("psi_d"), m = col("m"),
            mh = col("m_hat");
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const double* row = &r.data[i * r.n_cols];
    if (row[t] < 5.0 - 1e-9) continue;
    for (int a = 0; a < 3; ++a) e.pos = std::max(e.pos, std::abs(row[x + a] - row[xd + a]));
    const double da[3] = {row[phi] - row[phic], row[theta] - row[thetac], row[psi] - row[psid]};
    for (double d : da) e.att_deg = std::max(e.att_deg, std::abs(wrap_pi(d)) * 180.0 / M_PI);
    e.mass = std::max(e.mass, std::abs(row[mh] - row[m]));
  }
  return e;
}

SimResult<double> fly_case1(double motor_tau, int control_every, double duration) {
  SimConfig<double> cfg;  // case 1, Table 2 gains
  cfg.plant_model = PlantModel::kRigidBody;
  cfg.rigid_body.motor_tau = motor_tau;
  cfg.control_every = control_every;
  cfg.duration = duration;
  Simulator<double> sim;
  EXPECT_TRUE(sim.configure(cfg).ok());
  return sim.run();
}

struct Expect {
  double tau, pos, att_deg, mass;
};

}  // namespace

// Thresholds ~5 % above what each flight measures (8 s of case 1, control at 1 kHz).
// Table 2's gains are slow enough that 50 ms of motor lag changes their errors by a few %.
// With instant rotors the rigid body flies like eq. (4) (second-order terms only).
TEST(SimRigidBody, Table2FliesCase1AtEachMotorLag) {
  SimConfig<double> cfg;
  cfg.duration = 8.0;
  cfg.control_every = 10;
  Simulator<double> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  const Errors paper = errors_after_5s(sim.run());
  ::testing::Test::RecordProperty("paper", std::to_string(paper.pos) + " " + std::to_string(paper.att_deg) + " " +
                                               std::to_string(paper.mass));
  // measured: eq. (4) 0.1522 m, 7.879 deg, 0.0922 kg; tau 0: 0.1521, 7.884, 0.0922;
  // 20 ms: 0.1570, 7.940, 0.0908; 50 ms: 0.1584, 8.019, 0.0891
  const Expect cases[] = {{0.0, 0.160, 8.30, 0.097}, {0.02, 0.165, 8.35, 0.096}, {0.05, 0.167, 8.45, 0.094}};
  for (const Expect& c : cases) {
    const SimResult<double> r = fly_case1(c.tau, 10, 8.0);
    ASSERT_FALSE(r.diverged) << "tau " << c.tau << ": " << r.divergence_reason << " at " << r.divergence_time;
    EXPECT_EQ(r.fault_steps, 0u);
    EXPECT_EQ(r.rotor_clip_steps, 0u) << "tau " << c.tau;
    EXPECT_EQ(r.plant_steps, 80000u);
    const Errors e = errors_after_5s(r);
    ::testing::Test::RecordProperty("tau_" + std::to_string(c.tau),
                                    std::to_string(e.pos) + " " + std::to_string(e.att_deg) + " " +
                                        std::to_string(e.mass));
    EXPECT_LT(e.pos, c.pos) << "tau " << c.tau;
    EXPECT_LT(e.att_deg, c.att_deg) << "tau " << c.tau;
    EXPECT_LT(e.mass, c.mass) << "tau " << c.tau;
    if (c.tau == 0.0) {
      EXPECT_NEAR(e.pos, paper.pos, 0.01 * paper.pos);
      EXPECT_NEAR(e.att_deg, paper.att_deg, 0.01 * paper.att_deg);
      EXPECT_NEAR(e.mass, paper.mass, 0.01 * paper.mass);
    }
  }
}

TEST(SimRigidBody, ClippedRotorsAreCountedAndBadParamsNamed) {
  SimConfig<double> cfg;
  cfg.plant_model = PlantModel::kRigidBody;
  cfg.duration = 1.0;
  cfg.rigid_body.w_max = 720.0;  // 4 k_f w_max^2 = 20.7 N: barely above the 19.6 N weight
  Simulator<double> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  const SimResult<double> r = sim.run();
  EXPECT_GT(r.rotor_clip_steps, 0u);
  EXPECT_LE(r.rotor_clip_steps, r.plant_steps);
  cfg.rigid_body.motor_tau = -0.01;
  cfg.rigid_body.w_min = 800.0;
  const ValidationReport v = cfg.validate();
  ASSERT_EQ(v.size(), 2u);
  EXPECT_STREQ(v[0].field, "rigid_body.motor_tau");
  EXPECT_STREQ(v[1].field, "rigid_body.w_max");
  cfg = SimConfig<double>{};
  cfg.plant_model = static_cast<PlantModel>(7);
  ASSERT_EQ(cfg.validate().size(), 1u);
  EXPECT_STREQ(cfg.validate()[0].field, "plant_model");
}
