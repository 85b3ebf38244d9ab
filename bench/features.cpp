// bench_features (issue 17): how far isotet's meshes are from the input's sharp features.
// Per case: tetmesh --sharp (lib/pipeline, keep_features) at a target size, then tets, MiDA, MaDA, the crease distance
// (lib/report/crease_distance.h: the detected feature polylines sampled every 0.05 SDM voxel,
// exact distance to the mesh boundary) in SDM voxels and relative to the bounding-box diagonal,
// corner distances, and for a volume cut by its box how far boundary vertices reach past the
// box's planes. Built with the CGAL peer (-DISOTET_WITH_CGAL_BENCH=ON), each surface case gets a
// "cgal+feat" row: CGAL Mesh_3 with its sharp edges protected (Polyhedral_mesh_domain_with_features_3,
// detect_features(60), bench/cgal_mesh3.h) sized to our tet count, judged by the same code (our
// quality report, the crease distance to the curves we detected); its time includes the size search.
// Figures, not a test: nothing is asserted.
//   bench_features [case ...] [--tets N] [--feature-levels N] [--no-cgal]   cases: cube cylinder screwdriver ct (default: all)
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_clock.h"
#include "bench/bench_data.h"
#include "formats/registry.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "lib/report/crease_distance.h"
#include "lib/report/quality.h"
#ifdef ISOTET_HAVE_CGAL
#include <array>
#include <map>

#include "bench/cgal_mesh3.h"
#endif

namespace {

using isotet::bench::Clock;

struct Case {
  std::string name, path;
  std::size_t tets;
  bool volume;
};

// One row: `mesh` judged by our own code (its MiDA/MaDA from `quality`, the crease distance to the
// curves `features` detected on the input), in voxels of `voxel` and relative to the box [lo, hi].
void report(const std::string& label, const isotet::TetMesh& mesh, const isotet::QualityReport& quality,
            const isotet::FeatureCurves& features, double voxel, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
            double seconds, const isotet::Grid* box) {
  const double diagonal = (hi - lo).norm();
  std::vector<std::vector<Eigen::Vector3d>> lines;
  std::vector<bool> closed;
  for (const auto& curve : features.curves) {
    lines.push_back(curve.points);
    closed.push_back(curve.closed);
  }
  isotet::CreaseDistanceOptions o;
  o.sample_spacing = 0.05 * voxel;
  const isotet::CreaseDistance d =
      isotet::crease_distance(lines, closed, features.corners, isotet::boundary_surface(mesh), o);
  std::printf("%-12s %8zu %6.2f %7.2f %6zu %6zu %8.3f %8.3f %8.4f%% %8.4f%% %8.3f %8.3f", label.c_str(), mesh.tets.size(),
              quality.MiDA, quality.MaDA, features.curves.size(), features.corners.size(), d.mean / voxel,
              d.max / voxel, 100 * d.mean / diagonal, 100 * d.max / diagonal, d.corner_mean / voxel, d.corner_max / voxel);
  if (box) {  // boundary vertices past the original grid's box (an object cut by the border closes beyond it)
    const auto [blo, bhi] = box->world_bounds();
    double past = 0;
    for (const auto& v : mesh.vertices) past = std::max(past, (v - v.cwiseMin(bhi).cwiseMax(blo)).norm());
    std::printf(" %9.3f", past / voxel);
  } else {
    std::printf(" %9s", "-");
  }
  std::printf(" %8.1f\n", seconds);
  std::fflush(stdout);
}

#ifdef ISOTET_HAVE_CGAL
// Vertices at the same position merged (OBJ/OFF inputs may repeat them per face): CGAL's
// Surface_mesh needs the closed manifold they describe.
isotet::TriMesh welded(const isotet::TriMesh& s) {
  isotet::TriMesh out;
  std::map<std::array<double, 3>, int> index;
  std::vector<int> remap(s.vertices.size());
  for (std::size_t v = 0; v < s.vertices.size(); ++v) {
    const std::array<double, 3> key{s.vertices[v].x(), s.vertices[v].y(), s.vertices[v].z()};
    const auto it = index.emplace(key, int(out.vertices.size())).first;
    if (it->second == int(out.vertices.size())) out.vertices.push_back(s.vertices[v]);
    remap[v] = it->second;
  }
  for (const auto& t : s.triangles) out.triangles.push_back({remap[std::size_t(t[0])], remap[std::size_t(t[1])], remap[std::size_t(t[2])]});
  return out;
}

// The CGAL Mesh_3 row with its features protected, sized to our count, judged by the same code.
void report_cgal(const Case& c, const isotet::TriMesh& surface, const isotet::TetmeshResult& ours,
                 const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  isotet::bench::CgalMeshOptions o;
  o.protect_features = true;
  o.feature_angle = 60.0;  // the same as our detection (FeatureCurveOptions::feature_angle)
  o.target_tets = ours.mesh.tets.size();
  o.name = c.path;
  try {
    const isotet::bench::CgalMeshResult r = isotet::bench::cgal_mesh_surface(welded(surface), o);
    const isotet::QualityReport q = isotet::compute_quality(r.mesh);
    report("  cgal+feat", r.mesh, q, ours.features, ours.sdm.grid.min_spacing(), lo, hi, r.seconds + r.search_seconds, nullptr);
  } catch (const std::exception& e) {
    std::printf("  cgal+feat  skipped: %s\n", e.what());
  }
}
#endif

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
  int feature_levels = 0;  // TetmeshOptions::feature_levels
  bool cgal = true;  // the CGAL rows, when built with them (-DISOTET_WITH_CGAL_BENCH=ON)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--feature-levels" && i + 1 < argc)
      feature_levels = std::atoi(argv[++i]);
    else if (a == "--no-cgal")
      cgal = false;
    else if (a == "--tets" && i + 1 < argc)
      tets_override = std::strtoull(argv[++i], nullptr, 10);
    else
      wanted.push_back(a);
  }
  std::printf("%-12s %8s %6s %7s %6s %6s %8s %8s %9s %9s %8s %8s %9s %8s\n", "case", "tets", "MiDA", "MaDA", "curves",
              "corner", "crs_mean", "crs_max", "mean/diag", "max/diag", "cor_mean", "cor_max", "past_box", "seconds");
  std::printf("%-12s %8s %6s %7s %6s %6s %8s %8s %9s %9s %8s %8s %9s %8s\n", "", "", "deg", "deg", "", "", "voxel",
              "voxel", "", "", "voxel", "voxel", "voxel", "");
