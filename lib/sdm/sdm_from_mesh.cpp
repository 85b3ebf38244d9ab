#include "lib/sdm/sdm_from_mesh.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "lib/numerics/bvh.h"
#include "lib/core/error.h"
#include "lib/core/huge_pages.h"
#include "lib/core/memory_limit.h"
#include "lib/numerics/winding_number.h"

namespace isotet {

namespace {

constexpr float kFar = std::numeric_limits<float>::infinity();
// Bytes per sample while computing: output double, EDT float, triangle int32, sign.
constexpr double kBytesPerSample = 8 + 4 + 4 + 1;

// Throws InputError unless the mesh has faces, valid indices and finite vertices.
void check_mesh(const TriMesh& mesh, const std::string& name) {
  if (mesh.vertices.empty()) throw InputError(name + ": mesh has no vertices");
  if (mesh.triangles.empty()) throw InputError(name + ": mesh has no faces");
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (!mesh.vertices[v].allFinite())
      throw InputError(name + ": vertex " + std::to_string(v) + " is NaN or infinite");
  const int n = int(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int index : mesh.triangles[t])
      if (index < 0 || index >= n)
        throw InputError(name + ": face " + std::to_string(t) + " refers to vertex " + std::to_string(index) +
                         ", outside 0.." + std::to_string(n - 1));
}

// Grid over the bounding box of the referenced vertices plus padding; refuses oversized grids.
Grid grid_for(const TriMesh& mesh, const SdmFromMeshOptions& o) {
  if (!(o.voxel_size >= 0) || !std::isfinite(o.voxel_size))
    throw InputError(o.name + ": voxel size must be positive and finite");
  if (o.voxel_size == 0 && o.resolution < 1) throw InputError(o.name + ": resolution must be at least 1");
  if (o.padding < 0) throw InputError(o.name + ": padding must be >= 0");
  if (!(o.band >= 1) || !std::isfinite(o.band)) throw InputError(o.name + ": band must be at least 1 voxel");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& f : mesh.triangles)
    for (int v : f) lo = lo.cwiseMin(mesh.vertices[v]), hi = hi.cwiseMax(mesh.vertices[v]);
  const double extent = (hi - lo).maxCoeff();
  const double h = o.voxel_size > 0 ? o.voxel_size : extent / o.resolution;
  if (!(h > 0) || !std::isfinite(h))
    throw InputError(o.name + ": mesh has zero extent; give a voxel size");
  Grid grid;
  grid.spacing = Eigen::Vector3d::Constant(h);
  grid.origin = lo - Eigen::Vector3d::Constant(o.padding * h);
  double count = 1;
  for (int axis = 0; axis < 3; ++axis) {
    const double cells = std::ceil((hi[axis] - lo[axis]) / h - 1e-9);
    const double samples = std::max(0.0, cells) + 1 + 2.0 * o.padding;
    count *= samples;
    grid.size[axis] = samples < 2e9 ? int(samples) : -1;
  }
  char what[200];
  std::snprintf(what, sizeof what, "%s: SDM of %.0fx%.0fx%.0f samples at voxel %g", o.name.c_str(),
                std::ceil((hi[0] - lo[0]) / h) + 1 + 2.0 * o.padding, std::ceil((hi[1] - lo[1]) / h) + 1 + 2.0 * o.padding,
                std::ceil((hi[2] - lo[2]) / h) + 1 + 2.0 * o.padding, h);
  check_allocation(count, kBytesPerSample, what);
  if (count >= double(std::numeric_limits<int>::max()) || grid.size[0] < 0 || grid.size[1] < 0 || grid.size[2] < 0)
    throw ResourceError(std::string(what) + ": more than 2^31 samples");
  return grid;
}

// Sets sq[s] = 0 at the grid sample nearest to each point of a lattice on every triangle (the
// others keep their value). Returns, in voxels, how far a surface point can be from a marked
// sample: √3/2 (rounding to the nearest sample) plus the lattice's covering radius, which is at
// most its longest edge / √3 (the circumradius of an acute triangle, half the longest edge
// otherwise). The lattice edges are at most h/2, so the result is at most 1.155.
double mark_surface_samples(const TriMesh& mesh, const Grid& grid, std::vector<float>& sq) {
  const double inv_h = 1.0 / grid.spacing[0];
  auto mark = [&](const Eigen::Vector3d& x) {
    const Eigen::Vector3d c = (x - grid.origin) * inv_h;
    int ijk[3];
    for (int axis = 0; axis < 3; ++axis)
      ijk[axis] = std::clamp(int(std::lround(c[axis])), 0, grid.size[axis] - 1);
    sq[grid.index(ijk[0], ijk[1], ijk[2])] = 0.0f;
  };
  double longest_lattice_edge = 0;  // in voxels
  for (const auto& f : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const Eigen::Vector3d& b = mesh.vertices[f[1]];
    const Eigen::Vector3d& c = mesh.vertices[f[2]];
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()}) * inv_h;
    const int n = std::max(1, int(std::ceil(2 * longest)));
    longest_lattice_edge = std::max(longest_lattice_edge, longest / n);
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n - i; ++j)
        mark(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
  }
  return (std::sqrt(3.0) / 2 + longest_lattice_edge / std::sqrt(3.0)) * (1 + 1e-6) + 1e-6;
}

