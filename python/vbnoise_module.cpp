// The Python module `vbnoise`: a thin layer over the library. estimate() calls
// vbnoise::estimate_noise_tiled (estimate_noise_selected for `classes`), read() and write() the
// io readers and writers; method and option names are parsed by the library, so whatever it
// accepts is accepted here, and the defaults are EstimateOptions{}'s.
#include <pybind11/eval.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>

#include "vbnoise/estimate.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/point_selection.hpp"
#include "vbnoise/summary.hpp"
#include "vbnoise/tiling.hpp"

namespace py = pybind11;

namespace vbnoise::python {
namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// One row of Estimate.fits (a numpy structured array).
struct FitRow {
  std::uint32_t centre;  // index of the centre point
  double radius;         // r, input units
  std::int32_t point_count;
  double sigma;    // sigma_surf, input units
  std::int32_t m;  // selected lattice side
  double c_kl;
  char status[24];  // FitStatus name
};

/// What estimate() returns; the numpy arrays are built from `estimate` on access.
struct PyEstimate {
  NoiseEstimate estimate;
  SummaryContext context;
};

py::array_t<double> to_array(const std::vector<double>& values) {
  return py::array_t<double>(static_cast<py::ssize_t>(values.size()), values.data());
}

/// `object` as numpy.asarray(object, float) makes it (lists, float32, ints: converted), but
/// complex numbers are refused: the cast would drop their imaginary parts with only a warning.
/// An empty array when it is no array of numbers (the callers' own checks then say what).
DoubleArray real_numbers(const py::handle& object, const char* what) {
  const py::array any = py::array::ensure(object);
  if (!any) PyErr_Clear();  // ensure() may leave its conversion error set
  if (any && any.dtype().kind() == 'c') {
    throw py::type_error(std::string(what) + " must be real numbers, not complex");
  }
  // A list is converted once: `any` is then the array.
  DoubleArray array = DoubleArray::ensure(any ? py::handle(any) : object);
  if (!array) {
    PyErr_Clear();
    // An array of strings or objects that are no numbers: say so, not that its shape is wrong.
    if (any && any.size() > 0 &&
        (any.dtype().kind() == 'U' || any.dtype().kind() == 'S' || any.dtype().kind() == 'O')) {
      throw py::type_error(std::string(what) +
                           " must be an array of numbers (its values, of dtype " +
                           py::str(any.dtype()).cast<std::string>() + ", are not all numbers)");
    }
  }
  return array;
}

/// An (n, 3) array viewed as points; no copy when it is C-contiguous float64.
std::span<const Eigen::Vector3d> as_points(const DoubleArray& array, const char* what) {
  if (!array || array.ndim() != 2 || array.shape(1) != 3) {
    throw py::value_error(std::string(what) + " must be an (n, 3) array");
  }
  // Eigen::Vector3d is three packed doubles without alignment beyond double's.
  return {reinterpret_cast<const Eigen::Vector3d*>(array.data()),
          static_cast<std::size_t>(array.shape(0))};
}

std::vector<double> as_vector(const py::object& object, std::size_t size, const char* what) {
  const DoubleArray array = real_numbers(object, what);
  if (!array || array.ndim() != 1 || static_cast<std::size_t>(array.shape(0)) != size) {
    py::object shape = py::none();
    if (py::hasattr(object, "shape")) shape = object.attr("shape");
    throw py::value_error(
        "'" + std::string(what) + "' must be a 1-D array of numbers, one per point (" +
        std::to_string(size) + "), not " + py::repr(py::type::of(object)).cast<std::string>() +
        " of shape " + py::repr(shape).cast<std::string>());
  }
  return {array.data(), array.data() + size};
}

/// An int option given as a Python int of any size, or any integer (numpy's, by __index__): out
/// of int's range is a ValueError, as any out-of-range value is (pybind11's int cast made it a
/// TypeError listing the signature); a bool or a non-integer is a TypeError naming the option.
int int_option(const py::handle& value, const char* name) {
  if (PyBool_Check(value.ptr()) || !PyIndex_Check(value.ptr())) {
    throw py::type_error(std::string(name) + " must be an int, not " +
                         py::repr(py::type::of(value)).cast<std::string>());
  }
  const py::int_ integer = py::reinterpret_steal<py::int_>(PyNumber_Index(value.ptr()));
  if (!integer) throw py::error_already_set();
  int overflow = 0;
  const long long wide = PyLong_AsLongLongAndOverflow(integer.ptr(), &overflow);
  if (overflow != 0 || wide < std::numeric_limits<int>::min() ||
      wide > std::numeric_limits<int>::max()) {
    throw py::value_error(std::string(name) + " is out of range, not " +
                          py::repr(integer).cast<std::string>());
  }
  return static_cast<int>(wide);
}

/// A float option given as any real number (an int, numpy's float32, anything with __float__);
/// a bool (numpy's too), a str or None is a TypeError naming the option (a plain double parameter
/// had taken True as 1.0, and given pybind11's signature dump for "4"); an int beyond the
/// doubles is taken as an infinity, which the library's range check then names with its range.
double float_option(const py::handle& value, const char* name) {
  static const py::handle numpy_bool =
      py::object(py::module_::import("numpy").attr("bool_")).release();
  const bool boolean_array = py::isinstance<py::array>(value) &&
                             py::reinterpret_borrow<py::array>(value).dtype().kind() == 'b';
  if (PyBool_Check(value.ptr()) || py::isinstance(value, numpy_bool) || boolean_array ||
      PyUnicode_Check(value.ptr()) || PyBytes_Check(value.ptr()) || value.is_none() ||
      !(PyFloat_Check(value.ptr()) || PyIndex_Check(value.ptr()) ||
        PyObject_HasAttrString(value.ptr(), "__float__"))) {
    throw py::type_error(std::string(name) + " must be a real number, not " +
                         py::repr(py::type::of(value)).cast<std::string>());
  }
  const double number = PyFloat_AsDouble(value.ptr());
  if (number == -1.0 && PyErr_Occurred()) {
    if (!PyErr_ExceptionMatches(PyExc_OverflowError)) throw py::error_already_set();
    PyErr_Clear();  // an int beyond the doubles, 10**400
    return PyObject_RichCompareBool(value.ptr(), py::int_(0).ptr(), Py_LT) == 1
               ? -std::numeric_limits<double>::infinity()
               : std::numeric_limits<double>::infinity();
  }
  return number;
}

/// The options, parsed by the library exactly as the CLI parses them.
EstimateOptions make_options(const std::optional<std::string>& method, int k, int threads,
                             const std::optional<std::string>& normal_source,
                             const std::optional<std::string>& selection, const DiffOptions& diff) {
  EstimateOptions options;
  if (method && !parse_noise_method(*method, options.method)) {
    throw py::value_error("unknown method '" + *method + "' (diff, vb, plane, jet2 or jet4)");
  }
  if (normal_source && !parse_normal_source(*normal_source, options.normals)) {
    throw py::value_error("unknown normal_source '" + *normal_source + "' (auto, given or pca)");
  }
  if (selection && !parse_selection_rule(*selection, options.fit.selection)) {
    throw py::value_error("unknown selection '" + *selection + "' (first-increase or exhaustive)");
  }
  options.k = k;
  options.threads = threads;
  options.diff = diff;
  return options;
}

/// Runs `compute` without the GIL. Progress goes to `progress(stage, fraction)` with the GIL
/// held; a pending signal (Ctrl-C) or an exception from `progress` cancels the run and is
/// raised once the library has returned.
template <class Compute>
NoiseEstimate run_released(EstimateOptions& options, const py::object& progress, Compute compute) {
  std::optional<py::error_already_set> error;
  options.progress = [&](std::string_view stage, double fraction) {
    py::gil_scoped_acquire gil;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (!progress.is_none()) progress(py::str(stage.data(), stage.size()), fraction);
    } catch (py::error_already_set& raised) {
      error.emplace(std::move(raised));
      return false;
    }
    return true;
  };
  NoiseEstimate estimate;
  {
    py::gil_scoped_release release;
    estimate = compute();
  }
  if (error) throw std::move(*error);
  if (estimate.cancelled) throw std::runtime_error("estimate cancelled");
  return estimate;
}

