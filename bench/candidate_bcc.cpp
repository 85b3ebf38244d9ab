// bench_candidate_bcc: time and size of the graded BCC candidate (lib/candidate/candidate_bcc.h), with the
// quality of the candidate per red/green class (MiDA/MaDA/MaAR/MaRE, METHOD.md definitions).
//   bench_candidate_bcc [--cells N] [--levels L] [--curvature K] [sdm.nrrd ...]
//   [--spacing H] [--min-layer-level L] [--no-outside-refinement] [--layer W] [--outside W] [--keep vertex|centroid|possibly]
// With SDM files: those, with the options given (defaults --cells 17 --levels 3, candidate_bcc's
// otherwise). Without arguments: an analytic torus with those defaults, then the dragon sized for
// about 500K tets (kDragon: the SDM of the full scan at 256 cells from ../shared/data, graded over
// 4 levels with the boundary layer at levels 3-4 by curvature).
#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "bench/bench_data.h"
#include "formats/registry.h"
#include "lib/candidate/boundary_cleanup.h"
#include "lib/numerics/bspline.h"
#include "lib/candidate/candidate_bcc.h"
#include "lib/sdm/sdm_from_mesh.h"
#include "lib/core/tet_mesh.h"
#include "lib/numerics/tet_measures.h"

using namespace isotet;

namespace {

Sdm torus_sdm(int n) {
  Sdm sdm;
  sdm.grid.size = {n, n, n / 2};
  const double step = 3.2 / (n - 1);
  sdm.grid.origin = Eigen::Vector3d(-1.6, -1.6, -0.8);
  sdm.grid.spacing = Eigen::Vector3d::Constant(step);
  sdm.values.resize(sdm.grid.sample_count());
  for (int k = 0; k < sdm.grid.size[2]; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d x = sdm.grid.world(i, j, k);
        sdm.at(i, j, k) = std::hypot(std::hypot(x.x(), x.y()) - 1.0, x.z()) - 0.35;
      }
  return sdm;
}

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) + 1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Best wall time over `runs` runs; `cpu` gets the CPU seconds (all threads) of that run, `first`
// the wall time of the first run (the one that takes its memory fresh from the system).
CandidateBccResult timed(const Sdm& sdm, const CandidateBccOptions& o, double& best, int runs, double* cpu = nullptr,
                         double* first = nullptr) {
  best = INFINITY;
  CandidateBccResult r;
  for (int run = 0; run < runs; ++run) {
    const double cpu_start = cpu_seconds();
    const auto start = std::chrono::steady_clock::now();
    r = candidate_bcc(sdm, o);
    const double wall = seconds_since(start);
    if (wall < best && cpu) *cpu = cpu_seconds() - cpu_start;
    if (run == 0 && first) *first = wall;
    best = std::min(best, wall);
  }
  return r;
}

void quality_by_class(const CandidateBccResult& r) {
  const char* names[4] = {"red", "green 1-edge", "green 2-edge", "green 3-edge"};
  const auto* pattern = r.mesh.find_cell_field("green_pattern");
  for (int cls = 0; cls < 4; ++cls) {
    double mida = 180, mada = 0, maar = 0, mare = 0, sumar = 0;
    std::size_t count = 0;
    for (std::size_t t = 0; t < r.mesh.tets.size(); ++t) {
      if (int(pattern->values[t]) != cls) continue;
      const auto& tet = r.mesh.tets[t];
      const TetMeasures m = tet_measures(r.mesh.vertices[tet[0]], r.mesh.vertices[tet[1]], r.mesh.vertices[tet[2]],
                                         r.mesh.vertices[tet[3]]);
      mida = std::min(mida, m.min_dihedral_deg);
      mada = std::max(mada, m.max_dihedral_deg);
      maar = std::max(maar, m.aspect_ratio);
      sumar += m.aspect_ratio;
      mare = std::max(mare, m.radius_edge);
      ++count;
    }
    if (count)
      std::printf("    %-13s %8zu tets  MiDA %6.2f  MaDA %6.2f  MaAR %5.3f  AvAR %5.3f  MaRE %5.3f\n", names[cls], count,
                  mida, mada, maar, sumar / double(count), mare);
  }
}

