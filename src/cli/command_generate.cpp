// vbnoise generate: a sampled shape with Gaussian noise of known size along the normal,
// for trying the estimator and for validation (the paper's sets A-D, on analytic shapes).
#include <fmt/core.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/point_index.hpp"
#include "vbnoise/synthetic.hpp"

namespace vbnoise::cli {
namespace {

struct GenerateArgs {
  std::string shape = "sphere";  // sphere | torus
  std::string output;            // PLY file
  int points = 20000;            // samples, uniform by area
  double sigma = 1.0;            // noise standard deviation in units of d
  std::string ramp;              // "LO:HI": noise rising linearly along --axis, units of d
  std::string axis = "x";        // axis of the ramp
  double cancel = 0.01;          // fraction of largest displacements set to zero
  std::uint64_t seed = 1;        // random seed
  bool normals = false;          // also write the clean normals
};

bool parse_ramp(const std::string& text, double& lo, double& hi) {
  return std::sscanf(text.c_str(), "%lf:%lf", &lo, &hi) == 2 && lo >= 0.0 && hi >= 0.0;
}

int run_generate(const GenerateArgs& args) {
  double lo = args.sigma, hi = args.sigma;
  if (!args.ramp.empty() && !parse_ramp(args.ramp, lo, hi)) {
    fmt::print(stderr, "vbnoise generate: error: --ramp wants LO:HI, not '{}'\n", args.ramp);
    return kExitUsage;
  }
  const SurfaceSamples clean = args.shape == "sphere"
                                   ? sphere_samples(args.points, 1.0, args.seed)
                                   : torus_samples(args.points, 1.0, 0.4, args.seed);
  const PointIndex index(clean.positions);
  const double d = mean_nearest_neighbour_distance(index);  // d of the clean points

  const int axis = args.axis == "x" ? 0 : args.axis == "y" ? 1 : 2;
  double axis_min = clean.positions.front()[axis], axis_max = axis_min;
  for (const Eigen::Vector3d& p : clean.positions) {
    axis_min = std::min(axis_min, p[axis]);
    axis_max = std::max(axis_max, p[axis]);
  }
  std::vector<double> true_sigma;
  for (const Eigen::Vector3d& p : clean.positions) {
    const double t = (p[axis] - axis_min) / (axis_max - axis_min);
    true_sigma.push_back(d * (lo + (hi - lo) * t));
  }
  PointCloud cloud;
  cloud.positions = clean.positions;
  const NormalNoise noise =
      displace_along_normals(cloud.positions, clean.normals, true_sigma, args.cancel, args.seed + 1);
  if (args.normals) cloud.normals = clean.normals;
  cloud.scalars.push_back({"scalar_true_sigma", true_sigma});
  cloud.scalars.push_back({"scalar_displacement", noise.displacement});
  io::write_ply(args.output, cloud);
  double squares = 0.0;
  for (double offset : noise.displacement) squares += offset * offset;
  const double realised = std::sqrt(squares / noise.displacement.size());
  fmt::print("generated {} points on a {} (clean d = {:.6g}), noise {} d along the normal -> {}\n"
             "realised displacement RMS: {:.6g} (input units) = {:.4f} clean d\n",
             args.points, args.shape, d,
             args.ramp.empty() ? fmt::format("{}", args.sigma) : fmt::format("{} to {}", lo, hi),
             args.output, realised, realised / d);
  return kExitOk;
}

}  // namespace

Command add_generate_command(CLI::App& app) {
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "generate", "Sample a sphere or torus and add Gaussian noise of known size along the normal");
  cmd->add_option("SHAPE", args->shape, "sphere | torus (radii 1 and 0.4)")
      ->check(CLI::IsMember({"sphere", "torus"}));
  cmd->add_option("-o,--output", args->output, "Output PLY with scalar_true_sigma and "
                                               "scalar_displacement")
      ->required();
  cmd->add_option("--points", args->points, "Number of points (default 20000)")
      ->check(CLI::Range(1, 100000000));
  cmd->add_option("--sigma", args->sigma, "Noise standard deviation in units of d (default 1)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--ramp", args->ramp, "LO:HI noise in units of d, rising along --axis");
  cmd->add_option("--axis", args->axis, "Axis of the ramp: x | y | z (default x)")
      ->check(CLI::IsMember({"x", "y", "z"}));
  cmd->add_option("--cancel", args->cancel,
                  "Fraction of the largest displacements set to zero (default 0.01)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--seed", args->seed, "Random seed (default 1)");
  cmd->add_flag("--normals", args->normals, "Also write the clean surface normals");
  return {cmd, [args] { return run_generate(*args); }};
}

}  // namespace vbnoise::cli
