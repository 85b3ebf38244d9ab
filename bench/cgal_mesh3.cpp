// CGAL Mesh_3 peer for the benchmarks: see cgal_mesh3.h.
#include "bench/cgal_mesh3.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/ImageIO.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_3/initialize_triangulation_from_labeled_image.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Polyhedral_mesh_domain_3.h>
#include <CGAL/Polyhedral_mesh_domain_with_features_3.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/make_mesh_3.h>
#include <CGAL/version.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <ctime>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "bench/bench_clock.h"
#include "lib/core/error.h"

namespace isotet::bench {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;
using PolyDomain = CGAL::Polyhedral_mesh_domain_3<SurfaceMesh, K>;
using FeatureDomain = CGAL::Polyhedral_mesh_domain_with_features_3<K, SurfaceMesh>;

// The complex of a domain: with features it also records the corners and curves it protects.
template <class Tr, class Domain, bool kFeatures>
struct ComplexOf {
  using type = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
};
template <class Tr, class Domain>
struct ComplexOf<Tr, Domain, true> {
  using type = CGAL::Mesh_complex_3_in_triangulation_3<Tr, typename Domain::Corner_index, typename Domain::Curve_index>;
};
using ImageDomain = CGAL::Labeled_mesh_domain_3<K>;

void check_options(const CgalMeshOptions& o) {
  const std::string& n = o.name;
  if (o.target_tets == 0 && !(o.size > 0) ) throw InputError(n + ": CGAL Mesh_3 needs a target tet count or a size > 0");
  if (o.size_trials < 1) throw InputError(n + ": CGAL size_trials must be >= 1");
  if (!(o.first_size >= 0)) throw InputError(n + ": CGAL first_size must be >= 0");
  if (!(o.size_tolerance >= 0)) throw InputError(n + ": CGAL size_tolerance must be >= 0");
  if (!(o.facet_angle > 0 && o.facet_angle <= 30)) throw InputError(n + ": CGAL facet_angle must be in (0, 30] degrees");
  if (!(o.facet_distance_ratio > 0)) throw InputError(n + ": CGAL facet_distance_ratio must be > 0");
  if (!(o.cell_radius_edge_ratio >= 2)) throw InputError(n + ": CGAL cell_radius_edge_ratio must be >= 2");
  if (!(o.weights_sigma >= 0)) throw InputError(n + ": CGAL weights_sigma must be >= 0");
  if (!(o.feature_angle > 0 && o.feature_angle < 180)) throw InputError(n + ": CGAL feature_angle must be in (0, 180) degrees");
}

std::string criteria_line(const CgalMeshOptions& o, double s) {
  std::string c = (o.protect_features ? "detect_features(" + fmt("%g", o.feature_angle) + "), edge_size " + fmt("%.4g", s) + ", " : std::string()) +
                  "facet_angle " + fmt("%g", o.facet_angle) + ", facet_size = cell_size " + fmt("%.4g", s) +
                  ", facet_distance " + fmt("%.4g", o.facet_distance_ratio * s) + ", cell_radius_edge_ratio " +
                  fmt("%g", o.cell_radius_edge_ratio);
  c += o.perturb ? ", perturb (time_limit " + fmt("%g", o.perturb_time_limit) + ", sliver_bound " +
                       fmt("%g", o.perturb_sliver_bound) + ")"
                 : ", no perturb";
  c += o.exude ? ", exude (time_limit " + fmt("%g", o.exude_time_limit) + ", sliver_bound " +
                     fmt("%g", o.exude_sliver_bound) + ")"
               : ", no exude";
  return c;
}

// Refine (size search) + perturb + exude on any Mesh_3 domain; `to_world` maps CGAL points. With
// `init` (a callable (C3t3&, const Criteria&)), each refinement starts from the points it inserts
// (CGAL::refine_mesh_3) instead of make_mesh_3's own initial points.
template <bool kFeatures = false, class Domain, class ToWorld, class Init = std::nullptr_t>
CgalMeshResult mesh_domain(const Domain& domain, double domain_volume, const CgalMeshOptions& o,
                           const ToWorld& to_world, const Init& init = nullptr) {
  using Tr = typename CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
  using C3t3 = typename ComplexOf<Tr, Domain, kFeatures>::type;
  using Criteria = CGAL::Mesh_criteria_3<Tr>;
  namespace p = CGAL::parameters;

  auto log = [&](const std::string& s) {
    if (o.log) o.log(s);
  };
  auto refine = [&](double s, C3t3& out) {
    if constexpr (kFeatures) {
      Criteria criteria(p::edge_size = s, p::facet_angle = o.facet_angle, p::facet_size = s,
                        p::facet_distance = o.facet_distance_ratio * s,
                        p::cell_radius_edge_ratio = o.cell_radius_edge_ratio, p::cell_size = s);
      out = CGAL::make_mesh_3<C3t3>(domain, criteria, p::no_perturb(), p::no_exude());
    } else {
      Criteria criteria(p::facet_angle = o.facet_angle, p::facet_size = s,
                        p::facet_distance = o.facet_distance_ratio * s,
                        p::cell_radius_edge_ratio = o.cell_radius_edge_ratio, p::cell_size = s);
      if constexpr (std::is_same_v<Init, std::nullptr_t>) {
        out = CGAL::make_mesh_3<C3t3>(domain, criteria, p::no_perturb(), p::no_exude());
      } else {
        out.clear();
        init(out, criteria);
        CGAL::refine_mesh_3(out, domain, criteria, p::no_perturb(), p::no_exude());
      }
    }
  };

  CgalMeshResult r;
  C3t3 best;
  double best_size = 0, best_err = 1e300, best_wall = 0, best_cpu = 0;
  if (o.target_tets == 0) {
    const auto t = Clock::now();
    const double c = cpu_now();
    refine(o.size, best);
    best_size = o.size;
    best_wall = since(t);
    best_cpu = cpu_now() - c;
    r.trials = 1;
    log("CGAL refine size " + fmt("%.4g", o.size) + ": " + std::to_string(best.number_of_cells_in_complex()) +
        " tets, " + fmt("%.1f", best_wall) + " s");
  } else {
    const double n = double(o.target_tets);
    double s = o.first_size > 0 ? o.first_size : std::cbrt(5.0 * domain_volume / n);
    double prev_s = 0, prev_t = 0, total_wall = 0;
    for (int trial = 0; trial < o.size_trials; ++trial) {
      C3t3 cur;
      const auto t = Clock::now();
      const double c = cpu_now();
      refine(s, cur);
      const double wall = since(t), cpu = cpu_now() - c;
      total_wall += wall;
      ++r.trials;
      const double tets = double(cur.number_of_cells_in_complex());
      log("CGAL trial " + std::to_string(trial + 1) + ": size " + fmt("%.4g", s) + " -> " + fmt("%.0f", tets) +
          " tets (target " + fmt("%.0f", n) + "), " + fmt("%.1f", wall) + " s");
      const double err = tets > 0 ? std::abs(std::log(tets / n)) : 1e300;
      if (err < best_err) {
        best_err = err;
        best.swap(cur);
        best_size = s;
        best_wall = wall;
        best_cpu = cpu;
      }
      if (tets > 0 && std::abs(tets / n - 1) <= o.size_tolerance) break;
      double e = 2.5;
      if (prev_t > 0 && tets > 0 && prev_s != s && prev_t != tets)
        e = std::clamp(-std::log(tets / prev_t) / std::log(s / prev_s), 1.0, 3.5);
      prev_s = s;
      prev_t = tets;
      s = tets > 0 ? s * std::pow(tets / n, 1.0 / e) : s / 2;
    }
    r.search_seconds = total_wall - best_wall;
  }
  if (best.number_of_cells_in_complex() == 0)
    throw InputError(o.name + ": CGAL Mesh_3 produced no tets (domain empty or size too large)");
  r.size = best_size;
  r.refine_seconds = best_wall;
  r.criteria = criteria_line(o, best_size);
  double cpu = best_cpu;
  if (o.perturb) {
    const auto t = Clock::now();
    const double c = cpu_now();
    CGAL::perturb_mesh_3(best, domain, p::time_limit = o.perturb_time_limit, p::sliver_bound = o.perturb_sliver_bound);
    r.perturb_seconds = since(t);
    cpu += cpu_now() - c;
    log("CGAL perturb: " + fmt("%.1f", r.perturb_seconds) + " s");
  }
  if (o.exude) {
    const auto t = Clock::now();
    const double c = cpu_now();
    CGAL::exude_mesh_3(best, p::time_limit = o.exude_time_limit, p::sliver_bound = o.exude_sliver_bound);
    r.exude_seconds = since(t);
    cpu += cpu_now() - c;
    log("CGAL exude: " + fmt("%.1f", r.exude_seconds) + " s");
  }
  r.seconds = r.refine_seconds + r.perturb_seconds + r.exude_seconds;
  r.cpu_seconds = cpu;

  // C3t3 → TetMesh.
  using VertexHandle = typename Tr::Vertex_handle;
  std::unordered_map<VertexHandle, int> index;
  const auto& tr = best.triangulation();
  auto point_of = tr.geom_traits().construct_point_3_object();
  TetMesh& m = r.mesh;
  m.tets.reserve(best.number_of_cells_in_complex());
  m.tet_labels.reserve(best.number_of_cells_in_complex());
  for (auto c = best.cells_in_complex_begin(); c != best.cells_in_complex_end(); ++c) {
    std::array<int, 4> t{};
    for (int i = 0; i < 4; ++i) {
      const VertexHandle v = c->vertex(i);
      auto it = index.find(v);
      if (it == index.end()) {
        const auto& q = point_of(v->point());
        it = index.emplace(v, int(m.vertices.size())).first;
        m.vertices.push_back(to_world(Eigen::Vector3d(CGAL::to_double(q.x()), CGAL::to_double(q.y()),
                                                      CGAL::to_double(q.z()))));
      }
      t[std::size_t(i)] = it->second;
    }
    if (six_signed_volume(m.vertices[std::size_t(t[0])], m.vertices[std::size_t(t[1])],
                          m.vertices[std::size_t(t[2])], m.vertices[std::size_t(t[3])]) < 0)
      std::swap(t[2], t[3]);
    m.tets.push_back(t);
    m.tet_labels.push_back(int(best.subdomain_index(c)));
  }
  log("CGAL mesh: " + std::to_string(m.vertices.size()) + " vertices, " + std::to_string(m.tets.size()) + " tets, " +
      fmt("%.1f", r.seconds) + " s wall, " + fmt("%.1f", r.cpu_seconds) + " s CPU");
  return r;
}

// 1D Gaussian blur along one axis of a float image (edge samples replicated). Serial: it is
// cheap, and bench_paper runs CGAL in a forked child, where OpenMP is not safe to start.
void blur_axis(std::vector<float>& a, const std::array<int, 3>& n, int axis, double sigma) {
  const int radius = std::max(1, int(std::ceil(3 * sigma)));
  std::vector<double> w(std::size_t(2 * radius + 1));
  double sum = 0;
  for (int k = -radius; k <= radius; ++k) sum += w[std::size_t(k + radius)] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (double& x : w) x /= sum;
  const std::size_t stride = axis == 0 ? 1 : axis == 1 ? std::size_t(n[0]) : std::size_t(n[0]) * std::size_t(n[1]);
  const int len = n[std::size_t(axis)];
  const std::size_t lines = a.size() / std::size_t(len);
  std::vector<float> out(a.size());
  for (long long l = 0; l < (long long)lines; ++l) {
    // line l: its first sample
    std::size_t base;
    const std::size_t ll = std::size_t(l);
    if (axis == 0) base = ll * std::size_t(n[0]);
    else if (axis == 1) base = (ll / std::size_t(n[0])) * std::size_t(n[0]) * std::size_t(n[1]) + ll % std::size_t(n[0]);
    else base = ll;
    for (int i = 0; i < len; ++i) {
      double v = 0;
      for (int k = -radius; k <= radius; ++k) {
        const int j = std::clamp(i + k, 0, len - 1);
        v += w[std::size_t(k + radius)] * a[base + std::size_t(j) * stride];
      }
      out[base + std::size_t(i) * stride] = float(v);
    }
  }
  a.swap(out);
}

// generate_label_weights without ITK, for any number of labels (cgal_mesh3.h): max over every label
// present of its 0/255 indicator blurred by blur_axis (σ in voxels), each blur on the label's box
// grown by the blur's radius (the whole-volume blur there, 0 beyond), rounded once at the end.
std::vector<unsigned char> label_weights(const std::vector<int>& labels, const std::array<int, 3>& n, int max_label,
                                         double sigma) {
  const int radius = std::max(1, int(std::ceil(3 * sigma)));  // blur_axis's
  std::vector<std::array<int, 6>> box(std::size_t(max_label) + 1, {n[0], n[1], n[2], -1, -1, -1});
  std::size_t at = 0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i, ++at) {
        auto& b = box[std::size_t(labels[at])];
        const int ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          b[std::size_t(a)] = std::min(b[std::size_t(a)], ijk[a]);
          b[std::size_t(a) + 3] = std::max(b[std::size_t(a) + 3], ijk[a]);
        }
      }
  std::vector<float> best(labels.size(), 0.f);
  for (int label = 0; label <= max_label; ++label) {
    const auto& b = box[std::size_t(label)];
    if (b[3] < 0) continue;  // absent
    std::array<int, 3> lo{}, m{};
    for (std::size_t a = 0; a < 3; ++a) {
      lo[a] = std::max(0, b[a] - radius);
      m[a] = std::min(n[a] - 1, b[a + 3] + radius) - lo[a] + 1;
    }
    std::vector<float> crop(std::size_t(m[0]) * std::size_t(m[1]) * std::size_t(m[2]));
    auto volume_index = [&](int i, int j, int k) {
      return std::size_t(lo[0] + i) + std::size_t(n[0]) * (std::size_t(lo[1] + j) + std::size_t(n[1]) * std::size_t(lo[2] + k));
    };
    std::size_t c = 0;
    for (int k = 0; k < m[2]; ++k)
      for (int j = 0; j < m[1]; ++j)
        for (int i = 0; i < m[0]; ++i, ++c) crop[c] = labels[volume_index(i, j, k)] == label ? 255.f : 0.f;
    for (int axis = 0; axis < 3; ++axis)
      if (n[std::size_t(axis)] > 1) blur_axis(crop, m, axis, sigma);
    c = 0;
    for (int k = 0; k < m[2]; ++k)
      for (int j = 0; j < m[1]; ++j)
        for (int i = 0; i < m[0]; ++i, ++c) {
          float& w = best[volume_index(i, j, k)];
          w = std::max(w, crop[c]);
        }
  }
  std::vector<unsigned char> out(best.size());
  for (std::size_t i = 0; i < best.size(); ++i) out[i] = static_cast<unsigned char>(std::lround(std::clamp(best[i], 0.f, 255.f)));
  return out;
}

}  // namespace