// The unit tests' checks, on a big mesh: orientation, faces used at most twice, no hanging node,
// closed manifold boundary and (ii), (iii).
void check(const CandidateBccResult& r, const Sdm& sdm) {
  const TetMesh& m = r.mesh;
  std::size_t inverted = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) inverted += !(signed_volume(m, int(t)) > 0);
  std::map<std::array<int, 3>, int> faces;
  for (const auto& t : m.tets)
    for (const auto& f : kTetFaces) {
      std::array<int, 3> key{t[f[0]], t[f[1]], t[f[2]]};
      std::sort(key.begin(), key.end());
      ++faces[key];
    }
  std::size_t overused = 0;
  for (const auto& [key, count] : faces) overused += count > 2;
  auto lattice = [&](int v) {
    const Eigen::Vector3d p = (m.vertices[std::size_t(v)] - r.lattice_origin) / r.lattice_unit;
    return std::array<long long, 3>{std::llround(p[0]), std::llround(p[1]), std::llround(p[2])};
  };
  std::set<std::array<long long, 3>> points;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) points.insert(lattice(int(v)));
  std::set<std::pair<int, int>> edges;
  for (const auto& t : m.tets)
    for (const auto& e : kTetEdges) edges.insert(std::minmax(t[e[0]], t[e[1]]));
  std::size_t hanging = 0;
  for (const auto& [a, b] : edges) {
    const auto pa = lattice(a), pb = lattice(b);
    long long d[3], g = 0;
    for (int i = 0; i < 3; ++i) g = std::gcd(g, std::llabs(d[i] = pb[i] - pa[i]));
    for (long long s = 1; s < g; ++s)
      hanging += points.count({pa[0] + d[0] / g * s, pa[1] + d[1] / g * s, pa[2] + d[2] / g * s});
  }
  const auto bfaces = boundary_faces(m);
  const auto topo = surface_topology(bfaces);
  const BsplineVolume spline(sdm);
  double max_phi = 0, sum_phi = 0;
  const auto bverts = boundary_vertices(bfaces);
  for (int v : bverts) {
    const double phi = std::abs(spline.value(m.vertices[std::size_t(v)]));
    max_phi = std::max(max_phi, phi);
    sum_phi += phi;
  }
  std::printf("    boundary |Φ|: max %.2f, mean %.2f voxels (%zu boundary vertices)\n", max_phi / sdm.grid.min_spacing(),
              sum_phi / double(bverts.size()) / sdm.grid.min_spacing(), bverts.size());
  const auto v = boundary_violations(m);
  std::printf("    checks: %zu inverted, %zu faces in >2 tets, %zu hanging nodes, boundary closed manifold %s "
              "(Euler %d, %d components), %zu tets with 4 boundary nodes, %zu interior boundary-boundary edges\n",
              inverted, overused, hanging, topo.closed_manifold() ? "yes" : "NO", topo.euler_characteristic,
              topo.components, v.four_boundary_node_tets, v.interior_boundary_edges);
}