// 1-D lower envelope of parabolas (Felzenszwalb & Huttenlocher): d[q] = min_p (q-p)² + f[p],
// feature[q] = feature of the minimising p (first one on ties). v, z: scratch of n and n+1.
void edt_line(int n, const float* f, const int* feature_in, float* d, int* feature_out, std::vector<int>& v,
              std::vector<double>& z) {
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!(f[q] < kFar)) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -INFINITY;
      z[1] = INFINITY;
      continue;
    }
    double s;
    while (true) {
      const int p = v[k];
      s = ((double(f[q]) + double(q) * q) - (double(f[p]) + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[k] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    if (s <= z[k]) {  // k == 0 and the new parabola dominates the first one everywhere
      v[0] = q;
      z[1] = INFINITY;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = INFINITY;
  }
  if (k < 0) {
    for (int q = 0; q < n; ++q) d[q] = kFar;
    if (feature_in)
      for (int q = 0; q < n; ++q) feature_out[q] = -1;
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const int p = v[j];
    d[q] = float(double(q - p) * (q - p) + f[p]);
    if (feature_in) feature_out[q] = feature_in[p];
  }
}

// Separable exact squared EDT in index units over `sq` (0 at sites, kFar elsewhere), carrying
// `feature` (site ids) along unless it is null. In place. Parallel over lines, deterministic.
void feature_edt(const Grid& grid, std::vector<float>& sq, std::vector<int>* feature_list) {
  int* feature = feature_list ? feature_list->data() : nullptr;
  const int nx = grid.size[0], ny = grid.size[1], nz = grid.size[2];
  const std::size_t slice = std::size_t(nx) * ny;
  // Pass along x (contiguous lines) and along y, one k-slice at a time.
#pragma omp parallel
  {
    const int longest = std::max({nx, ny, nz});
    std::vector<int> v(longest + 1), fin(longest), fout(longest);
    std::vector<double> z(longest + 2);
    std::vector<float> lin(longest), lout(longest);
#pragma omp for schedule(static)
    for (int k = 0; k < nz; ++k) {
      for (int j = 0; j < ny; ++j) {
        const std::size_t base = k * slice + std::size_t(j) * nx;
        std::copy_n(&sq[base], nx, lin.data());
        if (feature) std::copy_n(&feature[base], nx, fin.data());
        edt_line(nx, lin.data(), feature ? fin.data() : nullptr, &sq[base], feature ? &feature[base] : nullptr, v, z);
      }
      for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < ny; ++j) {
          const std::size_t s = k * slice + std::size_t(j) * nx + i;
          lin[j] = sq[s];
          if (feature) fin[j] = feature[s];
        }
        edt_line(ny, lin.data(), feature ? fin.data() : nullptr, lout.data(), fout.data(), v, z);
        for (int j = 0; j < ny; ++j) {
          const std::size_t s = k * slice + std::size_t(j) * nx + i;
          sq[s] = lout[j];
          if (feature) feature[s] = fout[j];
        }
      }
    }
    // Pass along z, one j-row at a time (gather the rows of all k so reads stay contiguous).
    std::vector<float> rows(std::size_t(nx) * nz);
    std::vector<int> row_features(feature ? std::size_t(nx) * nz : 0);
#pragma omp for schedule(static)
    for (int j = 0; j < ny; ++j) {
      for (int k = 0; k < nz; ++k) {
        const std::size_t base = k * slice + std::size_t(j) * nx;
        std::copy_n(&sq[base], nx, &rows[std::size_t(k) * nx]);
        if (feature) std::copy_n(&feature[base], nx, &row_features[std::size_t(k) * nx]);
      }
      for (int i = 0; i < nx; ++i) {
        for (int k = 0; k < nz; ++k) lin[k] = rows[std::size_t(k) * nx + i];
        if (feature)
          for (int k = 0; k < nz; ++k) fin[k] = row_features[std::size_t(k) * nx + i];
        edt_line(nz, lin.data(), feature ? fin.data() : nullptr, lout.data(), fout.data(), v, z);
        for (int k = 0; k < nz; ++k) rows[std::size_t(k) * nx + i] = lout[k];
        if (feature)
          for (int k = 0; k < nz; ++k) row_features[std::size_t(k) * nx + i] = fout[k];
      }
      for (int k = 0; k < nz; ++k) {
        const std::size_t base = k * slice + std::size_t(j) * nx;
        std::copy_n(&rows[std::size_t(k) * nx], nx, &sq[base]);
        if (feature) std::copy_n(&row_features[std::size_t(k) * nx], nx, &feature[base]);
      }
    }
  }
}

