#include "lib/candidate/red_green_refine.h"

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <string>

#include "lib/core/huge_pages.h"
#include "lib/core/memory_limit.h"
#include "lib/core/tet_mesh.h"

namespace isotet {

using bcc::LatticeTet;
using bcc::PointKey;

namespace {

constexpr PointKey kEmpty = ~PointKey(0);

// Open-addressing hash set of undirected lattice edges (pairs of point keys). Membership does
// not depend on insertion order, so the refinement is deterministic.
class EdgeSet {
 public:
  EdgeSet() { rehash(1 << 16); }
  bool contains(PointKey a, PointKey b) const {
    if (a > b) std::swap(a, b);
    for (std::size_t i = slot(a, b);; i = (i + 1) & mask_) {
      if (slots_[i].lo == kEmpty) return false;
      if (slots_[i].lo == a && slots_[i].hi == b) return true;
    }
  }
  void insert(PointKey a, PointKey b) {
    if (a > b) std::swap(a, b);
    if (2 * (count_ + 1) > slots_.size()) rehash(2 * slots_.size());
    place(a, b);
  }
  /// Makes room for `more` insertions without rehashing on the way.
  void reserve_more(std::size_t more) {
    std::size_t capacity = slots_.size();
    while (2 * (count_ + more) > capacity) capacity *= 2;
    if (capacity != slots_.size()) rehash(capacity);
  }
  std::size_t size() const { return count_; }