std::string cgal_version() { return std::string("CGAL ") + CGAL_VERSION_STR; }

CgalMeshResult cgal_mesh_surface(const TriMesh& surface, const CgalMeshOptions& options) {
  check_options(options);
  surface.validate(options.name);
  if (surface.triangles.empty()) throw InputError(options.name + ": CGAL Mesh_3 needs a non-empty surface");
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> vi;
  vi.reserve(surface.vertices.size());
  for (const auto& v : surface.vertices) vi.push_back(sm.add_vertex(K::Point_3(v.x(), v.y(), v.z())));
  double volume = 0;
  for (const auto& t : surface.triangles) {
    if (sm.add_face(vi[std::size_t(t[0])], vi[std::size_t(t[1])], vi[std::size_t(t[2])]) == SurfaceMesh::null_face())
      throw InputError(options.name + ": the surface is not an oriented 2-manifold (CGAL Surface_mesh refused a face)");
    volume += surface.vertices[std::size_t(t[0])].dot(
                  surface.vertices[std::size_t(t[1])].cross(surface.vertices[std::size_t(t[2])])) / 6;
  }
  if (!CGAL::is_closed(sm)) throw InputError(options.name + ": the surface is not closed (CGAL needs a closed polyhedron)");
  auto identity = [](const Eigen::Vector3d& p) { return p; };
  if (options.protect_features) {
    FeatureDomain domain(sm);
    domain.detect_features(options.feature_angle);
    return mesh_domain<true>(domain, std::abs(volume), options, identity);
  }
  PolyDomain domain(sm);
  return mesh_domain(domain, std::abs(volume), options, identity);
}

