// The summary's arithmetic: exact sums, exact order statistics over parts, and figures that
// have the same bits however the points and fits were split between parts (threads here stand
// for MPI ranks: each calls the collective sums at the same points).
#include <gtest/gtest.h>

#include <algorithm>
#include <barrier>
#include <bit>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include "vbnoise/exact_sum.hpp"
#include "vbnoise/order_statistics.hpp"
#include "vbnoise/summary.hpp"

namespace vbnoise {
namespace {

double exact_sum(const std::vector<double>& terms) {
  ExactSum sum;
  for (double t : terms) sum.add(t);
  return sum.value();
}

TEST(ExactSum, KnownAnswers) {
  EXPECT_EQ(exact_sum({}), 0.0);
  EXPECT_EQ(exact_sum({1e16, 1.0, -1e16}), 1.0);         // a plain loop gives 0
  EXPECT_EQ(exact_sum({1.0, 1e100, 1.0, -1e100}), 2.0);  // a plain loop gives 0
  EXPECT_EQ(exact_sum({-3.5, 1.25}), -2.25);
  // Ties go to even; anything below the tie breaks it.
  const double two53 = 9007199254740992.0;
  EXPECT_EQ(exact_sum({two53, 1.0}), two53);
  EXPECT_EQ(exact_sum({two53, 1.0, 0x1p-60}), two53 + 2.0);
  EXPECT_EQ(exact_sum({two53, 3.0}), two53 + 4.0);
  // Both ends of the range.
  const double least = std::numeric_limits<double>::denorm_min();
  EXPECT_EQ(exact_sum({least, least, least}), 3 * least);
  const double most = std::numeric_limits<double>::max();
  EXPECT_EQ(exact_sum({most, most, -most}), most);
  EXPECT_EQ(exact_sum({most, most}), std::numeric_limits<double>::infinity());
  EXPECT_EQ(exact_sum({-most, -most}), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(exact_sum({most, least, -most}), least);
  // Infinite and NaN terms give what IEEE addition gives, however many finite terms there are.
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(exact_sum({1.0, inf, -most}), inf);
  EXPECT_EQ(exact_sum({-inf, 2.0}), -inf);
  EXPECT_TRUE(std::isnan(exact_sum({inf, -inf})));
  EXPECT_TRUE(std::isnan(exact_sum({1.0, std::numeric_limits<double>::quiet_NaN()})));
  ExactSum a, b;
  a.add(inf);
  b.add(-inf);
  a.add(b);
  EXPECT_TRUE(std::isnan(a.value()));
}

TEST(ExactSum, EqualsIntegerArithmeticOnDyadicTerms) {
  // Terms that are multiples of 2^-30 below 2^32 in magnitude: their exact sum fits an int128,
  // so the correctly rounded double is known.
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<std::int64_t> units(-(std::int64_t{1} << 62),
                                                    std::int64_t{1} << 62);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> terms;
    __int128 total = 0;
    for (int i = 0; i < 1000; ++i) {
      const std::int64_t u = units(rng) >> (rng() % 40);
      const std::int64_t representable = u >> 11 << 11;  // 51 significant bits at most
      terms.push_back(std::ldexp(static_cast<double>(representable), -30));
      total += representable;
    }
    const auto magnitude = static_cast<unsigned __int128>(total < 0 ? -total : total);
    const double expected = std::ldexp(static_cast<double>(magnitude), -30);  // rounds once
    EXPECT_EQ(exact_sum(terms), total < 0 ? -expected : expected) << trial;
  }
}

TEST(ExactSum, AnyOrderAndAnySplitGiveTheSameBits) {
  std::mt19937_64 rng(2);
  std::lognormal_distribution<double> spread(0.0, 8.0);
  std::vector<double> terms;
  for (int i = 0; i < 20000; ++i) terms.push_back((rng() % 3 == 0 ? -1 : 1) * spread(rng));
  const double reference = exact_sum(terms);
  double naive = 0.0;
  for (double t : terms) naive += t;
  std::shuffle(terms.begin(), terms.end(), rng);
  double shuffled_naive = 0.0;
  for (double t : terms) shuffled_naive += t;
  EXPECT_NE(naive, shuffled_naive) << "the terms should be hard for a plain loop";
  EXPECT_EQ(std::bit_cast<std::uint64_t>(exact_sum(terms)),
            std::bit_cast<std::uint64_t>(reference));
  // Three parts, added as sums and as limbs summed element-wise (as an MPI all-reduce does).
  ExactSum parts[3];
  for (std::size_t i = 0; i < terms.size(); ++i) parts[i % 3].add(terms[i]);
  ExactSum joined = parts[2];
  joined.add(parts[0]);
  joined.add(parts[1]);
  EXPECT_EQ(joined.value(), reference);
  ExactSum::Words words = parts[0].words();
  for (int p = 1; p < 3; ++p) {
    const ExactSum::Words more = parts[p].words();
    for (int i = 0; i < ExactSum::kWords; ++i) words[i] += more[i];
  }
  EXPECT_EQ(ExactSum::from_words(words).value(), reference);
}

/// `parts` threads that meet at every collective sum and union, as MPI ranks do.
class ThreadParts {
 public:
  explicit ThreadParts(int parts) : sync_(parts) {}
  void sum(std::vector<std::int64_t>& values) {
    {
      std::lock_guard lock(mutex_);
      if (sum_.empty()) sum_.assign(values.size(), 0);
      EXPECT_EQ(values.size(), sum_.size()) << "the parts' collective sums do not match";
      for (std::size_t i = 0; i < values.size() && i < sum_.size(); ++i) sum_[i] += values[i];
    }
    sync_.arrive_and_wait();
    values = sum_;
    sync_.arrive_and_wait();
    if (std::lock_guard lock(mutex_); !sum_.empty()) sum_.clear();
    sync_.arrive_and_wait();
  }
  void unite(std::vector<long>& values) {
    {
      std::lock_guard lock(mutex_);
      union_.insert(values.begin(), values.end());
    }
    sync_.arrive_and_wait();
    values.assign(union_.begin(), union_.end());
    sync_.arrive_and_wait();
    if (std::lock_guard lock(mutex_); !union_.empty()) union_.clear();
    sync_.arrive_and_wait();
  }