/// The CLI's --tile-size, by its rule (parse_tile_size): "auto" (tiles of about 2e6 points, as
/// TileOptions' default), "none" (never tiled) or a positive length in input units.
TileOptions tile_options(const py::object& tile_size) {
  constexpr const char* kWhat = "tile_size takes a positive length, 'auto' or 'none'";
  TileOptions tiles;
  if (tile_size.is_none()) return tiles;  // the default, as for the other options
  const bool text = py::isinstance<py::str>(tile_size);
  // Any real number, numpy's float32 and int64 scalars included; not a bool.
  const bool number = PyNumber_Check(tile_size.ptr()) && !PyBool_Check(tile_size.ptr()) &&
                      !PyComplex_Check(tile_size.ptr());
  if (!text && !number) throw py::type_error(kWhat);
  if (text ? !parse_tile_size(tile_size.cast<std::string>(), tiles)
           : !set_tile_size(py::float_(tile_size).cast<double>(), tiles)) {
    throw py::value_error(std::string(kWhat) + ", not " + py::repr(tile_size).cast<std::string>());
  }
  return tiles;
}

/// The class codes of `classes`: the CLI's text ("2,6") or a sequence of integers, each 0-255.
std::vector<int> class_codes(const py::object& classes) {
  constexpr const char* kWhat =
      "classes takes class codes 0-255: a sequence such as [2, 6] or "
      "the CLI's text '2,6'";
  std::vector<int> codes;
  if (py::isinstance<py::str>(classes)) {
    if (!parse_class_list(classes.cast<std::string>(), codes)) throw py::value_error(kWhat);
    return codes;
  }
  try {
    codes = classes.cast<std::vector<int>>();
  } catch (const py::cast_error&) {
    throw py::type_error(kWhat);
  }
  for (int code : codes) {
    if (code < 0 || code > 255) throw py::value_error(kWhat);
  }
  if (codes.empty()) throw py::value_error(kWhat);
  return codes;
}