// Progress from inside an OpenMP loop: only the first thread calls back.
struct LoopProgress {
  const ProgressFn& progress;
  std::string stage;
  std::size_t total;
  std::atomic<std::size_t> done{0};
  void step(std::size_t amount) {
    const std::size_t now = done.fetch_add(amount) + amount;
    if (progress && omp_get_thread_num() == 0) progress(stage, std::min(1.0, double(now) / double(total)));
  }
};

// Exact distance (into `distance`) and closest triangle (into `triangle`) for every sample within
// band_h of the surface (band_h = INFINITY: every sample). `sq` holds the squared index distance to
// the nearest marked sample: every surface point is within `slack` voxels of a marked sample, so
// samples with sq > (band + slack)² are skipped unseen, and the true distance is at most
// (sqrt(sq) + 0.87) h, which bounds the search, as do the distances to the triangles found for
// neighbouring samples. Samples go in blocks of 2x2x2: the tree is walked once per block for the
// leaves any of its samples could need (TriangleBvh::leaves_near), and each sample scans that
// short list. Samples found farther than band_h keep triangle -1.
void exact_band(const TriangleBvh& bvh, const Grid& grid, const std::vector<float>& sq, double band_h,
                double slack, std::vector<double>& distance, std::vector<int>& triangle,
                const ProgressFn& progress) {
  constexpr int kBlock = 2;
  const int nx = grid.size[0], ny = grid.size[1], nz = grid.size[2];
  const double h = grid.spacing[0];
  const int slabs = (nz + kBlock - 1) / kBlock;
  LoopProgress loop{progress, "distance band", std::size_t(slabs)};
  const TriMesh& mesh = bvh.mesh();
  const double reach_limit = std::isfinite(band_h) ? band_h / h + slack : INFINITY;
  const float candidate2 = std::isfinite(band_h) ? float(reach_limit * reach_limit) : INFINITY;
  auto tri_d2 = [&](const Eigen::Vector3d& p, int t) {
    const auto& f = mesh.triangles[t];
    return squared_distance_to_triangle(p, mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]) *
               (1 + 1e-9) + 1e-300;
  };
