// The rigid-body plant (sim/rigid_body.hpp) flying rotor layouts other than the paper's X:
// a hexa hovering through the cascade and its allocator, a rectangular quad through the
// paper's case 1 (sim/simulator.hpp), the full inertia tensor and tilted rotors.
#include <quavctl/quavctl.hpp>
#include <quavctl/sim/rigid_body.hpp>
#include <quavctl/sim/simulator.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "test_common.hpp"

using namespace quavctl;
using namespace quavctl::sim;

namespace {

int layout_col(const char* name) {
  std::size_t n = 0;
  const char* const* names = column_names(n);
  for (std::size_t j = 0; j < n; ++j)
    if (std::strcmp(names[j], name) == 0) return int(j);
  return -1;
}

/// Max |p - p_d| (any axis) and |attitude - command| [deg] after t0.
void layout_errors(const SimResult<double>& r, double t0, double& pos, double& att_deg) {
  pos = att_deg = 0;
  const int t = layout_col("t"), x = layout_col("x"), xd = layout_col("x_d"), phi = layout_col("phi"),
            phic = layout_col("phi_cmd"), theta = layout_col("theta"), thetac = layout_col("theta_cmd");
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const double* row = &r.data[i * r.n_cols];
    if (row[t] < t0 - 1e-9) continue;
    for (int a = 0; a < 3; ++a) pos = std::max(pos, std::abs(row[x + a] - row[xd + a]));
    att_deg = std::max({att_deg, std::abs(row[phi] - row[phic]) * 180.0 / M_PI,
                        std::abs(row[theta] - row[thetac]) * 180.0 / M_PI});
  }
}

}  // namespace

// GIVEN case 1 (Table 2 gains) on the rigid body with a 0.30 m (front-rear) by 0.45 m
// (left-right) rectangle of rotors, 9.8 N each, 20 ms lag, control at 1 kHz
// WHEN flown for 8 s
// THEN it tracks as the paper's X does (the controller outputs U1..U4, the plant's
// pseudo-inverse allocates them); thresholds ~5 % above what it measures.
TEST(SimRotorLayouts, RectangularQuadFliesCase1) {
  SimConfig<double> cfg;
  cfg.plant_model = PlantModel::kRigidBody;
  cfg.duration = 8.0;
  cfg.control_every = 10;
  Rotor<double> like;
  like.f_max = 9.8;
  like.motor_tau = 0.02;
  cfg.rigid_body.layout = RotorLayout<double>::quad_rectangle(0.30, 0.45, like);
  Simulator<double> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  const SimResult<double> r = sim.run();
  ASSERT_FALSE(r.diverged) << r.divergence_reason << " at " << r.divergence_time;
  EXPECT_EQ(r.fault_steps, 0u);
  EXPECT_EQ(r.rotor_clip_steps, 0u);
  double pos, att;
  layout_errors(r, 5.0, pos, att);
  ::testing::Test::RecordProperty("rectangle", std::to_string(pos) + " " + std::to_string(att));
  // measured: 0.1275 m, 0.450 deg of roll/pitch tracking (the paper's X at 20 ms: 0.1275 m
  // in SimRigidBody.Table2FliesCase1AtEachMotorLag)
  EXPECT_LT(pos, 0.134);
  EXPECT_LT(att, 0.475);
  // a rectangle whose rotors cannot yaw independently is refused by name
  auto bad = cfg;
  const int s[4] = {1, -1, -1, 1};
  for (int k = 0; k < 4; ++k) bad.rigid_body.layout.rotors[k].spin = s[k];
  const ValidationReport v = bad.validate();
  ASSERT_EQ(v.size(), 1u);
  EXPECT_STREQ(v[0].field, "rigid_body.layout.yaw");
}

// GIVEN a hexa X (arm 0.3 m, 6.5 N per rotor, 20 ms lag) carrying 2.3 kg on the rigid body,
// at rest at the origin, and the cascade (Table 2 gains, m_hat0 = 2 kg) with its mixer on
// the same layout
// WHEN it holds the origin for 10 s, controller and plant at 1 kHz
// THEN it sags by the payload and climbs back (Table 2's slow position loop), stays on
// the vertical, and the six motors share the weight equally.
TEST(SimRotorLayouts, HexaHoversThroughTheCascadeAllocator) {
  Rotor<double> like;
  like.f_max = 6.5;
  like.motor_tau = 0.02;
  const RotorLayout<double> hexa = RotorLayout<double>::hexa_x(0.3, like);
  RigidBodyParams<double> rp;
  rp.layout = hexa;
  RigidBody<double> body;
  const VehicleParams<double> vp;
  ASSERT_TRUE(body.set_params(vp, rp).ok());
  ASSERT_EQ(body.rotor_count(), 6);
  CascadeParams<double> cp;
  cp.mixer.enabled = true;
  cp.mixer.layout = hexa;
  CascadeController<double> ctl;
  ASSERT_TRUE(ctl.set_params(cp).ok());
  const double mass = 2.3;
  RigidBody<double>::State x = RigidBody<double>::State::Zero();
  body.reset(x, mass);
  Reference<double> ref;
  const double dt = 1e-3;
  auto env = [&](double, double& m, RigidBody<double>::Disturbance& d) {
    m = mass;
    d.setZero();
  };
  double worst = 0, lateral = 0;
  std::uint32_t sat_late = 0;
  const CascadeOutput<double>* o = nullptr;
  for (int k = 0; k < 10000; ++k) {
    o = &ctl.step(body.euler_state(), ref, dt);
    ASSERT_FALSE(o->fault()) << "step " << k;
    body.step(o->u, k * dt, dt, env);
    if (k >= 5000) {
      worst = std::max(worst, body.body().head<3>().cwiseAbs().maxCoeff());
      lateral = std::max(lateral, body.body().head<2>().cwiseAbs().maxCoeff());
      sat_late |= o->flags & flag::kMotorSat;
    }
  }
  ::testing::Test::RecordProperty("hexa_hover", std::to_string(worst));
  // measured: 0.0713 m of sag left at 5 s (0.099 m at 1 s), none sideways; 3.7565 N per motor
  EXPECT_LT(worst, 0.075);
  EXPECT_LT(lateral, 1e-6);
  EXPECT_EQ(sat_late, 0u);
  ASSERT_EQ(o->motor_thrust.size(), 6);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(o->motor_thrust[k], mass * vp.gravity / 6, 1e-3) << k;
}