PyEstimate estimate(const py::object& points, const py::object& normals,
                    const std::optional<std::string>& method, const py::object& k,
                    const py::object& threads, const py::object& progress,
                    const std::optional<std::string>& normal_source,
                    const std::optional<std::string>& selection, const py::object& classes,
                    const py::object& classification, const py::object& point_source_id,
                    const py::object& diff_neighbours, const py::object& diff_degree,
                    const py::object& diff_weight_radius, const py::object& diff_merge_radius,
                    const py::object& diff_sheet_split, const py::object& tile_size) {
  // Held for the whole call: the spans view their data.
  const DoubleArray point_array = real_numbers(points, "points");
  const std::span<const Eigen::Vector3d> positions = as_points(point_array, "points");
  DoubleArray normal_array;
  std::span<const Eigen::Vector3d> given;
  if (!normals.is_none()) {
    normal_array = real_numbers(normals, "normals");
    given = as_points(normal_array, "normals");
  }
  DiffOptions diff;  // the options Python names; the others keep their defaults
  diff.neighbours = int_option(diff_neighbours, "diff_neighbours");
  diff.degree = int_option(diff_degree, "diff_degree");
  diff.weight_radius = float_option(diff_weight_radius, "diff_weight_radius");
  diff.merge_radius = float_option(diff_merge_radius, "diff_merge_radius");
  diff.sheet_split = float_option(diff_sheet_split, "diff_sheet_split");
  EstimateOptions options = make_options(method, int_option(k, "k"), int_option(threads, "threads"),
                                         normal_source, selection, diff);
  PyEstimate result;
  result.context.method = std::string(to_string(options.method));
  result.context.k = options.k;
  result.context.points = result.context.selected_points = positions.size();
  if (!point_source_id.is_none()) {
    result.context.point_source_id =
        as_vector(point_source_id, positions.size(), "point_source_id");
    for (const double id : result.context.point_source_id) {
      // LAS's point source ID: a uint16. A fraction or NaN would be truncated or lost, silently.
      if (!(id >= 0.0 && id <= 65535.0 && id == std::floor(id))) {
        throw py::value_error(
            "point_source_id takes integers 0-65535 (LAS's point source ID), not " +
            py::repr(py::float_(id)).cast<std::string>());
      }
    }
  }
  std::vector<bool> keep;
  if (!classes.is_none()) {
    if (classification.is_none()) throw py::value_error("classes needs classification");
    const std::vector<double> codes = as_vector(classification, positions.size(), "classification");
    for (const double code : codes) {
      // LAS's classification: a byte. 2.7 matched no class and NaN none, silently.
      if (!(code >= 0.0 && code <= 255.0 && code == std::floor(code))) {
        throw py::value_error("classification takes integers 0-255 (LAS's class codes), not " +
                              py::repr(py::float_(code)).cast<std::string>());
      }
    }
    keep = select_classes(codes, class_codes(classes));
    result.context.selected_points =
        static_cast<std::size_t>(std::count(keep.begin(), keep.end(), true));
  }  // classification alone selects nothing: classes=None, as the CLI without --classes
  const TileOptions tiles = tile_options(tile_size);
  // As the CLI: tiled by --tile-size, the selected points only with --classes.
  TilingReport tiling;
  result.estimate = run_released(options, progress, [&] {
    const SubsetEstimate tiled = [&](std::span<const Eigen::Vector3d> points,
                                     std::span<const Eigen::Vector3d> normals) {
      return estimate_noise_tiled(points, normals, options, tiles, &tiling);
    };
    return keep.empty() ? tiled(positions, given)
                        : estimate_noise_selected(positions, given, keep, options, tiled);
  });
  result.context.tiles = in_memory_tiles(tiling, tiles);
  return result;
}

