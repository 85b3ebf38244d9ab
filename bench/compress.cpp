// bench_compress: objective+gradient throughput (tets/s) and full compression timings, r_eig and
// r_log: per case tets, boundary vertices, iterations, evaluations, wall and CPU seconds, MiDA,
// MaDA, max/mean |phi| (voxels), and the same per L-BFGS solve (phase).
//   bench_compress [target_tets=500000]      an analytic BCC torus of about that many tets
//   bench_compress --case NAME CANDIDATE SDM [--case ...] [--measures eig,log]
//                                            candidate files (e.g. candidate-bcc output) instead:
//     bench_compress --case torus torus_c.vtk torus.nrrd --case brain b_c.vtk b.nrrd
//                    --case dragon d_c.vtk d.nrrd  (one command line)
//   bench_compress --write DIR
// With --write, also writes the small sphere case used by tests/cli/compress.cmake
// (DIR/sphere_candidate.vtk, DIR/sphere_sdm.nrrd and two bad inputs) and exits.
//   bench_compress --write-shape sphere|torus RADIUS_VOXELS FILE.nrrd
// writes an analytic SDM (voxel 1; torus minor radius 0.4 R) for pipeline experiments.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <algorithm>
#include <array>
#include <utility>
#include <vector>

#include "formats/registry.h"
#include "lib/compress/compress.h"
#include "lib/numerics/covariance_measures.h"
#include "tests/support/compress_test_meshes.h"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }
// Process CPU seconds (all threads): on a shared machine wall time overstates the cost.
double cpu_seconds() { return double(std::clock()) / CLOCKS_PER_SEC; }

struct Case {
  std::string name;
  isotet::Sdm sdm;
  isotet::TetMesh candidate;
};

// A torus (major radius R, minor r = 0.45 R) sampled with voxel 1, BCC spacing h = 2 voxels;
// R chosen so the candidate has about target_tets tets.
Case torus_case(double target_tets) {
  // Candidate volume ≈ 2π² R (r + h)², 12 tets per h³.
  const double h = 2.0;
  double R = 10;
  for (int it = 0; it < 50; ++it) {
    const double r = 0.45 * R;
    const double tets = 12.0 * 2.0 * M_PI * M_PI * R * (r + h) * (r + h) / (h * h * h);
    R *= std::cbrt(target_tets / tets);
  }
  const double r = 0.45 * R;
  Case c;
  c.name = "torus R " + std::to_string(int(R)) + " r " + std::to_string(int(r)) + " voxels, h 2 voxels";
  const double extent = R + r + 2 * h + 2;
  isotet::Grid grid;
  const int n_xy = int(2 * extent) + 1, n_z = int(2 * (r + 2 * h + 2)) + 1;
  grid.size = {n_xy, n_xy, n_z};
  const Eigen::Vector3d centre(0.5 * (n_xy - 1), 0.5 * (n_xy - 1), 0.5 * (n_z - 1));
  auto torus = [&](const Eigen::Vector3d& x) {
    const Eigen::Vector3d p = x - centre;
    return std::hypot(std::hypot(p(0), p(1)) - R, p(2)) - r;
  };
  c.sdm = isotet::test::sampled_sdm(grid, torus);
  const int cubes = int(std::ceil(2 * (R + r + 2 * h) / h));
  c.candidate = isotet::test::bcc_candidate(centre - Eigen::Vector3d::Constant(0.5 * cubes * h), cubes, h, torus);
  return c;
}

