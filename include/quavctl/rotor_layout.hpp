// quavctl/rotor_layout.hpp - a vehicle's rotors and their control effectiveness matrix B.
//
// Beyond the paper (eq. 4 takes U1..U4 as the inputs; Fig. 2 draws a square "x").
// Body frame FLU (x forward, y left, z up, the frame of eq. 4), positions from the centre
// of mass. Rotor k at r_k with unit thrust axis a_k (default +z) gives the force f_k a_k,
// f_k = k_f w_k^2 in [f_min, f_max], and the drag torque -spin_k (k_m / k_f) f_k a_k
// (spin = +1: the rotor turns counter-clockwise seen from above, i.e. looking down its
// axis from the tip; its drag turns the body clockwise). Column k of B (4 x N, N <= 8):
//   B(0, k)    = a_k . e_z                                  thrust along body +z  (U1)
//   B(1..3, k) = r_k x a_k - spin_k (k_m / k_f)_k a_k        body torques about the CoM (U2..U4)
// so that U = B f for the motor thrusts f (the controller's U1..U4 of eq. 4).
// Named layouts follow PX4's motor numbering and spin directions (docs/allocation.md has
// the table; motor 1 is index 0): quad_x (PX4 "Quadrotor x"), quad_plus, quad_h (PX4
// "Quadrotor H": Quad X positions, spins reversed), quad_rectangle (PX4 "Quadrotor Wide"
// numbering and spins on an lx by ly rectangle), hexa_x, octo_x. paper_x is the mixer's
// historical X (motor_mixer.hpp before layouts): PX4's Quad X positions with every spin
// reversed (its motor 1 turns clockwise); it stays the default of MixerParams and
// RigidBodyParams so that the paper's configuration replays bit for bit.
// from_px4() converts PX4's CA_ROTORn_* parameters (FRD: x forward, y right, z down):
// position (PX, -PY, -PZ), axis (AX, -AY, -AZ) normalised, f_max = CT (thrust at full
// command, PX4's thrust = CT u^2, u in [0, 1]), k_m / k_f = |KM|, spin = sign(KM)
// (PX4: KM > 0 for a counter-clockwise rotor).
// Validation (validate_into) names every bad rotor field ("layout.rotors[i].field"), then checks
// what B can do: an axis whose row of B lies in the span of the rows before it (order
// thrust, roll, pitch, yaw; squared sine of its angle to that span below kRankTol) cannot
// be commanded independently and is named ("<prefix>.yaw" for a yaw locked to roll);
// every rotor must carry a positive share of the collective thrust (column 0 of the
// pseudo-inverse, "thrust_share[k]"); and the authority (authority(): max collective
// thrust [N], per-axis torque at hover_thrust [N m], defined in control_allocator.hpp)
// must reach min_authority, named by axis ("authority.roll").
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "quavctl/math.hpp"
#include "quavctl/validation.hpp"

// The two parts of a layout's validation are siblings, not nested, in the call tree
// (their name buffers and the packed Gram matrix never share a frame).
#if defined(__GNUC__)
#define QUAVCTL_LAYOUT_NOINLINE __attribute__((noinline))
#else
#define QUAVCTL_LAYOUT_NOINLINE
#endif

namespace quavctl {

constexpr int kMaxRotors = 8;

/// Per-rotor vectors (thrusts, speeds): size N <= kMaxRotors, fixed storage (no heap).
template <class T>
using RotorVector = Eigen::Matrix<T, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxRotors, 1>;

/// Axis names in the order of U1..U4 (rows of B).
inline const char* control_axis_name(int j) noexcept {
  static const char* const kNames[4] = {"thrust", "roll", "pitch", "yaw"};
  return (j >= 0 && j < 4) ? kNames[j] : "?";
}

/// One rotor: where it sits, its thrust axis and spin, its coefficients and limits (header
/// comment: its column of B).
template <class T>
struct Rotor {
  using Vec3 = Eigen::Matrix<T, 3, 1>;   ///< body FLU vector [m] or unit axis
  Vec3 position = Vec3::Zero();          ///< r_k in body FLU from the CoM [m]
  Vec3 axis{T(0), T(0), T(1)};           ///< unit thrust direction, body FLU
  int spin = 1;                          ///< +1 counter-clockwise seen from above (PX4 KM > 0), -1 clockwise
  T k_f = T(1e-5);                       ///< thrust coefficient [N/(rad/s)^2]
  T k_m = T(1.6e-7);                     ///< drag-torque coefficient [N m/(rad/s)^2]; k_m/k_f [m]
  T f_min = T(0);                        ///< thrust limits [N]
  T f_max = T(9.8);                      ///< upper thrust limit [N] (f_min above is the lower one)
  T motor_tau = T(0.02);                 ///< rotor-speed time constant [s] (the rigid-body plant's lag; 0 = instant)