 private:
  struct Slot {
    PointKey lo, hi;
  };
  static std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }
  std::size_t slot(PointKey a, PointKey b) const { return std::size_t(mix(a * 0x9e3779b97f4a7c15ULL ^ mix(b))) & mask_; }
  void place(PointKey a, PointKey b) {
    for (std::size_t i = slot(a, b);; i = (i + 1) & mask_) {
      if (slots_[i].lo == kEmpty) {
        slots_[i] = {a, b};
        ++count_;
        return;
      }
      if (slots_[i].lo == a && slots_[i].hi == b) return;
    }
  }
  void rehash(std::size_t capacity) {
    std::vector<Slot> old;
    fill_huge(old, capacity, Slot{kEmpty, kEmpty});
    old.swap(slots_);
    mask_ = capacity - 1;
    count_ = 0;
    for (const Slot& s : old)
      if (s.lo != kEmpty) place(s.lo, s.hi);
  }
  std::vector<Slot> slots_;
  std::size_t mask_ = 0, count_ = 0;
};

// Edge masks (bit e = kTetEdges[e]) of the four faces: face f is opposite vertex f.
constexpr int kFaceEdgeMask[4] = {(1 << 3) | (1 << 4) | (1 << 5), (1 << 1) | (1 << 2) | (1 << 5),
                                  (1 << 0) | (1 << 2) | (1 << 4), (1 << 0) | (1 << 1) | (1 << 3)};
// Pairs of opposite edges.
constexpr int kOppositeMask[3] = {(1 << 0) | (1 << 5), (1 << 1) | (1 << 4), (1 << 2) | (1 << 3)};

constexpr int kRefine = -1;

// The split pattern of a leaf (bit mask of its split edges), or kRefine when it must be red-refined:
// an unsupported pattern, or a finer split on one of its edges or faces (level jump above one).
int classify(const LatticeTet& t, const EdgeSet& split) {
  int mask = 0;
  for (int e = 0; e < 6; ++e)
    if (split.contains(t.v[kTetEdges[e][0]], t.v[kTetEdges[e][1]])) mask |= 1 << e;
  if (mask == 0) return 0;
  const int count = __builtin_popcount(unsigned(mask));
  bool supported = count == 1;
  if (count == 2) supported = mask != kOppositeMask[0] && mask != kOppositeMask[1] && mask != kOppositeMask[2];
  if (count == 3)
    for (int f = 0; f < 4; ++f) supported = supported || mask == kFaceEdgeMask[f];
  if (!supported) return kRefine;
  PointKey mid[6] = {};
  for (int e = 0; e < 6; ++e) {
    if (!(mask >> e & 1)) continue;
    const PointKey a = t.v[kTetEdges[e][0]], b = t.v[kTetEdges[e][1]];
    mid[e] = bcc::midpoint(a, b);
    if (split.contains(a, mid[e]) || split.contains(mid[e], b)) return kRefine;
  }
  for (int f = 0; f < 4; ++f) {
    if ((mask & kFaceEdgeMask[f]) != kFaceEdgeMask[f]) continue;
    int es[3], n = 0;
    for (int e = 0; e < 6; ++e)
      if (kFaceEdgeMask[f] >> e & 1) es[n++] = e;
    if (split.contains(mid[es[0]], mid[es[1]]) || split.contains(mid[es[0]], mid[es[2]]) ||
        split.contains(mid[es[1]], mid[es[2]]))
      return kRefine;
  }
  return mask;
}

struct OutTet {
  std::array<PointKey, 4> v;
  int level;
  int green;
};

template <class Out>
void push_oriented(Out& out, PointKey a, PointKey b, PointKey c, PointKey d, int level, int green) {
  if (bcc::orientation(a, b, c, d) < 0) std::swap(c, d);
  assert(bcc::orientation(a, b, c, d) > 0 && "degenerate green tet");
  out.push_back({{a, b, c, d}, level, green});
}

// Tets emit() writes for a leaf of this split pattern: 1 red, or 2, 3, 4 greens.
int emitted_count(int mask) { return 1 + __builtin_popcount(unsigned(mask)); }

// Emits a leaf as itself (mask 0) or as its green children.
template <class Out>
void emit(const LatticeTet& t, int mask, Out& out) {
  const auto& v = t.v;
  const int count = __builtin_popcount(unsigned(mask));
  if (count == 0) {
    out.push_back({v, t.level, 0});
    return;
  }
  if (count == 1) {
    const int e = __builtin_ctz(unsigned(mask));
    const int a = kTetEdges[e][0], b = kTetEdges[e][1];
    int others[2], n = 0;
    for (int i = 0; i < 4; ++i)
      if (i != a && i != b) others[n++] = i;
    const PointKey m = bcc::midpoint(v[a], v[b]);
    push_oriented(out, v[a], m, v[others[0]], v[others[1]], t.level, 1);
    push_oriented(out, m, v[b], v[others[0]], v[others[1]], t.level, 1);
    return;
  }
  // Two or three split edges on face f (opposite vertex d).
  int f = 0;
  while ((mask & kFaceEdgeMask[f]) != mask) ++f;
  const int d = f;
  if (count == 3) {
    const int a = kTetFaces[f][0], b = kTetFaces[f][1], c = kTetFaces[f][2];
    const PointKey mab = bcc::midpoint(v[a], v[b]), mbc = bcc::midpoint(v[b], v[c]), mca = bcc::midpoint(v[c], v[a]);
    push_oriented(out, v[a], mab, mca, v[d], t.level, 3);
    push_oriented(out, v[b], mbc, mab, v[d], t.level, 3);
    push_oriented(out, v[c], mca, mbc, v[d], t.level, 3);
    push_oriented(out, mab, mbc, mca, v[d], t.level, 3);
    return;
  }
  // count == 2: the split edges share vertex a; b, c are the other face vertices.
  const int e0 = __builtin_ctz(unsigned(mask)), e1 = __builtin_ctz(unsigned(mask & (mask - 1)));
  int a = -1;
  for (int i : kTetEdges[e0])
    if (i == kTetEdges[e1][0] || i == kTetEdges[e1][1]) a = i;
  const int b = kTetEdges[e0][0] == a ? kTetEdges[e0][1] : kTetEdges[e0][0];
  const int c = kTetEdges[e1][0] == a ? kTetEdges[e1][1] : kTetEdges[e1][0];
  const PointKey mab = bcc::midpoint(v[a], v[b]), mac = bcc::midpoint(v[a], v[c]);
  push_oriented(out, v[a], mab, mac, v[d], t.level, 2);
  // The quad mab, b, c, mac: diagonal mab–c or mac–b, chosen by the face alone.
  const std::int64_t l1 = bcc::squared_distance(mab, v[c]), l2 = bcc::squared_distance(mac, v[b]);
  const bool use_mab_c = l1 != l2 ? l1 < l2 : std::min(mab, v[c]) < std::min(mac, v[b]);
  if (use_mab_c) {
    push_oriented(out, mab, v[b], v[c], v[d], t.level, 2);
    push_oriented(out, mab, v[c], mac, v[d], t.level, 2);
  } else {
    push_oriented(out, mab, v[b], mac, v[d], t.level, 2);
    push_oriented(out, mac, v[b], v[c], v[d], t.level, 2);
  }
}

// Which leaves a closure pass has to classify again. A leaf's pattern depends only on whether
// segments on its own closed boundary are split, and a refinement splits only the edges of the
// refined tet, so a leaf can change only if it shares a point with a tet refined in the pass
// before; then their bounding boxes meet. Boxes are compared through a grid of cells marked
// under the refined tets' boxes (a closed box marks every cell it meets, so meeting boxes share
// a marked cell).
class TouchedCells {
 public:
  /// hi: the largest coordinate on each axis.
  explicit TouchedCells(const std::array<std::int64_t, 3>& hi) {
    // Cells of 2^shift units, at most about 2^22 of them.
    while (((hi[0] >> shift_) + 1) * ((hi[1] >> shift_) + 1) * ((hi[2] >> shift_) + 1) > (std::int64_t(1) << 22)) ++shift_;
    for (int a = 0; a < 3; ++a) size_[a] = (hi[a] >> shift_) + 1;
    cells_.assign(std::size_t(size_[0] * size_[1] * size_[2]), 0);
  }
  void clear() { std::fill(cells_.begin(), cells_.end(), 0); }
  void mark(const LatticeTet& t) {
    visit(t, [&](std::size_t c) {
      cells_[c] = 1;
      return false;
    });
  }
  bool touches(const LatticeTet& t) const {
    return visit(t, [&](std::size_t c) { return cells_[c] != 0; });
  }

