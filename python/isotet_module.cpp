// _isotet: the pybind11 extension under the Python package `isotet` (python/isotet/__init__.py).
// Each function converts numpy arrays to the library's core types, runs one library call with the
// GIL released and converts the result back; argument checks that need numpy (shapes, dtypes,
// finite values, index ranges) are here so that a bad array raises ValueError, never a crash.
// Errors: InputError / FormatError → ValueError, ResourceError → MemoryError, NumericalError →
// RuntimeError, IoError → OSError; messages are the library's (the tools print the same lines).
// Progress: the library's ProgressFn takes the GIL, checks for signals (Ctrl-C) and calls the
// user's callback. A Python exception there (KeyboardInterrupt included) is stored and the library
// call is abandoned by throwing Abort from the callback once outside an OpenMP parallel region (an
// exception may not leave one: sdm_from_mesh reports from inside its loops), then re-raised.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"
#include "lib/core/volume.h"
#include "lib/numerics/covariance_measures.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "lib/report/quality.h"
#include "lib/sdm/sdm_from_mask.h"
#include "lib/sdm/sdm_from_mesh.h"

namespace py = pybind11;
using namespace isotet;

namespace {

// Thrown from the progress callback to abandon a library call; deliberately not a std::exception,
// so no catch (const std::exception&) inside the library swallows it.
struct Abort {};

class Progress {
 public:
  explicit Progress(py::object callback) : callback_(std::move(callback)) {}
  ProgressFn fn() {
    return [this](const std::string& stage, double fraction) { call(stage, fraction); };
  }
  // Called with the GIL held, after the library call returned or threw.
  void rethrow_pending() {
    if (pending_) {
      std::exception_ptr pending = pending_;
      pending_ = nullptr;
      std::rethrow_exception(pending);
    }
  }

 private:
  void call(const std::string& stage, double fraction) {
    if (!pending_) {
      py::gil_scoped_acquire gil;
      try {
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (!callback_.is_none()) callback_(stage, fraction);
      } catch (py::error_already_set&) {
        pending_ = std::current_exception();
      } catch (...) {
        pending_ = std::current_exception();
      }
    }
    if (pending_ && omp_get_level() == 0) throw Abort{};  // level, not omp_in_parallel: a team of 1 counts too
  }
  py::object callback_;
  std::exception_ptr pending_;
};

// Runs `work` without the GIL; afterwards a pending callback error wins over the library's result.
template <class F>
auto run_released(Progress& progress, F&& work) -> decltype(work()) {
  std::optional<decltype(work())> result;
  std::exception_ptr error;
  {
    py::gil_scoped_release release;
    try {
      result.emplace(work());
    } catch (const Abort&) {
    } catch (...) {
      error = std::current_exception();
    }
  }
  progress.rethrow_pending();
  if (error) std::rethrow_exception(error);
  if (!result) throw std::runtime_error("isotet: the call was abandoned without an error");  // not reached
  return std::move(*result);
}

[[noreturn]] void bad(const std::string& message) { throw py::value_error(message); }

Eigen::Vector3d vector3(const py::array_t<double, py::array::forcecast>& a, const char* name) {
  if (a.ndim() != 1 || a.shape(0) != 3) bad(std::string(name) + ": expected 3 numbers");
  auto r = a.unchecked<1>();
  Eigen::Vector3d v(r(0), r(1), r(2));
  if (!v.allFinite()) bad(std::string(name) + ": not finite (NaN or inf)");
  return v;
}

// Grid geometry from spacing, origin and an orthonormal direction matrix (columns = axes).
Grid make_grid(const py::array& array, const py::array_t<double, py::array::forcecast>& spacing,
               const py::array_t<double, py::array::forcecast>& origin,
               const py::array_t<double, py::array::forcecast>& direction) {
  Grid grid;
  if (array.ndim() != 3)
    bad("array: expected a 3-D array indexed [i, j, k], got " + std::to_string(array.ndim()) + " dimension(s)");
  for (int a = 0; a < 3; ++a) {
    if (array.shape(a) > std::numeric_limits<int>::max() / 2)
      bad("array: axis " + std::to_string(a) + " has " + std::to_string(array.shape(a)) + " samples, too many");
    grid.size[a] = int(array.shape(a));
  }
  grid.spacing = vector3(spacing, "spacing");
  if (!(grid.spacing.array() > 0).all()) bad("spacing: must be > 0 along every axis");
  grid.origin = vector3(origin, "origin");
  if (direction.ndim() != 2 || direction.shape(0) != 3 || direction.shape(1) != 3)
    bad("direction: expected a 3x3 matrix (columns: the world directions of i, j, k)");
  auto d = direction.unchecked<2>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) grid.directions(r, c) = d(r, c);
  if (!grid.directions.allFinite()) bad("direction: not finite (NaN or inf)");
  const double off = (grid.directions.transpose() * grid.directions - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-6)
    bad("direction: not orthonormal (|DᵀD − I| = " + std::to_string(off) + " > 1e-6); the columns must be unit, orthogonal axes");
  return grid;
}