  /// c = k_m / k_f [m]: drag torque about the thrust axis per newton of thrust.
  T torque_ratio() const noexcept { return k_m / k_f; }

  /// The rotor's own report, names "<owner>.<field>".
  ValidationReport validate(const char* owner = "rotor") const noexcept {
    ValidationReport r;
    validate_into(r, owner);
    return r;
  }
  /// Append the violated constraints to r: names "<owner>.<list>[index].<field>" (an element
  /// of a layout: list "layout.rotors"), or "<owner>.<field>" when index < 0.
  void validate_into(ValidationReport& r, const char* owner = "rotor", int index = -1,
                     const char* list = "layout.rotors") const noexcept {
    auto bad = [&](const char* field, const char* range, double v) {
      if (index < 0) {
        r.add(owner, field, range, v);
      } else {
        r.add_item(owner, list, index, field, range, v);
      }
    };
    for (int i = 0; i < 3; ++i)
      if (!is_finite(position[i])) bad("position", "finite", double(position[i]));
    const T n = axis.norm();
    if (!(is_finite(n) && std::abs(n - T(1)) <= T(1e-3))) bad("axis", "unit length (|1 - |a|| <= 1e-3)", double(n));
    if (!(spin == 1 || spin == -1)) bad("spin", "{-1 clockwise, +1 counter-clockwise}", double(spin));
    if (!(is_finite(k_f) && k_f > T(0))) bad("k_f", "(0, inf)", double(k_f));
    if (!(is_finite(k_m) && k_m > T(0))) bad("k_m", "(0, inf)", double(k_m));
    if (!(is_finite(f_min) && f_min >= T(0))) bad("f_min", "[0, inf)", double(f_min));
    if (!(is_finite(f_max) && f_max > f_min)) bad("f_max", "(f_min, inf)", double(f_max));
    if (!(is_finite(motor_tau) && motor_tau >= T(0) && motor_tau <= T(1))) bad("motor_tau", "[0, 1]", double(motor_tau));
  }
};

/// One rotor as PX4's CA_ROTORn_* parameters give it (FRD body frame, PX4's units).
template <class T>
struct Px4Rotor {
  ///@{
  T px = T(0), py = T(0), pz = T(0);     ///< CA_ROTORn_PX/PY/PZ [m], FRD, from the CoM
  ///@}
  ///@{
  T ax = T(0), ay = T(0), az = T(-1);    ///< CA_ROTORn_AX/AY/AZ, thrust axis (FRD; default up)
  ///@}
  T ct = T(6.5);                         ///< CA_ROTORn_CT [N], thrust at full command
  T km = T(0.05);                        ///< CA_ROTORn_KM [m], > 0 counter-clockwise