py::array fits_array(const NoiseEstimate& e) {
  py::array_t<FitRow> rows(static_cast<py::ssize_t>(e.fits.size()));
  // Zeroed first and filled in place: the rows' padding would otherwise carry whatever the
  // buffer held into tobytes() and np.save.
  std::memset(rows.mutable_data(), 0, static_cast<std::size_t>(rows.nbytes()));
  auto out = rows.mutable_unchecked<1>();
  for (std::size_t i = 0; i < e.fits.size(); ++i) {
    const FitRecord& f = e.fits[i];
    FitRow& row = out(static_cast<py::ssize_t>(i));
    row.centre = f.centre;
    row.radius = f.radius;
    row.point_count = f.point_count;
    row.sigma = f.sigma;
    row.m = f.m;
    row.c_kl = f.c_kl;
    const std::string_view status = to_string(f.status);
    status.copy(row.status, std::min(status.size(), sizeof row.status - 1));
  }
  return rows;
}

py::dict times_dict(const StageTimes& t) {
  py::dict times;
  times["index"] = t.index;
  times["spacing"] = t.spacing;
  times["schedule"] = t.schedule;
  times["fits"] = t.fits;
  times["merge"] = t.merge;
  return times;
}

// ---------------------------------------------------------------- read and write

py::dtype dtype_of(ScalarType type) {
  switch (type) {
    case ScalarType::int8:
      return py::dtype::of<std::int8_t>();
    case ScalarType::uint8:
      return py::dtype::of<std::uint8_t>();
    case ScalarType::int16:
      return py::dtype::of<std::int16_t>();
    case ScalarType::uint16:
      return py::dtype::of<std::uint16_t>();
    case ScalarType::int32:
      return py::dtype::of<std::int32_t>();
    case ScalarType::uint32:
      return py::dtype::of<std::uint32_t>();
    case ScalarType::float32:
      return py::dtype::of<float>();
    case ScalarType::float64:
      break;
  }
  return py::dtype::of<double>();
}

/// The ScalarType that keeps a numpy dtype's values (wider integers and bool: see below).
ScalarType scalar_type_of(const py::dtype& dtype, const std::string& name) {
  const char kind = dtype.kind();
  const auto size = dtype.itemsize();
  if (kind == 'b') return ScalarType::uint8;
  if (kind == 'f') return size <= 4 ? ScalarType::float32 : ScalarType::float64;
  if ((kind == 'i' || kind == 'u') && size <= 4) {
    const int step = size == 1 ? 0 : size == 2 ? 2 : 4;
    return static_cast<ScalarType>(step + (kind == 'u' ? 1 : 0));
  }
  if (kind == 'i' || kind == 'u') return ScalarType::float64;  // 64-bit: as a double
  // Strings, objects, dates: whatever their values, no number type to write them as.
  throw py::type_error("array '" + name + "' must be of numbers, not of dtype " +
                       py::str(py::handle(dtype)).cast<std::string>());
}