 private:
  std::barrier<> sync_;
  std::mutex mutex_;
  std::vector<std::int64_t> sum_;
  std::set<long> union_;
};

/// Runs `work(part)` on `parts` threads at once.
template <class Work>
void on_parts(int parts, Work work) {
  std::vector<std::thread> threads;
  for (int p = 0; p < parts; ++p) threads.emplace_back(work, p);
  for (std::thread& t : threads) t.join();
}

/// numpy's linear quantile of the finite values, by sorting them.
double sorted_quantile(std::vector<double> values, double q) {
  std::erase_if(values, [](double v) { return !std::isfinite(v); });
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double at = q * static_cast<double>(values.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(at));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (at - static_cast<double>(below)) * (values[above] - values[below]);
}

TEST(OrderStatistics, EqualSortingWhateverTheParts) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(0.0, 1.0);
  constexpr std::size_t kGroups = 4;
  std::vector<double> values;
  std::vector<std::uint32_t> groups;
  for (int i = 0; i < 5000; ++i) {
    const auto g = static_cast<std::uint32_t>(rng() % kGroups);
    double v = g == 3 ? std::round(gauss(rng)) : gauss(rng) * std::pow(10.0, double(g));
    if (i % 97 == 0) v = std::numeric_limits<double>::quiet_NaN();  // skipped
    if (i % 89 == 0) v = -0.0;                                      // read as +0
    values.push_back(v);
    groups.push_back(g);
  }
  std::vector<std::vector<double>> of_group(kGroups);
  for (std::size_t i = 0; i < values.size(); ++i) of_group[groups[i]].push_back(values[i]);
  std::vector<OrderTarget> targets;
  std::vector<double> expected;
  for (std::uint32_t g = 0; g < kGroups; ++g) {
    std::vector<double> sorted = of_group[g];
    std::erase_if(sorted, [](double v) { return std::isnan(v); });
    std::sort(sorted.begin(), sorted.end());
    for (std::uint64_t rank : {std::uint64_t{0}, std::uint64_t{sorted.size() / 2},
                               std::uint64_t{sorted.size() - 1}, std::uint64_t{sorted.size()}}) {
      targets.push_back({g, rank});
      expected.push_back(rank < sorted.size() ? sorted[rank]
                                              : std::numeric_limits<double>::quiet_NaN());
    }
  }
  for (int parts : {1, 3}) {
    ThreadParts meet(parts);
    std::vector<std::vector<double>> found(parts);
    on_parts(parts, [&](int part) {
      const GroupedValues mine = [&](const GroupedChunk& chunk) {
        // Every part's values in two chunks: the interleaved share of the part.
        std::vector<double> v;
        std::vector<std::uint32_t> g;
        for (std::size_t i = part; i < values.size(); i += parts) {
          v.push_back(values[i]);
          g.push_back(groups[i]);
        }
        const std::size_t half = v.size() / 2;
        chunk(std::span(v).first(half), std::span(g).first(half));
        chunk(std::span(v).subspan(half), std::span(g).subspan(half));
      };
      found[part] = order_statistics(mine, kGroups, targets,
                                     [&](std::vector<std::int64_t>& c) { meet.sum(c); });
    });
    for (int part = 0; part < parts; ++part) {
      ASSERT_EQ(found[part].size(), expected.size());
      for (std::size_t t = 0; t < expected.size(); ++t) {
        if (std::isnan(expected[t])) {
          EXPECT_TRUE(std::isnan(found[part][t])) << t;
        } else {
          EXPECT_EQ(std::bit_cast<std::uint64_t>(found[part][t]),
                    std::bit_cast<std::uint64_t>(expected[t] == 0.0 ? 0.0 : expected[t]))
              << "parts " << parts << ", target " << t;
        }
      }
    }
  }
}

/// A run's worth of summary inputs: sigma with some NaN, two flight lines and a third with no
/// estimate, fits of every status.
struct SummaryInputs {
  std::vector<double> sigma, source;
  std::vector<FitRecord> fits;
};
SummaryInputs summary_inputs() {
  std::mt19937_64 rng(4);
  std::lognormal_distribution<double> spread(-5.0, 0.4);
  SummaryInputs in;
  for (int i = 0; i < 30000; ++i) {
    const int line = i % 7 == 0 ? 9 : (i % 3 == 0 ? 2 : 1);
    in.source.push_back(line);
    in.sigma.push_back(line == 9 || i % 50 == 0 ? std::numeric_limits<double>::quiet_NaN()
                                                : spread(rng) * (line == 2 ? 3.0 : 1.0));
  }
  for (int f = 0; f < 3000; ++f) {
    FitRecord fit;
    fit.sigma = spread(rng);
    fit.radius = fit.sigma * (f % 5 == 0 ? 3.0 : 4.0);  // every fifth with large noise; the
                                                        // others exactly at the limit, 0.25 r
    fit.m = 4 + f % 3;
    fit.status = f % 11 == 0 ? FitStatus::not_converged : FitStatus::ok;
    if (fit.status != FitStatus::ok) fit.sigma = std::numeric_limits<double>::quiet_NaN();
    in.fits.push_back(fit);
  }
  return in;
}

void expect_same_bits(const SummaryFigures& a, const SummaryFigures& b) {
  auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  EXPECT_EQ(a.fits, b.fits);
  EXPECT_EQ(a.ok_fits, b.ok_fits);
  EXPECT_EQ(bits(a.per_point.mean), bits(b.per_point.mean));
  EXPECT_EQ(bits(a.per_point.variance), bits(b.per_point.variance));
  EXPECT_EQ(a.per_point.count, b.per_point.count);
  EXPECT_EQ(bits(a.per_fit.mean), bits(b.per_fit.mean));
  EXPECT_EQ(bits(a.per_fit.variance), bits(b.per_fit.variance));
  EXPECT_EQ(a.status_counts, b.status_counts);
  EXPECT_EQ(a.lattice_counts, b.lattice_counts);
  EXPECT_EQ(a.large_noise_fits, b.large_noise_fits);
  ASSERT_EQ(a.sources.size(), b.sources.size());
  for (std::size_t s = 0; s < a.sources.size(); ++s) {
    EXPECT_EQ(a.sources[s].id, b.sources[s].id);
    EXPECT_EQ(a.sources[s].points, b.sources[s].points);
    EXPECT_EQ(a.sources[s].count, b.sources[s].count);
    EXPECT_EQ(bits(a.sources[s].mean), bits(b.sources[s].mean)) << a.sources[s].id;
    EXPECT_EQ(bits(a.sources[s].median), bits(b.sources[s].median)) << a.sources[s].id;
    EXPECT_EQ(bits(a.sources[s].p95), bits(b.sources[s].p95)) << a.sources[s].id;
  }
}

/// An in-memory run's estimate holding `in`'s sigma and fits, with d = 0.01.
NoiseEstimate estimate_of(const SummaryInputs& in) {
  NoiseEstimate e;
  e.sigma = in.sigma;
  e.fits = in.fits;
  e.mean_spacing = 0.01;
  return e;
}

TEST(SummaryFigures, InMemoryFiguresAreTheSortedAndSummedValues) {
  const SummaryInputs in = summary_inputs();
  const NoiseEstimate e = estimate_of(in);
  const SummaryFigures f = summary_figures(e, in.source);
  double mean = 0.0, count = 0.0;
  for (double v : in.sigma) {
    if (std::isfinite(v)) mean += v / 0.01, ++count;
  }
  mean /= count;
  EXPECT_EQ(f.per_point.count, std::size_t(count));
  EXPECT_NEAR(f.per_point.mean, mean, 1e-13 * mean);
  EXPECT_EQ(f.fits, 3000u);
  EXPECT_EQ(f.ok_fits, 3000u - 273u);
  EXPECT_EQ(f.status_counts.at("not_converged"), 273u);
  EXPECT_EQ(f.lattice_counts.size(), 3u);
  // Every fifth fit but the not-converged ones (every 55th): 600 - 55. A fit exactly at
  // 0.25 r is not above it.
  EXPECT_EQ(f.large_noise_fits, 545u);
  ASSERT_EQ(f.sources.size(), 3u);
  for (const SourceSigma& s : f.sources) {
    std::vector<double> mine;
    for (std::size_t i = 0; i < in.sigma.size(); ++i) {
      if (in.source[i] == double(s.id)) mine.push_back(in.sigma[i]);
    }
    EXPECT_EQ(s.points, mine.size());
    double total = 0.0;
    std::size_t finite = 0;
    for (double v : mine) {
      if (std::isfinite(v)) total += v, ++finite;
    }
    if (finite > 0) {
      EXPECT_NEAR(s.mean, total / double(finite), 1e-13 * s.mean) << s.id;
    }
    EXPECT_EQ(std::bit_cast<std::uint64_t>(s.median),
              std::bit_cast<std::uint64_t>(sorted_quantile(mine, 0.5)))
        << s.id;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(s.p95),
              std::bit_cast<std::uint64_t>(sorted_quantile(mine, 0.95)))
        << s.id;
  }
  EXPECT_EQ(f.sources[2].id, 9);
  EXPECT_EQ(f.sources[2].count, 0u);
  EXPECT_TRUE(std::isnan(f.sources[2].mean) && std::isnan(f.sources[2].median));
  EXPECT_TRUE(f.by_source);
  // IDs given but none usable: a run with sources, none listed.
  const std::vector<double> unusable(in.sigma.size(), std::numeric_limits<double>::quiet_NaN());
  const SummaryFigures none = summary_figures(e, unusable);
  EXPECT_TRUE(none.by_source);
  EXPECT_TRUE(none.sources.empty());
  EXPECT_EQ(none.per_point.mean, f.per_point.mean);
  EXPECT_FALSE(summary_figures(e, {}).by_source);
}

