#include "lib/numerics/bvh.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <utility>

#include <omp.h>

#include "lib/core/huge_pages.h"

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

// A query point or box in float for four-at-a-time box tests. Rounding p (or the box, outwards)
// to float and each difference moves a gap by at most 2^-23 of the largest coordinate; `slack`
// (4x that, with `extent` the tree's largest coordinate) and the factor in lower_bound keep every
// computed distance a lower bound of the true one, so no box that could hold a closer triangle is
// pruned.
struct FloatQuery {
  Eigen::Array4f lo[3], hi[3], slack;
  FloatQuery(const Eigen::Vector3d& p, double extent)
      : slack(Eigen::Array4f::Constant(float((extent + p.cwiseAbs().maxCoeff()) * 0x1p-21))) {
    for (int axis = 0; axis < 3; ++axis) lo[axis] = hi[axis] = Eigen::Array4f::Constant(float(p[axis]));
  }
  FloatQuery(const Eigen::Vector3d& box_lo, const Eigen::Vector3d& box_hi, double extent)
      : slack(Eigen::Array4f::Constant(
            float((extent + std::max(box_lo.cwiseAbs().maxCoeff(), box_hi.cwiseAbs().maxCoeff())) * 0x1p-21))) {
    for (int axis = 0; axis < 3; ++axis) {
      lo[axis] = Eigen::Array4f::Constant(std::nextafter(float(box_lo[axis]), -INFINITY));
      hi[axis] = Eigen::Array4f::Constant(std::nextafter(float(box_hi[axis]), INFINITY));
    }
  }
  /// Squared float gaps to four boxes given as coordinate columns (empty boxes: infinite).
  Eigen::Array4f squared_gaps(const Eigen::Array4f box_lo[3], const Eigen::Array4f box_hi[3]) const {
    Eigen::Array4f d2 = Eigen::Array4f::Zero();
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Array4f gap = ((box_lo[axis] - hi[axis]).max(lo[axis] - box_hi[axis]) - slack).max(0.0f);
      d2 += gap * gap;
    }
    return d2;
  }
  /// A lower bound (double) of the true squared distance from one computed squared gap.
  static double lower_bound(float squared_gap) { return double(squared_gap) * (1 - 1e-6); }
};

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
  // Per-triangle boxes (float, rounded outwards, so they still hold the triangle) and centroids,
  // computed once and partitioned in place with the tree: every build step reads its triangles
  // as one contiguous run instead of gathering them through an index list. The flat loops run in
  // parallel (each element written by one thread: the same result for any thread count), on huge pages.
  struct Item {
    Eigen::Vector3f lo, hi, centre;
    int triangle;
  };
  std::vector<Item> items;
  reserve_huge(items, std::size_t(n));
  items.resize(n);
  auto down = [](const Eigen::Vector3d& v) {
    return Eigen::Vector3f(std::nextafter(float(v.x()), -INFINITY), std::nextafter(float(v.y()), -INFINITY),
                           std::nextafter(float(v.z()), -INFINITY));
  };
  auto up = [](const Eigen::Vector3d& v) {
    return Eigen::Vector3f(std::nextafter(float(v.x()), INFINITY), std::nextafter(float(v.y()), INFINITY),
                           std::nextafter(float(v.z()), INFINITY));
  };
