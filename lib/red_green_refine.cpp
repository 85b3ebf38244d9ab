#include "lib/red_green_refine.h"

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <string>

#include "lib/memory_limit.h"
#include "lib/tet_mesh.h"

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
    std::vector<Slot> old(capacity, Slot{kEmpty, kEmpty});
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

// Writes tets one after the other from a fixed position (each leaf owns its slots).
struct OutSlots {
  OutTet* next;
  void push_back(const OutTet& t) { *next++ = t; }
};

void push_oriented(OutSlots& out, PointKey a, PointKey b, PointKey c, PointKey d, int level, int green) {
  if (bcc::orientation(a, b, c, d) < 0) std::swap(c, d);
  assert(bcc::orientation(a, b, c, d) > 0 && "degenerate green tet");
  out.push_back({{a, b, c, d}, level, green});
}

// Tets emit() writes for a leaf of this split pattern: 1 red, or 2, 3, 4 greens.
int emitted_count(int mask) { return 1 + __builtin_popcount(unsigned(mask)); }

// Emits a leaf as itself (mask 0) or as its green children.
void emit(const LatticeTet& t, int mask, OutSlots& out) {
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

// Replaces the marked leaves by their red children (in place of the parent, so the order stays
// deterministic) and records the parents' edges as split. Returns each old leaf's new position
// (#old leaves + 1 entries; a marked leaf's children start there).
std::vector<std::size_t> refine_marked(std::vector<LatticeTet>& leaves, const std::vector<char>& marked,
                                       std::size_t marked_count, EdgeSet& split) {
  check_allocation(double(leaves.size() + 7 * marked_count), 2.0 * sizeof(LatticeTet) + 48.0,
                   "red refinement to " + std::to_string(leaves.size() + 7 * marked_count) + " tets");
  split.reserve_more(2 * marked_count);  // about 6 edges per tet, each shared by about 3 refined tets
  std::vector<std::size_t> position(leaves.size() + 1, 0);
  for (std::size_t i = 0; i < leaves.size(); ++i) position[i + 1] = position[i] + (marked[i] ? 8 : 1);
  std::vector<LatticeTet> next(position.back());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    if (!marked[i]) {
      next[position[i]] = leaves[i];
      continue;
    }
    const auto children = bcc::red_children(leaves[i]);
    std::copy(children.begin(), children.end(), next.begin() + std::ptrdiff_t(position[i]));
  }
  for (std::size_t i = 0; i < leaves.size(); ++i)
    if (marked[i])
      for (const auto& e : kTetEdges) split.insert(leaves[i].v[e[0]], leaves[i].v[e[1]]);
  leaves.swap(next);
  return position;
}

// A per-leaf value moved along with refine_marked: unmarked leaves keep theirs, children get `fresh`.
template <class T>
void carry(std::vector<T>& values, const std::vector<char>& marked, const std::vector<std::size_t>& position, T fresh) {
  std::vector<T> next(position.back(), fresh);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!marked[i]) next[position[i]] = values[i];
  values.swap(next);
}

// Which leaves a closure pass has to classify again. A leaf's pattern depends only on whether
// segments on its own closed boundary are split, and a refinement splits only the edges of the
// refined tet, so a leaf can change only if it shares a point with a tet refined in the pass
// before; then their bounding boxes meet. Boxes are compared through a grid of cells marked
// under the refined tets' boxes (a closed box marks every cell it meets, so meeting boxes share
// a marked cell).
class TouchedCells {
 public:
  explicit TouchedCells(const std::vector<LatticeTet>& leaves) {
    std::int64_t hi[3] = {0, 0, 0};
    for (const LatticeTet& t : leaves)
      for (PointKey key : t.v) {
        const auto p = bcc::unpack(key);
        for (int a = 0; a < 3; ++a) hi[a] = std::max(hi[a], p[a]);
      }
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

// Dense numbering of lattice points: open addressing from key to index.
class PointIndex {
 public:
  explicit PointIndex(std::size_t expected) {
    std::size_t capacity = 1024;
    while (capacity < 2 * expected) capacity *= 2;
    keys_.assign(capacity, kEmpty);
    values_.assign(capacity, -1);
    mask_ = capacity - 1;
  }
  // Inserts key (if new); returns true when it was new.
  bool insert(PointKey key) {
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return false;
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        return true;
      }
    }
  }
  int& operator[](PointKey key) {
    std::size_t i = slot(key);
    while (keys_[i] != key) i = (i + 1) & mask_;
    return values_[i];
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
  std::vector<PointKey> keys_;
  std::vector<int> values_;
  std::size_t mask_;
};

}  // namespace

struct RedGreenRefinement::State {
  std::vector<LatticeTet> leaves;
  std::vector<char> declined;  // per leaf: the rule has said no
  EdgeSet split;
  int max_level = 0;
  std::size_t refined_by_rule = 0;
};

RedGreenRefinement::RedGreenRefinement(std::vector<LatticeTet> coarse, int max_level) : state_(std::make_unique<State>()) {
  state_->declined.assign(coarse.size(), 0);
  state_->leaves = std::move(coarse);
  state_->max_level = max_level;
}
RedGreenRefinement::~RedGreenRefinement() = default;
RedGreenRefinement::RedGreenRefinement(RedGreenRefinement&&) noexcept = default;
RedGreenRefinement& RedGreenRefinement::operator=(RedGreenRefinement&&) noexcept = default;