#pragma omp parallel
  {
    TriangleBvh::LeafList leaves;
    struct Candidate {
      std::size_t sample;
      Eigen::Vector3d point;
      double bound2;  // proven upper bound of the squared distance (slightly inflated)
      bool proven;    // bound2 is the marked-sample bound, not only the band's
    };
    std::vector<Candidate> block;
#pragma omp for schedule(dynamic, 1)
    for (int slab = 0; slab < slabs; ++slab) {
      const int k0 = slab * kBlock, k1 = std::min(nz, k0 + kBlock);
      int last = -1;  // closest triangle of the last sample found: a tight bound for the next ones
      for (int j0 = 0; j0 < ny; j0 += kBlock) {
        const int j1 = std::min(ny, j0 + kBlock);
        for (int i0 = 0; i0 < nx; i0 += kBlock) {
          const int i1 = std::min(nx, i0 + kBlock);
          block.clear();
          Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
          double block_bound2 = 0;
          for (int k = k0; k < k1; ++k)
            for (int j = j0; j < j1; ++j)
              for (int i = i0; i < i1; ++i) {
                const std::size_t s = grid.index(i, j, k);
                if (!(sq[s] <= candidate2)) continue;
                Candidate c{s, grid.world(i, j, k), 0, false};
                const double reach = (std::sqrt(double(sq[s])) + 0.87) * h;
                c.proven = !(band_h < reach);
                c.bound2 = std::min(reach * reach, band_h * band_h) * (1 + 1e-6) + 1e-300;
                if (last >= 0) c.bound2 = std::min(c.bound2, tri_d2(c.point, last));
                // the row below the block (done before, by this thread)
                const int below = j0 > 0 ? triangle[grid.index(i, j0 - 1, k)] : -1;
                if (below >= 0 && below != last) c.bound2 = std::min(c.bound2, tri_d2(c.point, below));
                block_bound2 = std::max(block_bound2, c.bound2);
                lo = lo.cwiseMin(c.point);
                hi = hi.cwiseMax(c.point);
                block.push_back(c);
              }
          if (block.empty()) continue;
          const bool listed = std::isfinite(block_bound2);
          if (listed) bvh.leaves_near(lo, hi, block_bound2, leaves);
          const int bounded_by = last;  // already in every candidate's bound2
          for (const Candidate& c : block) {
            double bound2 = c.bound2;
            if (last >= 0 && last != bounded_by) bound2 = std::min(bound2, tri_d2(c.point, last));
            TriangleBvh::Hit hit = listed ? bvh.closest_among(c.point, leaves, bound2) : bvh.closest(c.point, bound2);
            if (hit.triangle < 0 && c.proven) hit = bvh.closest(c.point);  // not expected: the bounds are proven
            if (hit.triangle < 0 || hit.squared_distance > band_h * band_h) continue;  // beyond the band
            distance[c.sample] = std::sqrt(hit.squared_distance);
            triangle[c.sample] = last = hit.triangle;
          }
        }
      }
      loop.step(1);
    }
  }
}

// The same result as exact_band for band_h < INFINITY, by scattering instead of searching: every
// triangle visits the samples of its bounding box grown by band_h (the closest point of a sample
// within band_h lies in that box) and keeps, per sample, the smallest squared distance (the lowest
// triangle index on ties). Threads own slabs of 8 k-planes and go through the triangles overlapping
// their slab in increasing order, so the result does not depend on the thread count. Cheaper than
// one BVH query per sample when the triangles are not much smaller than a voxel.
void scatter_band(const TriMesh& mesh, const Grid& grid, double band_h, std::vector<double>& distance,
                  std::vector<int>& triangle, const ProgressFn& progress) {
  const int nx = grid.size[0], ny = grid.size[1], nz = grid.size[2];
  const double h = grid.spacing[0], band2 = band_h * band_h;
  std::vector<double> xs(nx), ys(ny), zs(nz);  // sample coordinates, as grid.world computes them
  for (int i = 0; i < nx; ++i) xs[i] = grid.world(i, 0, 0).x();
  for (int j = 0; j < ny; ++j) ys[j] = grid.world(0, j, 0).y();
  for (int k = 0; k < nz; ++k) zs[k] = grid.world(0, 0, k).z();
  const int n = int(mesh.triangles.size());
  // Sample ranges (inclusive) of every triangle's grown box, one sample wider against rounding.
  std::vector<std::array<int, 6>> range(n);
  for (int t = 0; t < n; ++t) {
    const auto& f = mesh.triangles[t];
    const Eigen::Vector3d lo = mesh.vertices[f[0]].cwiseMin(mesh.vertices[f[1]]).cwiseMin(mesh.vertices[f[2]]);
    const Eigen::Vector3d hi = mesh.vertices[f[0]].cwiseMax(mesh.vertices[f[1]]).cwiseMax(mesh.vertices[f[2]]);
    for (int axis = 0; axis < 3; ++axis) {
      const double a = std::floor((lo[axis] - band_h - grid.origin[axis]) / h) - 1;
      const double b = std::ceil((hi[axis] + band_h - grid.origin[axis]) / h) + 1;
      range[t][axis] = int(std::clamp(a, 0.0, double(grid.size[axis] - 1)));
      range[t][axis + 3] = int(std::clamp(b, 0.0, double(grid.size[axis] - 1)));
    }
  }
  constexpr int kSlab = 8;
  const int slabs = (nz + kSlab - 1) / kSlab;
  std::vector<std::size_t> start(slabs + 1, 0);
  for (int t = 0; t < n; ++t)
    for (int b = range[t][2] / kSlab; b <= range[t][5] / kSlab; ++b) ++start[b + 1];
  for (int b = 0; b < slabs; ++b) start[b + 1] += start[b];
  std::vector<int> members(start[slabs]);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (int t = 0; t < n; ++t)
      for (int b = range[t][2] / kSlab; b <= range[t][5] / kSlab; ++b) members[fill[b]++] = t;
  }
  LoopProgress loop{progress, "distance band", std::size_t(slabs)};