  /// The rotor in quavctl's convention; k_f (and motor_tau) are not PX4 parameters.
  Rotor<T> to_rotor(T k_f = T(1e-5), T motor_tau = T(0.02)) const noexcept {
    Rotor<T> r;
    r.position = typename Rotor<T>::Vec3(px, -py, -pz);
    typename Rotor<T>::Vec3 a(ax, -ay, -az);
    const T n = a.norm();
    r.axis = n > T(0) ? typename Rotor<T>::Vec3(a / n) : a;
    r.spin = km < T(0) ? -1 : 1;
    r.k_f = k_f;
    r.k_m = std::abs(km) * k_f;
    r.f_min = T(0);
    r.f_max = ct;
    r.motor_tau = motor_tau;
    return r;
  }
};

/// A vehicle's rotors (N in [4, 8], body FLU from the CoM) and what follows from them: the
/// effectiveness matrix B with U = B f, its rank and the authority per axis; the named PX4
/// layouts (quad_x, hexa_x, ...) and from_px4().
template <class T>
struct RotorLayout {
  using Vec3 = Eigen::Matrix<T, 3, 1>;  ///< body FLU vector [m]
  using Vec4 = Eigen::Matrix<T, 4, 1>;  ///< U1 [N], U2..U4 [N m]
  static constexpr int kMax = kMaxRotors;  ///< largest rotor count N (kMaxRotors)
  /// Rank tolerance: squared sine of the angle between an axis's row of B and the span of
  /// the rows before it.
  static constexpr double kRankTol = 1e-5;

  int count = 0;                         ///< N, in [4, 8] (0 where an owner means "the paper X")
  Rotor<T> rotors[kMaxRotors]{};         ///< the rotors; the first `count` are used
  Vec4 min_authority = Vec4::Zero();     ///< [N, N m, N m, N m]: max collective thrust; torque at hover_thrust
  T hover_thrust = T(0);                 ///< [N] where the torque authority is checked (needed when min_authority[1..3] > 0)

  /// Column k of B: (thrust along +z, torque about x, y, z).
  Vec4 column(int k) const noexcept {
    const Rotor<T>& r = rotors[k];
    const Vec3& p = r.position;
    const Vec3& a = r.axis;
    const T d = T(r.spin) * r.torque_ratio();  // r x a - spin c a
    return Vec4(a[2], p[1] * a[2] - p[2] * a[1] - d * a[0], p[2] * a[0] - p[0] * a[2] - d * a[1],
                p[0] * a[1] - p[1] * a[0] - d * a[2]);
  }
  /// Column k of B in S, into c[4] (column() without a vector temporary).
  template <class S>
  void column_into(int k, S* c) const noexcept {
    const Rotor<T>& r = rotors[k];
    const T d = T(r.spin) * r.torque_ratio();
    const T px = r.position[0], py = r.position[1], pz = r.position[2];
    const T ax = r.axis[0], ay = r.axis[1], az = r.axis[2];
    c[0] = S(az);
    c[1] = S(py * az - pz * ay - d * ax);
    c[2] = S(pz * ax - px * az - d * ay);
    c[3] = S(px * ay - py * ax - d * az);
  }