#pragma omp parallel for schedule(static)
  for (int t = 0; t < n; ++t) {
    const auto& tri = mesh_.triangles[t];
    const Eigen::Vector3d& a = mesh_.vertices[tri[0]];
    const Eigen::Vector3d& b = mesh_.vertices[tri[1]];
    const Eigen::Vector3d& c = mesh_.vertices[tri[2]];
    items[t] = {down(a.cwiseMin(b).cwiseMin(c)), up(a.cwiseMax(b).cwiseMax(c)), ((a + b + c) / 3.0).cast<float>(), t};
  }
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
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo, clo = lo, chi = hi;
    auto bound = [&](int begin, int end, Eigen::Vector3f& l, Eigen::Vector3f& h, Eigen::Vector3f& cl,
                     Eigen::Vector3f& ch) {
      for (int i = begin; i < end; ++i) {
        const Item& item = items[i];
        l = l.cwiseMin(item.lo);
        h = h.cwiseMax(item.hi);
        cl = cl.cwiseMin(item.centre);
        ch = ch.cwiseMax(item.centre);
      }
    };
    const bool parallel = task.end - task.begin >= kParallelTask && !omp_in_parallel();
    if (!parallel) {
      bound(task.begin, task.end, lo, hi, clo, chi);
    } else {
#pragma omp parallel
      {
        Eigen::Vector3f l = Eigen::Vector3f::Constant(INFINITY), h = -l, cl = l, ch = h;
        const auto [begin, end] = thread_share(task.begin, task.end);
        bound(begin, end, l, h, cl, ch);
#pragma omp critical(isotet_bvh_bounds)
        lo = lo.cwiseMin(l), hi = hi.cwiseMax(h), clo = clo.cwiseMin(cl), chi = chi.cwiseMax(ch);
      }
    }
    nodes[task.node].lo = lo.cast<double>();
    nodes[task.node].hi = hi.cast<double>();
    const int count = task.end - task.begin;
    if (count <= kLeafSize) {
      nodes[task.node].first = task.begin;
      nodes[task.node].count = count;
      return;
    }
    int axis = 0;
    const Eigen::Vector3f extent = chi - clo;
    extent.maxCoeff(&axis);
    int mid = -1;
    if (!(extent[axis] > 0)) {
      mid = (task.begin + task.end) / 2;  // coincident centroids (duplicate faces): split by position in the list
    } else if (task.depth <= kSahMaxDepth) {
      // Binned SAH along `axis`.
      struct Bin {
        Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = Eigen::Vector3f::Constant(-INFINITY);
        int count = 0;
      };
      std::array<Bin, kBins> bins;
      const float scale = kBins / extent[axis];
      auto bin_of = [&](const Item& item) {
        return std::clamp(int((item.centre[axis] - clo[axis]) * scale), 0, kBins - 1);
      };
      auto fill = [&](int begin, int end, std::array<Bin, kBins>& into) {
        for (int i = begin; i < end; ++i) {
          const Item& item = items[i];
          Bin& bin = into[bin_of(item)];
          bin.lo = bin.lo.cwiseMin(item.lo);
          bin.hi = bin.hi.cwiseMax(item.hi);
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
      auto area = [](const Eigen::Vector3f& l, const Eigen::Vector3f& h) {
        const Eigen::Vector3d e = (h - l).cast<double>().cwiseMax(0.0);
        return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
      };
      std::array<double, kBins> left_cost{};
      Eigen::Vector3f l = Eigen::Vector3f::Constant(INFINITY), h = -l;
      int left_count = 0;
      for (int b = 0; b < kBins - 1; ++b) {
        l = l.cwiseMin(bins[b].lo);
        h = h.cwiseMax(bins[b].hi);
        left_count += bins[b].count;
        left_cost[b] = left_count ? area(l, h) * left_count : 0.0;
      }
      l = Eigen::Vector3f::Constant(INFINITY), h = -l;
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
        mid = int(std::partition(items.begin() + task.begin, items.begin() + task.end,
                                 [&](const Item& item) { return bin_of(item) < best_split; }) -
                  items.begin());
        if (mid == task.begin || mid == task.end) mid = -1;
      }
    }
    if (mid < 0) {  // median split on the widest centroid axis
      mid = (task.begin + task.end) / 2;
      std::nth_element(items.begin() + task.begin, items.begin() + mid, items.begin() + task.end,
                       [&](const Item& s, const Item& t) { return s.centre[axis] < t.centre[axis]; });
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
  // (a query's stack holds at most 3 entries per wide level, one wide level per two binary ones)
  assert(3 * (depth_ / 2 + 1) + 4 < kStackSize && "BVH deeper than the query stack");
  reserve_huge(order_, std::size_t(n));
  order_.resize(n);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) order_[i] = items[i].triangle;
  items = {};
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
  build_wide();
}

