#include "lib/report/fidelity.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "lib/core/error.h"
#include "lib/core/tet_mesh.h"
#include "lib/numerics/bvh.h"
#include "lib/numerics/marching_cubes.h"

namespace isotet {

namespace {

constexpr int kWeights[9][3] = {{7, 1, 1}, {1, 7, 1}, {1, 1, 7}, {4, 4, 1}, {4, 1, 4},
                                {1, 4, 4}, {5, 2, 2}, {2, 5, 2}, {2, 2, 5}};

// Neumaier's compensated sum in a fixed order: the mean does not depend on the thread count.
struct CompensatedSum {
  double sum = 0, compensation = 0;
  void add(double x) {
    const double t = sum + x;
    compensation += std::abs(sum) >= std::abs(x) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  double value() const { return sum + compensation; }
};

// Sample k of triangle t of `surface` (face_samples lists them in this order).
Eigen::Vector3d face_sample(const TriMesh& surface, std::size_t t, int k) {
  const auto& tri = surface.triangles[t];
  const auto& w = kWeights[k];
  return (w[0] * surface.vertices[std::size_t(tri[0])] + w[1] * surface.vertices[std::size_t(tri[1])] +
          w[2] * surface.vertices[std::size_t(tri[2])]) / 9.0;
}

// Triangles of `surface` per shared walk of the target's tree, and the reach of a group in units
// of its first sample's distance (below). Why 32 and 4: docs/decisions.md#report-grouped-distances.
constexpr std::size_t kGroupTriangles = 32;
constexpr double kGroupReach = 4.0;

// The distances of `surface`'s face samples to `target` (its BVH: `target_bvh`), sample by sample
// as face_samples lists them, without storing the samples (9 points of 24 bytes per triangle: 190 MB
// for the full dragon scan as reference). Nearby samples share one walk of the target's tree:
// `surface`'s triangles are taken in groups of kGroupTriangles consecutive slots of its own BVH's
// leaf order (spatially close), the first sample's closest triangle bounds every sample of the group
// (d(p) ≤ d(p, that triangle) = b_p), leaves_near lists the target's leaves within max b_p of the
// group's box once, and each sample searches only them with its own bound b_p. Exact: the closest
// triangle is never farther than the bound, and a leaf farther than it from the box is farther from
// every sample in it; the distances are the same as one full search per sample.
OneSidedDistance one_sided(const TriangleBvh& target_bvh, const TriMesh& target, const TriangleBvh& surface_bvh) {
  const TriMesh& surface = surface_bvh.mesh();
  const std::vector<int>& slots = surface_bvh.order();
  const std::size_t n_triangles = surface.triangles.size(), n_groups = (n_triangles + kGroupTriangles - 1) / kGroupTriangles;
  std::vector<double> d(9 * n_triangles);
#pragma omp parallel
  {
    TriangleBvh::LeafList leaves;
    std::vector<Eigen::Vector3d> points;
    std::vector<double> bounds;
#pragma omp for schedule(dynamic, 16)
    for (std::ptrdiff_t g = 0; g < std::ptrdiff_t(n_groups); ++g) {
      const std::size_t chunk_end = std::min(n_triangles, std::size_t(g + 1) * kGroupTriangles);
      for (std::size_t begin = std::size_t(g) * kGroupTriangles; begin < chunk_end;) {
        // The first sample's closest triangle; the group grows while its samples stay within
        // kGroupReach times that distance of the first sample, or within that triangle's longest
        // edge (a fine reference near a coarse mesh: its samples share the mesh's nearby leaves).
        const Eigen::Vector3d p0 = face_sample(surface, std::size_t(slots[begin]), 0);
        const TriangleBvh::Hit first = target_bvh.closest(p0);
        const auto& c = target.triangles[std::size_t(first.triangle)];
        const Eigen::Vector3d &a = target.vertices[std::size_t(c[0])], &b = target.vertices[std::size_t(c[1])],
                              &e = target.vertices[std::size_t(c[2])];
        const double size2 = std::max({(b - a).squaredNorm(), (e - b).squaredNorm(), (a - e).squaredNorm()});
        const double reach2 = std::max(kGroupReach * kGroupReach * first.squared_distance, size2);
        points.clear();
        std::size_t end = begin;
        for (; end < chunk_end; ++end) {
          const std::size_t size = points.size();
          bool near = true;
          for (int k = 0; k < 9; ++k) {
            points.push_back(face_sample(surface, std::size_t(slots[end]), k));
            near = near && (points.back() - p0).squaredNorm() <= reach2;
          }
          if (!near && end > begin) {
            points.resize(size);
            break;
          }
        }
        Eigen::Vector3d lo = points[0], hi = points[0];
        double group_bound = 0;
        bounds.resize(points.size());
        for (std::size_t j = 0; j < points.size(); ++j) {
          lo = lo.cwiseMin(points[j]);
          hi = hi.cwiseMax(points[j]);
          // (enlarged slightly, so that this triangle is found again when it is the closest)
          bounds[j] = squared_distance_to_triangle(points[j], a, b, e) * (1.0 + 1e-6) + std::numeric_limits<double>::min();
          group_bound = std::max(group_bound, bounds[j]);
        }
        target_bvh.leaves_near(lo, hi, group_bound, leaves);
        for (std::size_t j = 0; j < points.size(); ++j) {
          TriangleBvh::Hit hit = target_bvh.closest_among(points[j], leaves, bounds[j]);
          if (hit.triangle < 0) hit = target_bvh.closest(points[j]);  // (the bound's rounding: never expected)
          d[9 * std::size_t(slots[begin + j / 9]) + j % 9] = std::sqrt(hit.squared_distance);
        }
        begin = end;
      }
    }
  }
  OneSidedDistance r;
  r.samples = d.size();
  CompensatedSum sum;
  std::size_t farthest = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d[i] > r.max) {
      r.max = d[i];
      farthest = i;
    }
    sum.add(d[i]);
  }
  if (!d.empty()) {
    r.max_at = face_sample(surface, farthest / 9, int(farthest % 9));
    r.max_closest = target_bvh.closest(r.max_at).point;
  }
  r.mean = d.empty() ? 0.0 : sum.value() / double(d.size());
  r.p999 = nearest_rank_quantile(d, 0.999);
  return r;
}

}  // namespace