#pragma omp parallel for schedule(dynamic, 1)
  for (int b = 0; b < slabs; ++b) {
    const int k0 = b * kSlab, k1 = std::min(nz, k0 + kSlab) - 1;
    for (int k = k0; k <= k1; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) distance[grid.index(i, j, k)] = band2;
    for (std::size_t m = start[b]; m < start[b + 1]; ++m) {
      const int t = members[m];
      const auto& f = mesh.triangles[t];
      const Eigen::Vector3d& va = mesh.vertices[f[0]];
      const Eigen::Vector3d& vb = mesh.vertices[f[1]];
      const Eigen::Vector3d& vc = mesh.vertices[f[2]];
      const Eigen::Vector3d centre = (va + vb + vc) / 3.0;
      const double radius = std::sqrt(std::max({(va - centre).squaredNorm(), (vb - centre).squaredNorm(),
                                                (vc - centre).squaredNorm()}));
      const double reach = band_h + radius, reach2 = reach * reach * (1 + 1e-9) + 1e-300;
      Eigen::Vector3d normal = (vb - va).cross(vc - va);  // unit normal and offset of the plane (0 if degenerate)
      const double length = normal.norm();
      normal = length > 0 && std::isfinite(length) ? Eigen::Vector3d(normal / length) : Eigen::Vector3d::Zero();
      const double offset = -normal.dot(centre);
      const double slack = 1e-14 * (grid.origin.cwiseAbs().sum() + 3 * h * std::max({nx, ny, nz}) + std::abs(offset));
      const auto& r = range[t];
      for (int k = std::max(k0, r[2]); k <= std::min(k1, r[5]); ++k) {
        const double dz = zs[k] - centre.z();
        for (int j = r[1]; j <= r[4]; ++j) {
          const double dy = ys[j] - centre.y(), dyz = dy * dy + dz * dz;
          if (dyz > reach2) continue;
          const double hyz = normal.y() * ys[j] + normal.z() * zs[k] + offset;
          for (int i = r[0]; i <= r[3]; ++i) {
            const double dx = xs[i] - centre.x(), dc2 = dx * dx + dyz;
            if (dc2 > reach2) continue;  // the whole triangle is farther than the band
            const std::size_t s = grid.index(i, j, k);
            // Farther than the sample's best so far, by its bounding sphere or its plane (with
            // slack for rounding: never rejects a triangle that could be as close)?
            const double best = std::sqrt(distance[s]) * (1 + 1e-9);
            if (dc2 > (best + radius) * (best + radius)) continue;
            if (std::abs(normal.x() * xs[i] + hyz) > best + slack) continue;
            const double d2 = squared_distance_to_triangle(Eigen::Vector3d(xs[i], ys[j], zs[k]), va, vb, vc);
            if (d2 < distance[s] || (d2 == distance[s] && triangle[s] < 0)) {
              distance[s] = d2;
              triangle[s] = t;
            }
          }
        }
      }
    }
    for (int k = k0; k <= k1; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const std::size_t s = grid.index(i, j, k);
          distance[s] = triangle[s] >= 0 ? std::sqrt(distance[s]) : 0.0;
        }
    loop.step(1);
  }
}

// Samples the scatter visits (Σ of the triangles' grown boxes, roughly), against the BVH queries
// exact_band would make (samples within band + 1.5 voxels of the surface, from its area), weighted
// by their relative cost (a query costs ~100 point-triangle distances on a 50k-triangle mesh, and
// grows with the mesh): true when scattering is the cheaper way.
bool scatter_is_cheaper(const TriMesh& mesh, double h, double band) {
  double visits = 0, area = 0;
  for (const auto& f : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const Eigen::Vector3d& b = mesh.vertices[f[1]];
    const Eigen::Vector3d& c = mesh.vertices[f[2]];
    const Eigen::Vector3d extent = (a.cwiseMax(b).cwiseMax(c) - a.cwiseMin(b).cwiseMin(c)) / h;
    visits += (extent.x() + 2 * band + 1) * (extent.y() + 2 * band + 1) * (extent.z() + 2 * band + 1) * (M_PI / 6);
    area += 0.5 * (b - a).cross(c - a).norm() / (h * h);
  }
  const double queries = area * (2 * band + 3);
  const double query_cost = 100 * std::max(1.0, std::log2(double(mesh.triangles.size())) / 15.5);
  return visits < queries * query_cost;
}