CgalMeshResult cgal_mesh_mask(const Volume& volume, const CgalMeshOptions& options) {
  check_options(options);
  volume.validate(options.name);
  const Grid& g = volume.grid;
  if (g.sample_count() == 0) throw InputError(options.name + ": CGAL Mesh_3 needs a non-empty volume");
  _image* im = _createImage(std::size_t(g.size[0]), std::size_t(g.size[1]), std::size_t(g.size[2]), 1, g.spacing.x(),
                            g.spacing.y(), g.spacing.z(), 1, WK_FIXED, SGN_UNSIGNED);
  if (im == nullptr) throw ResourceError(options.name + ": CGAL could not allocate the label image");
  CGAL::Image_3 image(im);  // owns im
  auto* data = static_cast<unsigned char*>(im->data);
  std::size_t inside = 0;
  for (std::size_t i = 0; i < volume.values.size(); ++i) {
    const double v = volume.values[i];
    const bool in = options.label ? v == *options.label : options.threshold ? v >= *options.threshold : v != 0;
    data[i] = in ? 1 : 0;  // Image_3 data: x fastest, like Grid::index
    inside += in;
  }
  if (inside == 0) throw InputError(options.name + ": no object voxels for CGAL's labeled image");
  const double voxel_volume = g.spacing.prod();

  CGAL::Image_3 weights;
  if (options.weights_sigma > 0) {
    // generate_label_weights without ITK: labels {0, 1}; weight = max over labels of the
    // label's 0/255 indicator blurred by a Gaussian = max(b, 255 − b) with b the object's.
    std::vector<float> b(volume.values.size());
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = data[i] ? 255.f : 0.f;
    for (int axis = 0; axis < 3; ++axis)
      if (g.size[std::size_t(axis)] > 1) blur_axis(b, g.size, axis, options.weights_sigma);
    _image* wim = _createImage(std::size_t(g.size[0]), std::size_t(g.size[1]), std::size_t(g.size[2]), 1,
                               g.spacing.x(), g.spacing.y(), g.spacing.z(), 1, WK_FIXED, SGN_UNSIGNED);
    if (wim == nullptr) throw ResourceError(options.name + ": CGAL could not allocate the weights image");
    auto* wd = static_cast<unsigned char*>(wim->data);
    for (std::size_t i = 0; i < b.size(); ++i) {
      const float x = std::clamp(b[i], 0.f, 255.f);
      wd[i] = static_cast<unsigned char>(std::lround(std::max(x, 255.f - x)));
    }
    weights = CGAL::Image_3(wim);
  }
  namespace p = CGAL::parameters;
  ImageDomain domain = weights.is_valid()
                           ? ImageDomain::create_labeled_image_mesh_domain(image, p::weights = weights,
                                                                           p::relative_error_bound = 1e-6)
                           : ImageDomain::create_labeled_image_mesh_domain(image, p::relative_error_bound = 1e-6);
  // CGAL meshes in index·spacing coordinates (translation 0); map to the world.
  const Eigen::Vector3d origin = g.origin;
  const Eigen::Matrix3d dirs = g.directions;
  return mesh_domain(domain, double(inside) * voxel_volume, options,
                     [origin, dirs](const Eigen::Vector3d& q) -> Eigen::Vector3d { return origin + dirs * q; });
}