void TriangleBvh::build_wide() {
  wide_.clear();
  if (nodes_.empty()) return;
  extent_ = std::max(nodes_[0].lo.cwiseAbs().maxCoeff(), nodes_[0].hi.cwiseAbs().maxCoeff());
  if (nodes_[0].count > 0) return;
  // Breadth-first: wide node w stands for binary inner node binary_of[w] and holds its
  // grandchildren (a child that is a leaf stays one entry).
  std::vector<int> binary_of{0};
  reserve_huge(wide_, nodes_.size() / 2 + 1);
  for (std::size_t w = 0; w < binary_of.size(); ++w) {
    const Node& node = nodes_[binary_of[w]];
    int children[4], n = 0;
    for (int c = 0; c < 2; ++c) {
      const int child = node.first + c;
      if (nodes_[child].count > 0) {
        children[n++] = child;
      } else {
        children[n++] = nodes_[child].first;
        children[n++] = nodes_[child].first + 1;
      }
    }
    Wide wide;
    for (int q = 0; q < 4; ++q) {
      for (int axis = 0; axis < 3; ++axis) wide.lo[axis][q] = INFINITY, wide.hi[axis][q] = -INFINITY;
      wide.index[q] = 0;
      wide.count[q] = -1;
    }
    for (int q = 0; q < n; ++q) {
      const Node& child = nodes_[children[q]];
      for (int axis = 0; axis < 3; ++axis) {
        wide.lo[axis][q] = std::nextafter(float(child.lo[axis]), -INFINITY);
        wide.hi[axis][q] = std::nextafter(float(child.hi[axis]), INFINITY);
      }
      if (child.count > 0) {
        wide.index[q] = child.first;
        wide.count[q] = child.count;
      } else {
        wide.index[q] = int(binary_of.size());
        wide.count[q] = 0;
        binary_of.push_back(children[q]);
      }
    }
    wide_.push_back(wide);
  }
}

