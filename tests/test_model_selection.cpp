#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "vbnoise/model_selection.hpp"
#include "vbnoise/synthetic.hpp"

namespace vbnoise {
namespace {

constexpr int kSeeds = 20;

struct NoiseLevelSummary {
  double mean_sigma = 0.0;
  std::map<int, int> selected_m;  // m -> how many seeds selected it
};

NoiseLevelSummary summarise(double noise, SelectionRule rule) {
  FitOptions options;
  options.selection = rule;
  NoiseLevelSummary summary;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const HeightFieldFit fit =
        fit_height_field(wavy_surface_samples(130, noise, seed), 1.0, options);
    EXPECT_EQ(fit.status, FitStatus::ok);
    summary.mean_sigma += fit.sigma / kSeeds;
    ++summary.selected_m[fit.m];
  }
  return summary;
}

int most_frequent(const std::map<int, int>& counts) {
  int best = 0;
  int best_count = 0;
  for (const auto& [m, count] : counts) {
    if (count > best_count) {
      best = m;
      best_count = count;
    }
  }
  return best;
}

class WavySurface : public ::testing::TestWithParam<double> {};

TEST_P(WavySurface, MeanSigmaWithinFivePercentOfTruth) {
  const double noise = GetParam();
  const NoiseLevelSummary summary = summarise(noise, SelectionRule::first_increase);
  EXPECT_NEAR(summary.mean_sigma, noise, 0.05 * noise);
}

INSTANTIATE_TEST_SUITE_P(PaperNoiseLevels, WavySurface, ::testing::Values(0.01, 0.05, 0.2));

TEST(ModelSelection, PaperRuleSelectsSixAtLowNoise) {
  for (double noise : {0.01, 0.05}) {
    const NoiseLevelSummary summary = summarise(noise, SelectionRule::first_increase);
    EXPECT_EQ(most_frequent(summary.selected_m), 6) << "noise " << noise;
    EXPECT_GE(summary.selected_m.count(6) ? summary.selected_m.at(6) : 0, kSeeds * 3 / 4)
        << "noise " << noise;
  }
}

TEST(ModelSelection, TiltedPlaneSelectsFour) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 0.02);
  for (SelectionRule rule : {SelectionRule::first_increase, SelectionRule::exhaustive}) {
    for (int seed = 0; seed < 10; ++seed) {
      std::vector<Eigen::Vector3d> points;
      for (int i = 0; i < 130; ++i) {
        const double x = uniform(rng), y = uniform(rng);
        points.emplace_back(x, y, 0.4 * x - 0.25 * y + 0.1 + gauss(rng));
      }
      FitOptions options;
      options.selection = rule;
      const HeightFieldFit fit = fit_height_field(points, 1.0, options);
      EXPECT_EQ(fit.m, 4) << to_string(rule);
      EXPECT_NEAR(fit.sigma, 0.02, 0.006);
    }
  }
}

TEST(ModelSelection, ExhaustiveTriesEveryAdmissibleLattice) {
  FitOptions options;
  options.selection = SelectionRule::exhaustive;
  options.max_lattice = 8;
  const HeightFieldFit fit = fit_height_field(wavy_surface_samples(130, 0.05, 3), 1.0, options);
  ASSERT_EQ(fit.trials.size(), 5u);  // m = 4..8; 64 <= 0.5 * 130
  double lowest = fit.trials.front().c_kl;
  for (const LatticeTrial& trial : fit.trials) lowest = std::min(lowest, trial.c_kl);
  EXPECT_EQ(fit.c_kl, lowest);
}

TEST(ModelSelection, FirstIncreaseStopsAfterTheFirstRise) {
  const HeightFieldFit fit = fit_height_field(wavy_surface_samples(130, 0.05, 4), 1.0);
  ASSERT_GE(fit.trials.size(), 2u);
  for (std::size_t i = 1; i + 1 < fit.trials.size(); ++i) {
    EXPECT_LT(fit.trials[i].c_kl, fit.trials[i - 1].c_kl);
  }
  if (fit.trials.back().m < max_admissible_lattice(130, {})) {
    EXPECT_GT(fit.trials.back().c_kl, fit.trials[fit.trials.size() - 2].c_kl);
  }
  EXPECT_EQ(fit.m, fit.trials[fit.trials.size() - 2].m);
}

TEST(ModelSelection, CoefficientCountNeverExceedsTheFraction) {
  FitOptions options;
  options.selection = SelectionRule::exhaustive;
  const HeightFieldFit fit = fit_height_field(wavy_surface_samples(80, 0.05, 1), 1.0, options);
  for (const LatticeTrial& trial : fit.trials) {
    EXPECT_LE(trial.m * trial.m, options.max_coefficient_fraction * 80);
  }
  EXPECT_EQ(fit.trials.back().m, 6);  // 36 <= 40 < 49
}

TEST(ModelSelection, ScalingByAThousandScalesSigma) {
  for (int seed = 1; seed <= 5; ++seed) {
    auto points = wavy_surface_samples(130, 0.05, seed);
    const HeightFieldFit reference = fit_height_field(points, 1.0);
    for (Eigen::Vector3d& p : points) p *= 1000.0;
    const HeightFieldFit scaled = fit_height_field(points, 1000.0);
    EXPECT_EQ(scaled.m, reference.m);
    EXPECT_NEAR(scaled.sigma / (1000.0 * reference.sigma), 1.0, 1e-9);
  }
}