CgalMeshResult cgal_mesh_labels(const Volume& volume, const CgalMeshOptions& options) {
  check_options(options);
  volume.validate(options.name);
  const Grid& g = volume.grid;
  if (g.sample_count() == 0) throw InputError(options.name + ": CGAL Mesh_3 needs a non-empty volume");
  const auto start = Clock::now();
  // The image padded by one voxel of 0 on every side (see the header): padded (i, j, k) = voxel (i−1, j−1, k−1).
  const std::array<int, 3> n{g.size[0] + 2, g.size[1] + 2, g.size[2] + 2};
  std::vector<int> labels(std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]), 0);
  int max_label = 0;
  std::size_t inside = 0;
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i) {
        const double v = volume.values[g.index(i, j, k)];
        if (!(v >= 0 && v <= 65535 && v == std::floor(v)))
          throw InputError(options.name + ": CGAL's labeled image needs integer labels in 0..65535 (voxel " +
                           std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) + " holds " + fmt("%g", v) + ")");
        const int label = int(v);
        labels[std::size_t(i + 1) + std::size_t(n[0]) * (std::size_t(j + 1) + std::size_t(n[1]) * std::size_t(k + 1))] = label;
        max_label = std::max(max_label, label);
        inside += label != 0;
      }
  if (inside == 0) throw InputError(options.name + ": no labelled voxels for CGAL's labeled image");
  const bool bytes = max_label <= 255;  // uint8, else uint16
  _image* im = _createImage(std::size_t(n[0]), std::size_t(n[1]), std::size_t(n[2]), 1, g.spacing.x(),
                            g.spacing.y(), g.spacing.z(), bytes ? 1 : 2, WK_FIXED, SGN_UNSIGNED);
  if (im == nullptr) throw ResourceError(options.name + ": CGAL could not allocate the label image");
  CGAL::Image_3 image(im);  // owns im
  for (std::size_t i = 0; i < labels.size(); ++i) {  // Image_3 data: x fastest, like Grid::index
    if (bytes) static_cast<unsigned char*>(im->data)[i] = static_cast<unsigned char>(labels[i]);
    else static_cast<unsigned short*>(im->data)[i] = static_cast<unsigned short>(labels[i]);
  }
  CGAL::Image_3 weights;
  if (options.weights_sigma > 0) {
    const std::vector<unsigned char> w = label_weights(labels, n, max_label, options.weights_sigma);
    _image* wim = _createImage(std::size_t(n[0]), std::size_t(n[1]), std::size_t(n[2]), 1,
                               g.spacing.x(), g.spacing.y(), g.spacing.z(), 1, WK_FIXED, SGN_UNSIGNED);
    if (wim == nullptr) throw ResourceError(options.name + ": CGAL could not allocate the weights image");
    std::copy(w.begin(), w.end(), static_cast<unsigned char*>(wim->data));
    weights = CGAL::Image_3(wim);
  }
  labels = std::vector<int>();
  namespace p = CGAL::parameters;
  ImageDomain domain = weights.is_valid()
                           ? ImageDomain::create_labeled_image_mesh_domain(image, p::weights = weights,
                                                                           p::relative_error_bound = 1e-6)
                           : ImageDomain::create_labeled_image_mesh_domain(image, p::relative_error_bound = 1e-6);
  const double domain_seconds = since(start);
  if (options.log) options.log("CGAL labeled image: " + std::to_string(inside) + " labelled voxels, labels up to " +
                               std::to_string(max_label) + (bytes ? " (uint8)" : " (uint16)") + ", domain " +
                               fmt("%.1f", domain_seconds) + " s");
  const Eigen::Vector3d origin = g.origin - g.index_to_world() * Eigen::Vector3d::Ones();  // of padded voxel (0, 0, 0)
  const Eigen::Matrix3d dirs = g.directions;
  auto to_world = [origin, dirs](const Eigen::Vector3d& q) -> Eigen::Vector3d { return origin + dirs * q; };
  const double volume_of_labels = double(inside) * g.spacing.prod();
  CgalMeshResult r;
  if (options.image_initialization) {
    // One seed per connected component of every label (CGAL's initialize_triangulation_from_labeled_image,
    // as in its example mesh_3D_image_with_image_initialization.cpp): make_mesh_3's random initial
    // points miss components (example_seg_dicom: the two humeri, labels 69 and 70, ~10K voxels each).
    auto init = [&](auto& c3t3, const auto& criteria) {
      if (bytes) initialize_triangulation_from_labeled_image(c3t3, domain, image, criteria, static_cast<unsigned char>(0));
      else initialize_triangulation_from_labeled_image(c3t3, domain, image, criteria, static_cast<unsigned short>(0));
    };
    r = mesh_domain(domain, volume_of_labels, options, to_world, init);
  } else {
    r = mesh_domain(domain, volume_of_labels, options, to_world);
  }
  r.domain_seconds = domain_seconds;
  return r;
}

}  // namespace isotet::bench
