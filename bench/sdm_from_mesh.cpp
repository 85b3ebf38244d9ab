// Benchmark: sdm_from_mesh on the Stanford dragon at 256 cells along the longest axis (full dense
// SDM, band 4), time and peak memory, side by side with OpenVDB's meshToLevelSet (narrow band of
// the same half-width and voxel size) when built with ISOTET_HAVE_OPENVDB.
// Each measurement runs in a forked child so its peak RSS (getrusage ru_maxrss) is its own:
// it includes reading the mesh. Usage: bench_sdm_from_mesh [--no-openvdb] [--search|--scatter] [resolution] [mesh.ply ...]
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "bench/bench_data.h"
#include "formats/registry.h"
#include "lib/numerics/bvh.h"
#include "lib/sdm/sdm_from_mesh.h"
#include "lib/numerics/winding_number.h"

#ifdef ISOTET_HAVE_OPENVDB
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#endif

namespace {

using Clock = std::chrono::steady_clock;
isotet::SdmFromMeshOptions::Band band_method = isotet::SdmFromMeshOptions::Band::Auto;

// Figures the children write for the parent's ratios (shared anonymous mapping).
struct Figures {
  double band_wall, band_cpu, total_wall, total_cpu, vdb_wall, vdb_cpu;
};
Figures* figures = nullptr;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// User + system CPU seconds of this process so far (the machine may be shared: wall time alone misleads).
double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

double peak_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

// Runs `body` in a child process and waits; the child prints its own figures.
template <class Body>
void in_child(Body body) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    body();
    std::fflush(stdout);
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::printf("  (child failed, status %d)\n", status);
}

isotet::TriMesh load(const std::string& path, double* load_seconds) {
  const auto start = Clock::now();
  isotet::TriMesh mesh = isotet::bench::read_surface_inflated(path);
  *load_seconds = seconds_since(start);
  return mesh;
}

[[maybe_unused]] double voxel_for(const isotet::TriMesh& mesh, int resolution) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& f : mesh.triangles)
    for (int v : f) lo = lo.cwiseMin(mesh.vertices[v]), hi = hi.cwiseMax(mesh.vertices[v]);
  return (hi - lo).maxCoeff() / resolution;
}

void run_isotet(const std::string& path, int resolution) {
  double load_seconds = 0;
  const isotet::TriMesh mesh = load(path, &load_seconds);
  const double load_peak = peak_mib();
  struct Mark {
    std::string stage;
    double wall, cpu;
  };
  std::vector<Mark> marks;
  const double cpu_start = cpu_seconds();
  const auto start = Clock::now();
  isotet::SdmFromMeshOptions options;
  options.resolution = resolution;
  options.band_method = band_method;
  options.progress = [&](const std::string& stage, double) {
    if (marks.empty() || marks.back().stage != stage) marks.push_back({stage, seconds_since(start), cpu_seconds() - cpu_start});
  };
  const isotet::Sdm sdm = isotet::sdm_from_mesh(mesh, options);
  const double total = seconds_since(start), cpu = cpu_seconds() - cpu_start;
  std::size_t inside = 0;
  for (double v : sdm.values) inside += v < 0;
  std::printf("  isotet sdm_from_mesh: %d tris, grid %dx%dx%d (%.1f M samples), voxel %.3g\n", int(mesh.triangles.size()),
              sdm.grid.size[0], sdm.grid.size[1], sdm.grid.size[2], sdm.grid.sample_count() / 1e6, sdm.grid.spacing[0]);
  std::printf("    total %.3f s wall, %.3f s CPU; read %.2f s. Stages (wall / CPU s):\n", total, cpu, load_seconds);
  marks.push_back({"end", total, cpu});
  double band_wall = 0, band_cpu = 0;
  for (std::size_t m = 0; m + 1 < marks.size(); ++m) {
    const double w = marks[m + 1].wall - marks[m].wall, c = marks[m + 1].cpu - marks[m].cpu;
    std::printf("      %-20s %7.3f %7.3f\n", marks[m].stage.c_str(), w, c);
    if (marks[m].stage == "distance propagate") band_wall = marks[m].wall, band_cpu = marks[m].cpu;
  }
  std::printf("    narrow band (BVH, band distances: everything before \"distance propagate\"): %.3f s wall, %.3f s CPU\n",
              band_wall, band_cpu);
  *figures = Figures{band_wall, band_cpu, total, cpu, figures->vdb_wall, figures->vdb_cpu};
  std::printf("    peak RSS %.0f MiB (%.0f MiB after reading the mesh); inside samples %.1f%%\n", peak_mib(), load_peak,
              100.0 * double(inside) / double(sdm.values.size()));
  // Sign check (after the timings): random samples >= 2 voxels from the surface, their winding
  // number w (fast tree evaluation): how many are ambiguous (0.25 < w < 0.75) or disagree with the sign.
  {
    const isotet::TriangleBvh bvh(mesh);
    const isotet::FastWindingNumber winding(bvh);
    const double h = sdm.grid.spacing[0];
    unsigned state = 12345;
    int checked = 0, ambiguous = 0, disagree = 0, counts[2] = {0, 0};  // outside, inside
    while (checked < 3000) {
      state = state * 1664525u + 1013904223u;
      const std::size_t s = (std::size_t(state) * 2654435761u) % sdm.values.size();
      if (std::abs(sdm.values[s]) < 2 * h || counts[sdm.values[s] < 0] >= 1500) continue;
      ++counts[sdm.values[s] < 0];
      const int i = int(s % sdm.grid.size[0]), j = int(s / sdm.grid.size[0] % sdm.grid.size[1]),
                k = int(s / (std::size_t(sdm.grid.size[0]) * sdm.grid.size[1]));
      const double w = winding(sdm.grid.world(i, j, k));
      ++checked;
      ambiguous += w > 0.25 && w < 0.75;
      disagree += (w > 0.5) != (sdm.values[s] < 0);
    }
    std::printf("    sign check: %d random samples >= 2 voxels from the surface (half inside): %d with ambiguous w (0.25..0.75), %d whose sign disagrees with w > 0.5\n",
                checked, ambiguous, disagree);
  }
}