TEST(ModelSelection, QuarterTurnAboutZGivesTheSameSigma) {
  for (int seed = 1; seed <= 5; ++seed) {
    auto points = wavy_surface_samples(130, 0.05, seed);
    const HeightFieldFit reference = fit_height_field(points, 1.0);
    for (Eigen::Vector3d& p : points) p = Eigen::Vector3d(-p.y(), p.x(), p.z());
    const HeightFieldFit rotated = fit_height_field(points, 1.0);
    EXPECT_EQ(rotated.m, reference.m);
    EXPECT_NEAR(rotated.sigma / reference.sigma, 1.0, 1e-9);
  }
}

// --- Degenerate input: a status, never an exception or a silent NaN. ---

TEST(ModelSelectionDegenerate, FewerPointsThanCoefficients) {
  const HeightFieldFit fit = fit_height_field(wavy_surface_samples(20, 0.05, 1), 1.0);
  EXPECT_EQ(fit.status, FitStatus::too_few_points);
  EXPECT_TRUE(std::isnan(fit.sigma));
  EXPECT_EQ(fit.m, 0);
  EXPECT_TRUE(fit.trials.empty());
}

TEST(ModelSelectionDegenerate, NoPointsAtAll) {
  const HeightFieldFit fit = fit_height_field({}, 1.0);
  EXPECT_EQ(fit.status, FitStatus::too_few_points);
}

TEST(ModelSelectionDegenerate, CollinearFootprint) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 130; ++i) {
    const double t = -1.0 + 2.0 * i / 129.0;
    points.emplace_back(t, 0.5 * t, std::sin(3.0 * t));
  }
  const HeightFieldFit fit = fit_height_field(points, 1.0);
  EXPECT_EQ(fit.status, FitStatus::degenerate_footprint);
  EXPECT_TRUE(std::isnan(fit.sigma));
}

TEST(ModelSelectionDegenerate, AllPointsAtOneSpot) {
  const std::vector<Eigen::Vector3d> points(130, Eigen::Vector3d(0.2, 0.3, 0.4));
  EXPECT_EQ(fit_height_field(points, 1.0).status, FitStatus::degenerate_footprint);
}

TEST(ModelSelectionDegenerate, AllHeightsEqualGiveNearZeroSigma) {
  for (double height : {0.0, 0.7}) {
    auto points = wavy_surface_samples(130, 0.0, 9);
    for (Eigen::Vector3d& p : points) p.z() = height;
    const HeightFieldFit fit = fit_height_field(points, 1.0);
    EXPECT_EQ(fit.status, FitStatus::ok);
    EXPECT_EQ(fit.m, 4);
    ASSERT_TRUE(std::isfinite(fit.sigma));
    EXPECT_GT(fit.sigma, 0.0);   // the Gamma prior's floor, not an exact zero
    EXPECT_LT(fit.sigma, 1e-2);  // but far below any real noise on a unit domain
  }
}

TEST(ModelSelectionDegenerate, DuplicatedPointsAreFitted) {
  auto points = wavy_surface_samples(130, 0.05, 6);
  const auto copy = points;
  points.insert(points.end(), copy.begin(), copy.end());
  const HeightFieldFit fit = fit_height_field(points, 1.0);
  EXPECT_EQ(fit.status, FitStatus::ok);
  // Each residual now appears twice: the same noise, seen with twice the evidence.
  EXPECT_NEAR(fit.sigma, 0.05, 0.01);
}

TEST(ModelSelectionDegenerate, ZeroOrNonFiniteRadius) {
  const auto points = wavy_surface_samples(130, 0.05, 1);
  for (double r : {0.0, -1.0, std::nan(""), double(INFINITY)}) {
    const HeightFieldFit fit = fit_height_field(points, r);
    EXPECT_EQ(fit.status, FitStatus::invalid_radius) << r;
    EXPECT_TRUE(std::isnan(fit.sigma));
  }
}

TEST(ModelSelectionDegenerate, NonFiniteCoordinates) {
  for (double bad : {std::nan(""), double(INFINITY), -double(INFINITY)}) {
    for (int axis = 0; axis < 3; ++axis) {
      auto points = wavy_surface_samples(130, 0.05, 1);
      points[17][axis] = bad;
      EXPECT_EQ(fit_height_field(points, 1.0).status, FitStatus::non_finite_input);
    }
  }
}

TEST(ModelSelection, StatusAndRuleNames) {
  SelectionRule rule{};
  EXPECT_TRUE(parse_selection_rule("exhaustive", rule));
  EXPECT_EQ(rule, SelectionRule::exhaustive);
  EXPECT_TRUE(parse_selection_rule("first-increase", rule));
  EXPECT_EQ(rule, SelectionRule::first_increase);
  EXPECT_FALSE(parse_selection_rule("best", rule));
  EXPECT_EQ(to_string(FitStatus::degenerate_footprint), "degenerate_footprint");
}

}  // namespace
}  // namespace vbnoise