// The samples s with selected(s), in index order; gathered per k-plane in parallel (counts, then
// offsets: the same list for any thread count).
template <class Selected>
std::vector<std::size_t> samples_where(const Grid& grid, const Selected& selected) {
  const int nz = grid.size[2];
  const std::size_t slice = std::size_t(grid.size[0]) * grid.size[1];
  std::vector<std::size_t> first(nz + 1, 0);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nz; ++k)
    for (std::size_t s = k * slice; s < (k + 1) * slice; ++s) first[k + 1] += selected(s);
  for (int k = 0; k < nz; ++k) first[k + 1] += first[k];
  std::vector<std::size_t> out(first[nz]);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nz; ++k) {
    std::size_t next = first[k];
    for (std::size_t s = k * slice; s < (k + 1) * slice; ++s)
      if (selected(s)) out[next++] = s;
  }
  return out;
}

// Outside the band: distance to the closest surface point of the nearest band sample (feature EDT
// over the band), and the lower bound band·h + e − √3 h of the true distance (e: distance to the
// band), written into `lower` (as float) for the sign step; band samples get lower = their exact
// distance. `triangle` holds the closest triangle of band samples (-1 elsewhere) and is used up:
// it becomes the nearest band sample's number in index order.
void propagate(const TriMesh& mesh, const Grid& grid, double band_h, std::vector<double>& distance,
               std::vector<int>& triangle, std::vector<float>& sq, const ProgressFn& progress) {
  report(progress, "distance propagate", 0.0);
  const int nx = grid.size[0], ny = grid.size[1], nz = grid.size[2];
  const std::size_t slice = std::size_t(nx) * ny;
  const double h = grid.spacing[0];
  // The band samples' closest points, numbered in index order. A point is cheaper to measure
  // against than its triangle, and it still bounds the distance from above.
  const std::vector<std::size_t> band = samples_where(grid, [&](std::size_t s) { return triangle[s] >= 0; });
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t s = 0; s < std::ptrdiff_t(sq.size()); ++s) sq[std::size_t(s)] = kFar;
  std::vector<Eigen::Vector3d> points;
  reserve_huge(points, band.size());
  points.resize(band.size());
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < band.size(); ++b) {
    const std::size_t s = band[b];
    const auto& f = mesh.triangles[triangle[s]];
    const int i = int(s % nx), j = int((s / nx) % ny), k = int(s / slice);
    points[b] = closest_point_on_triangle(grid.world(i, j, k), mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]);
    triangle[s] = int(b);
    sq[s] = 0.0f;
  }
  feature_edt(grid, sq, &triangle);  // sq: 0 exactly at band samples
  report(progress, "distance propagate", 0.5);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t s = grid.index(i, j, k);
        if (sq[s] == 0.0f) {
          sq[s] = float(distance[s]);
          continue;
        }
        // The nearest band sample's closest point, and those of the six neighbours' nearest band
        // samples (they differ only along Voronoi boundaries, where the nearest one can be the
        // wrong one).
        const Eigen::Vector3d p = grid.world(i, j, k);
        double best = (points[triangle[s]] - p).squaredNorm();
        auto consider = [&](std::size_t neighbour) { best = std::min(best, (points[triangle[neighbour]] - p).squaredNorm()); };
        if (i > 0) consider(s - 1);
        if (i + 1 < nx) consider(s + 1);
        if (j > 0) consider(s - nx);
        if (j + 1 < ny) consider(s + nx);
        if (k > 0) consider(s - slice);
        if (k + 1 < nz) consider(s + slice);
        distance[s] = std::sqrt(best);
        sq[s] = float(std::max(0.0, std::sqrt(double(sq[s])) * h + band_h - std::sqrt(3.0) * h));
      }
  report(progress, "distance propagate", 1.0);
}