// Copies a 3-D numpy array of any layout into values[i + nx (j + ny k)] (i fastest).
template <class T>
void copy_samples(const py::array& array, std::vector<double>& values, const std::set<double>* labels) {
  const char* base = static_cast<const char*>(array.data());
  const py::ssize_t n0 = array.shape(0), n1 = array.shape(1), n2 = array.shape(2);
  const py::ssize_t s0 = array.strides(0), s1 = array.strides(1), s2 = array.strides(2);
  std::size_t n = 0;
  for (py::ssize_t k = 0; k < n2; ++k)
    for (py::ssize_t j = 0; j < n1; ++j) {
      const char* row = base + j * s1 + k * s2;
      for (py::ssize_t i = 0; i < n0; ++i) {
        const double v = double(*reinterpret_cast<const T*>(row + i * s0));
        values[n++] = labels ? double(labels->count(v) != 0) : v;
      }
    }
}

// The volume of `array` on `grid`. Integer and bool arrays are masks (an integer ScalarType),
// float arrays SDMs unless a label or threshold says otherwise (volume_is_mask).
Volume make_volume(const py::array& array, Grid grid, const std::optional<std::vector<double>>& labels) {
  if (array.ndim() != 3)
    bad("array: expected a 3-D array indexed [i, j, k], got " + std::to_string(array.ndim()) + " dimension(s)");
  for (int a = 0; a < 3; ++a)
    if (array.shape(a) < 1) bad("array: axis " + std::to_string(a) + " is empty");
  const char kind = array.dtype().kind();
  const py::ssize_t itemsize = array.dtype().itemsize();
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f')
    bad("array: dtype " + std::string(py::str(array.dtype())) + " is not supported (bool, integer or float)");
  if (kind == 'f' && itemsize != 4 && itemsize != 8)
    bad("array: dtype " + std::string(py::str(array.dtype())) + " is not supported (float32 or float64)");
  if (!array.dtype().attr("isnative").cast<bool>())
    bad("array: non-native byte order (convert with array.astype(array.dtype.newbyteorder('=')))");
  Volume volume;
  volume.grid = grid;
  check_allocation(double(grid.sample_count()), 8.0,
                   "array: the volume (" + std::to_string(grid.sample_count()) + " samples as float64)");
  volume.values.resize(grid.sample_count());
  std::set<double> label_set;
  const std::set<double>* selected = nullptr;
  if (labels) {
    for (double l : *labels) {
      if (!std::isfinite(l)) bad("labels: a label is NaN or infinite");
      label_set.insert(l);
    }
    if (label_set.empty()) bad("labels: the list is empty");
    selected = &label_set;
  }
  switch (kind) {
    case 'b': copy_samples<bool>(array, volume.values, selected); volume.type = ScalarType::UInt8; break;
    case 'u':
      if (itemsize == 1) copy_samples<std::uint8_t>(array, volume.values, selected), volume.type = ScalarType::UInt8;
      else if (itemsize == 2) copy_samples<std::uint16_t>(array, volume.values, selected), volume.type = ScalarType::UInt16;
      else if (itemsize == 4) copy_samples<std::uint32_t>(array, volume.values, selected), volume.type = ScalarType::UInt32;
      else copy_samples<std::uint64_t>(array, volume.values, selected), volume.type = ScalarType::UInt32;
      break;
    case 'i':
      if (itemsize == 1) copy_samples<std::int8_t>(array, volume.values, selected), volume.type = ScalarType::Int8;
      else if (itemsize == 2) copy_samples<std::int16_t>(array, volume.values, selected), volume.type = ScalarType::Int16;
      else if (itemsize == 4) copy_samples<std::int32_t>(array, volume.values, selected), volume.type = ScalarType::Int32;
      else copy_samples<std::int64_t>(array, volume.values, selected), volume.type = ScalarType::Int32;
      break;
    default:
      if (itemsize == 4) copy_samples<float>(array, volume.values, selected), volume.type = ScalarType::Float32;
      else copy_samples<double>(array, volume.values, selected), volume.type = ScalarType::Float64;
  }
  if (labels) {
    bool any = false;
    for (double v : volume.values) any |= v != 0.0;
    if (!any) bad("labels: none of the given labels occurs in array");
    volume.type = ScalarType::UInt8;  // the union, as a 0/1 mask
  }
  return volume;
}