void RedGreenRefinement::refine(const RefineCriterion& rule, const RefineCriterion& more, const ProgressFn& progress) {
  State& s = *state_;
  // One level at a time; a level with nothing to refine does not end the loop, since leaves of
  // finer levels may exist from an earlier call.
  for (int level = 0; level < s.max_level; ++level) {
    report(progress, "refine", double(level) / double(s.max_level + 1));
    std::vector<char> marked(s.leaves.size(), 0);
    std::size_t count = 0;
#pragma omp parallel for schedule(dynamic, 4096) reduction(+ : count)
    for (std::size_t i = 0; i < s.leaves.size(); ++i) {
      if (s.leaves[i].level != level) continue;
      bool yes = more && more(s.leaves[i]);
      if (!yes && !s.declined[i]) {
        yes = rule(s.leaves[i]);
        s.declined[i] = !yes;
      }
      if (yes) {
        marked[i] = 1;
        ++count;
      }
    }
    if (count == 0) continue;
    s.refined_by_rule += count;
    const auto position = refine_marked(s.leaves, marked, count, s.split);
    carry(s.declined, marked, position, char(0));
  }
}

namespace {

RedGreenMesh close_and_emit(std::vector<LatticeTet> leaves, EdgeSet split, int max_level, std::size_t refined_by_rule,
                            const ProgressFn& progress) {
  RedGreenMesh result;
  result.refined_by_rule = refined_by_rule;

  // Green closure to a fixed point; after the first pass only the leaves touching a tet refined in
  // the pass before are classified again (TouchedCells).
  std::vector<int> pattern(leaves.size(), 0);
  std::vector<char> dirty(leaves.size(), 1);
  TouchedCells touched(leaves);
  for (;;) {
    ++result.closure_rounds;
    report(progress, "refine", double(max_level) / double(max_level + 1));
    std::vector<char> marked(leaves.size(), 0);
    std::size_t count = 0;
#pragma omp parallel for schedule(dynamic, 4096) reduction(+ : count)
    for (std::size_t i = 0; i < leaves.size(); ++i) {
      if (!dirty[i]) continue;
      pattern[i] = classify(leaves[i], split);
      if (pattern[i] == kRefine) {
        assert(leaves[i].level < max_level && "closure asked to refine a finest-level tet");
        marked[i] = 1;
        ++count;
      }
    }
    if (count == 0) break;
    result.refined_by_closure += count;
    touched.clear();
    for (std::size_t i = 0; i < leaves.size(); ++i)
      if (marked[i]) touched.mark(leaves[i]);
    const auto position = refine_marked(leaves, marked, count, split);
    carry(pattern, marked, position, 0);
    dirty.assign(leaves.size(), 0);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < leaves.size(); ++i) dirty[i] = touched.touches(leaves[i]);
  }

  // Emit red leaves and green children; number the points in key order.
  std::vector<std::size_t> first(leaves.size() + 1, 0);
  for (std::size_t i = 0; i < leaves.size(); ++i) first[i + 1] = first[i] + std::size_t(emitted_count(pattern[i]));
  std::vector<OutTet> out(first.back());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    OutSlots slots{out.data() + first[i]};
    emit(leaves[i], pattern[i], slots);
  }
  leaves.clear();
  leaves.shrink_to_fit();
  // Number the points in key order: distinct keys through a hash table, then sort only those.
  PointIndex index(out.size());
  for (const OutTet& t : out)
    for (PointKey key : t.v)
      if (index.insert(key)) result.points.push_back(key);
  std::sort(result.points.begin(), result.points.end());
  for (std::size_t v = 0; v < result.points.size(); ++v) index[result.points[v]] = int(v);
  result.tets.resize(out.size());
  result.level.resize(out.size());
  result.green.resize(out.size());
#pragma omp parallel for schedule(static)
  for (std::size_t t = 0; t < out.size(); ++t) {
    for (int k = 0; k < 4; ++k) result.tets[t][k] = index.find(out[t].v[k]);
    result.level[t] = out[t].level;
    result.green[t] = out[t].green;
  }
  report(progress, "refine", 1.0);
  return result;
}

}  // namespace

RedGreenMesh RedGreenRefinement::mesh(const ProgressFn& progress) const& {
  return close_and_emit(state_->leaves, state_->split, state_->max_level, state_->refined_by_rule, progress);
}

RedGreenMesh RedGreenRefinement::mesh(const ProgressFn& progress) && {
  State& s = *state_;
  return close_and_emit(std::move(s.leaves), std::move(s.split), s.max_level, s.refined_by_rule, progress);
}

RedGreenMesh red_green_refine(std::vector<LatticeTet> coarse, int max_level, const RefineCriterion& refine,
                              const ProgressFn& progress) {
  RedGreenRefinement refinement(std::move(coarse), max_level);
  refinement.refine(refine, nullptr, progress);
  return std::move(refinement).mesh(progress);
}

}  // namespace isotet