TEST(SummaryText, WarnsWhenATenthOfTheFitsHaveNoiseLargeAgainstTheirRadius) {
  const SummaryInputs in = summary_inputs();
  NoiseEstimate e = estimate_of(in);
  SummaryContext context;
  context.method = "diff";
  // 545 of the 2727 ok fits (20.0%) are above 0.25 r.
  std::string text = summary_text(e, context);
  EXPECT_NE(text.find("warning:            sigma is above 0.25 r in 20.0% of the ok fits "
                      "(545 of 2727)"),
            std::string::npos)
      << text;
  const auto json = summary_json(e, context);
  EXPECT_NE(json.find("\"fits_with_large_noise\": {\n    \"sigma_over_r_above\": 0.25,\n"
                      "    \"count\": 545\n  }"),
            std::string::npos)
      << json;
  // 273 of 2727 (just over a tenth): warned of.
  for (std::size_t f = 0; f < e.fits.size(); f += 10) e.fits[f].radius = 4.0 * e.fits[f].sigma;
  text = summary_text(e, context);
  EXPECT_NE(text.find("sigma is above 0.25 r in 10.0% of the ok fits (273 of 2727)"),
            std::string::npos)
      << text;
  // 272 (just under): counted, not warned of.
  e.fits[5].radius = 4.0 * e.fits[5].sigma;
  EXPECT_EQ(summary_figures(e, {}).large_noise_fits, 272u);
  text = summary_text(e, context);
  EXPECT_EQ(text.find("0.25 r"), std::string::npos) << text;
}

