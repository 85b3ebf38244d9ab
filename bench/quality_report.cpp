// Benchmark: read a ~1M-tet binary VTK and compute its quality report (quality-report's work).
// Targets (issue 2): read + report < 1 s on 2 cores; read < 0.3 s.
// Usage: bench_quality_report [CUBES_PER_SIDE=44] [REPEATS=3]   (44 → 998,976 BCC tets)
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <string>

#include "formats/input_file.h"
#include "formats/registry.h"
#include "formats/vtk.h"
#include "lib/report/quality.h"
#include "lib/numerics/tet_measures.h"

using namespace isotet;

namespace {

// BCC lattice over an n×n×n block of unit cubes: for each pair of face-adjacent cube centres,
// the four tets (centre, centre, edge of the shared square); 12·n²·(n−1) tets.
TetMesh bcc_block(int n) {
  TetMesh m;
  auto corner = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  const int corners = (n + 1) * (n + 1) * (n + 1);
  auto centre = [&](int i, int j, int k) { return corners + i + n * (j + n * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.vertices.emplace_back(i, j, k);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) m.vertices.emplace_back(i + 0.5, j + 0.5, k + 0.5);
  m.tets.reserve(std::size_t(12) * n * n * (n - 1));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int axis = 0; axis < 3; ++axis) {
          int c[3] = {i, j, k};
          if (++c[axis] >= n) continue;
          const int u = (axis + 1) % 3, w = (axis + 2) % 3;
          int square[4];
          const int du[4] = {0, 1, 1, 0}, dw[4] = {0, 0, 1, 1};
          for (int s = 0; s < 4; ++s) {
            int p[3] = {i, j, k};
            p[axis] += 1;
            p[u] += du[s];
            p[w] += dw[s];
            square[s] = corner(p[0], p[1], p[2]);
          }
          for (int e = 0; e < 4; ++e) {
            std::array<int, 4> t = {centre(i, j, k), centre(c[0], c[1], c[2]), square[e], square[(e + 1) % 4]};
            const auto& v = m.vertices;
            if (six_signed_volume(v[t[0]], v[t[1]], v[t[2]], v[t[3]]) < 0) std::swap(t[0], t[1]);
            m.tets.push_back(t);
          }
        }
  return m;
}

// Wall clock and process CPU time (all threads) at one instant.
struct Stamp {
  std::chrono::steady_clock::time_point wall;
  double cpu_ms;
};
Stamp now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return {std::chrono::steady_clock::now(), ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6};
}
struct Elapsed {
  double wall_ms, cpu_ms;
};
Elapsed since(const Stamp& start) {
  const Stamp end = now();
  return {std::chrono::duration<double, std::milli>(end.wall - start.wall).count(), end.cpu_ms - start.cpu_ms};
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 44;
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
  const TetMesh mesh = bcc_block(n);
  const std::string path = "/tmp/isotet_bench_quality_" + std::to_string(getpid()) + ".vtk";
  formats::write_tet_mesh(path, mesh);
  std::printf("bench_quality_report: BCC block %d^3 cubes: %zu vertices, %zu tets, binary VTK; %d threads\n", n,
              mesh.vertices.size(), mesh.tets.size(), omp_get_max_threads());

  std::map<std::string, Elapsed> best;
  auto keep = [&](const char* what, Elapsed e) {
    auto it = best.find(what);
    if (it == best.end() || e.wall_ms < it->second.wall_ms) best[what] = e;
  };
  QualityReport q;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = now();
    const TetMesh read = formats::read_tet_mesh(path);
    keep("read", since(t0));
    auto t6 = now();
    const formats::InputFile input = formats::read_input(path);
    keep("  of which read_input (bytes)", since(t6));
    auto t7 = now();
    const TetMesh parsed = formats::read_vtk_tet_mesh(input.bytes, input.name);
    keep("  of which VTK parse", since(t7));
    auto t8 = now();
    parsed.validate(input.name);
    keep("  of which validate", since(t8));
    auto t1 = now();
    q = compute_quality(read);
    keep("report", since(t1));
    keep("read+report", since(t0));
    auto t4 = now();
    double sink_measures = 0;
#pragma omp parallel for reduction(+ : sink_measures)
    for (std::ptrdiff_t t = 0; t < std::ptrdiff_t(read.tets.size()); ++t) {
      const auto& tet = read.tets[t];
      sink_measures +=
          tet_shape(read.vertices[tet[0]], read.vertices[tet[1]], read.vertices[tet[2]], read.vertices[tet[3]])
              .aspect_ratio;
    }
    keep("  of which tet_shape", since(t4));
    auto t2 = now();
    const auto faces = boundary_faces(read);
    keep("  of which boundary faces", since(t2));
    auto t3 = now();
    volatile std::size_t sink = surface_topology(faces).edges;
    (void)sink;
    keep("  of which surface_topology", since(t3));
  }
  std::remove(path.c_str());
  const double tets = double(mesh.tets.size());
  std::printf("best of %d (wall clock; figures of concurrent runs on a shared machine are inflated):\n", repeats);
  for (const char* what : {"read", "  of which read_input (bytes)", "  of which VTK parse", "  of which validate",
                           "report", "  of which tet_shape", "  of which boundary faces", "  of which surface_topology",
                           "read+report"})
    std::printf("  %-30s %8.1f ms wall  %8.1f ms CPU  %6.2f Mtets/s\n", what, best[what].wall_ms, best[what].cpu_ms,
                tets / best[what].wall_ms / 1e3);
  std::printf("check: MiDA %.4f MaDA %.4f MaAR %.4f AvRE %.4f, %zu boundary triangles, closed %s\n", q.MiDA, q.MaDA,
              q.MaAR, q.AvRE, q.boundary_triangles, q.boundary.closed_manifold() ? "yes" : "no");
  return 0;
}
