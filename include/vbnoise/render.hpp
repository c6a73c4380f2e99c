// Pictures of a per-point scalar field: an orthographic point splat coloured by the field with
// a colour bar, and a histogram of the field; written as PNG (libpng). No window, no GPU.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vbnoise {

/// An 8-bit RGB colour.
using Rgb = std::array<std::uint8_t, 3>;

/// An RGB image, row-major from the top row, 3 bytes per pixel.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // width * height * 3 bytes

  RgbImage() = default;
  /// A `width` x `height` image (pixels) filled with `fill`.
  RgbImage(int width, int height, Rgb fill);
  /// The colour at column x, row y (0, 0 = top left); both must be inside.
  Rgb at(int x, int y) const;
  /// Sets the pixel at column x, row y; a pixel outside the image is ignored.
  void set(int x, int y, Rgb colour);
};

/// The direction the camera looks along (orthographic): `x` looks down -x with y right and
/// z up, `y` looks along +y (front view) with x right and z up, `z` looks down -z with x right
/// and y up, `iso` looks along -(1, 1, 1) with z up.
enum class ViewDirection { x, y, z, iso };

/// The image sides accepted, pixels: below 200 the plot left beside the colour bar's panel and
/// margins (about 100 pixels) is too narrow to show anything, and the histogram's labels overlap.
constexpr int kMinImageSide = 200;
constexpr int kMaxImageSide = 16384;

/// What to draw and how big. Values outside [range_lo, range_hi] take the end colours.
struct RenderOptions {
  int width = 1200, height = 900;           // image size in pixels, each in [kMinImageSide, 16384]
  ViewDirection view = ViewDirection::iso;  // camera direction (render_points only)
  std::optional<double> range_lo;           // colour / histogram range, value units; default:
  std::optional<double> range_hi;           // the finite minimum and maximum of the values
  double splat_radius = 0.0;                // disc radius in input units; 0: 1.2 d (d = mean
                                            // nearest-neighbour distance of the positions)
  int histogram_bins = 40;                  // bars of render_histogram, >= 1
};

/// The colour of t in [0, 1] (clamped) on a viridis-like perceptual map (9 control colours,
/// linearly interpolated: dark blue-violet at 0, yellow at 1); NaN gives grey (128, 128, 128).
Rgb colour_map(double t);

/// The colour range used for `values`: the options' range where given, else the finite
/// minimum and maximum ({0, 1} when no value is finite).
std::array<double, 2> value_range(std::span<const double> values, const RenderOptions& options);

/// An orthographic splat of `positions` (input units) coloured by `values` (same length; NaN:
/// grey) on a white background, fitted to the image left of a colour bar labelled with the
/// range's minimum (bottom) and maximum (top). A z-buffer keeps the nearest splat per pixel.
/// Throws std::invalid_argument for mismatched lengths or a bad size.
RgbImage render_points(std::span<const Eigen::Vector3d> positions, std::span<const double> values,
                       const RenderOptions& options);

/// A histogram of the finite `values` inside the range: `histogram_bins` equal-width bars
/// coloured by the colour map, the range's minimum and maximum below the axis and the largest
/// count at the top left. Throws std::invalid_argument for a bad size or bin count.
RgbImage render_histogram(std::span<const double> values, const RenderOptions& options);

/// Draws `text` (digits, '.', '-', '+', 'e' and blanks; other characters are skipped as blanks)
/// with a 5x7 bitmap font, each font pixel `scale` x `scale` image pixels, top left at (x, y).
/// A character advances 6 * scale pixels.
void draw_text(RgbImage& image, int x, int y, const std::string& text, int scale, Rgb colour);

/// Writes `image` as an 8-bit RGB PNG to a temporary file beside `path`, renamed over `path`:
/// a failure never leaves a partial file. Throws io::IoError naming `path` on failure.
void write_png(const std::filesystem::path& path, const RgbImage& image);

}  // namespace vbnoise