py::array points_array(const std::vector<Eigen::Vector3d>& points) {
  py::array_t<double> array({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  std::memcpy(array.mutable_data(), points.data(), points.size() * 3 * sizeof(double));
  return array;
}

/// A field's name as a str, decoded as os.fsdecode decodes a file name: a byte that is not UTF-8
/// (a Latin-1 "h\xf6he" in a PLY) becomes a surrogate, which field_name() gives back. A strict
/// decode had raised a UnicodeDecodeError that named no file, for a file the CLI reads.
py::str python_name(const std::string& name) {
  PyObject* decoded =
      PyUnicode_DecodeUTF8(name.data(), static_cast<py::ssize_t>(name.size()), "surrogateescape");
  if (decoded == nullptr) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(decoded);
}

/// The bytes of the field name `key`, as python_name() decoded them (os.fsencode's rule).
std::string field_name(const py::handle& key) {
  PyObject* encoded = PyUnicode_AsEncodedString(key.ptr(), "utf-8", "surrogateescape");
  if (encoded == nullptr) throw py::error_already_set();
  return py::reinterpret_steal<py::bytes>(encoded);
}

/// `bytes` as UTF-8 for a message: each byte that is not UTF-8 as \xNN (backslashreplace).
std::string message_text(const std::string& bytes) {
  PyObject* decoded = PyUnicode_DecodeUTF8(bytes.data(), static_cast<py::ssize_t>(bytes.size()),
                                           "backslashreplace");
  if (decoded == nullptr) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(decoded).cast<std::string>();
}

py::dict read_arrays(const std::filesystem::path& path, const std::string& columns) {
  PointCloud cloud;
  {
    py::gil_scoped_release release;
    cloud = io::read_point_cloud(path, io::ReadOptions{columns});
  }
  py::dict arrays;
  arrays["positions"] = points_array(cloud.positions);
  // float64 whatever the file's type: a text file's decimal normals, held as doubles, are what
  // the CLI estimates with.
  if (cloud.has_normals()) arrays["normals"] = points_array(cloud.normals);
  for (const ScalarField& field : cloud.scalars) {
    if (field.name == "positions" || field.name == "normals") {
      // Its array would replace the coordinates' (or the normals') under the same key.
      throw io::IoError(path.string() + ": its field '" + field.name +
                            "' has the name of read()'s own key for the " + field.name,
                        0, path);
    }
    arrays[python_name(field.name)] = to_array(field.values).attr("astype")(dtype_of(field.type));
  }
  return arrays;
}

std::vector<Eigen::Vector3d> copy_points(const py::handle& object, const char* what) {
  const DoubleArray array = real_numbers(object, what);
  const std::span<const Eigen::Vector3d> points = as_points(array, what);
  return {points.begin(), points.end()};
}

void write_arrays(const std::filesystem::path& path, const py::dict& arrays) {
  if (!arrays.contains("positions")) throw py::value_error("arrays has no 'positions'");
  PointCloud cloud;
  cloud.positions = copy_points(arrays["positions"], "positions");
  if (arrays.contains("normals")) {
    const py::array normals = py::array::ensure(arrays["normals"]);
    if (!normals) PyErr_Clear();  // copy_points says what is wrong
    cloud.double_normals = normals && normals.dtype().is(py::dtype::of<double>());
    cloud.normals = copy_points(arrays["normals"], "normals");
  }
  for (const auto& [key, value] : arrays) {
    // str() of any key would make 1 and "1" one name, and the LAS writer keeps the last.
    if (!py::isinstance<py::str>(key)) {
      throw py::type_error("arrays' keys must be str, not " +
                           py::repr(py::type::of(key)).cast<std::string>());
    }
    const std::string name = field_name(key);
    if (name == "positions" || name == "normals") continue;
    // Messages name it in UTF-8: pybind11 drops a message that is not, and left it empty.
    const std::string shown = message_text(name);
    const py::array array = py::array::ensure(value);
    if (!array) throw py::value_error("array '" + shown + "' is not an array");
    const ScalarType type = scalar_type_of(array.dtype(), shown);  // before any conversion
    cloud.scalars.push_back({name, as_vector(array, cloud.size(), shown.c_str()), type});
  }
  py::gil_scoped_release release;
  io::write_point_cloud(path, cloud);
}

const char* kEstimateDoc = R"(Per-point noise sigma of a point set (the CLI's `vbnoise estimate`).

Returns an Estimate: sigma (per point, input units, NaN where no estimate exists), lattice (vb:
per point, the mean lattice side m of the fits that cover it, weighted by their merge bells; a
fraction where fits of two sizes cover it), coverage, fits (a structured array, one row per fit; its status
is bytes: fits['status'] == b'ok'), mean_spacing (d, input units), times (seconds per stage)
and summary() (the CLI's --json as a dict).

points: (n, 3) array of real numbers (no copy when C-contiguous float64).
normals: None or (n, 3) array, the CLI's given normals.
method: 'diff' (the default), 'vb' (the paper's), or the peers 'plane', 'jet2', 'jet4'.
k: neighbours per fit radius, 1-100000.
threads: worker threads, 0-1024, 0 = all cores; the result does not depend on it.
progress: None or progress(stage, fraction), called with the GIL held; its return value is
  ignored, an exception it raises cancels the run and is raised again.
normal_source: the CLI's --normals (named so beside the normals array): 'auto' (the default:
  given normals when there are, PCA where there are none or one is zero or not finite), 'given'
  (a ValueError names the first zero or non-finite normal) or 'pca'. The peers (plane, jet2,
  jet4) take PCA planes whatever it says, and check no normal.
selection: vb's lattice choice, 'first-increase' (the default) or 'exhaustive'.
classes, classification: estimate only the points whose classification (per point, integers
  0-255) is in classes (a sequence such as [2, 6], or the text '2,6'); the others get NaN.
point_source_id: per point, integers 0-65535, for the summary's sigma_by_point_source.
diff_neighbours (3-1000, 6 or more for degree 2), diff_degree (1 plane, 2 quadric),
  diff_weight_radius (units of r, 0.5-1e6), diff_merge_radius (units of r, 1-1e6),
  diff_sheet_split (0-0.999, 0: never split): diff's
  options, the CLI's --diff-neighbours, --diff-degree, --diff-weight-radius,
  --diff-merge-radius and --diff-sheet-split. Defaults as in the signature.
tile_size: the CLI's --tile-size: 'auto' or None (the default: tiles of about 2e6 points),
  'none' (never tiled) or a length in input units (diff and the peers give the same bits for
  any tiling; vb runs its sweeps per tile).

The GIL is released while it computes; Ctrl-C cancels. Bad options raise ValueError naming the
option and its range (the library's check, as the CLI's).)";

/// Estimate's tp_new: a TypeError, as its __new__ (see PYBIND11_MODULE).
extern "C" PyObject* refuse_new_estimate(PyTypeObject*, PyObject*, PyObject*) {
  PyErr_SetString(PyExc_TypeError, "vbnoise.Estimate objects come from vbnoise.estimate()");
  return nullptr;
}

/// A library message (std::invalid_argument) in Python's option names: it names diff's options
/// as DiffOptions' fields ("diff's weight_radius") and the normal source as the CLI's
/// "--normals given", where Python has diff_weight_radius and normal_source='given'.
std::string python_message(std::string message) {
  const auto replace_all = [&](std::string_view from, std::string_view to) {
    for (std::size_t at = message.find(from); at != std::string::npos;
         at = message.find(from, at + to.size())) {
      message.replace(at, from.size(), to);
    }
  };
  replace_all("diff's ", "diff_");
  replace_all("--normals given", "normal_source='given'");
  return message;
}

/// Sets the Python error for `error`, of exception class `type`. The message holds the path's
/// bytes as given: decoded with backslashreplace, a path that is not UTF-8 keeps its message
/// (register_exception's translator gave an empty one); filename is decoded as os.fsdecode does.
void raise_io_error(const io::IoError& error, py::handle type) {
  const std::string what = error.what();
  PyObject* message =
      PyUnicode_DecodeUTF8(what.data(), static_cast<py::ssize_t>(what.size()), "backslashreplace");
  if (message == nullptr) return;  // out of memory: that error stands
  // One argument, so that str() is the message alone; errno and the rest are set after.
  py::object instance = py::reinterpret_steal<py::object>(PyObject_CallOneArg(type.ptr(), message));
  Py_DECREF(message);
  if (!instance) return;
  try {
    if (const int code = error.error_number(); code != 0) {
      instance.attr("errno") = code;
      instance.attr("strerror") = std::strerror(code);
    }
    if (!error.path().empty()) {
      const std::string& path = error.path().native();
      instance.attr("filename") = py::reinterpret_steal<py::object>(
          PyUnicode_DecodeFSDefaultAndSize(path.data(), static_cast<py::ssize_t>(path.size())));
    }
  } catch (py::error_already_set& failed) {
    failed.restore();
    return;
  }
  PyErr_SetObject(type.ptr(), instance.ptr());
}

/// IoError's str() and pickling, in Python: str() is the message, which names the path and what
/// failed (OSError's would be "[Errno 2] No such file or directory" once errno is set); a pickle
/// or copy keeps errno, strerror and filename (OSError's __reduce__ knows only the arguments).
constexpr const char* kIoErrorMethods = R"(
def _io_error_str(self):
    return str(self.args[0]) if len(self.args) == 1 else OSError.__str__(self)

def _io_error_reduce(self):
    return (_io_error_rebuild, (type(self), self.args, self.errno, self.strerror, self.filename))

def _io_error_rebuild(cls, args, errno, strerror, filename):
    error = cls(*args)
    error.errno, error.strerror, error.filename = errno, strerror, filename
    return error
)";

/// vbnoise.IoError, an OSError; for a failed system call, a subclass that is also the builtin
/// OSError subclass of its errno (FileNotFoundError, PermissionError, IsADirectoryError,
/// NotADirectoryError), so that `except FileNotFoundError` works as with open(). errno,
/// strerror and filename are set as OSError's.
void register_io_errors(py::module_& m) {
  static py::handle io_error = py::exception<io::IoError>(m, "IoError", PyExc_OSError).release();
  static std::map<int, py::handle> by_errno;
  py::exec(kIoErrorMethods, m.attr("__dict__"));
  py::setattr(io_error, "__str__", m.attr("_io_error_str"));
  py::setattr(io_error, "__reduce__", m.attr("_io_error_reduce"));
  const auto subclass = [&](const char* name, PyObject* builtin, std::initializer_list<int> codes) {
    const std::string qualified = std::string("vbnoise.") + name;
    py::object bases = py::make_tuple(py::handle(io_error), py::handle(builtin));
    PyObject* type = PyErr_NewException(qualified.c_str(), bases.ptr(), nullptr);
    if (type == nullptr) throw py::error_already_set();
    // Our reference is kept for by_errno; add_object takes one of its own for the module.
    m.add_object(name, py::handle(type));
    for (int code : codes) by_errno[code] = type;
  };
  subclass("FileNotFoundError", PyExc_FileNotFoundError, {ENOENT});
  subclass("PermissionError", PyExc_PermissionError, {EACCES, EPERM});
  subclass("IsADirectoryError", PyExc_IsADirectoryError, {EISDIR});
  subclass("NotADirectoryError", PyExc_NotADirectoryError, {ENOTDIR});
  // Local: another module's std::invalid_argument keeps its own message.
  py::register_local_exception_translator([](std::exception_ptr raised) {
    try {
      if (raised) std::rethrow_exception(raised);
    } catch (const io::IoError& error) {
      raise_io_error(error, by_errno.contains(error.error_number())
                                ? by_errno.at(error.error_number())
                                : io_error);
    } catch (const std::invalid_argument& error) {
      PyErr_SetString(PyExc_ValueError, python_message(error.what()).c_str());
    }
  });
}

}  // namespace
}  // namespace vbnoise::python

