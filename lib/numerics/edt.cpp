#include "lib/numerics/edt.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kBatch = 16;  // neighbouring lines processed together (cache lines along i)

void check_grid(std::size_t flags, const std::array<int, 3>& size, const Eigen::Vector3d& spacing,
                const char* what) {
  for (int a = 0; a < 3; ++a)
    if (size[a] <= 0) throw InputError(std::string(what) + ": grid has an empty axis");
  const double count = double(size[0]) * double(size[1]) * double(size[2]);
  if (count > double(std::numeric_limits<std::int32_t>::max()))
    throw ResourceError(std::string(what) + ": grid of " + std::to_string(count) +
                        " voxels is larger than the 2^31-1 supported");
  if (double(flags) != count)
    throw InputError(std::string(what) + ": " + std::to_string(flags) + " flags for a grid of " +
                     std::to_string(std::size_t(count)) + " voxels");
  if (!(spacing.array() > 0).all() || !spacing.allFinite())
    throw InputError(std::string(what) + ": spacing must be positive and finite");
}

// Pass 1 (along i) on a binary line: distance to the nearest feature by two sweeps.
void binary_line(const std::uint8_t* feature, int n, double h, std::size_t line_start, double* d,
                 std::int32_t* nearest, int* last) {
  int prev = -1;
  for (int p = 0; p < n; ++p) {
    if (feature[p]) prev = p;
    last[p] = prev;
  }
  int next = -1;
  for (int p = n - 1; p >= 0; --p) {
    if (feature[p]) next = p;
    int q = last[p];
    if (next >= 0 && (q < 0 || next - p < p - q)) q = next;
    if (q < 0) {
      d[p] = kInf;
      nearest[p] = -1;
    } else {
      const double dist = double(p - q) * h;
      d[p] = dist * dist;
      nearest[p] = std::int32_t(line_start + std::size_t(q));
    }
  }
}

// One Felzenszwalb–Huttenlocher pass: out[p] = min_q f[q] + ((p - q) h)², over finite f[q].
// v, z: scratch of n and n+1 entries. Writes the minimising site's nearest index to out_nearest.
void envelope_line(const double* f, const std::int32_t* in_nearest, int n, double h, double* out,
                   std::int32_t* out_nearest, int* v, double* z) {
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!(f[q] < kInf)) continue;
    const double fq = f[q] + (q * h) * (q * h);
    double s = -kInf;
    while (k >= 0) {
      const int r = v[k];
      s = (fq - (f[r] + (r * h) * (r * h))) / (2.0 * h * (q - r));
      if (s <= z[k]) {
        --k;
        s = -kInf;
      } else {
        break;
      }
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -kInf : s;
    z[k + 1] = kInf;
  }
  if (k < 0) {
    for (int p = 0; p < n; ++p) {
      out[p] = kInf;
      out_nearest[p] = -1;
    }
    return;
  }
  int j = 0;
  for (int p = 0; p < n; ++p) {
    const double x = p * h;
    while (z[j + 1] < x) ++j;
    const double dx = (p - v[j]) * h;
    out[p] = f[v[j]] + dx * dx;
    out_nearest[p] = in_nearest[v[j]];
  }
}

// Envelope pass along axis 1 or 2 on d/nearest in place, lines batched along i for locality.
void envelope_pass(int axis, const std::array<int, 3>& size, double h, std::vector<double>& d,
                   std::vector<std::int32_t>& nearest) {
  const int ni = size[0], nj = size[1], nk = size[2];
  const int n = size[axis];
  const int other = axis == 1 ? nk : nj;  // the axis that is neither i nor `axis`
  const std::size_t stride = axis == 1 ? std::size_t(ni) : std::size_t(ni) * nj;
  const int i_batches = (ni + kBatch - 1) / kBatch;
  const long long tasks = (long long)i_batches * other;
#pragma omp parallel
  {
    std::vector<double> f(std::size_t(n) * kBatch), out(n), z(n + 1);
    std::vector<std::int32_t> near_in(std::size_t(n) * kBatch), near_out(n);
    std::vector<int> v(n);
#pragma omp for schedule(static)
    for (long long t = 0; t < tasks; ++t) {
      const int o = int(t / i_batches);
      const int i0 = int(t % i_batches) * kBatch;
      const int b = std::min(kBatch, ni - i0);
      const std::size_t base = axis == 1 ? std::size_t(i0) + std::size_t(ni) * nj * o
                                         : std::size_t(i0) + std::size_t(ni) * o;
      for (int p = 0; p < n; ++p) {
        const std::size_t at = base + stride * p;
        for (int c = 0; c < b; ++c) {
          f[std::size_t(c) * n + p] = d[at + c];
          near_in[std::size_t(c) * n + p] = nearest[at + c];
        }
      }
      for (int c = 0; c < b; ++c) {
        envelope_line(&f[std::size_t(c) * n], &near_in[std::size_t(c) * n], n, h, out.data(),
                      near_out.data(), v.data(), z.data());
        for (int p = 0; p < n; ++p) {
          const std::size_t at = base + stride * p + c;
          d[at] = out[p];
          nearest[at] = near_out[p];
        }
      }
    }
  }
}

}  // namespace