#ifndef ISOTET_HAVE_CGAL
  (void)cgal;  // no CGAL rows in this build
#endif
  for (const Case& c : cases) {
    bool run = wanted.empty();
    for (const auto& w : wanted) run |= w == c.name;
    if (!run) continue;
    isotet::TetmeshOptions o;
    o.keep_features = true;  // tetmesh --sharp: the mode this bench measures
    o.target_tets = tets_override ? tets_override : c.tets;
    o.feature_levels = feature_levels;
    o.name = c.path;
    try {
      const auto start = Clock::now();
      if (c.volume) {
        o.threshold = -500;
        o.largest_component = true;
        const isotet::Volume v = isotet::formats::read_volume(c.path);
        const isotet::TetmeshResult r = isotet::tetmesh_from_volume(v, o);
        const auto [lo, hi] = v.grid.world_bounds();
        report(c.name, r.mesh, r.quality, r.features, r.sdm.grid.min_spacing(), lo, hi, isotet::bench::since(start), &v.grid);
      } else {
        const isotet::TriMesh s = isotet::bench::read_surface_inflated(c.path);
        const isotet::TetmeshResult r = isotet::tetmesh_from_surface(s, o);
        Eigen::Vector3d lo = s.vertices[0], hi = s.vertices[0];
        for (const auto& v : s.vertices) {
          lo = lo.cwiseMin(v);
          hi = hi.cwiseMax(v);
        }
        report(c.name, r.mesh, r.quality, r.features, r.sdm.grid.min_spacing(), lo, hi, isotet::bench::since(start), nullptr);
#ifdef ISOTET_HAVE_CGAL
        if (cgal) report_cgal(c, s, r, lo, hi);
#endif
      }
    } catch (const std::exception& e) {
      std::printf("%-12s skipped: %s\n", c.name.c_str(), e.what());
    }
  }
  return 0;
}
