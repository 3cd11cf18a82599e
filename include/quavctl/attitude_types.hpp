// quavctl/attitude_types.hpp - reference and output shared by the attitude loops
// (ARSMC of eqs. 8-21 and the comparison laws), so the cascade treats them alike.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include "quavctl/math.hpp"

namespace quavctl {

/// Desired (phi, theta, psi) with first and second derivatives (from the TD).
template <class T>
struct AttitudeReference {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (phi, theta, psi)
  /// Desired Euler angles [rad], their rates [rad/s] and accelerations [rad/s^2].
  ///@{
  Vec3 angle = Vec3::Zero(), rate = Vec3::Zero(), accel = Vec3::Zero();
  ///@}
  /// True when every component is finite (the attitude loops reject the step otherwise).
  bool finite() const noexcept { return all_finite(angle) && all_finite(rate) && all_finite(accel); }
};

/// One step of an attitude loop: the torques U2..U4 and the law's internal signals, so the
/// cascade and the logs treat the ARSMC (eqs. 8-21) and the comparison laws alike.
template <class T>
struct AttitudeOutput {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< per-axis vector (phi, theta, psi)
  using Mat3 = Eigen::Matrix<T, 3, 3>;  ///< b_hat layout (rows phi, theta, psi)
  Vec3 torque = Vec3::Zero();  ///< U2, U3, U4 [N m]
  Vec3 e = Vec3::Zero();       ///< angle errors (8)
  Vec3 e_dot = Vec3::Zero();   ///< rate errors (8)
  Vec3 eps = Vec3::Zero();     ///< inner surface: NTSM eps of (9) (ARSMC); zero for other laws
  Vec3 s = Vec3::Zero();       ///< outer sliding variable: s of (11) (ARSMC), s or z2 (SMC, BSMC)
  Vec3 sigma = Vec3::Zero();   ///< integral states sigma of (12) used in this step (ARSMC)
  Mat3 b_hat = Mat3::Zero();   ///< rows phi, theta, psi; columns b0, b1, b2 (20) (ARSMC)
  std::uint32_t flags = 0;     ///< OR of the quavctl::flag bits this step raised
};

}  // namespace quavctl
