#include "lib/bvh.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <utility>

#include <omp.h>

#include "lib/huge_pages.h"

namespace isotet {

namespace {

constexpr int kLeafSize = 4;
constexpr int kBins = 16;
constexpr int kSahMaxDepth = 48;  // below this depth, median splits only: depth <= 48 + log2(n)
constexpr int kStackSize = 256;
constexpr int kParallelTask = 1 << 16;  // build steps over at least this many triangles use the threads

Eigen::Vector3d closest_point_on_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (!(len2 > 0)) return a;
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return a + t * ab;
}

// The calling thread's contiguous share of [begin, end) inside a parallel region.
std::pair<int, int> thread_share(int begin, int end) {
  const long long threads = omp_get_num_threads(), me = omp_get_thread_num(), span = end - begin;
  return {begin + int(span * me / threads), begin + int(span * (me + 1) / threads)};
}

// Squared distance from p to the box [lo, hi] (0 inside).
inline double box_squared_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                                   const Eigen::Vector3d& hi) {
  double d2 = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const double below = lo[axis] - p[axis], above = p[axis] - hi[axis];
    const double e = std::max(0.0, std::max(below, above));
    d2 += e * e;
  }
  return d2;
}

}  // namespace

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Voronoi regions of the vertices, then edges, then the face (Ericson §5.1.5).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double sum = va + vb + vc;
  if (sum > 0) {
    const Eigen::Vector3d q = a + ab * (vb / sum) + ac * (vc / sum);
    if (q.allFinite()) return q;
  }
  // Degenerate (collinear or coincident corners) and rounding left us here: nearest of the edges.
  const Eigen::Vector3d candidates[3] = {closest_point_on_segment(p, a, b), closest_point_on_segment(p, b, c),
                                         closest_point_on_segment(p, c, a)};
  int best = 0;
  double best_d2 = (candidates[0] - p).squaredNorm();
  for (int k = 1; k < 3; ++k) {
    const double d = (candidates[k] - p).squaredNorm();
    if (d < best_d2) best = k, best_d2 = d;
  }
  return candidates[best];
}

double squared_distance_to_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return (closest_point_on_triangle(p, a, b, c) - p).squaredNorm();
}

TriangleBvh::TriangleBvh(const TriMesh& mesh) : mesh_(mesh) { build(); }