EdtResult squared_edt(const std::vector<std::uint8_t>& feature, const std::array<int, 3>& size,
                      const Eigen::Vector3d& spacing) {
  check_grid(feature.size(), size, spacing, "squared_edt");
  const std::size_t count = feature.size();
  check_allocation(double(count), sizeof(double) + sizeof(std::int32_t), "distance transform");
  EdtResult r;
  r.squared_distance.resize(count);
  r.nearest.resize(count);
  const int ni = size[0];
  const long long lines = (long long)size[1] * size[2];
#pragma omp parallel
  {
    std::vector<int> last(ni);
#pragma omp for schedule(static)
    for (long long l = 0; l < lines; ++l) {
      const std::size_t start = std::size_t(l) * ni;
      binary_line(&feature[start], ni, spacing[0], start, &r.squared_distance[start],
                  &r.nearest[start], last.data());
    }
  }
  if (size[1] > 1) envelope_pass(1, size, spacing[1], r.squared_distance, r.nearest);
  if (size[2] > 1) envelope_pass(2, size, spacing[2], r.squared_distance, r.nearest);
  return r;
}

std::vector<std::uint8_t> zero_crossing_voxels(const std::vector<std::uint8_t>& inside,
                                               const std::array<int, 3>& size) {
  check_grid(inside.size(), size, Eigen::Vector3d::Ones(), "zero_crossing_voxels");
  const int ni = size[0], nj = size[1], nk = size[2];
  std::vector<std::uint8_t> zc(inside.size(), 0);
  const std::size_t sj = std::size_t(ni), sk = std::size_t(ni) * nj;
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nk; ++k)
    for (int j = 0; j < nj; ++j)
      for (int i = 0; i < ni; ++i) {
        const std::size_t n = std::size_t(i) + sj * j + sk * k;
        const bool in = inside[n] != 0;
        // Beyond the grid is outside: border voxels inside the object are zero-crossings.
        auto other = [&](bool valid, std::size_t m) { return valid ? (inside[m] != 0) != in : in; };
        zc[n] = other(i > 0, n - 1) || other(i + 1 < ni, n + 1) || other(j > 0, n - sj) ||
                other(j + 1 < nj, n + sj) || other(k > 0, n - sk) || other(k + 1 < nk, n + sk);
      }
  return zc;
}

ZeroCrossingDistance zero_crossing_distance(const std::vector<std::uint8_t>& inside,
                                            const std::array<int, 3>& size,
                                            const Eigen::Vector3d& spacing) {
  check_grid(inside.size(), size, spacing, "zero_crossing_distance");
  EdtResult e = squared_edt(zero_crossing_voxels(inside, size), size, spacing);
  if (e.nearest.empty() || e.nearest[0] < 0)
    throw InputError("zero_crossing_distance: the mask has no zero-crossing voxel");
  ZeroCrossingDistance r;
  r.phi = std::move(e.squared_distance);
  r.nearest = std::move(e.nearest);
#pragma omp parallel for schedule(static)
  for (long long n = 0; n < (long long)r.phi.size(); ++n) {
    const double dist = std::sqrt(r.phi[n]);
    r.phi[n] = inside[n] ? -dist : dist;
  }
  return r;
}

}  // namespace isotet