TEST(SummaryFigures, NoEstimateAnywhereHasNoMeanNotAMeanOfZero) {
  // Collinear points, every fit degenerate: the means and variances were 0, as if every point
  // read no noise.
  const SummaryInputs in = summary_inputs();
  NoiseEstimate e = estimate_of(in);
  std::fill(e.sigma.begin(), e.sigma.end(), std::numeric_limits<double>::quiet_NaN());
  for (FitRecord& fit : e.fits) fit.status = FitStatus::degenerate_footprint;
  const SummaryFigures f = summary_figures(e, {});
  EXPECT_EQ(f.per_point.count, 0u);
  EXPECT_TRUE(std::isnan(f.per_point.mean) && std::isnan(f.per_point.variance));
  EXPECT_TRUE(std::isnan(f.per_fit.mean) && std::isnan(f.per_fit.variance));
  SummaryContext context;
  context.method = "diff";
  const std::string json = summary_json(e, context);
  EXPECT_NE(json.find("\"points\": {\n      \"mean\": null,\n      \"variance\": null\n    }"),
            std::string::npos)
      << json;
  const std::string text = summary_text(e, context);
  EXPECT_NE(text.find("sigma per point:    none (no point has an estimate)\n"), std::string::npos)
      << text;
  EXPECT_EQ(text.find("sigma/d per"), std::string::npos) << text;
}