// Sign by winding number over an octree of blocks; `lower` bounds each sample's distance from
// below. A block inside the surface-free ball around its centre sample takes that sample's sign;
// blocks of <= 2 samples per axis that fail are left to propagate_signs. Writes sign[s] = ±1 or 0.
void block_signs(const FastWindingNumber& winding, double orientation, const Grid& grid,
                 const std::vector<float>& lower, std::vector<std::int8_t>& sign, const ProgressFn& progress) {
  constexpr int kBlock = 16;
  const double h = grid.spacing[0];
  struct Box {
    int lo[3], hi[3];  // half-open sample ranges
  };
  std::vector<Box> blocks;
  for (int k = 0; k < grid.size[2]; k += kBlock)
    for (int j = 0; j < grid.size[1]; j += kBlock)
      for (int i = 0; i < grid.size[0]; i += kBlock)
        blocks.push_back({{i, j, k},
                          {std::min(i + kBlock, grid.size[0]), std::min(j + kBlock, grid.size[1]), std::min(k + kBlock, grid.size[2])}});
  LoopProgress loop{progress, "sign", blocks.size()};
#pragma omp parallel
  {
    std::vector<Box> work;
#pragma omp for schedule(dynamic, 4)
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      work.assign(1, blocks[b]);
      while (!work.empty()) {
        const Box box = work.back();
        work.pop_back();
        int c[3];
        double radius2 = 0;
        bool small = true;
        for (int axis = 0; axis < 3; ++axis) {
          c[axis] = (box.lo[axis] + box.hi[axis] - 1) / 2;
          const int reach = std::max(c[axis] - box.lo[axis], box.hi[axis] - 1 - c[axis]);
          radius2 += double(reach) * reach;
          small = small && box.hi[axis] - box.lo[axis] <= 2;
        }
        const std::size_t centre = grid.index(c[0], c[1], c[2]);
        // (1e-6: lower is a float rounded to nearest)
        if (double(lower[centre]) > std::sqrt(radius2) * h * (1 + 1e-6)) {
          // The ball of radius lower[centre] around the centre holds the whole box and no surface.
          const std::int8_t value = orientation * winding(grid.world(c[0], c[1], c[2])) > 0.5 ? -1 : 1;
          for (int k = box.lo[2]; k < box.hi[2]; ++k)
            for (int j = box.lo[1]; j < box.hi[1]; ++j)
              for (int i = box.lo[0]; i < box.hi[0]; ++i) sign[grid.index(i, j, k)] = value;
          continue;
        }
        if (small) continue;  // left to propagate_signs
        // Split every axis longer than one sample in two.
        int mid[3];
        for (int axis = 0; axis < 3; ++axis) mid[axis] = (box.lo[axis] + box.hi[axis] + 1) / 2;
        for (int octant = 0; octant < 8; ++octant) {
          Box child;
          bool empty = false;
          for (int axis = 0; axis < 3; ++axis) {
            const bool upper = (octant >> axis) & 1;
            if (box.hi[axis] - box.lo[axis] == 1) {
              if (upper) empty = true;
              child.lo[axis] = box.lo[axis], child.hi[axis] = box.hi[axis];
            } else {
              child.lo[axis] = upper ? mid[axis] : box.lo[axis];
              child.hi[axis] = upper ? box.hi[axis] : mid[axis];
            }
          }
          if (!empty) work.push_back(child);
        }
      }
      loop.step(1);
    }
  }
}

