// One VB height-field fit of 130 points for m = 4..8: the exact eigenbasis fixed point with
// eigenvectors (FitEigenbasis), without them as model selection runs it (FitProjected), and
// the paper's dense iteration (FitDense, the test oracle); and the default diff method's fit of
// the same 130 points, with and without its detrending and trimming (DiffFit/options).
// Run: build/bench/bench_vb_fit
#include <benchmark/benchmark.h>

#include "dense_vb_fit.hpp"
#include "vbnoise/diff_fit.hpp"
#include "vbnoise/synthetic.hpp"
#include "vbnoise/vb_fit.hpp"

namespace {

const std::vector<Eigen::Vector3d>& sample() {
  static const std::vector<Eigen::Vector3d> points = vbnoise::wavy_surface_samples(130, 0.05, 1);
  return points;
}

void BM_FitEigenbasis(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const vbnoise::VbOptions options;
  const vbnoise::VbPriors priors = vbnoise::priors_for_radius(1.0, options);
  for (auto _ : state) {
    const auto equations = vbnoise::assemble_normal_equations(sample(), 1.0, m);
    benchmark::DoNotOptimize(vbnoise::fit_vb(equations, priors, options));
  }
}

// The path model selection takes: eigenvalues and U^T F z only, no eigenvectors.
void BM_FitProjected(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const vbnoise::VbOptions options;
  const vbnoise::VbPriors priors = vbnoise::priors_for_radius(1.0, options);
  for (auto _ : state) {
    const auto equations = vbnoise::assemble_normal_equations(sample(), 1.0, m);
    benchmark::DoNotOptimize(vbnoise::fit_vb(equations, priors, options, false));
  }
}

void BM_FitDense(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const vbnoise::VbOptions options;
  const vbnoise::VbPriors priors = vbnoise::priors_for_radius(1.0, options);
  for (auto _ : state) {
    benchmark::DoNotOptimize(vbnoise::oracle::fit_vb_dense(sample(), 1.0, m, priors, options));
  }
}

// range(0): detrend, range(1): trim (0 or 3).
void BM_DiffFit(benchmark::State& state) {
  vbnoise::DiffOptions options;
  options.detrend = state.range(0) != 0;
  options.trim = static_cast<double>(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(vbnoise::fit_differences(sample(), 1.0, options));
}

}  // namespace

BENCHMARK(BM_DiffFit)->Args({1, 3})->Args({0, 3})->Args({0, 0})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FitEigenbasis)->DenseRange(4, 8)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FitProjected)->DenseRange(4, 8)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FitDense)->DenseRange(4, 8)->Unit(benchmark::kMicrosecond);