 private:
  // Calls f on the cells under t's box until it returns true; returns whether it did.
  template <class F>
  bool visit(const LatticeTet& t, F&& f) const {
    std::int64_t lo[3], hi[3];
    const auto p0 = bcc::unpack(t.v[0]);
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = p0[a];
    for (int k = 1; k < 4; ++k) {
      const auto p = bcc::unpack(t.v[k]);
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    }
    for (std::int64_t z = lo[2] >> shift_; z <= hi[2] >> shift_; ++z)
      for (std::int64_t y = lo[1] >> shift_; y <= hi[1] >> shift_; ++y)
        for (std::int64_t x = lo[0] >> shift_; x <= hi[0] >> shift_; ++x)
          if (f(std::size_t(x + size_[0] * (y + size_[1] * z)))) return true;
    return false;
  }
  int shift_ = 0;
  std::int64_t size_[3] = {0, 0, 0};
  std::vector<char> cells_;
};

// Dense numbering of lattice points: open addressing from key to index, growing as keys arrive.
class PointIndex {
 public:
  explicit PointIndex(std::size_t expected) {
    std::size_t capacity = 1024;
    while (capacity < 2 * expected) capacity *= 2;
    rehash(capacity);
  }
  // Inserts key (if new); returns true when it was new.
  bool insert(PointKey key) {
    if (2 * (count_ + 1) > keys_.size()) rehash(2 * keys_.size());
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return false;
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        ++count_;
        return true;
      }
    }
  }
  /// Sets the index of every inserted key to its rank in `sorted` (all the inserted keys, sorted).
  void number(const std::vector<PointKey>& sorted) {
    values_.assign(keys_.size(), -1);
    for (std::size_t v = 0; v < sorted.size(); ++v) {
      std::size_t i = slot(sorted[v]);
      while (keys_[i] != sorted[v]) i = (i + 1) & mask_;
      values_[i] = int(v);
    }
  }
  int find(PointKey key) const {
    std::size_t i = slot(key);
    while (keys_[i] != key) i = (i + 1) & mask_;
    return values_[i];
  }

 private:
  std::size_t slot(PointKey key) const {
    std::uint64_t x = key * 0x9e3779b97f4a7c15ULL;
    return std::size_t(x ^ (x >> 29)) & mask_;
  }
  void rehash(std::size_t capacity) {
    std::vector<PointKey> old;
    fill_huge(old, capacity, kEmpty);
    old.swap(keys_);
    mask_ = capacity - 1;
    for (PointKey key : old)
      if (key != kEmpty) {
        std::size_t i = slot(key);
        while (keys_[i] != kEmpty) i = (i + 1) & mask_;
        keys_[i] = key;
      }
  }
  std::vector<PointKey> keys_;
  std::vector<int> values_;
  std::size_t mask_ = 0, count_ = 0;
};