std::vector<Eigen::Vector3d> face_samples(const TriMesh& surface) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(9 * surface.triangles.size());
  for (std::size_t t = 0; t < surface.triangles.size(); ++t)
    for (int k = 0; k < 9; ++k) out.push_back(face_sample(surface, t, k));
  return out;
}

double nearest_rank_quantile(std::vector<double>& values, double q) {
  if (values.empty()) return 0.0;
  const std::size_t n = values.size();
  std::size_t rank = std::size_t(std::ceil(q * double(n)));  // 1-based
  rank = std::clamp<std::size_t>(rank, 1, n);
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(rank - 1), values.end());
  return values[rank - 1];
}

double enclosed_volume(const TriMesh& surface) {
  CompensatedSum sum;
  for (const auto& t : surface.triangles)
    sum.add(surface.vertices[t[0]].dot(surface.vertices[t[1]].cross(surface.vertices[t[2]])));
  return sum.value() / 6.0;
}

SurfaceFidelity surface_fidelity(const TriMesh& boundary, double mesh_volume, const TriMesh& reference,
                                 const FidelityOptions& options) {
  boundary.validate("mesh boundary");
  reference.validate("reference surface");
  if (reference.triangles.empty()) throw InputError("reference surface: no triangles");
  if (boundary.triangles.empty()) throw InputError("mesh boundary: no triangles");
  const TriangleBvh boundary_bvh(boundary), reference_bvh(reference);
  SurfaceFidelity f;
  f.computed = true;
  f.mesh_to_reference = one_sided(reference_bvh, reference, boundary_bvh);
  f.reference_to_mesh = one_sided(boundary_bvh, boundary, reference_bvh);
  f.hausdorff = std::max(f.mesh_to_reference.max, f.reference_to_mesh.max);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& t : reference.triangles)
    for (int v : t) {
      lo = lo.cwiseMin(reference.vertices[v]);
      hi = hi.cwiseMax(reference.vertices[v]);
    }
  f.diagonal = (hi - lo).norm();
  f.mesh_volume = mesh_volume;
  f.reference_volume = std::isnan(options.reference_volume) ? enclosed_volume(reference) : options.reference_volume;
  f.volume_error = f.reference_volume != 0 ? (mesh_volume - f.reference_volume) / std::abs(f.reference_volume) : 0.0;
  f.voxel_size = options.voxel_size;
  const SurfaceTopology mt = surface_topology(boundary.triangles), rt = surface_topology(reference.triangles);
  f.mesh_components = mt.components;
  f.mesh_euler = mt.euler_characteristic;
  f.reference_components = rt.components;
  f.reference_euler = rt.euler_characteristic;
  f.topology_kept = mt.components == rt.components && mt.euler_characteristic == rt.euler_characteristic;
  return f;
}