// Samples still without a sign (near the surface) copy it from a 6-neighbour when one of the two
// has a surface-free ball (lower bound > h) that holds both; a few Jacobi passes (deterministic),
// then the rest gets its own winding number.
void propagate_signs(const FastWindingNumber& winding, double orientation, const Grid& grid,
                     const std::vector<float>& lower, std::vector<std::int8_t>& sign) {
  const int nx = grid.size[0], ny = grid.size[1], nz = grid.size[2];
  const std::size_t slice = std::size_t(nx) * ny;
  const float h = float(grid.spacing[0] * (1 + 1e-6));
  std::vector<std::size_t> unknown = samples_where(grid, [&](std::size_t s) { return sign[s] == 0; });
  std::vector<std::int8_t> found(unknown.size());
  for (int pass = 0; pass < 4 && !unknown.empty(); ++pass) {
#pragma omp parallel for schedule(static)
    for (std::size_t u = 0; u < unknown.size(); ++u) {
      const std::size_t s = unknown[u];
      const int i = int(s % nx), j = int((s / nx) % ny), k = int(s / slice);
      std::int8_t value = 0;
      auto from = [&](std::size_t n) {
        if (value == 0 && sign[n] != 0 && lower[n] + lower[s] > h) value = sign[n];
      };
      if (i > 0) from(s - 1);
      if (i + 1 < nx) from(s + 1);
      if (j > 0) from(s - nx);
      if (j + 1 < ny) from(s + nx);
      if (k > 0) from(s - slice);
      if (k + 1 < nz) from(s + slice);
      found[u] = value;
    }
    std::size_t kept = 0;
    for (std::size_t u = 0; u < unknown.size(); ++u) {
      if (found[u] != 0)
        sign[unknown[u]] = found[u];
      else
        unknown[kept++] = unknown[u];
    }
    if (kept == unknown.size()) break;
    unknown.resize(kept);
    found.resize(kept);
  }
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t u = 0; u < unknown.size(); ++u) {
    const std::size_t s = unknown[u];
    const int i = int(s % nx), j = int((s / nx) % ny), k = int(s / slice);
    sign[s] = orientation * winding(grid.world(i, j, k)) > 0.5 ? -1 : 1;
  }
}

// +1 when the mesh encloses a positive signed volume (counter-clockwise faces seen from outside),
// -1 when it is mostly inverted. Volume = Σ a·(b×c)/6, relative to the bounding-box centre.
double orientation_of(const TriMesh& mesh) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& f : mesh.triangles)
    for (int v : f) lo = lo.cwiseMin(mesh.vertices[v]), hi = hi.cwiseMax(mesh.vertices[v]);
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  double volume = 0;
  for (const auto& f : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[f[0]] - centre, b = mesh.vertices[f[1]] - centre, c = mesh.vertices[f[2]] - centre;
    volume += a.dot(b.cross(c));
  }
  return volume < 0 ? -1.0 : 1.0;
}

}  // namespace

Sdm sdm_from_mesh(const TriMesh& mesh, const SdmFromMeshOptions& options) {
  check_mesh(mesh, options.name);
  const Grid grid = grid_for(mesh, options);
  const double h = grid.spacing[0];
  const std::size_t count = grid.sample_count();

  report(options.progress, "bvh", 0.0);
  const TriangleBvh bvh(mesh);
  report(options.progress, "bvh", 1.0);
  const bool scatter = !options.exact && (options.band_method == SdmFromMeshOptions::Band::Auto
                                              ? scatter_is_cheaper(mesh, h, options.band)
                                              : options.band_method == SdmFromMeshOptions::Band::Scatter);
  report(options.progress, "distance band", 0.0);
  // Band candidates for exact_band: samples within (band + slack) h of a marked sample (all samples
  // when exact).
  std::vector<float> sq;
  fill_huge(sq, count, kFar);
  double slack = 0;  // voxels between a surface point and its nearest marked sample, at most
  if (!options.exact && !scatter) {
    slack = mark_surface_samples(mesh, grid, sq);
    feature_edt(grid, sq, nullptr);
  }

  Sdm sdm;
  sdm.grid = grid;
  sdm.type = ScalarType::Float32;
  fill_huge(sdm.values, count, 0.0);
  std::vector<int> triangle;
  fill_huge(triangle, count, -1);
  report(options.progress, "distance band", 0.0);
  if (scatter)
    scatter_band(mesh, grid, options.band * h, sdm.values, triangle, options.progress);
  else
    exact_band(bvh, grid, sq, options.exact ? INFINITY : options.band * h, slack, sdm.values, triangle, options.progress);
  if (options.exact) {
    for (std::size_t s = 0; s < count; ++s) sq[s] = float(sdm.values[s]);
  } else {
    propagate(mesh, grid, options.band * h, sdm.values, triangle, sq, options.progress);
  }
  triangle = {};

  report(options.progress, "sign", 0.0);
  const FastWindingNumber winding(bvh);
  const double orientation = orientation_of(mesh);
  std::vector<std::int8_t> sign;
  fill_huge(sign, count, std::int8_t(0));
  block_signs(winding, orientation, grid, sq, sign, options.progress);
  report(options.progress, "sign near surface", 0.0);
  propagate_signs(winding, orientation, grid, sq, sign);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t s = 0; s < std::ptrdiff_t(count); ++s) sdm.values[s] *= sign[s];
  report(options.progress, "sign near surface", 1.0);
  return sdm;
}

}  // namespace isotet