// A leaf's output tets (1 red or 2-4 greens) in a small buffer.
struct EmittedTets {
  OutTet tets[4];
  int count = 0;
  void push_back(const OutTet& t) { tets[count++] = t; }
};

}  // namespace

struct RedGreenRefinement::State {
  // The refinement tree: the coarse tets are the roots; a refined tet's 8 red children are stored
  // together (first_child). Children are appended, so a node's index says nothing about the output
  // order, which is the tree's (depth first, children in red_children order): the order a list of
  // leaves has when each refined leaf is replaced by its children in place.
  struct Node {
    LatticeTet tet;
    int first_child = -1;   // -1: a leaf
    int pattern = 0;        // a leaf's split pattern (classify), kept up to date by the closure
    bool in_sizing = false; // reached by the sizing refinements alone (the rule is asked of it)
    bool by_rule = false;   // refined by the rule or `more` (else, when refined, by the closure)
    bool declined = false;  // the rule has said no
  };

  std::vector<Node> nodes;
  std::size_t roots = 0;
  EdgeSet split;
  int max_level = 0;
  std::vector<int> refined_since_close;  // nodes refined by refine() since the last closure
  std::array<std::int64_t, 3> hi{0, 0, 0};

  // Gives node i its 8 children (their index is returned) and records its edges as split.
  int add_children(int i) {
    const auto children = bcc::red_children(nodes[std::size_t(i)].tet);
    const int first = int(nodes.size());
    nodes[std::size_t(i)].first_child = first;
    for (const LatticeTet& c : children) {
      nodes.emplace_back();
      nodes.back().tet = c;
    }
    for (const auto& e : kTetEdges) split.insert(nodes[std::size_t(i)].tet.v[e[0]], nodes[std::size_t(i)].tet.v[e[1]]);
    return first;
  }
  // Room for `refinements` more add_children calls, after checking the memory they need.
  void reserve_refinements(std::size_t refinements) {
    check_allocation(double(nodes.size() + 8 * refinements), sizeof(Node) + 48.0,
                     "red refinement to " + std::to_string(nodes.size() + 8 * refinements) + " tets");
    if (nodes.size() + 8 * refinements > nodes.capacity()) {
      std::vector<Node> larger;
      reserve_huge(larger, std::max(2 * nodes.capacity(), nodes.size() + 8 * refinements));
      larger.assign(nodes.begin(), nodes.end());
      nodes.swap(larger);
    }
    split.reserve_more(2 * refinements);  // about 6 edges per tet, each shared by about 3 refined tets
  }
  // Calls leaf(i) for the leaves of the subtree of `root`, depth first in the tree's order, skipping
  // the subtrees whose root fails keep(node).
  template <class Keep, class Leaf>
  void visit_leaves(int root, std::vector<int>& stack, const Keep& keep, const Leaf& leaf) const {
    stack.assign(1, root);
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      const Node& n = nodes[std::size_t(i)];
      if (!keep(n)) continue;
      if (n.first_child < 0) {
        leaf(i);
        continue;
      }
      for (int c = 7; c >= 0; --c) stack.push_back(n.first_child + c);
    }
  }
  // Leaves of the subtree of `root` whose box meets a marked cell (children's boxes lie in their
  // parent's, so a subtree whose root misses every marked cell is skipped).
  void touching_leaves(int root, const TouchedCells& touched, std::vector<int>& out, std::vector<int>& stack) const {
    visit_leaves(root, stack, [&](const Node& n) { return touched.touches(n.tet); }, [&](int i) { out.push_back(i); });
  }
  // Leaves in the tree's order.
  std::vector<int> leaves_in_order() const {
    std::vector<int> out, stack;
    for (std::size_t r = 0; r < roots; ++r)
      visit_leaves(int(r), stack, [](const Node&) { return true; }, [&](int i) { out.push_back(i); });
    return out;
  }
};

