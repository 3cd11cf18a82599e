// The fault path under -ffast-math: built by scripts/check_fast_math.sh with g++ and
// clang++ at -O2 -ffast-math (ctest: fast_math_faults). Under -ffinite-math-only a
// compiler may fold std::isfinite(x) to true; quavctl tests finiteness on the bit
// pattern (math.hpp), so every non-finite input must still give fault() and a finite,
// safe U, and leave the controller's states as they were. No gtest: the checks below
// use the bit-pattern test too (a std::isnan in this file could be folded away).
#include <quavctl/quavctl.hpp>

#include <cstdio>
#include <cstring>
#include <limits>

namespace {

int failures = 0;

void check(bool ok, const char* what, const char* scalar) {
  if (!ok) {
    std::printf("FAIL [%s] %s\n", scalar, what);
    ++failures;
  }
}

template <class T>
bool bits_finite(const Eigen::Matrix<T, 4, 1>& u) {
  return quavctl::all_finite(u);
}

template <class T>
bool same_bits(const Eigen::Matrix<T, 4, 1>& a, const Eigen::Matrix<T, 4, 1>& b) {
  return std::memcmp(a.data(), b.data(), sizeof(T) * 4) == 0;
}

template <class T>
void run(const char* name) {
  using namespace quavctl;
  using State = typename CascadeController<T>::State;
  // volatile: the compiler must not see the non-finite values as constants
  volatile T vnan = std::numeric_limits<T>::quiet_NaN();
  volatile T vinf = std::numeric_limits<T>::infinity();
  const T nan = vnan, inf = vinf;
  CascadeParams<T> p;
  p.actuator.enabled = true;
  p.mixer.enabled = true;
  CascadeController<T> ctl, twin;
  ctl.set_params(p);
  twin.set_params(p);
  State x = State::Zero();
  x[idx::z] = T(0.5);
  Reference<T> ref;
  ref.p << T(0.2), T(0), T(0.5);
  ref.psi = T(0.5);
  const T dt = T(1e-3);
  for (int k = 0; k < 50; ++k) {  // the same history in both
    ctl.step(x, ref, dt);
    twin.step(x, ref, dt);
  }
  struct Case {
    const char* what;
    int field;  // state index, -1: reference, -2: dt
    T value;
  };
  const Case cases[] = {{"NaN position", idx::x, nan},  {"inf body rate", idx::r, inf},
                        {"-inf roll rate", idx::p, -inf}, {"NaN yaw", idx::psi, nan},
                        {"NaN reference", -1, nan},       {"inf reference", -1, inf},
                        {"NaN dt", -2, nan},              {"inf dt", -2, inf},
                        {"zero dt", -2, T(0)},            {"negative dt", -2, T(-1e-3)},
                        {"dt above dt_max", -2, T(1)},    {"overflowing rate", idx::q, std::numeric_limits<T>::max()}};
  for (const Case& c : cases) {
    State xb = x;
    Reference<T> rb = ref;
    T db = dt;
    if (c.field >= 0) xb[c.field] = c.value;
    else if (c.field == -1) rb.p[1] = c.value;
    else db = c.value;
    const CascadeOutput<T> out = ctl.step(xb, rb, db);
    check(out.fault(), c.what, name);
    check(bits_finite<T>(out.u), c.what, name);
    check(out.u[1] == T(0) && out.u[2] == T(0) && out.u[3] == T(0), c.what, name);
  }
  // the faults left every state as it was: the next normal step equals the twin's
  const CascadeOutput<T> a = ctl.step(x, ref, dt);
  const CascadeOutput<T> b = twin.step(x, ref, dt);
  check(!a.fault() && same_bits<T>(a.u, b.u), "states unchanged by the faults", name);
  check(!is_finite(nan) && !is_finite(inf) && !is_finite(-inf) && is_finite(T(1)), "is_finite", name);
}

}  // namespace

int main() {
#ifdef __FAST_MATH__
  std::printf("built with __FAST_MATH__\n");
#endif
  run<float>("float");
  run<double>("double");
  std::printf("%s: %d failure(s)\n", failures ? "FAILED" : "passed", failures);
  return failures ? 1 : 0;
}