  /// What B can do, in one frame (validation's stack stays small: the Gram matrix B B^T
  /// packed in 10 numbers of S and factored in place, no 4x4 matrix). Returns the axes
  /// (bit j = axis j) whose row of B lies in the span of the rows before it: the pivots of
  /// a Cholesky factorisation of B B^T in the order thrust, roll, pitch, yaw. When there is
  /// none, fills a[0..3] (authority(): max collective [N], torque per axis at `hover`
  /// [N m]). With a report, also appends the issues of validate_into under `owner`.
  template <class S>
  QUAVCTL_LAYOUT_NOINLINE unsigned analyse(S hover, S* out, ValidationReport* r = nullptr, const char* owner = "") const noexcept {
    S g[10] = {};  // lower triangle, row by row: (i, j) at i (i + 1) / 2 + j
    S c[4], abuf[4];
    S* a = out ? out : abuf;
    for (int k = 0; k < count; ++k) {
      column_into(k, c);
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j <= i; ++j) g[i * (i + 1) / 2 + j] += c[i] * c[j];
    }
    unsigned dep = 0;
    for (int k = 0; k < 4; ++k) {  // in place: g becomes the factor L (a dependent column zero)
      const S gkk = g[k * (k + 1) / 2 + k];
      S d = gkk;
      for (int j = 0; j < k; ++j) d -= g[k * (k + 1) / 2 + j] * g[k * (k + 1) / 2 + j];
      if (!(gkk > S(0)) || !(d > S(kRankTol) * gkk)) {
        dep |= 1u << k;
        for (int i = k; i < 4; ++i) g[i * (i + 1) / 2 + k] = S(0);
        if (r) r->add(owner, kAxisField[k], "independent of the axes before it (rank 4)", 0.0);
        continue;
      }
      g[k * (k + 1) / 2 + k] = std::sqrt(d);
      for (int i = k + 1; i < 4; ++i) {
        S t = g[i * (i + 1) / 2 + k];
        for (int j = 0; j < k; ++j) t -= g[i * (i + 1) / 2 + j] * g[k * (k + 1) / 2 + j];
        g[i * (i + 1) / 2 + k] = t / g[k * (k + 1) / 2 + k];
      }
    }
    if (dep) return dep;
    for (int i = 0; i < 4; ++i) {  // in place: L^-1 (lower triangular)
      g[i * (i + 1) / 2 + i] = S(1) / g[i * (i + 1) / 2 + i];
      for (int j = 0; j < i; ++j) {
        S t = S(0);
        for (int m = j; m < i; ++m) t += g[i * (i + 1) / 2 + m] * g[m * (m + 1) / 2 + j];
        g[i * (i + 1) / 2 + j] = -t * g[i * (i + 1) / 2 + i];
      }
    }
    for (int j = 0; j < 4; ++j) a[j] = S(-1);  // -1: not yet bounded
    for (int k = 0; k < count; ++k) {
      column_into(k, c);
      for (int i = 3; i >= 0; --i) {  // c = L^-1 c in place (row i reads c[0..i], not yet overwritten)
        S t = S(0);
        for (int j = 0; j <= i; ++j) t += g[i * (i + 1) / 2 + j] * c[j];
        c[i] = t;
      }
      for (int i = 0; i < 4; ++i) {  // c = L^-T c in place: row k of P = B^T (B B^T)^-1
        S t = S(0);
        for (int m = i; m < 4; ++m) t += g[m * (m + 1) / 2 + i] * c[m];
        c[i] = t;
      }
      if (r && !(c[0] > S(0))) r->add_elem(owner, "layout.thrust_share", k, "(0, inf)", double(c[0]));
      const S hi = S(rotors[k].f_max), lo = S(rotors[k].f_min);
      if (c[0] > S(0) && (a[0] < S(0) || hi / c[0] < a[0])) a[0] = hi / c[0];
      const S fh = c[0] * hover;
      const S room = std::max(std::min(hi - fh, fh - lo), S(0));
      for (int j = 1; j < 4; ++j)
        if (c[j] != S(0) && (a[j] < S(0) || room / std::abs(c[j]) < a[j])) a[j] = room / std::abs(c[j]);
    }
    for (int j = 0; j < 4; ++j) a[j] = std::max(a[j], S(0));
    if (r) {
      if ((min_authority[1] > T(0) || min_authority[2] > T(0) || min_authority[3] > T(0)) &&
          !(hover > S(0) && hover < a[0]))
        r->add(owner, "layout.hover_thrust", "(0, max collective thrust)", double(hover));
      for (int j = 0; j < 4; ++j)
        if (double(a[j]) < double(min_authority[j])) r->add(owner, kAuthorityField[j], "[min_authority, inf)", double(a[j]));
    }
    return 0;
  }

  /// Axes (bit j = axis j) that cannot be commanded independently (analyse()).
  unsigned dependent_axes() const noexcept {
    T a[4];
    return analyse<T>(T(0), a);
  }

  /// Max collective thrust [N] (all torques zero) and the torque each axis can add alone,
  /// both signs, from the hover point f_h = P(:, 0) hover before a rotor leaves
  /// [f_min, f_max] [N m] (control_allocator.hpp documents it); zero for a layout that
  /// is not of rank 4.
  Vec4 authority(T hover) const noexcept {
    T a[4];
    if (analyse<T>(hover, a) != 0) return Vec4::Zero();
    return Vec4(a[0], a[1], a[2], a[3]);
  }