namespace {

// True when a sample on the grid's border is inside (Φ < 0): the object is cut by the grid's box.
bool cut_by_border(const Sdm& sdm) {
  const auto& n = sdm.grid.size;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const bool border = i == 0 || j == 0 || k == 0 || i == n[0] - 1 || j == n[1] - 1 || k == n[2] - 1;
        if (border && sdm.at(i, j, k) < 0.0) return true;
      }
  return false;
}

// The SDM of the object cut by the voxel box (the samples' cubes: half a spacing beyond the border
// samples), on the grid grown by one sample per side: max(Φ, box distance), Φ beyond the grid the
// nearest sample's. The zero level of that is the cut object's closed surface, its cap faces on the
// voxel box, so it encloses the voxels' volume there (the mask's reference volume).
Sdm capped_by_voxel_box(const Sdm& sdm) {
  const Grid& g = sdm.grid;
  Sdm out;
  out.grid = g;
  for (int a = 0; a < 3; ++a) out.grid.size[std::size_t(a)] = g.size[std::size_t(a)] + 2;
  out.grid.origin = g.world(-1, -1, -1);
  out.values.resize(out.grid.sample_count());
  for (int k = 0; k < out.grid.size[2]; ++k)
    for (int j = 0; j < out.grid.size[1]; ++j)
      for (int i = 0; i < out.grid.size[0]; ++i) {
        const std::array<int, 3> u{i - 1, j - 1, k - 1};
        Eigen::Vector3d d;  // per axis: the signed distance beyond the box's slab, world units
        std::array<int, 3> c{};
        for (int a = 0; a < 3; ++a) {
          const int n = g.size[std::size_t(a)];
          const double q = double(u[std::size_t(a)]);
          d[a] = (std::max(-0.5 - q, q - (n - 0.5))) * g.spacing[a];
          c[std::size_t(a)] = std::clamp(u[std::size_t(a)], 0, n - 1);
        }
        const double box = d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
        out.at(i, j, k) = std::max(sdm.at(c[0], c[1], c[2]), box);
      }
  return out;
}

}  // namespace

TriMesh sdm_zero_level(const Sdm& sdm) {
  IsoSurfaceOptions o;
  o.clamp = 1e-6;  // distinct vertices where the level passes through a sample (0 would merge them)
  sdm.validate("sdm zero level");
  if (cut_by_border(sdm)) return iso_surface(capped_by_voxel_box(sdm), o);
  return iso_surface(sdm, o);
}

}  // namespace isotet
