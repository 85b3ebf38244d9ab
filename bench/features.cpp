// bench_features (issue 17): how far isotet's meshes are from the input's sharp features.
// Per case: tetmesh --sharp (lib/pipeline, keep_features) at a target size, then tets, MiDA, MaDA, the crease distance
// (lib/report/crease_distance.h: the detected feature polylines sampled every 0.05 SDM voxel,
// exact distance to the mesh boundary) in SDM voxels and relative to the bounding-box diagonal,
// corner distances, and for a volume cut by its box how far boundary vertices reach past the
// box's planes. Figures, not a test: nothing is asserted.
//   bench_features [case ...]   cases: cube cylinder screwdriver ct (default: all); --tets N overrides
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_clock.h"
#include "bench/bench_data.h"
#include "formats/registry.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "lib/report/crease_distance.h"

namespace {

using isotet::bench::Clock;

struct Case {
  std::string name, path;
  std::size_t tets;
  bool volume;
};

void report(const Case& c, const isotet::TetmeshResult& r, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
            double seconds, const isotet::Grid* box) {
  const double voxel = r.sdm.grid.min_spacing();
  const double diagonal = (hi - lo).norm();
  std::vector<std::vector<Eigen::Vector3d>> lines;
  std::vector<bool> closed;
  for (const auto& curve : r.features.curves) {
    lines.push_back(curve.points);
    closed.push_back(curve.closed);
  }
  isotet::CreaseDistanceOptions o;
  o.sample_spacing = 0.05 * voxel;
  const isotet::CreaseDistance d =
      isotet::crease_distance(lines, closed, r.features.corners, isotet::boundary_surface(r.mesh), o);
  std::printf("%-12s %8zu %6.2f %7.2f %6zu %6zu %8.3f %8.3f %8.4f%% %8.4f%% %8.3f %8.3f", c.name.c_str(), r.mesh.tets.size(),
              r.quality.MiDA, r.quality.MaDA, r.features.curves.size(), r.features.corners.size(), d.mean / voxel,
              d.max / voxel, 100 * d.mean / diagonal, 100 * d.max / diagonal, d.corner_mean / voxel, d.corner_max / voxel);
  if (box) {  // boundary vertices past the original grid's box (an object cut by the border closes beyond it)
    const auto [blo, bhi] = box->world_bounds();
    double past = 0;
    for (const auto& v : r.mesh.vertices) past = std::max(past, (v - v.cwiseMin(bhi).cwiseMax(blo)).norm());
    std::printf(" %9.3f", past / voxel);
  } else {
    std::printf(" %9s", "-");
  }
  std::printf(" %8.1f\n", seconds);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string shared = ISOTET_SHARED_DATA_DIR;
  std::vector<Case> cases = {
      {"cube", shared + "/sharp/cube.obj", 20000, false},
      {"cylinder", shared + "/sharp/cylinder.obj", 50000, false},
      {"screwdriver", shared + "/sharp/screwdriver.off", 100000, false},
      {"ct", shared + "/ct/totalsegmentator/example_ct.nii.gz", 280000, true},
  };
  std::vector<std::string> wanted;
  std::size_t tets_override = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--tets" && i + 1 < argc)
      tets_override = std::strtoull(argv[++i], nullptr, 10);
    else
      wanted.push_back(a);
  }
  std::printf("%-12s %8s %6s %7s %6s %6s %8s %8s %9s %9s %8s %8s %9s %8s\n", "case", "tets", "MiDA", "MaDA", "curves",
              "corner", "crs_mean", "crs_max", "mean/diag", "max/diag", "cor_mean", "cor_max", "past_box", "seconds");
  std::printf("%-12s %8s %6s %7s %6s %6s %8s %8s %9s %9s %8s %8s %9s %8s\n", "", "", "deg", "deg", "", "", "voxel",
              "voxel", "", "", "voxel", "voxel", "voxel", "");
  for (const Case& c : cases) {
    bool run = wanted.empty();
    for (const auto& w : wanted) run |= w == c.name;
    if (!run) continue;
    isotet::TetmeshOptions o;
    o.keep_features = true;  // tetmesh --sharp: the mode this bench measures
    o.target_tets = tets_override ? tets_override : c.tets;
    o.name = c.path;
    try {
      const auto start = Clock::now();
      if (c.volume) {
        o.threshold = -500;
        o.largest_component = true;
        const isotet::Volume v = isotet::formats::read_volume(c.path);
        const isotet::TetmeshResult r = isotet::tetmesh_from_volume(v, o);
        const auto [lo, hi] = v.grid.world_bounds();
        report(c, r, lo, hi, isotet::bench::since(start), &v.grid);
      } else {
        const isotet::TriMesh s = isotet::bench::read_surface_inflated(c.path);
        const isotet::TetmeshResult r = isotet::tetmesh_from_surface(s, o);
        Eigen::Vector3d lo = s.vertices[0], hi = s.vertices[0];
        for (const auto& v : s.vertices) {
          lo = lo.cwiseMin(v);
          hi = hi.cwiseMax(v);
        }
        report(c, r, lo, hi, isotet::bench::since(start), nullptr);
      }
    } catch (const std::exception& e) {
      std::printf("%-12s skipped: %s\n", c.name.c_str(), e.what());
    }
  }
  return 0;
}