void TriangleBvh::build() {
  const int n = int(mesh_.triangles.size());
  if (n == 0) return;
  // Per-triangle boxes and centroids, computed once. The flat per-triangle loops run in parallel
  // (each element written by one thread: the same result for any thread count), on huge pages.
  std::vector<Eigen::Vector3d> tri_lo, tri_hi;
  for (auto* v : {&tri_lo, &tri_hi, &centroids_}) {
    reserve_huge(*v, std::size_t(n));
    v->resize(n);  // Eigen vectors are left uninitialised: the loop below is the first touch
  }
#pragma omp parallel for schedule(static)
  for (int t = 0; t < n; ++t) {
    const auto& tri = mesh_.triangles[t];
    const Eigen::Vector3d& a = mesh_.vertices[tri[0]];
    const Eigen::Vector3d& b = mesh_.vertices[tri[1]];
    const Eigen::Vector3d& c = mesh_.vertices[tri[2]];
    tri_lo[t] = a.cwiseMin(b).cwiseMin(c);
    tri_hi[t] = a.cwiseMax(b).cwiseMax(c);
    centroids_[t] = (a + b + c) / 3.0;
  }
  reserve_huge(order_, std::size_t(n));
  for (int t = 0; t < n; ++t) order_.push_back(t);
  nodes_.clear();
  // Leaves hold 1..kLeafSize triangles (2.5 on average on scans), so up to 2n nodes.
  reserve_huge(nodes_, std::size_t(2) * std::size_t(n));
  nodes_.emplace_back();

  struct Task {
    int node, begin, end, depth;
  };
  // One step of the top-down build on `nodes`: bounds of the task's triangles, then a leaf or a
  // split whose two child tasks go on `work` (children allocated as a pair at the end of `nodes`).
  auto step = [&](const Task& task, std::vector<Node>& nodes, std::vector<Task>& work) {
    // Bounds of the triangles and of their centroids (for the top levels, where one task holds a
    // large part of the mesh, in parallel: min and max do not depend on the order).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo, clo = lo, chi = hi;
    auto bound = [&](int begin, int end, Eigen::Vector3d& l, Eigen::Vector3d& h, Eigen::Vector3d& cl,
                     Eigen::Vector3d& ch) {
      for (int i = begin; i < end; ++i) {
        const int t = order_[i];
        l = l.cwiseMin(tri_lo[t]);
        h = h.cwiseMax(tri_hi[t]);
        cl = cl.cwiseMin(centroids_[t]);
        ch = ch.cwiseMax(centroids_[t]);
      }
    };
    const bool parallel = task.end - task.begin >= kParallelTask && !omp_in_parallel();
    if (!parallel) {
      bound(task.begin, task.end, lo, hi, clo, chi);
    } else {
#pragma omp parallel
      {
        Eigen::Vector3d l = Eigen::Vector3d::Constant(INFINITY), h = -l, cl = l, ch = h;
        const auto [begin, end] = thread_share(task.begin, task.end);
        bound(begin, end, l, h, cl, ch);
#pragma omp critical(isotet_bvh_bounds)
        lo = lo.cwiseMin(l), hi = hi.cwiseMax(h), clo = clo.cwiseMin(cl), chi = chi.cwiseMax(ch);
      }
    }
    nodes[task.node].lo = lo;
    nodes[task.node].hi = hi;
    const int count = task.end - task.begin;
    if (count <= kLeafSize) {
      nodes[task.node].first = task.begin;
      nodes[task.node].count = count;
      return;
    }
    int axis = 0;
    const Eigen::Vector3d extent = chi - clo;
    extent.maxCoeff(&axis);
    int mid = -1;
    if (!(extent[axis] > 0)) {
      mid = (task.begin + task.end) / 2;  // coincident centroids (duplicate faces): split by position in the list
    } else if (task.depth <= kSahMaxDepth) {
      // Binned SAH along `axis`.
      struct Bin {
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
        int count = 0;
      };
      std::array<Bin, kBins> bins;
      const double scale = kBins / extent[axis];
      auto bin_of = [&](int t) {
        return std::min(kBins - 1, int((centroids_[t][axis] - clo[axis]) * scale));
      };
      auto fill = [&](int begin, int end, std::array<Bin, kBins>& into) {
        for (int i = begin; i < end; ++i) {
          const int t = order_[i];
          Bin& bin = into[bin_of(t)];
          bin.lo = bin.lo.cwiseMin(tri_lo[t]);
          bin.hi = bin.hi.cwiseMax(tri_hi[t]);
          ++bin.count;
        }
      };
      if (!parallel) {
        fill(task.begin, task.end, bins);
      } else {
#pragma omp parallel
        {
          std::array<Bin, kBins> mine;
          const auto [begin, end] = thread_share(task.begin, task.end);
          fill(begin, end, mine);
#pragma omp critical(isotet_bvh_bins)
          for (int b = 0; b < kBins; ++b) {
            bins[b].lo = bins[b].lo.cwiseMin(mine[b].lo);
            bins[b].hi = bins[b].hi.cwiseMax(mine[b].hi);
            bins[b].count += mine[b].count;
          }
        }
      }
      auto area = [](const Eigen::Vector3d& l, const Eigen::Vector3d& h) {
        const Eigen::Vector3d e = (h - l).cwiseMax(0.0);
        return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
      };
      std::array<double, kBins> left_cost{};
      Eigen::Vector3d l = Eigen::Vector3d::Constant(INFINITY), h = -l;
      int left_count = 0;
      for (int b = 0; b < kBins - 1; ++b) {
        l = l.cwiseMin(bins[b].lo);
        h = h.cwiseMax(bins[b].hi);
        left_count += bins[b].count;
        left_cost[b] = left_count ? area(l, h) * left_count : 0.0;
      }
      l = Eigen::Vector3d::Constant(INFINITY), h = -l;
      int right_count = 0, best_split = -1;
      double best_cost = INFINITY;
      for (int b = kBins - 1; b > 0; --b) {
        l = l.cwiseMin(bins[b].lo);
        h = h.cwiseMax(bins[b].hi);
        right_count += bins[b].count;
        const int lc = count - right_count;
        if (lc == 0 || right_count == 0) continue;
        const double cost = left_cost[b - 1] + area(l, h) * right_count;
        if (cost < best_cost) best_cost = cost, best_split = b;
      }
      if (best_split > 0) {
        mid = int(std::partition(order_.begin() + task.begin, order_.begin() + task.end,
                                 [&](int t) { return bin_of(t) < best_split; }) -
                  order_.begin());
        if (mid == task.begin || mid == task.end) mid = -1;
      }
    }
    if (mid < 0) {  // median split on the widest centroid axis
      mid = (task.begin + task.end) / 2;
      std::nth_element(order_.begin() + task.begin, order_.begin() + mid, order_.begin() + task.end,
                       [&](int s, int t) { return centroids_[s][axis] < centroids_[t][axis]; });
    }
    const int child = int(nodes.size());
    nodes.emplace_back();
    nodes.emplace_back();
    nodes[task.node].first = child;
    nodes[task.node].count = 0;
    work.push_back({child + 1, mid, task.end, task.depth + 1});
    work.push_back({child, task.begin, mid, task.depth + 1});
  };
  // Top levels breadth-first on one thread until there are enough independent subtrees, then the
  // subtrees in parallel into their own node lists, appended in a fixed order (deterministic).
  std::vector<Task> frontier{{0, 0, n, 1}}, subtrees;
  const int enough = 64, small = std::max(kLeafSize, n / 256);
  while (!frontier.empty() && int(frontier.size() + subtrees.size()) < enough) {
    std::vector<Task> next;
    for (const Task& task : frontier) {
      if (task.end - task.begin <= small) {
        subtrees.push_back(task);
        continue;
      }
      depth_ = std::max(depth_, task.depth);
      step(task, nodes_, next);
    }
    frontier.swap(next);
  }
  subtrees.insert(subtrees.end(), frontier.begin(), frontier.end());
  std::vector<std::vector<Node>> local(subtrees.size());
  std::vector<int> local_depth(subtrees.size(), 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < int(subtrees.size()); ++s) {
    std::vector<Node>& nodes = local[s];
    reserve_huge(nodes, std::size_t(2) * std::size_t(subtrees[s].end - subtrees[s].begin));
    nodes.emplace_back();
    std::vector<Task> work{{0, subtrees[s].begin, subtrees[s].end, subtrees[s].depth}};
    while (!work.empty()) {
      const Task task = work.back();
      work.pop_back();
      local_depth[s] = std::max(local_depth[s], task.depth);
      step(task, nodes, work);
    }
  }
  for (std::size_t s = 0; s < subtrees.size(); ++s) {
    const int offset = int(nodes_.size()) - 1;  // local node L >= 1 goes to offset + L
    auto remap = [&](Node node) {
      if (node.count == 0) node.first += offset;
      return node;
    };
    nodes_[subtrees[s].node] = remap(local[s][0]);
    for (std::size_t l = 1; l < local[s].size(); ++l) nodes_.push_back(remap(local[s][l]));
    depth_ = std::max(depth_, local_depth[s]);
    local[s] = {};
  }
  assert(depth_ < kStackSize - 2 && "BVH deeper than the query stack");
  reserve_huge(corners_, std::size_t(3) * n);
  corners_.resize(std::size_t(3) * n);
  for (auto* v : {&spheres_, &planes_}) {
    reserve_huge(*v, std::size_t(n));
    v->resize(n);
  }
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) corners_[3 * std::size_t(i) + k] = mesh_.vertices[mesh_.triangles[order_[i]][k]];
    const Eigen::Vector3d* v = &corners_[3 * std::size_t(i)];
    const Eigen::Vector3d centre = (v[0] + v[1] + v[2]) / 3.0;
    const double radius = std::sqrt(std::max({(v[0] - centre).squaredNorm(), (v[1] - centre).squaredNorm(),
                                              (v[2] - centre).squaredNorm()})) * (1 + 1e-12);
    spheres_[i] = Eigen::Vector4d(centre.x(), centre.y(), centre.z(), radius);
    const Eigen::Vector3d normal = (v[1] - v[0]).cross(v[2] - v[0]);
    const double length = normal.norm();
    planes_[i].setZero();
    if (length > 0 && std::isfinite(length)) {
      const Eigen::Vector3d unit = normal / length;
      planes_[i] = Eigen::Vector4d(unit.x(), unit.y(), unit.z(), -unit.dot(centre));
    }
  }
  reserve_huge(inner_, nodes_.size());
  inner_.resize(nodes_.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t n = 0; n < std::ptrdiff_t(nodes_.size()); ++n) {
    if (nodes_[n].count > 0) continue;
    Inner& in = inner_[n];
    for (int c = 0; c < 2; ++c) {
      const Node& child = nodes_[nodes_[n].first + c];
      for (int axis = 0; axis < 3; ++axis) {
        in.lo[c][axis] = std::nextafter(float(child.lo[axis]), -INFINITY);
        in.hi[c][axis] = std::nextafter(float(child.hi[axis]), INFINITY);
      }
      in.index[c] = child.count > 0 ? child.first : nodes_[n].first + c;
      in.count[c] = child.count;
    }
  }
}