  /// Append the violated constraints to r, named "<owner>.layout.<field>" ("layout.<field>"
  /// without an owner): "layout.rotors[i].<field>", "layout.<axis>" (rank),
  /// "layout.thrust_share[k]", "layout.authority.<axis>". The rank and authority checks run
  /// in single precision (thresholds; and a small stack, scripts/check_stack.sh).
  QUAVCTL_LAYOUT_NOINLINE void validate_into(ValidationReport& r, const char* owner = "") const noexcept {
    if (count < 4 || count > kMaxRotors) {
      r.add(owner, "layout.count", "[4, 8]", double(count));
      return;
    }
    if (!validate_fields_into(r, owner)) return;  // B is not meaningful with bad rotors
    analyse<float>(float(hover_thrust), nullptr, &r, owner);
  }
  /// The violated constraints as a report of their own (names as validate_into()).
  ValidationReport validate(const char* owner = "") const noexcept {
    ValidationReport r;
    validate_into(r, owner);
    return r;
  }

  /// In-place inverse of a symmetric positive definite 4x4 matrix (Gauss-Jordan, no
  /// pivoting: the pivots of an SPD matrix are positive); false (a unchanged in part) when a
  /// pivot is not positive. A diagonal matrix gives 1/a_ii exactly rounded.
  static bool invert_spd4(Eigen::Matrix<T, 4, 4>& a) noexcept {
    for (int k = 0; k < 4; ++k) {
      const T piv = a(k, k);
      if (!(piv > T(0))) return false;
      a(k, k) = T(1);
      for (int j = 0; j < 4; ++j) a(k, j) /= piv;
      for (int i = 0; i < 4; ++i) {
        if (i == k) continue;
        const T f = a(i, k);
        a(i, k) = T(0);
        for (int j = 0; j < 4; ++j) a(i, j) -= f * a(k, j);
      }
    }
    return true;
  }

 private:
  static constexpr const char* kAxisField[4] = {"layout.thrust", "layout.roll", "layout.pitch", "layout.yaw"};
  static constexpr const char* kAuthorityField[4] = {"layout.authority.thrust", "layout.authority.roll",
                                                     "layout.authority.pitch", "layout.authority.yaw"};
  /// The fields of every rotor, min_authority and hover_thrust; true when all are valid.
  QUAVCTL_LAYOUT_NOINLINE bool validate_fields_into(ValidationReport& r, const char* owner) const noexcept {
    const std::size_t before = r.size() + r.dropped();
    for (int k = 0; k < count; ++k) rotors[k].validate_into(r, owner, k);
    r.nonnegative_each(owner, "layout.min_authority", min_authority);
    r.nonnegative(owner, "layout.hover_thrust", hover_thrust);
    return r.size() + r.dropped() == before;
  }
 public:
  // ---- named layouts: geometry and spins; every rotor's coefficients copied from `like` ----

