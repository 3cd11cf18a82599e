// The hot loop is heap-free: every step() (and Plant::rk4_step), including fault steps,
// runs without a single call to operator new / new[] (all overloads replaced below by
// counting versions) and without an Eigen heap allocation (EIGEN_RUNTIME_NO_MALLOC with
// set_is_malloc_allowed(false); Eigen allocates with std::malloc, not operator new, so
// its own check is needed too). Float and double.

// Eigen's malloc check is an eigen_assert, compiled out under NDEBUG: route it (and every
// other eigen_assert) to a counter so the check is active in Release builds and reports
// through the test instead of aborting.
#include <atomic>
#include <cstdio>
namespace quavctl_test {
inline std::atomic<long> eigen_assert_failures{0};
inline void eigen_assert_failed(const char* what, const char* file, int line) {
  eigen_assert_failures.fetch_add(1, std::memory_order_relaxed);
  std::fprintf(stderr, "eigen_assert failed: %s (%s:%d)\n", what, file, line);
}
}  // namespace quavctl_test
#define eigen_assert(x)                                                              \
  do {                                                                               \
    if (!static_cast<bool>(x)) ::quavctl_test::eigen_assert_failed(#x, __FILE__, __LINE__); \
  } while (false)

#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "EIGEN_RUNTIME_NO_MALLOC must be defined for this test (see tests/cpp/CMakeLists.txt)"
#endif

#include <quavctl/quavctl.hpp>
#include <quavctl/sim/attitude_axis_run.hpp>

#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include "case1_reference.hpp"
#include "test_common.hpp"

// ---------------------------------------------------------------- counting operator new/delete

namespace {
std::atomic<long> g_news{0};
std::atomic<long> g_deletes{0};

void* counted_alloc(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* counted_aligned_alloc(std::size_t n, std::align_val_t al) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  std::size_t a = static_cast<std::size_t>(al);
  if (a < sizeof(void*)) a = sizeof(void*);
  void* p = nullptr;
  if (posix_memalign(&p, a, n ? n : 1) != 0) return nullptr;
  return p;
}
// The replaced operator new (below) allocates with malloc, so free is its matching
// deallocation; GCC 12, seeing both inlined into a new/delete pair of the test, reports a
// mismatch (-Wmismatched-new-delete, a false positive here).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void counted_free(void* p) noexcept {
  if (!p) return;
  g_deletes.fetch_add(1, std::memory_order_relaxed);
  std::free(p);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
}  // namespace

void* operator new(std::size_t n) {
  void* p = counted_alloc(n);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) {
  void* p = counted_alloc(n);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted_alloc(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted_alloc(n); }
void* operator new(std::size_t n, std::align_val_t al) {
  void* p = counted_aligned_alloc(n, al);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n, std::align_val_t al) {
  void* p = counted_aligned_alloc(n, al);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new(std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  return counted_aligned_alloc(n, al);
}
void* operator new[](std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  return counted_aligned_alloc(n, al);
}
void operator delete(void* p) noexcept { counted_free(p); }
void operator delete[](void* p) noexcept { counted_free(p); }
void operator delete(void* p, std::size_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { counted_free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { counted_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counted_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { counted_free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_free(p); }

// ---------------------------------------------------------------- guard

namespace {

/// Counts heap activity between construction and stop(); Eigen's heap forbidden meanwhile.
class NoHeapScope {
 public:
  NoHeapScope()
      : news0_(g_news.load()), deletes0_(g_deletes.load()), eigen0_(quavctl_test::eigen_assert_failures.load()) {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~NoHeapScope() { Eigen::internal::set_is_malloc_allowed(true); }
  void stop() {
    Eigen::internal::set_is_malloc_allowed(true);
    news_ = g_news.load() - news0_;
    deletes_ = g_deletes.load() - deletes0_;
    eigen_ = quavctl_test::eigen_assert_failures.load() - eigen0_;
  }
  long news() const { return news_; }
  long deletes() const { return deletes_; }
  long eigen() const { return eigen_; }

 private:
  long news0_, deletes0_, eigen0_;
  long news_ = -1, deletes_ = -1, eigen_ = -1;
};

}  // namespace

// The counters themselves must see allocations, or the tests below would prove nothing.
TEST(NoAllocHarness, CountsOperatorNewAndEigenMalloc) {
  NoHeapScope scope;
  {
    std::vector<int>* v = new std::vector<int>(100, 1);
    volatile int sink = (*v)[50];
    (void)sink;
    delete v;
  }
  {
    Eigen::MatrixXd m(8, 8);  // dynamic Eigen storage: std::malloc through Eigen's check
    m.setOnes();
    volatile double sink = m(3, 3);
    (void)sink;
  }
  scope.stop();
  EXPECT_GE(scope.news(), 2);
  EXPECT_EQ(scope.news(), scope.deletes());
  EXPECT_GE(scope.eigen(), 1) << "EIGEN_RUNTIME_NO_MALLOC check is not active";
}

using namespace quavctl;

template <class T>
class NoAllocTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(NoAllocTest);

TYPED_TEST(NoAllocTest, EveryStepIsHeapFree) {
  using T = TypeParam;
  using State = typename Plant<T>::State;
  using Input = typename Plant<T>::Input;
  using Dist = typename Plant<T>::Disturbance;
  const T nanv = quavctl_test::nan<T>();

  // construction and set_params happen before the scope (they do not allocate either,
  // checked in ParamsAndValidationAreHeapFree)
  Plant<T> plant;
  TrackingDifferentiator<T> td;
  PositionAsmc<T> asmc;
  AttitudeArsmc<T> arsmc;
  AttitudeSmc<T> smc;
  AttitudeBsmc<T> bsmc;
  CascadeController<T> cascade, cascade_smc, cascade_td;
  ArsmcCascadeController<T> cascade_lean;  // the flight build, stepped lean with the mixer
  ASSERT_TRUE(td.set_params(TdParams<T>{}).ok());
  ASSERT_TRUE(asmc.set_params(AsmcParams<T>{}).ok());
  ASSERT_TRUE(arsmc.set_params(ArsmcParams<T>{}).ok());
  ASSERT_TRUE(smc.set_params(SmcParams<T>{}).ok());
  ASSERT_TRUE(bsmc.set_params(BsmcParams<T>{}).ok());
  ASSERT_TRUE(cascade.set_params(CascadeParams<T>{}).ok());
  CascadeParams<T> ps;
  ps.attitude_law = AttitudeLaw::kSmc;
  ASSERT_TRUE(cascade_smc.set_params(ps).ok());
  CascadeParams<T> pt;
  pt.attitude_law = AttitudeLaw::kBsmc;
  pt.td_on_position = pt.td_on_yaw = true;
  ASSERT_TRUE(cascade_td.set_params(pt).ok());
  CascadeParams<T> pl;
  pl.actuator.enabled = pl.mixer.enabled = true;
  ASSERT_TRUE(cascade_lean.set_params(pl).ok());

  State x = State::Zero();
  x[idx::z] = T(0.5);
  const T dt = T(1e-3);
  double checksum = 0;
  std::uint32_t fault_flags = 0;
  NoHeapScope scope;
  for (int k = 0; k < 3000; ++k) {
    const T t = T(k) * dt;
    Reference<T> ref = quavctl_test::case1_reference(t, T(0.5));
    const bool fault_step = (k % 97) == 13;
    State xs = x;
    T dts = dt;
    if (fault_step) {
      switch ((k / 97) % 3) {
        case 0: xs[idx::theta] = nanv; break;
        case 1: ref.p[1] = nanv; break;
        default: dts = nanv; break;
      }
    }
    PositionReference<T> pr;
    pr.p = ref.p;
    pr.v = ref.v;
    pr.a = ref.a;
    AttitudeReference<T> ar;
    ar.angle << T(0.01) * std::sin(t), T(-0.01), ref.psi;

    const auto& tdx = td.step(ref.p[2], dt);
    const auto a = asmc.step(xs, pr, dts);
    const auto da = desired_attitude(a.force[0], a.force[1], a.force[2], xs[idx::psi], xs[idx::theta], T(0.1));
    const auto o1 = arsmc.step(xs, ar, dts);
    const auto o2 = smc.step(xs, ar, dts);
    const auto o3 = bsmc.step(xs, ar, dts);
    const auto c1 = cascade.step(xs, ref, dts);
    const auto c2 = cascade_smc.step(xs, ref, dts);
    const auto c3 = cascade_td.step(xs, ref, dts);
    const auto& c4 = cascade_lean.step_lean(xs, ref, dts);
    fault_flags |= c1.flags & flag::kFaultMask;
    // the plant, both RK4 overloads
    x = plant.rk4_step(x, c1.u, T(2), Dist::Zero(), dt);
    const State y = plant.rk4_step(x, Input(T(19.6), T(0), T(0), T(0)), t, dt, [](T tt, T& m, Dist& d) {
      m = T(2) - T(0.01) * tt;
      d.setConstant(T(0.01));
    });
    checksum += double(tdx[0] + a.force.sum() + da.u1 + o1.torque.sum() + o2.torque.sum() + o3.torque.sum() +
                       c2.u.sum() + c3.u.sum() + c4.u.sum() + y[0]);
  }
  // reset and re-initialisation paths too
  cascade.reset();
  arsmc.reset();
  asmc.reset();
  td.reset();
  checksum += double(cascade.step(x, Reference<T>{}, dt).u[0]);
  scope.stop();

  EXPECT_EQ(scope.news(), 0) << "operator new called in the hot loop";
  EXPECT_EQ(scope.deletes(), 0);
  EXPECT_EQ(scope.eigen(), 0) << "Eigen heap allocation in the hot loop";
  // the loop really ran, flew and hit its fault paths
  EXPECT_TRUE(std::isfinite(checksum));
  EXPECT_TRUE(x.allFinite());
  EXPECT_TRUE(fault_flags & flag::kNonFiniteState);
  EXPECT_TRUE(fault_flags & flag::kNonFiniteReference);
  EXPECT_TRUE(fault_flags & flag::kBadDt);
}

TYPED_TEST(NoAllocTest, ParamsAndValidationAreHeapFree) {
  using T = TypeParam;
  NoHeapScope scope;
  CascadeController<T> c;
  CascadeParams<T> p;
  ValidationReport ok = c.set_params(p);
  p.arsmc.axis[0].alpha = T(2.5);
  p.model.mass = T(-1);
  ValidationReport bad = c.set_params(p);
  Plant<T> plant;
  ValidationReport vr = plant.set_params(VehicleParams<T>{});
  scope.stop();
  EXPECT_EQ(scope.news(), 0);
  EXPECT_EQ(scope.eigen(), 0);
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(bad.size(), 2u);
  EXPECT_TRUE(vr.ok());
}

// The verification loop of the bounds checks (sim/attitude_axis_run.hpp) writes into the
// caller's buffers and allocates nothing itself, including its fault and bad-spec returns.
TYPED_TEST(NoAllocTest, AxisRunIsHeapFree) {
  using T = TypeParam;
  const long n = 2000;
  const std::size_t un = std::size_t(n);
  std::vector<T> dist(un, T(0.3)), s(un), e(un), b(3 * un);
  dist[1500] = std::numeric_limits<T>::max();  // overflows the state: step 1501 faults
  AttitudeArsmc<T> ctl;
  ASSERT_TRUE(ctl.set_params(ArsmcParams<T>{}).ok());
  const Plant<T> plant;
  sim::AxisRunSpec<T> spec;
  spec.target = T(0.2);
  spec.steps = n;
  spec.disturbance = dist.data();
  spec.n_disturbance = n;
  sim::AxisRunBuffers<T> buf;
  buf.s = s.data();
  buf.e = e.data();
  buf.b_hat = b.data();
  NoHeapScope scope;
  const sim::AxisRunResult<T> res = sim::run_attitude_axis(ctl, plant, spec, buf);
  spec.dt = T(-1);
  const sim::AxisRunResult<T> bad = sim::run_attitude_axis(ctl, plant, spec, buf);
  scope.stop();
  EXPECT_EQ(scope.news(), 0);
  EXPECT_EQ(scope.deletes(), 0);
  EXPECT_EQ(scope.eigen(), 0);
  EXPECT_EQ(res.status, sim::AxisRunStatus::kFault);
  EXPECT_EQ(res.fault_step, 1501);
  EXPECT_EQ(bad.status, sim::AxisRunStatus::kBadSpec);
  EXPECT_GT(b[3 * 1500], T(0));  // b0_hat grew: the loop ran
}