RedGreenRefinement::RedGreenRefinement(std::vector<LatticeTet> coarse, int max_level) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.max_level = max_level;
  s.roots = coarse.size();
  s.nodes.resize(coarse.size());
  for (std::size_t i = 0; i < coarse.size(); ++i) {
    s.nodes[i].tet = coarse[i];
    s.nodes[i].in_sizing = true;
    for (PointKey key : coarse[i].v) {
      const auto p = bcc::unpack(key);
      for (int a = 0; a < 3; ++a) s.hi[std::size_t(a)] = std::max(s.hi[std::size_t(a)], p[std::size_t(a)]);
    }
  }
}
RedGreenRefinement::~RedGreenRefinement() = default;
RedGreenRefinement::RedGreenRefinement(RedGreenRefinement&&) noexcept = default;
RedGreenRefinement& RedGreenRefinement::operator=(RedGreenRefinement&&) noexcept = default;

void RedGreenRefinement::refine(const RefineCriterion& rule, const RefineCriterion& more, const ProgressFn& progress) {
  using Node = State::Node;
  State& s = *state_;
  // One level at a time, over the leaves of the sizing refinements (a tet the closure refined
  // earlier counts as a leaf here: its children exist already and are asked in the next level).
  for (int level = 0; level < s.max_level; ++level) {
    report(progress, "refine", double(level) / double(s.max_level + 1));
    std::vector<int> asked;
    for (std::size_t i = 0; i < s.nodes.size(); ++i) {
      const Node& n = s.nodes[i];
      if (n.in_sizing && !n.by_rule && n.tet.level == level && (more || !n.declined)) asked.push_back(int(i));
    }
    std::vector<char> yes(asked.size(), 0);
#pragma omp parallel for schedule(dynamic, 4096)
    for (std::size_t k = 0; k < asked.size(); ++k) {
      Node& n = s.nodes[std::size_t(asked[k])];
      bool refine_it = more && more(n.tet);
      if (!refine_it && !n.declined) {
        refine_it = rule(n.tet);
        n.declined = !refine_it;
      }
      yes[k] = refine_it;
    }
    s.reserve_refinements(std::size_t(std::count(yes.begin(), yes.end(), 1)));
    for (std::size_t k = 0; k < asked.size(); ++k) {
      if (!yes[k]) continue;
      const int i = asked[k];
      s.nodes[std::size_t(i)].by_rule = true;
      const int first = s.nodes[std::size_t(i)].first_child >= 0 ? s.nodes[std::size_t(i)].first_child : s.add_children(i);
      for (int c = 0; c < 8; ++c) s.nodes[std::size_t(first + c)].in_sizing = true;
      s.refined_since_close.push_back(i);
    }
  }
}