void write_cli_sample(const std::string& dir) {
  isotet::Grid grid;
  grid.size = {25, 25, 25};
  grid.spacing = Eigen::Vector3d::Constant(0.5);
  grid.origin = Eigen::Vector3d(-6, -6, -6);
  auto sphere = [](const Eigen::Vector3d& x) { return x.norm() - 4.0; };
  isotet::Sdm sdm = isotet::test::sampled_sdm(grid, sphere);
  sdm.type = isotet::ScalarType::Float32;
  const isotet::TetMesh candidate = isotet::test::bcc_candidate(Eigen::Vector3d::Constant(-6), 12, 1.0, sphere);
  isotet::formats::write_volume(dir + "/sphere_sdm.nrrd", sdm);
  isotet::formats::write_tet_mesh(dir + "/sphere_candidate.vtk", candidate);
  // Bad inputs: one tet flipped; an SDM that covers only half of the mesh.
  isotet::TetMesh inverted;
  inverted.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  inverted.tets = {{0, 1, 2, 3}, {1, 2, 3, 4}};  // the second is positive: swap to invert it
  std::swap(inverted.tets[1][0], inverted.tets[1][1]);
  isotet::formats::write_tet_mesh(dir + "/inverted.vtk", inverted, "vtk-ascii");
  isotet::Grid half = grid;
  half.size = {12, 25, 25};
  isotet::Sdm small = isotet::test::sampled_sdm(half, sphere);
  small.type = isotet::ScalarType::Float32;
  isotet::formats::write_volume(dir + "/sphere_sdm_half.nrrd", small);
  std::printf("wrote %s/sphere_sdm.nrrd (25^3, voxel 0.5), sphere_sdm_half.nrrd, sphere_candidate.vtk (%zu tets), "
              "inverted.vtk\n", dir.c_str(), candidate.tets.size());
}

// Objective+gradient throughput at the candidate's positions: wall and CPU per evaluation.
void bench_throughput(const Case& c, isotet::CovarianceMeasure measure) {
  isotet::CompressOptions options;
  options.measure = measure;
  isotet::CompressObjective objective(c.candidate, c.sdm, options);
  const std::ptrdiff_t n = std::ptrdiff_t(c.candidate.vertices.size());
  Eigen::VectorXd x(3 * n), g(3 * n);
  for (std::ptrdiff_t v = 0; v < n; ++v) x.segment<3>(3 * v) = c.candidate.vertices[std::size_t(v)];
  objective.evaluate(x, g);  // warm up
  const int repeats = std::max(3, int(4e6 / double(c.candidate.tets.size())));
  const auto start = Clock::now();
  const double cpu_start = cpu_seconds();
  double sink = 0;
  for (int k = 0; k < repeats; ++k) sink += objective.evaluate(x, g);
  const double per_eval = seconds_since(start) / repeats;
  const double cpu_per_eval = (cpu_seconds() - cpu_start) / repeats;
  std::printf("%s objective+gradient r_%s: %.2f ms per evaluation (wall), %.3g tets/s wall, %.3g tets/s per CPU-second "
              "(F = %.6g)\n",
              c.name.c_str(), isotet::covariance_measure_name(measure), 1e3 * per_eval,
              double(c.candidate.tets.size()) / per_eval, double(c.candidate.tets.size()) / cpu_per_eval,
              sink / repeats);
}