TEST(SummaryFigures, SplitIntoPartsGiveTheWholeRunsBits) {
  const SummaryInputs in = summary_inputs();
  const NoiseEstimate e = estimate_of(in);
  const SummaryFigures whole = summary_figures(e, in.source);
  for (int parts : {2, 3, 4}) {
    // Contiguous shares of the points (as ranks read them), fits dealt round; a part may hold
    // no fit, or none of a source, and with 4 parts the first holds no point.
    ThreadParts meet(parts);
    std::vector<SummaryFigures> figures(parts);
    on_parts(parts, [&](int p) {
      const std::size_t begin = parts == 4 && p < 2 ? 0 : in.sigma.size() * p / parts,
                        end = parts == 4 && p == 0 ? 0 : in.sigma.size() * (p + 1) / parts;
      std::vector<FitRecord> fits;
      for (std::size_t f = p; f < in.fits.size() && p + 1 < parts; f += parts - 1) {
        fits.push_back(in.fits[f]);
      }
      SummaryPart part;
      part.sources = true;
      part.points = [&](const PointChunk& visit) {
        const std::span<const double> sigma(in.sigma), source(in.source);
        for (std::size_t at = begin; at < end; at += 1000) {
          const std::size_t n = std::min<std::size_t>(1000, end - at);
          visit(sigma.subspan(at, n), source.subspan(at, n));
        }
      };
      part.fits = [&](const FitChunk& visit) { visit(fits); };
      part.sum = [&](std::vector<std::int64_t>& v) { meet.sum(v); };
      part.unite = [&](std::vector<long>& v) { meet.unite(v); };
      figures[p] = summary_figures(part, e.mean_spacing);
    });
    for (int p = 0; p < parts; ++p) {
      SCOPED_TRACE("parts " + std::to_string(parts) + ", part " + std::to_string(p));
      expect_same_bits(figures[p], whole);
    }
  }
}

}  // namespace
}  // namespace vbnoise