py::array_t<double> points_array(const std::vector<Eigen::Vector3d>& points) {
  py::array_t<double> out({py::ssize_t(points.size()), py::ssize_t(3)});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t n = 0; n < points.size(); ++n)
    for (int a = 0; a < 3; ++a) w(py::ssize_t(n), a) = points[n][a];
  return out;
}

py::array_t<std::int64_t> tets_array(const std::vector<std::array<int, 4>>& tets) {
  py::array_t<std::int64_t> out({py::ssize_t(tets.size()), py::ssize_t(4)});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t n = 0; n < tets.size(); ++n)
    for (int a = 0; a < 4; ++a) w(py::ssize_t(n), a) = tets[n][a];
  return out;
}

// (N, 3) finite float points.
std::vector<Eigen::Vector3d> points_from(const py::array& input, const char* name) {
  if (input.ndim() != 2 || input.shape(1) != 3)
    bad(std::string(name) + ": expected an (N, 3) array of coordinates");
  const char kind = input.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    bad(std::string(name) + ": dtype " + std::string(py::str(input.dtype())) + " is not a number type");
  check_allocation(double(input.shape(0)), 24.0, std::string(name) + " (" + std::to_string(input.shape(0)) + " points)");
  py::array_t<double, py::array::forcecast> a(input);
  auto r = a.unchecked<2>();
  std::vector<Eigen::Vector3d> out(std::size_t(a.shape(0)));
  for (py::ssize_t n = 0; n < a.shape(0); ++n) {
    out[std::size_t(n)] = Eigen::Vector3d(r(n, 0), r(n, 1), r(n, 2));
    if (!out[std::size_t(n)].allFinite()) bad(std::string(name) + ": row " + std::to_string(n) + " is NaN or infinite");
  }
  return out;
}