void bench_compress(const Case& c, isotet::CovarianceMeasure measure) {
  isotet::CompressOptions options;
  options.measure = measure;
  const auto start = Clock::now();
  const double cpu_start = cpu_seconds();
  const isotet::CompressResult r = isotet::compress(c.candidate, c.sdm, options);
  const double t = seconds_since(start), cpu = cpu_seconds() - cpu_start;
  double whole = 0;  // evaluations counted in whole-mesh equivalents (an active-set one touches fewer tets)
  for (const isotet::CompressPhase& p : r.phases) whole += p.tet_evaluations;
  std::printf("%s compress r_%s: %zu tets, %zu boundary vertices, %d iterations, %d evaluations (%.1f whole), %.2f s wall, %.2f s "
              "CPU, %.3g tets/s (CPU), MiDA %.2f, MaDA %.2f, max |phi| %.3g voxel, mean %.3g voxel, "
              "%zu projections cut back\n",
              c.name.c_str(), isotet::covariance_measure_name(measure), c.candidate.tets.size(), r.boundary_vertices,
              r.iterations, r.evaluations, whole, t, cpu, double(c.candidate.tets.size()) * whole / cpu,
              r.min_dihedral_deg, r.max_dihedral_deg, r.max_abs_phi_voxels, r.mean_abs_phi_voxels,
              r.projection_limited);
  for (const isotet::CompressPhase& p : r.phases)
    std::printf("  %-22s %4d iterations %4d evaluations %6.1f whole %2d active passes %8.2f s wall  MiDA %6.2f MaDA %6.2f max |phi| %.3f mean %.3f\n",
                p.name.c_str(), p.iterations, p.evaluations, p.tet_evaluations, p.active_passes, p.seconds, p.min_dihedral_deg, p.max_dihedral_deg,
                p.max_abs_phi_voxels, p.mean_abs_phi_voxels);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // figures appear as they are measured
  double target = 500000;
  std::vector<std::array<std::string, 3>> files;  // name, candidate, SDM
  std::vector<isotet::CovarianceMeasure> measures = {isotet::CovarianceMeasure::Eig, isotet::CovarianceMeasure::Log};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--write-shape" && i + 3 < argc) {  // sphere|torus RADIUS_VOXELS FILE: an SDM, voxel 1
      const std::string shape = argv[i + 1];
      const double radius = std::atof(argv[i + 2]);
      const double minor = 0.4 * radius;
      isotet::Grid grid;
      const int n = int(2 * (radius + (shape == "torus" ? minor : 0.0)) + 16);
      grid.size = {n, n, shape == "torus" ? int(2 * minor + 16) : n};
      const Eigen::Vector3d centre(0.5 * (grid.size[0] - 1), 0.5 * (grid.size[1] - 1), 0.5 * (grid.size[2] - 1));
      isotet::Sdm sdm = isotet::test::sampled_sdm(grid, [&](const Eigen::Vector3d& x) {
        const Eigen::Vector3d p = x - centre;
        return shape == "torus" ? std::hypot(std::hypot(p(0), p(1)) - radius, p(2)) - minor : p.norm() - radius;
      });
      sdm.type = isotet::ScalarType::Float32;
      isotet::formats::write_volume(argv[i + 3], sdm);
      return 0;
    }
    if (arg == "--write" && i + 1 < argc) {
      write_cli_sample(argv[i + 1]);
      return 0;
    }
    if (arg == "--case" && i + 3 < argc) {
      files.push_back({argv[i + 1], argv[i + 2], argv[i + 3]});
      i += 3;
      continue;
    }
    if (arg == "--measures" && i + 1 < argc) {
      measures.clear();
      std::string list = argv[++i];
      for (std::size_t pos = 0; pos <= list.size();) {
        const std::size_t comma = std::min(list.find(',', pos), list.size());
        measures.push_back(isotet::parse_covariance_measure(list.substr(pos, comma - pos)));
        pos = comma + 1;
      }
      continue;
    }
    target = std::atof(argv[i]);
  }
  std::printf("bench_compress: %d OpenMP threads\n", omp_get_max_threads());
  std::vector<Case> cases;
  if (files.empty()) {
    const auto start = Clock::now();
    cases.push_back(torus_case(target));
    const Case& c = cases.back();
    std::printf("%s: %zu tets, %zu vertices, SDM %dx%dx%d (built in %.2f s)\n", c.name.c_str(), c.candidate.tets.size(),
                c.candidate.vertices.size(), c.sdm.grid.size[0], c.sdm.grid.size[1], c.sdm.grid.size[2],
                seconds_since(start));
  }
  for (const auto& f : files) {
    Case c;
    c.name = f[0];
    c.candidate = isotet::formats::read_tet_mesh(f[1]);
    c.sdm = isotet::formats::read_volume(f[2]);
    std::printf("%s: %s (%zu tets, %zu vertices), SDM %s %dx%dx%d\n", c.name.c_str(), f[1].c_str(),
                c.candidate.tets.size(), c.candidate.vertices.size(), f[2].c_str(), c.sdm.grid.size[0],
                c.sdm.grid.size[1], c.sdm.grid.size[2]);
    cases.push_back(std::move(c));
  }
  for (const Case& c : cases) {
    for (isotet::CovarianceMeasure measure : measures) bench_throughput(c, measure);
    for (isotet::CovarianceMeasure measure : measures) bench_compress(c, measure);
  }
  return 0;
}