RedGreenMesh RedGreenRefinement::mesh(const ProgressFn& progress) {
  using Node = State::Node;
  State& s = *state_;
  RedGreenMesh result;
  // Green closure to a fixed point. Only leaves touching a tet refined since the last pass can
  // change pattern (TouchedCells); every other leaf keeps its pattern from an earlier closure, or
  // 0 (no split edge) if it never touched a refined tet.
  TouchedCells touched(s.hi);
  std::vector<int> refined = std::move(s.refined_since_close);
  s.refined_since_close.clear();
  while (!refined.empty()) {
    ++result.closure_rounds;
    report(progress, "refine", double(s.max_level) / double(s.max_level + 1));
    touched.clear();
    for (int i : refined) touched.mark(s.nodes[std::size_t(i)].tet);
    std::vector<int> dirty;
#pragma omp parallel
    {
      std::vector<int> mine, stack;
#pragma omp for schedule(dynamic, 256) nowait
      for (std::size_t r = 0; r < s.roots; ++r) s.touching_leaves(int(r), touched, mine, stack);
#pragma omp critical
      dirty.insert(dirty.end(), mine.begin(), mine.end());
    }
    std::vector<char> must_refine(dirty.size(), 0);
#pragma omp parallel for schedule(dynamic, 4096)
    for (std::size_t k = 0; k < dirty.size(); ++k) {
      Node& n = s.nodes[std::size_t(dirty[k])];
      n.pattern = classify(n.tet, s.split);
      must_refine[k] = n.pattern == kRefine;
    }
    refined.clear();
    for (std::size_t k = 0; k < dirty.size(); ++k)
      if (must_refine[k]) refined.push_back(dirty[k]);
    std::sort(refined.begin(), refined.end());  // the tree does not depend on it; node numbering does
    s.reserve_refinements(refined.size());
    for (int i : refined) {
      assert(s.nodes[std::size_t(i)].tet.level < s.max_level && "closure asked to refine a finest-level tet");
      s.add_children(i);
    }
  }

  // Emit red leaves and green children in the tree's order; number the points in key order.
  for (const Node& n : s.nodes)
    if (n.first_child >= 0) ++(n.by_rule ? result.refined_by_rule : result.refined_by_closure);
  const std::vector<int> leaves = s.leaves_in_order();
  // Two passes over the leaves' output tets, emitted again in the second rather than stored: the
  // first numbers the points, the second writes the tets.
  std::vector<std::size_t> first(leaves.size() + 1, 0);
  for (std::size_t i = 0; i < leaves.size(); ++i)
    first[i + 1] = first[i] + std::size_t(emitted_count(s.nodes[std::size_t(leaves[i])].pattern));
  PointIndex index(leaves.size() / 2);
  for (int leaf : leaves) {
    EmittedTets tets;
    emit(s.nodes[std::size_t(leaf)].tet, s.nodes[std::size_t(leaf)].pattern, tets);
    for (int k = 0; k < tets.count; ++k)
      for (PointKey key : tets.tets[k].v)
        if (index.insert(key)) result.points.push_back(key);
  }
  std::sort(result.points.begin(), result.points.end());
  index.number(result.points);
  reserve_huge(result.tets, first.back());
  result.tets.resize(first.back());
  fill_huge(result.level, first.back(), 0);
  fill_huge(result.green, first.back(), 0);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    EmittedTets tets;
    emit(s.nodes[std::size_t(leaves[i])].tet, s.nodes[std::size_t(leaves[i])].pattern, tets);
    for (int k = 0; k < tets.count; ++k) {
      const std::size_t t = first[i] + std::size_t(k);
      for (int c = 0; c < 4; ++c) result.tets[t][c] = index.find(tets.tets[k].v[c]);
      result.level[t] = tets.tets[k].level;
      result.green[t] = tets.tets[k].green;
    }
  }
  report(progress, "refine", 1.0);
  return result;
}

RedGreenMesh red_green_refine(std::vector<LatticeTet> coarse, int max_level, const RefineCriterion& refine,
                              const ProgressFn& progress) {
  RedGreenRefinement refinement(std::move(coarse), max_level);
  refinement.refine(refine, nullptr, progress);
  return refinement.mesh(progress);
}

}  // namespace isotet
