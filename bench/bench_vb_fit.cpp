// One VB height-field fit of 130 points for m = 4..8: the exact eigenbasis fixed point with
// eigenvectors (FitEigenbasis), without them as model selection runs it (FitProjected), and
// the paper's dense iteration (FitDense, the test oracle). Run: build/bench/bench_vb_fit
#include <benchmark/benchmark.h>

#include "dense_vb_fit.hpp"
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

}  // namespace

BENCHMARK(BM_FitEigenbasis)->DenseRange(4, 8)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FitProjected)->DenseRange(4, 8)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FitDense)->DenseRange(4, 8)->Unit(benchmark::kMicrosecond);
