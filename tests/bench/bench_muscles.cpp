// The muscle step of the nms controller: all simulated muscles per 1 ms tick, scalar
// (nms::step, one muscle after the other) against MuscleBatch (all at once).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "model/nms/muscle.hpp"
#include "model/nms/muscle_batch.hpp"
#include "model/nms/muscle_table.hpp"

namespace nms = nw::model::nms;

namespace {
// Precomputed inputs for 1000 ticks (cycled), so that the timed loop holds only the muscle step.
struct Drive {
  static constexpr int kTicks = 1000;
  std::vector<nms::MuscleParams> params;
  std::vector<std::vector<double>> l, s;
  explicit Drive(int n) {
    const auto all = nms::coman_muscles();
    for (int i = 0; i < n; ++i) params.push_back(all[static_cast<std::size_t>(i) % all.size()].params);
    for (int k = 0; k < kTicks; ++k) {
      const double t = 1e-3 * k;
      std::vector<double> lk, sk;
      for (std::size_t i = 0; i < params.size(); ++i) {
        const auto& p = params[i];
        lk.push_back(p.l_opt + p.l_slack + 0.3 * p.l_opt * std::sin(6.0 * t + static_cast<double>(i)));
        sk.push_back(0.5 + 0.4 * std::sin(4.0 * t + static_cast<double>(i)));
      }
      l.push_back(lk);
      s.push_back(sk);
    }
  }
};
}  // namespace

static void BM_MusclesScalar(benchmark::State& st) {
  Drive d(static_cast<int>(st.range(0)));
  std::vector<nms::MuscleState> ms;
  for (const auto& p : d.params) ms.push_back(nms::initial_state(p));
  long k = 0;
  for (auto _ : st) {
    const auto& l = d.l[static_cast<std::size_t>(k)];
    const auto& s = d.s[static_cast<std::size_t>(k)];
    k = (k + 1) % Drive::kTicks;
    for (std::size_t i = 0; i < ms.size(); ++i) benchmark::DoNotOptimize(nms::step(d.params[i], ms[i], l[i], s[i], 1e-3));
  }
}
BENCHMARK(BM_MusclesScalar)->Arg(34)->Arg(48)->Unit(benchmark::kMicrosecond);

// Arguments: muscles, sub-steps (the slope over sub-steps is the cost of one sub-step), contraction
// scheme (0 = explicit Euler, the authors'; 1 = implicit Euler, a root per muscle and sub-step).
static void BM_MusclesBatch(benchmark::State& st) {
  Drive d(static_cast<int>(st.range(0)));
  nms::MuscleBatch b(d.params);
  nms::MuscleOptions o;
  o.substeps = static_cast<int>(st.range(1));
  o.contraction = st.range(2) == 1 ? nms::ContractionScheme::kImplicitEuler : nms::ContractionScheme::kExplicitEuler;
  long k = 0;
  for (auto _ : st) {
    b.step(d.l[static_cast<std::size_t>(k)], d.s[static_cast<std::size_t>(k)], 1e-3, o);
    k = (k + 1) % Drive::kTicks;
    benchmark::DoNotOptimize(b.force(0));
  }
}
BENCHMARK(BM_MusclesBatch)
    ->Args({34, 5, 0})
    ->Args({48, 5, 0})
    ->Args({34, 1, 0})
    ->Args({34, 10, 0})
    ->Args({34, 1, 1})
    ->Args({34, 2, 1})
    ->Args({34, 5, 1})
    ->Unit(benchmark::kMicrosecond);