// GIVEN the rigid body with a full inertia tensor (products of inertia, positive definite)
// and no input, gravity or drag, spinning about a non-principal axis
// WHEN it tumbles for 2 s
// THEN the world-frame angular momentum R J omega and the energy omega' J omega / 2 are kept.
TEST(SimRotorLayouts, FullInertiaTensorKeepsAngularMomentum) {
  RigidBodyParams<double> rp;
  rp.drag = false;
  rp.motor_tau = 0.0;
  rp.inertia << 0.012, 0.001, -0.0005, 0.001, 0.009, 0.0008, -0.0005, 0.0008, 0.018;
  VehicleParams<double> vp;
  vp.gravity = 9.8;
  RigidBody<double> body;
  ASSERT_TRUE(body.set_params(vp, rp).ok());
  EXPECT_EQ(body.inertia(), rp.inertia);
  RigidBody<double>::State x = RigidBody<double>::State::Zero();
  x[idx::p] = 2.0;
  x[idx::q] = -1.0;
  x[idx::r] = 3.0;
  body.reset(x, RigidBody<double>::Rotors::Zero(4));
  const Eigen::Vector3d w0 = body.body_rates();
  const Eigen::Vector3d L0 = body.rotation() * rp.inertia * w0;
  const double E0 = 0.5 * w0.dot(rp.inertia * w0);
  auto env = [](double, double& m, RigidBody<double>::Disturbance& d) {
    m = 2.0;
    d.setZero();
  };
  const RigidBody<double>::Input zero = RigidBody<double>::Input::Zero();
  for (int k = 0; k < 2000; ++k) body.step(zero, k * 1e-3, 1e-3, env);
  const Eigen::Vector3d w = body.body_rates();
  EXPECT_GT((w - w0).norm(), 0.1);  // not a principal axis: the body rates move
  EXPECT_LT((body.rotation() * rp.inertia * w - L0).norm(), 1e-9 * L0.norm());
  EXPECT_NEAR(0.5 * w.dot(rp.inertia * w), E0, 1e-9 * E0);
}

TEST(SimRotorLayouts, InertiaTensorIsValidatedByName) {
  RigidBodyParams<double> rp;
  rp.inertia << 0.01, 0.02, 0, 0.02, 0.01, 0, 0, 0, 0.02;  // symmetric, not positive definite
  ValidationReport r = rp.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "rigid_body.inertia");
  rp.inertia(0, 1) = 0.001;  // not symmetric
  rp.inertia(1, 0) = 0.0;
  r = rp.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "rigid_body.inertia");
  rp.inertia = Eigen::Matrix3d::Zero();  // zero: VehicleParams' diagonal
  EXPECT_TRUE(rp.validate().ok());
}

// GIVEN a quad X whose four rotors lean 10 deg toward the body's left (+y), level, at rest
// THEN the plant accelerates sideways by sum f sin(10 deg) / m and up by sum f cos / m - g.
TEST(SimRotorLayouts, TiltedRotorsPushSideways) {
  Rotor<double> like;
  const double a = 10.0 * M_PI / 180.0;
  auto l = RotorLayout<double>::quad_x(0.25, like);
  for (int k = 0; k < 4; ++k) l.rotors[k].axis = Eigen::Vector3d(0.0, std::sin(a), std::cos(a));
  RigidBodyParams<double> rp;
  rp.layout = l;
  rp.drag = false;
  RigidBody<double> body;
  ASSERT_TRUE(body.set_params(VehicleParams<double>{}, rp).ok());
  const RigidBody<double>::State x = RigidBody<double>::State::Zero();
  body.reset(x, RigidBody<double>::Rotors::Constant(4, 600.0));
  RigidBody<double>::Disturbance d = RigidBody<double>::Disturbance::Zero();
  const RigidBody<double>::Body db = body.derivative(body.body(), body.rotor_speeds(), 2.0, d);
  const double F = 4 * 1e-5 * 600.0 * 600.0;
  EXPECT_NEAR(db[RigidBody<double>::kV + 0], 0.0, 1e-12);
  EXPECT_NEAR(db[RigidBody<double>::kV + 1], F * std::sin(a) / 2.0, 1e-12);
  EXPECT_NEAR(db[RigidBody<double>::kV + 2], F * std::cos(a) / 2.0 - 9.8, 1e-12);
}