#ifdef ISOTET_HAVE_OPENVDB
void run_openvdb(const std::string& path, int resolution, float half_width) {
  double load_seconds = 0;
  const isotet::TriMesh mesh = load(path, &load_seconds);
  const double load_peak = peak_mib();
  openvdb::initialize();
  const double h = voxel_for(mesh, resolution);
  const double cpu_start = cpu_seconds();
  const auto start = Clock::now();
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  points.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) points.emplace_back(float(v.x()), float(v.y()), float(v.z()));
  for (const auto& f : mesh.triangles) triangles.emplace_back(f[0], f[1], f[2]);
  const auto transform = openvdb::math::Transform::createLinearTransform(h);
  const auto grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*transform, points, triangles, half_width);
  const double total = seconds_since(start), cpu = cpu_seconds() - cpu_start;
  figures->vdb_wall = total, figures->vdb_cpu = cpu;
  std::printf("  OpenVDB meshToLevelSet: half-width %.0f voxels, voxel %.3g: %.3f s wall, %.3f s CPU, %zu active voxels, peak RSS %.0f MiB (%.0f after reading)\n",
              half_width, h, total, cpu, std::size_t(grid->activeVoxelCount()), peak_mib(), load_peak);
}
#endif

}  // namespace

int main(int argc, char** argv) {
  bool with_openvdb = true;  // --no-openvdb: isotet figures only (profiling)
  // --search / --scatter: force sdm_from_mesh's band method (default: automatic)
  std::vector<std::string> args;
  for (int a = 1; a < argc; ++a) {
    if (std::string(argv[a]) == "--no-openvdb")
      with_openvdb = false;
    else if (std::string(argv[a]) == "--search")
      band_method = isotet::SdmFromMeshOptions::Band::Search;
    else if (std::string(argv[a]) == "--scatter")
      band_method = isotet::SdmFromMeshOptions::Band::Scatter;
    else
      args.push_back(argv[a]);
  }
  const int resolution = !args.empty() ? std::atoi(args[0].c_str()) : 256;
  std::vector<std::string> meshes(args.size() > 1 ? args.begin() + 1 : args.end(), args.end());
  if (meshes.empty()) {
    const std::string dir = std::string(ISOTET_SHARED_DATA_DIR) + "/dragon/";
    meshes = {dir + "dragon_vrip_res3.ply", dir + "dragon_vrip.ply.gz"};
  }
  std::printf("bench_sdm_from_mesh: resolution %d cells on the longest axis, band 4 voxels, padding %d voxels (the default), %ld cores\n", resolution, isotet::SdmFromMeshOptions{}.padding,
              sysconf(_SC_NPROCESSORS_ONLN));
  figures = static_cast<Figures*>(mmap(nullptr, sizeof(Figures), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0));
  if (figures == MAP_FAILED) return 1;
  for (const auto& path : meshes) {
    std::printf("%s\n", path.c_str());
    *figures = Figures{NAN, NAN, NAN, NAN, NAN, NAN};
    in_child([&] { run_isotet(path, resolution); });
#ifdef ISOTET_HAVE_OPENVDB
    if (with_openvdb) {
      in_child([&] { run_openvdb(path, resolution, 4.0f); });
      const Figures& f = *figures;
      std::printf("  ratio isotet / OpenVDB: narrow band %.2f wall, %.2f CPU; full dense SDM %.2f wall, %.2f CPU\n",
                  f.band_wall / f.vdb_wall, f.band_cpu / f.vdb_cpu, f.total_wall / f.vdb_wall, f.total_cpu / f.vdb_cpu);
    }
#else
    std::printf("  (OpenVDB not found at configure time: no side-by-side figure)\n");
#endif
  }
  return 0;
}
