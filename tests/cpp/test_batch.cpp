// Tests of the batch simulator (sim/batch.hpp) and the row-by-row flight summary
// (sim/flight_summary.hpp): a batch on 2 threads is the sequential runs bit for bit,
// run_rows hands out exactly the rows run() records, and the summary equals the same
// reductions of the recording. Double and float (the summary is templated).
#include <quavctl/sim/batch.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "test_common.hpp"

namespace {

using namespace quavctl::sim;

template <class T>
std::vector<Simulator<T>> some_flights() {
  std::vector<Simulator<T>> sims(5);
  for (std::size_t i = 0; i < sims.size(); ++i) {
    SimConfig<T> c;
    c.dt = T(1e-3);
    c.duration = T(3 + i);  // different lengths: the pool hands out one at a time
    c.record_interval = T(2e-3);
    c.mass = i % 2 ? MassProfile<T>::case2() : MassProfile<T>::case1();
    c.measurement.pos_std = T(0.01) * T(i);
    c.measurement.seed = 7 + i;
    EXPECT_TRUE(sims[i].configure(c).ok());
  }
  return sims;
}

template <class T>
class Batch : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(Batch, Scalars);

TYPED_TEST(Batch, TwoThreadsGiveTheSequentialRunsBitForBit) {
  using T = TypeParam;
  const auto sims = some_flights<T>();
  const auto batch = run_batch(sims, 2);
  ASSERT_EQ(batch.size(), sims.size());
  for (std::size_t i = 0; i < sims.size(); ++i) {
    const SimResult<T> seq = sims[i].run();
    ASSERT_EQ(batch[i].data.size(), seq.data.size());
    for (std::size_t k = 0; k < seq.data.size(); ++k)
      ASSERT_TRUE(batch[i].data[k] == seq.data[k] || (std::isnan(seq.data[k]) && std::isnan(batch[i].data[k])));
    EXPECT_EQ(batch[i].flags_seen, seq.flags_seen);
    EXPECT_EQ(batch[i].fault_steps, seq.fault_steps);
  }
}

TYPED_TEST(Batch, SummaryIsTheReductionOfTheRecording) {
  using T = TypeParam;
  const auto sims = some_flights<T>();
  SummaryParams<T> p;
  p.settle_s = T(1);
  std::vector<SimResult<T>> meta;
  const auto sum = summarize_batch(sims, p, meta, 2);
  std::size_t nc = 0;
  const char* const* names = column_names(nc);
  auto col = [&](const char* n) {
    for (std::size_t j = 0; j < nc; ++j)
      if (std::string(names[j]) == n) return j;
    throw std::logic_error(n);
  };
  const std::size_t ct = col("t"), cx = col("x"), cxd = col("x_d"), cm = col("m"), cu = col("U1");
  for (std::size_t i = 0; i < sims.size(); ++i) {
    const SimResult<T> r = sims[i].run();
    const FlightSummary<T>& s = sum[i];
    EXPECT_TRUE(meta[i].data.empty());
    EXPECT_EQ(meta[i].flags_seen, r.flags_seen);
    ASSERT_EQ(std::size_t(s.rows), r.rows());
    T max_norm = -std::numeric_limits<T>::infinity(), max_u1 = max_norm;
    long late = 0;
    int steps = 0;
    for (std::size_t k = 0; k < r.rows(); ++k) {
      const T* row = &r.data[k * nc];
      const T ex = row[cx] - row[cxd], ey = row[cx + 1] - row[cxd + 1], ez = row[cx + 2] - row[cxd + 2];
      if (row[ct] >= p.settle_s - T(1e-9)) {
        ++late;
        max_norm = std::max(max_norm, std::sqrt(ex * ex + ey * ey + ez * ez));
      }
      max_u1 = std::max(max_u1, row[cu]);
      if (k > 0 && std::abs(row[cm] - r.data[(k - 1) * nc + cm]) > p.mass_step_min) ++steps;
    }
    EXPECT_EQ(s.rows_after_settle, late);
    EXPECT_EQ(s.max_err_norm_after_settle, max_norm);
    EXPECT_EQ(s.max_u1, max_u1);
    EXPECT_EQ(s.n_steps, steps);
    EXPECT_EQ(s.t_end, r.data[(r.rows() - 1) * nc + ct]);
    EXPECT_FALSE(s.nonfinite_u);
  }
  EXPECT_EQ(sum[1].n_steps, 0);  // case 2 drops at 10 s and 20 s: after these 4 s flights
}

TEST(Batch, WrapIsNumpysModMinusPi) {
  using R = SummaryReducer<double>;
  EXPECT_EQ(R::wrap(0.0), 0.0);
  EXPECT_NEAR(R::wrap(3.0 * M_PI / 2), -M_PI / 2, 1e-15);
  EXPECT_NEAR(R::wrap(-3.0 * M_PI / 2), M_PI / 2, 1e-15);
  EXPECT_EQ(R::wrap(-M_PI), -M_PI);  // numpy: mod(0, 2 pi) - pi
}

TEST(Batch, AnExceptionInOneItemIsRethrownAndStopsTheRest) {
  std::vector<int> done(100, 0);
  EXPECT_THROW(parallel_for(100, 2,
                            [&](std::size_t i) {
                              if (i == 3) throw std::runtime_error("x");
                              done[i] = 1;
                            }),
               std::runtime_error);
  int n = 0;
  for (int d : done) n += d;
  EXPECT_LT(n, 100);
  EXPECT_EQ(batch_threads(1, 8), 1u);
  EXPECT_EQ(batch_threads(10, 2), 2u);
}

}  // namespace