PYBIND11_MODULE(vbnoise, m) {
  using namespace vbnoise;
  using namespace vbnoise::python;
  m.doc() =
      "Per-point noise of 3D point sets, by local differences (diff, the default) or the "
      "paper's variational Bayesian B-spline fits (vb)";
  m.attr("__version__") = VBNOISE_VERSION;
  register_io_errors(m);
  PYBIND11_NUMPY_DTYPE(FitRow, centre, radius, point_count, sigma, m, c_kl, status);

  py::class_<PyEstimate> estimate_class(m, "Estimate", "The result of vbnoise.estimate()");
  estimate_class
      .def_property_readonly(
          "sigma", [](const PyEstimate& e) { return to_array(e.estimate.sigma); },
          "Noise sigma per point along the normal, input units; NaN where none (a fresh copy)")
      .def_property_readonly(
          "lattice", [](const PyEstimate& e) { return to_array(e.estimate.lattice); },
          "vb: per point, the bell-weighted mean lattice side m of the fits merged into its sigma "
          "(a fraction where fits of two sizes meet); empty otherwise")
      .def_property_readonly(
          "coverage", [](const PyEstimate& e) { return to_array(e.estimate.coverage); },
          "diff and vb: the merge's total weight at each point (L of Eq. 28); empty for the peers")
      .def_property_readonly(
          "mean_spacing", [](const PyEstimate& e) { return e.estimate.mean_spacing; },
          "d, the mean distance to the nearest point at another position, input units")
      .def_property_readonly("fits", [](const PyEstimate& e) { return fits_array(e.estimate); })
      .def_property_readonly("times",
                             [](const PyEstimate& e) { return times_dict(e.estimate.times); })
      .def("summary",
           [](const PyEstimate& e) {
             // The CLI's --json, parsed: the same keys by construction.
             return py::module_::import("json").attr("loads")(summary_json(e.estimate, e.context));
           })
      // Estimate.__new__(Estimate) would make an object whose C++ value was never built, and
      // reading it read memory never written. vbnoise.estimate() builds its objects without it.
      .def_static("__new__", [](const py::args&, const py::kwargs&) -> py::object {
        throw py::type_error("vbnoise.Estimate objects come from vbnoise.estimate()");
      });
  // The base's pybind11_object.__new__(Estimate) would make one too. Python refuses a base's
  // __new__ for a type whose C-level tp_new differs from the base's, so Estimate gets one of its
  // own, which refuses as well (set after the __new__ above, whose definition resets it).
  auto* estimate_type = reinterpret_cast<PyTypeObject*>(estimate_class.ptr());
  estimate_type->tp_new = refuse_new_estimate;
  PyType_Modified(estimate_type);

  const EstimateOptions defaults;
  m.def("estimate", &estimate, kEstimateDoc, py::arg("points"), py::arg("normals") = py::none(),
        py::arg("method") = py::none(), py::arg("k") = defaults.k,
        py::arg("threads") = defaults.threads, py::arg("progress") = py::none(),
        py::arg("normal_source") = py::none(), py::arg("selection") = py::none(),
        py::arg("classes") = py::none(), py::arg("classification") = py::none(),
        py::arg("point_source_id") = py::none(),
        py::arg("diff_neighbours") = defaults.diff.neighbours,
        py::arg("diff_degree") = defaults.diff.degree,
        py::arg("diff_weight_radius") = defaults.diff.weight_radius,
        py::arg("diff_merge_radius") = defaults.diff.merge_radius,
        py::arg("diff_sheet_split") = defaults.diff.sheet_split, py::arg("tile_size") = "auto");
  m.def("read", &read_arrays, py::arg("path"), py::kw_only(), py::arg("columns") = "",
        "Reads a point file (any format the CLI reads) into a dict of numpy arrays: positions "
        "(n, 3), normals (n, 3) when present (both float64), and every other attribute by name "
        "in its type (a "
        "name that is not UTF-8 decoded as os.fsdecode does, which write() gives back to a LAS). "
        "columns: a text file's column names, as a header line would give them, as the CLI's "
        "--columns (\"x y z intensity\"); empty: the file's header or column count decides.");
  m.def("write", &write_arrays, py::arg("path"), py::arg("arrays"),
        "Writes a dict like read()'s as .ply or .las (by the extension), atomically: each array "
        "in its dtype's type, normals double when their array is float64, else float.");
}