void run(const std::string& label, const Sdm& sdm, CandidateBccOptions o) {
  double t_graded = 0, t_uniform = 0, t_flat = 0, cpu_graded = 0, first_graded = 0;
  const CandidateBccResult graded = timed(sdm, o, t_graded, 3, &cpu_graded, &first_graded);
  std::printf("%s: SDM %dx%dx%d, h %.4g, levels %d, curvature %.3g, %d threads\n", label.c_str(), sdm.grid.size[0],
              sdm.grid.size[1], sdm.grid.size[2], graded.spacing, o.levels, o.curvature_threshold, omp_get_max_threads());
  std::printf("  graded:              %8zu tets %7zu vertices  %.3f s wall (best of 3; first run %.3f s), %.3f s CPU  (pool %zu, kept %zu, clean-up +%zu in %d rounds)\n",
              graded.mesh.tets.size(), graded.mesh.vertices.size(), t_graded, first_graded, cpu_graded, graded.pool_tets, graded.kept_by_rule,
              graded.added_by_cleanup, graded.cleanup_rounds);
  std::printf("    outside refinement: %d more builds for %zu interior vertices outside the surface; %zu left (on finest tets)\n",
              graded.outside_refinement_builds, graded.outside_interior_refined, graded.outside_interior_left);
  std::printf("    stages (last run, summed over its builds): lattice %.3f, refine %.3f, select %.3f, clean-up %.3f, output %.3f s\n",
              graded.seconds_lattice, graded.seconds_refine, graded.seconds_select, graded.seconds_cleanup,
              graded.seconds_output);
  std::printf("    boundary: %zu vertices, Φ %.2f .. %.2f finest h (mean |Φ| %.2f); %zu green and %zu coarser tets touch it\n",
              graded.boundary_vertices, graded.boundary_phi_min, graded.boundary_phi_max, graded.boundary_phi_mean,
              graded.green_boundary_tets, graded.coarse_boundary_tets);
  std::printf("    tets per level:");
  for (std::size_t l = 0; l < graded.tets_per_level.size(); ++l) std::printf(" L%zu %zu", l, graded.tets_per_level[l]);
  std::printf("\n");
  quality_by_class(graded);
  check(graded, sdm);
  o.uniform = true;
  const CandidateBccResult uniform = timed(sdm, o, t_uniform, 1);
  std::printf("  uniform near surface: %7zu tets  %.3f s  (graded has %.2fx fewer)\n", uniform.mesh.tets.size(), t_uniform,
              double(uniform.mesh.tets.size()) / double(graded.mesh.tets.size()));
  CandidateBccOptions flat = o;
  flat.uniform = false;
  flat.levels = 0;
  flat.cells = 0;
  flat.spacing = graded.finest_spacing;
  const CandidateBccResult finest = timed(sdm, flat, t_flat, 1);
  std::printf("  uniform finest lattice: %6zu tets  %.3f s  (graded has %.2fx fewer)\n", finest.mesh.tets.size(), t_flat,
              double(finest.mesh.tets.size()) / double(graded.mesh.tets.size()));
}

}  // namespace

// The dragon configuration: spacing 0.0198 (25.3 voxels of the 256-cell SDM; finest tets 1.6 voxels).
CandidateBccOptions dragon_options() {
  CandidateBccOptions o;
  o.spacing = 0.0198;
  o.levels = 4;
  o.layer_min_level = 3;
  o.curvature_threshold = 2;
  return o;
}

void run_dragon() {
  const std::string path = std::string(ISOTET_SHARED_DATA_DIR) + "/dragon/dragon_vrip.ply.gz";
  SdmFromMeshOptions sdm_options;
  sdm_options.resolution = 256;
  const auto start = std::chrono::steady_clock::now();
  const Sdm sdm = sdm_from_mesh(bench::read_surface_inflated(path), sdm_options);
  std::printf("dragon SDM (read + sdm_from_mesh at 256 cells, not in the candidate's time): %.1f s\n", seconds_since(start));
  run(path + " (SDM 256)", sdm, dragon_options());
}

int main(int argc, char** argv) {
  if (argc == 1) {
    CandidateBccOptions o;
    o.cells = 17;
    o.levels = 3;
    run("torus R=1 r=0.35", torus_sdm(161), o);
    run_dragon();
    return 0;
  }
  CandidateBccOptions o;
  o.cells = 17;
  o.levels = 3;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--cells" && i + 1 < argc)
      o.cells = std::atoi(argv[++i]);
    else if (arg == "--levels" && i + 1 < argc)
      o.levels = std::atoi(argv[++i]);
    else if (arg == "--curvature" && i + 1 < argc)
      o.curvature_threshold = std::atof(argv[++i]);
    else if (arg == "--spacing" && i + 1 < argc)
      o.spacing = std::atof(argv[++i]), o.cells = 0;
    else if (arg == "--no-outside-refinement")
      o.refine_outside_interior = false;
    else if (arg == "--min-layer-level" && i + 1 < argc)
      o.layer_min_level = std::atoi(argv[++i]);
    else if (arg == "--layer" && i + 1 < argc)
      o.boundary_layer = std::atof(argv[++i]);
    else if (arg == "--outside" && i + 1 < argc)
      o.outside_layer = std::atof(argv[++i]);
    else if (arg == "--keep" && i + 1 < argc) {
      const std::string k = argv[++i];
      o.keep = k == "centroid" ? CandidateKeep::CentroidInside : k == "possibly" ? CandidateKeep::PossiblyInside : CandidateKeep::VertexInside;
    }
    else
      files.push_back(arg);
  }
  if (files.empty()) run("torus R=1 r=0.35", torus_sdm(161), o);
  for (const std::string& file : files) run(file, formats::read_volume(file), o);
  return 0;
}