void TriangleBvh::test_leaf(const Eigen::Vector3d& p, int first, int count, Hit& best, double& best_distance) const {
  const double px = p.x(), py = p.y(), pz = p.z();
  for (int i = first; i < first + count; ++i) {
    const Eigen::Vector4d& sphere = spheres_[i];
    const double dx = px - sphere[0], dy = py - sphere[1], dz = pz - sphere[2];
    const double reach = best_distance + sphere[3], centre2 = dx * dx + dy * dy + dz * dz;
    if (centre2 > reach * reach) continue;  // the whole triangle is farther
    const Eigen::Vector4d& plane = planes_[i];
    const double height = std::abs(plane[0] * px + plane[1] * py + plane[2] * pz + plane[3]);
    // (slack: rounding of the plane equation, so that no test rejects the closest triangle)
    const double slack = 1e-14 * (std::abs(px) + std::abs(py) + std::abs(pz) + std::abs(plane[3]));
    if (height > best_distance * (1 + 1e-9) + slack) continue;  // so is its plane
    // The triangle lies in the disc of the sphere's radius around its centroid in its plane: the
    // distance is at least that to the disc, sqrt(height² + (lateral − radius)²).
    const double up = height + slack, down = std::max(0.0, height - slack);
    const double lateral = std::sqrt(std::max(0.0, centre2 - up * up)), off = std::max(0.0, lateral - sphere[3]);
    if (down * down + off * off > best.squared_distance * (1 + 1e-9)) continue;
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
}

TriangleBvh::Hit TriangleBvh::closest(const Eigen::Vector3d& p, double max_squared_distance) const {
  Hit best;
  best.squared_distance = max_squared_distance;
  best.point = Eigen::Vector3d::Constant(NAN);
  if (nodes_.empty()) return best;
  struct Entry {
    int index, count;  // as in Wide: wide node (count 0) or leaf slots [index, index + count)
    double d2;         // lower bound of the squared distance to the entry's box
  };
  Entry stack[kStackSize];
  int top = 0;
  double best_distance = std::sqrt(best.squared_distance);  // for the sphere test
  if (wide_.empty()) {
    stack[top++] = {nodes_[0].first, nodes_[0].count, box_squared_distance(p, nodes_[0].lo, nodes_[0].hi)};
  } else {
    stack[top++] = {0, 0, box_squared_distance(p, nodes_[0].lo, nodes_[0].hi)};
  }
  const FloatQuery query(p, extent_);
  while (top > 0) {
    const Entry e = stack[--top];
    if (!(e.d2 < best.squared_distance)) continue;
    if (e.count > 0) {
      test_leaf(p, e.index, e.count, best, best_distance);
      continue;
    }
    const Wide& w = wide_[e.index];
    const Eigen::Array4f d2 = query.squared_gaps(w.lo, w.hi);
    // Children that could hold a closer triangle, pushed farthest first so the nearest is searched
    // first (on ties, the first child: the binary tree's depth-first order).
    Entry near[4];
    int n = 0;
    for (int q = 0; q < 4; ++q) {
      const double lower = FloatQuery::lower_bound(d2[q]);
      if (!(lower < best.squared_distance)) continue;
      int at = n++;
      for (; at > 0 && near[at - 1].d2 <= lower; --at) near[at] = near[at - 1];
      near[at] = {w.index[q], w.count[q], lower};
    }
    for (int q = 0; q < n; ++q) stack[top++] = near[q];
  }
  return best;
}

void TriangleBvh::LeafList::clear() {
  for (int axis = 0; axis < 3; ++axis) lo[axis].clear(), hi[axis].clear();
  first.clear();
  count.clear();
}

void TriangleBvh::leaves_near(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double max_squared_distance,
                              LeafList& leaves) const {
  leaves.clear();
  if (nodes_.empty()) return;
  // Appends a leaf: its box is column `lane` of box_lo/box_hi.
  auto add = [&](int first, int count, const Eigen::Array4f box_lo[3], const Eigen::Array4f box_hi[3], int lane) {
    const int n = leaves.size();
    if (n % 4 == 0)
      for (int axis = 0; axis < 3; ++axis) {
        leaves.lo[axis].push_back(Eigen::Array4f::Constant(INFINITY));
        leaves.hi[axis].push_back(Eigen::Array4f::Constant(-INFINITY));
      }
    for (int axis = 0; axis < 3; ++axis) {
      leaves.lo[axis].back()[n % 4] = box_lo[axis][lane];
      leaves.hi[axis].back()[n % 4] = box_hi[axis][lane];
    }
    leaves.first.push_back(first);
    leaves.count.push_back(count);
  };
  if (wide_.empty()) {  // the whole tree is one leaf
    Eigen::Array4f box_lo[3], box_hi[3];
    for (int axis = 0; axis < 3; ++axis) {
      box_lo[axis] = Eigen::Array4f::Constant(std::nextafter(float(nodes_[0].lo[axis]), -INFINITY));
      box_hi[axis] = Eigen::Array4f::Constant(std::nextafter(float(nodes_[0].hi[axis]), INFINITY));
    }
    add(nodes_[0].first, nodes_[0].count, box_lo, box_hi, 0);
    return;
  }
  const FloatQuery query(lo, hi, extent_);  // box-to-box gaps: lower bounds, no needed leaf is left out
  int stack[kStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Wide& w = wide_[stack[--top]];
    const Eigen::Array4f d2 = query.squared_gaps(w.lo, w.hi);
    for (int q = 3; q >= 0; --q) {  // pushed last to first: children visited in order
      if (w.count[q] < 0 || !(FloatQuery::lower_bound(d2[q]) < max_squared_distance)) continue;
      if (w.count[q] > 0)
        add(w.index[q], w.count[q], w.lo, w.hi, q);
      else
        stack[top++] = w.index[q];
    }
  }
}

TriangleBvh::Hit TriangleBvh::closest_among(const Eigen::Vector3d& p, const LeafList& leaves,
                                            double max_squared_distance) const {
  Hit best;
  best.squared_distance = max_squared_distance;
  best.point = Eigen::Vector3d::Constant(NAN);
  double best_distance = std::sqrt(max_squared_distance);
  const FloatQuery query(p, extent_);
  const int chunks = int(leaves.lo[0].size());
  for (int c = 0; c < chunks; ++c) {
    const Eigen::Array4f box_lo[3] = {leaves.lo[0][c], leaves.lo[1][c], leaves.lo[2][c]};
    const Eigen::Array4f box_hi[3] = {leaves.hi[0][c], leaves.hi[1][c], leaves.hi[2][c]};
    const Eigen::Array4f d2 = query.squared_gaps(box_lo, box_hi);
    for (int lane = 0; lane < 4; ++lane) {
      if (!(FloatQuery::lower_bound(d2[lane]) < best.squared_distance)) continue;  // (padding: infinite)
      const int leaf = 4 * c + lane;
      test_leaf(p, leaves.first[leaf], leaves.count[leaf], best, best_distance);
    }
  }
  return best;
}

}  // namespace isotet