// (M, K) integer indices into `count` points.
template <int K>
std::vector<std::array<int, K>> cells_from(const py::array& input, std::size_t count, const char* name,
                                           const char* what) {
  if (input.ndim() != 2 || input.shape(1) != K)
    bad(std::string(name) + ": expected an (M, " + std::to_string(K) + ") array of vertex indices");
  const char kind = input.dtype().kind();
  if (kind != 'i' && kind != 'u')
    bad(std::string(name) + ": dtype " + std::string(py::str(input.dtype())) + " is not an integer type");
  if (input.shape(0) == 0) bad(std::string(name) + ": no " + what + " (empty array)");
  check_allocation(double(input.shape(0)), 4.0 * K, std::string(name) + " (" + std::to_string(input.shape(0)) + " " + what + ")");
  py::array_t<std::int64_t, py::array::forcecast> a(input);
  auto r = a.unchecked<2>();
  std::vector<std::array<int, K>> out(std::size_t(a.shape(0)));
  for (py::ssize_t n = 0; n < a.shape(0); ++n)
    for (int c = 0; c < K; ++c) {
      const std::int64_t v = r(n, c);
      if (v < 0 || std::uint64_t(v) >= count)
        bad(std::string(name) + ": index " + std::to_string(v) + " in row " + std::to_string(n) +
            " is out of range for " + std::to_string(count) + " vertices");
      out[std::size_t(n)][std::size_t(c)] = int(v);
    }
  return out;
}

TriMesh surface_from(const py::array& vertices, const py::array& faces) {
  TriMesh mesh;
  mesh.vertices = points_from(vertices, "vertices");
  if (mesh.vertices.empty()) bad("vertices: no vertices (empty array)");
  mesh.triangles = cells_from<3>(faces, mesh.vertices.size(), "faces", "faces");
  return mesh;
}

py::dict sdm_dict(const Sdm& sdm) {
  const Grid& g = sdm.grid;
  // i fastest = Fortran order for shape (nx, ny, nz).
  py::array_t<double, py::array::f_style> values({py::ssize_t(g.size[0]), py::ssize_t(g.size[1]), py::ssize_t(g.size[2])});
  std::copy(sdm.values.begin(), sdm.values.end(), values.mutable_data());
  py::array_t<double> direction({py::ssize_t(3), py::ssize_t(3)});
  auto d = direction.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) d(r, c) = g.directions(r, c);
  py::dict out;
  out["values"] = values;
  out["spacing"] = py::make_tuple(g.spacing[0], g.spacing[1], g.spacing[2]);
  out["origin"] = py::make_tuple(g.origin[0], g.origin[1], g.origin[2]);
  out["direction"] = direction;
  return out;
}

py::dict mesh_dict(TetmeshResult& r) {
  py::dict out;
  out["points"] = points_array(r.mesh.vertices);
  out["tets"] = tets_array(r.mesh.tets);
  py::array_t<std::int64_t> labels(py::ssize_t(r.mesh.tets.size()));
  auto w = labels.mutable_unchecked<1>();
  for (std::size_t t = 0; t < r.mesh.tets.size(); ++t)
    w(py::ssize_t(t)) = r.mesh.tet_labels.empty() ? 1 : r.mesh.tet_labels[t];
  out["labels"] = labels;
  out["quality_json"] = format_quality_json("mesh", r.quality);
  out["sdm"] = sdm_dict(r.sdm);
  out["input_kind"] = r.input_kind;
  out["spacing"] = r.spacing;
  out["candidate_tets"] = r.candidate_tets;
  out["seconds"] = py::make_tuple(r.sdm_seconds, r.candidate_seconds, r.compress_seconds, r.quality_seconds);
  return out;
}

TetmeshOptions mesh_options(std::int64_t tets, double spacing, int levels, const std::string& measure, double gamma,
                            const std::string& name) {
  if (tets < 0) bad("tets: must be >= 0 (0: the candidate's default spacing), got " + std::to_string(tets));
  if (levels < 0 || levels > 8) bad("levels: must be in 0..8, got " + std::to_string(levels));
  if (!(gamma > 0) || !std::isfinite(gamma)) bad("gamma: must be > 0 and finite");
  if (!(spacing >= 0) || !std::isfinite(spacing)) bad("spacing_h: must be >= 0 and finite (0: default)");
  TetmeshOptions o;
  o.target_tets = std::size_t(tets);
  o.spacing = spacing;
  o.levels = levels;
  try {
    o.measure = parse_covariance_measure(measure);
  } catch (const InputError& e) {
    bad(std::string("measure: ") + e.what());
  }
  o.gamma = gamma;
  o.name = name;
  return o;
}

}  // namespace