TriangleBvh::Hit TriangleBvh::closest(const Eigen::Vector3d& p, double max_squared_distance) const {
  Hit best;
  best.squared_distance = max_squared_distance;
  best.point = Eigen::Vector3d::Constant(NAN);
  if (nodes_.empty()) return best;
  struct Entry {
    int index, count;  // as in Inner: node index (count 0) or leaf slots [index, index + count)
    double d2;
  };
  Entry stack[kStackSize];
  int top = 0;
  double best_distance = std::sqrt(best.squared_distance);  // for the sphere test
  const Node& root = nodes_[0];
  stack[top++] = {root.count > 0 ? root.first : 0, root.count, box_squared_distance(p, root.lo, root.hi)};
  const double px = p.x(), py = p.y(), pz = p.z();
  auto box_d2 = [&](const float* lo, const float* hi) {
    const double ex = std::max(0.0, std::max(double(lo[0]) - px, px - double(hi[0])));
    const double ey = std::max(0.0, std::max(double(lo[1]) - py, py - double(hi[1])));
    const double ez = std::max(0.0, std::max(double(lo[2]) - pz, pz - double(hi[2])));
    return ex * ex + ey * ey + ez * ez;
  };
  while (top > 0) {
    const Entry e = stack[--top];
    if (!(e.d2 < best.squared_distance)) continue;
    if (e.count > 0) {
      for (int i = e.index; i < e.index + e.count; ++i) {
        const Eigen::Vector4d& sphere = spheres_[i];
        const double dx = px - sphere[0], dy = py - sphere[1], dz = pz - sphere[2];
        const double reach = best_distance + sphere[3];
        if (dx * dx + dy * dy + dz * dz > reach * reach) continue;  // the whole triangle is farther
        const Eigen::Vector4d& plane = planes_[i];
        const double height = plane[0] * px + plane[1] * py + plane[2] * pz + plane[3];
        // (slack: rounding of the plane equation, so that a plane test never rejects the closest triangle)
        const double slack = 1e-14 * (std::abs(px) + std::abs(py) + std::abs(pz) + std::abs(plane[3]));
        if (std::abs(height) > best_distance * (1 + 1e-9) + slack) continue;  // so is its plane
        const Eigen::Vector3d* corner = &corners_[3 * std::size_t(i)];
        const Eigen::Vector3d q = closest_point_on_triangle(p, corner[0], corner[1], corner[2]);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best.squared_distance) {
          best.squared_distance = d2;
          best.point = q;
          best.triangle = order_[i];
          best_distance = std::sqrt(d2);
        }
      }
      continue;
    }
    const Inner& in = inner_[e.index];
    const double d0 = box_d2(in.lo[0], in.hi[0]), d1 = box_d2(in.lo[1], in.hi[1]);
    // Push the farther child first so the nearer one is searched first.
    const int near = d1 < d0 ? 1 : 0, far = 1 - near;
    const double dn = near ? d1 : d0, df = near ? d0 : d1;
    if (df < best.squared_distance) stack[top++] = {in.index[far], in.count[far], df};
    if (dn < best.squared_distance) stack[top++] = {in.index[near], in.count[near], dn};
  }
  return best;
}

}  // namespace isotet