  /// Rotors at (x, y) [m] (FLU) with spins s, thrust along +z.
  static RotorLayout planar(int n, const T* x, const T* y, const int* s, const Rotor<T>& like) noexcept {
    RotorLayout l;
    l.count = n;
    for (int k = 0; k < n; ++k) {
      l.rotors[k] = like;
      l.rotors[k].position = Vec3(x[k], y[k], T(0));
      l.rotors[k].axis = Vec3(T(0), T(0), T(1));
      l.rotors[k].spin = s[k];
    }
    return l;
  }
  /// Rotors on a circle of radius `arm` at the angles deg[k] measured from the nose toward
  /// the right (PX4's convention), spins s.
  static RotorLayout circle(int n, T arm, const double* deg, const int* s, const Rotor<T>& like) noexcept {
    T x[kMaxRotors], y[kMaxRotors];
    for (int k = 0; k < n; ++k) {
      const T a = T(deg[k] * 3.14159265358979323846 / 180.0);
      x[k] = arm * std::cos(a);
      y[k] = -arm * std::sin(a);  // toward the right is -y in FLU
    }
    return planar(n, x, y, s, like);
  }
  /// The historical X of motor_mixer.hpp: 1 front-right, 2 rear-left, 3 front-left, 4 rear-right
  /// at (arm/sqrt2)(sx, sy), spins -1, -1, +1, +1 (PX4's Quad X reversed).
  static RotorLayout paper_x(T arm, const Rotor<T>& like = Rotor<T>{}) noexcept {
    const T a = arm / std::sqrt(T(2));
    const T x[4] = {a, -a, a, -a}, y[4] = {-a, a, a, -a};
    const int s[4] = {-1, -1, 1, 1};
    return planar(4, x, y, s, like);
  }
  /// PX4 Quad X: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW.
  static RotorLayout quad_x(T arm, const Rotor<T>& like = Rotor<T>{}) noexcept {
    const T a = arm / std::sqrt(T(2));
    const T x[4] = {a, -a, a, -a}, y[4] = {-a, a, a, -a};
    const int s[4] = {1, 1, -1, -1};
    return planar(4, x, y, s, like);
  }
  /// PX4 Quad +: 1 right CCW, 2 left CCW, 3 front CW, 4 rear CW.
  static RotorLayout quad_plus(T arm, const Rotor<T>& like = Rotor<T>{}) noexcept {
    const T x[4] = {T(0), T(0), arm, -arm}, y[4] = {-arm, arm, T(0), T(0)};
    const int s[4] = {1, 1, -1, -1};
    return planar(4, x, y, s, like);
  }
  /// A rectangle lx (front-rear rotor spacing) by ly (left-right) [m] in PX4's Quad X /
  /// Quad Wide numbering and spins: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW.
  static RotorLayout quad_rectangle(T lx, T ly, const Rotor<T>& like = Rotor<T>{}) noexcept {
    const T hx = lx / 2, hy = ly / 2;
    const T x[4] = {hx, -hx, hx, -hx}, y[4] = {-hy, hy, hy, -hy};
    const int s[4] = {1, 1, -1, -1};
    return planar(4, x, y, s, like);
  }
  /// PX4 Quad H on an lx by ly rectangle: Quad X numbering, spins reversed (1 front-right CW,
  /// 2 rear-left CW, 3 front-left CCW, 4 rear-right CCW).
  static RotorLayout quad_h(T lx, T ly, const Rotor<T>& like = Rotor<T>{}) noexcept {
    RotorLayout l = quad_rectangle(lx, ly, like);
    for (int k = 0; k < 4; ++k) l.rotors[k].spin = -l.rotors[k].spin;
    return l;
  }
  /// PX4 Hexa X (angles from the nose toward the right): 1 at 90 CW, 2 at -90 CCW,
  /// 3 at -30 CW, 4 at 150 CCW, 5 at 30 CCW, 6 at -150 CW.
  static RotorLayout hexa_x(T arm, const Rotor<T>& like = Rotor<T>{}) noexcept {
    const double deg[6] = {90, -90, -30, 150, 30, -150};
    const int s[6] = {-1, 1, -1, 1, 1, -1};
    return circle(6, arm, deg, s, like);
  }
  /// PX4 Octo X: 1 at 22.5 CW, 2 at -157.5 CW, 3 at 67.5 CCW, 4 at 157.5 CCW, 5 at -22.5 CCW,
  /// 6 at -112.5 CCW, 7 at -67.5 CW, 8 at 112.5 CW.
  static RotorLayout octo_x(T arm, const Rotor<T>& like = Rotor<T>{}) noexcept {
    const double deg[8] = {22.5, -157.5, 67.5, 157.5, -22.5, -112.5, -67.5, 112.5};
    const int s[8] = {-1, -1, 1, 1, 1, 1, -1, -1};
    return circle(8, arm, deg, s, like);
  }
  /// An airframe's CA_ROTOR0.._(n-1) parameters (n in [4, 8]; more are ignored, count stays n
  /// so that validation names it); k_f and motor_tau for every rotor.
  static RotorLayout from_px4(const Px4Rotor<T>* px4, int n, T k_f = T(1e-5), T motor_tau = T(0.02)) noexcept {
    RotorLayout l;
    l.count = n;
    for (int k = 0; k < n && k < kMaxRotors; ++k) l.rotors[k] = px4[k].to_rotor(k_f, motor_tau);
    return l;
  }
};

using Rotord = Rotor<double>;
using Rotorf = Rotor<float>;
using Px4Rotord = Px4Rotor<double>;
using Px4Rotorf = Px4Rotor<float>;
using RotorLayoutd = RotorLayout<double>;
using RotorLayoutf = RotorLayout<float>;

}  // namespace quavctl