PYBIND11_MODULE(_isotet, m) {
  m.doc() = "isotet's C++ extension; use the package `isotet` (its functions check and document the arguments).";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ResourceError& e) {
      PyErr_SetString(PyExc_MemoryError, e.what());
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const FormatError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const NumericalError& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    } catch (const Error& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });

  // For tests/python only: throws the library error `kind` so that the translation above is tested
  // for every type (NumericalError has no cheap input that provokes it).
  m.def("_throw_for_test", [](const std::string& kind, const std::string& message) {
    if (kind == "input") throw InputError(message);
    if (kind == "format") throw FormatError(message);
    if (kind == "io") throw IoError(message);
    if (kind == "numerical") throw NumericalError(message);
    if (kind == "resource") throw ResourceError(message);
    bad("kind: unknown error kind '" + kind + "'");
  });

  m.def(
      "mesh_volume",
      [](const py::array& array, const py::array_t<double, py::array::forcecast>& spacing,
         const py::array_t<double, py::array::forcecast>& origin,
         const py::array_t<double, py::array::forcecast>& direction, std::optional<double> label,
         std::optional<std::vector<double>> labels, std::optional<double> threshold, bool largest_component,
         std::int64_t tets, double spacing_h, int levels, const std::string& measure, double gamma, py::object progress) {
        if (label && labels) bad("label: give label or labels, not both");
        if (threshold && (label || labels)) bad("threshold: give a threshold or label(s), not both");
        if (label && !std::isfinite(*label)) bad("label: NaN or infinite");
        if (threshold && !std::isfinite(*threshold)) bad("threshold: NaN or infinite");
        TetmeshOptions o = mesh_options(tets, spacing_h, levels, measure, gamma, "array");
        o.label = label;
        o.threshold = threshold;
        o.largest_component = largest_component;
        const Volume volume = make_volume(array, make_grid(array, spacing, origin, direction), labels);
        if (!volume_is_mask(volume, o)) {
          bool negative = false;
          for (double v : volume.values) negative |= v < 0;
          if (!negative)
            bad("array: a float array is read as a signed distance map (negative inside) and this one has no "
                "negative value; for a mask (e.g. from nibabel's get_fdata()) pass threshold=0.5, label=… or "
                "array.astype(numpy.uint8)");
        }
        Progress p(progress);
        o.progress = p.fn();
        TetmeshResult r = run_released(p, [&] { return tetmesh_from_volume(volume, o); });
        return mesh_dict(r);
      },
      py::arg("array"), py::arg("spacing"), py::arg("origin"), py::arg("direction"), py::arg("label"),
      py::arg("labels"), py::arg("threshold"), py::arg("largest_component"), py::arg("tets"), py::arg("spacing_h"),
      py::arg("levels"), py::arg("measure"), py::arg("gamma"), py::arg("progress"));

  m.def(
      "mesh_surface",
      [](const py::array& vertices, const py::array& faces, std::int64_t tets, int resolution, double voxel_size,
         double spacing_h, int levels, const std::string& measure, double gamma, py::object progress) {
        if (resolution < 0 || resolution > 4096) bad("resolution: must be in 8..4096 (0: default), got " + std::to_string(resolution));
        if (resolution > 0 && resolution < 8) bad("resolution: must be in 8..4096 (0: default), got " + std::to_string(resolution));
        if (!(voxel_size >= 0) || !std::isfinite(voxel_size)) bad("voxel_size: must be >= 0 and finite (0: from resolution)");
        TetmeshOptions o = mesh_options(tets, spacing_h, levels, measure, gamma, "surface");
        o.resolution = resolution;
        o.voxel_size = voxel_size;
        const TriMesh surface = surface_from(vertices, faces);
        Progress p(progress);
        o.progress = p.fn();
        TetmeshResult r = run_released(p, [&] { return tetmesh_from_surface(surface, o); });
        return mesh_dict(r);
      },
      py::arg("vertices"), py::arg("faces"), py::arg("tets"), py::arg("resolution"), py::arg("voxel_size"),
      py::arg("spacing_h"), py::arg("levels"), py::arg("measure"), py::arg("gamma"), py::arg("progress"));

  m.def(
      "sdm_from_volume",
      [](const py::array& array, const py::array_t<double, py::array::forcecast>& spacing,
         const py::array_t<double, py::array::forcecast>& origin,
         const py::array_t<double, py::array::forcecast>& direction, std::optional<double> label,
         std::optional<std::vector<double>> labels, std::optional<double> threshold, bool largest_component, bool raw,
         py::object progress) {
        if (label && labels) bad("label: give label or labels, not both");
        if (threshold && (label || labels)) bad("threshold: give a threshold or label(s), not both");
        if (label && !std::isfinite(*label)) bad("label: NaN or infinite");
        if (threshold && !std::isfinite(*threshold)) bad("threshold: NaN or infinite");
        const Volume volume = make_volume(array, make_grid(array, spacing, origin, direction), labels);
        if (!label && !threshold && !labels && (volume.type == ScalarType::Float32 || volume.type == ScalarType::Float64))
          bad("array: a float volume needs threshold=… or label=… to say what the object is (or cast a 0/1 mask to an integer dtype)");
        SdmFromMaskOptions o;
        o.label = label;
        o.threshold = threshold;
        o.largest_component = largest_component;
        o.raw = raw;
        o.name = "array";
        Progress p(progress);
        o.progress = p.fn();
        const Sdm sdm = run_released(p, [&] { return sdm_from_mask(volume, o); });
        return sdm_dict(sdm);
      },
      py::arg("array"), py::arg("spacing"), py::arg("origin"), py::arg("direction"), py::arg("label"),
      py::arg("labels"), py::arg("threshold"), py::arg("largest_component"), py::arg("raw"), py::arg("progress"));

  m.def(
      "sdm_from_surface",
      [](const py::array& vertices, const py::array& faces, double voxel_size, int resolution, int padding,
         bool exact, py::object progress) {
        if (resolution < 8 || resolution > 4096) bad("resolution: must be in 8..4096, got " + std::to_string(resolution));
        if (!(voxel_size >= 0) || !std::isfinite(voxel_size)) bad("voxel_size: must be >= 0 and finite (0: from resolution)");
        if (padding < 0 || padding > 1024) bad("padding: must be in 0..1024 voxels, got " + std::to_string(padding));
        const TriMesh surface = surface_from(vertices, faces);
        SdmFromMeshOptions o;
        o.voxel_size = voxel_size;
        o.resolution = resolution;
        o.padding = padding;
        o.exact = exact;
        o.name = "surface";
        Progress p(progress);
        o.progress = p.fn();
        const Sdm sdm = run_released(p, [&] { return sdm_from_mesh(surface, o); });
        return sdm_dict(sdm);
      },
      py::arg("vertices"), py::arg("faces"), py::arg("voxel_size"), py::arg("resolution"), py::arg("padding"),
      py::arg("exact"), py::arg("progress"));

  m.def(
      "quality",
      [](const py::array& points, const py::array& tets, int histogram_bins) {
        if (histogram_bins < 1 || histogram_bins > 1800) bad("bins: must be in 1..1800, got " + std::to_string(histogram_bins));
        TetMesh mesh;
        mesh.vertices = points_from(points, "points");
        if (mesh.vertices.empty()) bad("points: no points (empty array)");
        mesh.tets = cells_from<4>(tets, mesh.vertices.size(), "tets", "tets");
        try {
          mesh.validate("tets");
        } catch (const FormatError& e) {
          bad(e.what());
        }
        QualityOptions o;
        o.histogram_bins = histogram_bins;
        QualityReport q;
        {
          py::gil_scoped_release release;
          q = compute_quality(mesh, o);
        }
        return format_quality_json("mesh", q);
      },
      py::arg("points"), py::arg("tets"), py::arg("bins"));
}
