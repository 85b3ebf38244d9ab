// bench_cgal_peer: isotet beside CGAL Mesh_3 on the same inputs, at a similar tet count (issue 6:
// "better MiDA than CGAL at no more time").
//   dragon: dragon_vrip_res3.ply → sdm_from_mesh (resolution 256) → ours: tetmesh_from_sdm
//           (candidate-bcc sized to ~540K tets + compress); CGAL: Polyhedral_mesh_domain_3 on the
//           SDM's zero iso-surface (marching tetrahedra, every sample), sized to our tet count.
//   brain:  MNI152_T1_1mm_brain_mask.nii.gz → sdm_from_mask → ours at ~80K tets; CGAL: labeled
//           image domain of the same mask (with CGAL's label weights, σ = 1 voxel), sized to ours.
// Both with perturb + exude on (CGAL's defaults: no time limit, sliver bound 0 = as far as it
// goes). Quality of both meshes by lib/report/quality.h with |Φ| against the same SDM.
// Times: wall (steady clock) and process CPU (std::clock, all threads) of the meshing proper —
// ours: candidate (its size trials included) + compress; CGAL: refine + perturb + exude of the
// kept size (its size-search trials printed apart). The SDM and the CGAL domain input are shared
// preparation, printed apart. The machine is shared: CPU time is the steadier figure.
//   bench_cgal_peer                   the paper's sizes (several minutes)
//   bench_cgal_peer --quick           the small samples/ inputs (dragon res4 / 2 mm brain)
//   bench_cgal_peer --only brain --json out.jsonl --measure log
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_clock.h"
#include "formats/registry.h"
#include "lib/core/error.h"
#include "lib/numerics/marching_cubes.h"
#include "lib/report/quality.h"
#include "lib/sdm/sdm_from_mask.h"
#include "lib/sdm/sdm_from_mesh.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#ifdef ISOTET_HAVE_CGAL
#include "bench/cgal_mesh3.h"
#endif

namespace {

using isotet::bench::Clock;
using isotet::bench::cpu_now;
using isotet::bench::fmt;
using isotet::bench::since;

struct Row {
  std::string method;
  isotet::QualityReport q;
  double wall = 0, cpu = 0;
  std::string note;
};

std::string row_md(const Row& r) {
  const auto& q = r.q;
  return "| " + r.method + " | " + std::to_string(q.n_tets) + (q.n_inverted ? " (" + std::to_string(q.n_inverted) + " inv.)" : "") +
         " | " + fmt("%.1f°", q.MiDA) + " | " + fmt("%.1f°", q.MaDA) + " | " + fmt("%.2f", q.MaAR) + " | " +
         fmt("%.2f", q.AvAR) + " | " + fmt("%.2f", q.MaRE) + " | " + fmt("%.2f", q.AvRE) + " | " +
         fmt("%.3f", q.fidelity.max_abs_phi_voxels) + " / " + fmt("%.3f", q.fidelity.mean_abs_phi_voxels) + " | " +
         (q.boundary.closed_manifold() ? "yes" : "no") + " | " + fmt("%.1f", r.wall) + " | " + fmt("%.1f", r.cpu) + " |\n";
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string only, json_path;
  isotet::CovarianceMeasure measure = isotet::CovarianceMeasure::Eig;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--quick") quick = true;
    else if (arg == "--only" && a + 1 < argc) only = argv[++a];
    else if (arg == "--json" && a + 1 < argc) json_path = argv[++a];
    else if (arg == "--measure" && a + 1 < argc) {
      const std::string m = argv[++a];
      measure = m == "log" ? isotet::CovarianceMeasure::Log : m == "tr" ? isotet::CovarianceMeasure::Tr : isotet::CovarianceMeasure::Eig;
    } else {
      std::fprintf(stderr, "usage: bench_cgal_peer [--quick] [--only dragon|brain] [--json FILE] [--measure eig|log|tr]\n");
      return 1;
    }
  }
  const std::string shared = ISOTET_SHARED_DATA_DIR, samples = ISOTET_SAMPLES_DIR;
  auto log = [](const std::string& line) { std::fprintf(stderr, "bench_cgal_peer: %s\n", line.c_str()); };
  std::ofstream json;
  if (!json_path.empty()) json.open(json_path);

  struct Case {
    std::string name, path;
    std::size_t target;
    bool surface;
  };
  const std::vector<Case> cases = {
      {"dragon", quick ? samples + "/dragon/dragon_vrip_res4.ply" : shared + "/dragon/dragon_vrip_res3.ply",
       quick ? 30000u : 540000u, true},
      {"brain",
       quick ? samples + "/brain/mni152_brain_mask_2mm.nii.gz" : shared + "/brain/fsl_mni152/MNI152_T1_1mm_brain_mask.nii.gz",
       quick ? 20000u : 80000u, false},
  };
  std::printf("# bench_cgal_peer%s: isotet (r_%s) beside CGAL Mesh_3\n\n", quick ? " --quick" : "",
              isotet::covariance_measure_name(measure));
  int status = 0;
  for (const Case& c : cases) {
    if (!only.empty() && c.name != only) continue;
    try {
      const std::string file = c.path.substr(c.path.rfind('/') + 1);
      log(c.name + ": SDM of " + file);
      auto t0 = Clock::now();
      isotet::Sdm sdm;
      isotet::TriMesh input_surface;
      isotet::Volume mask;
      std::string sdm_desc;
      if (c.surface) {
        input_surface = isotet::formats::read_surface(c.path);
        isotet::SdmFromMeshOptions o;
        o.resolution = quick ? 96 : 256;
        o.name = c.path;
        t0 = Clock::now();
        sdm = isotet::sdm_from_mesh(input_surface, o);
        sdm_desc = "sdm_from_mesh resolution " + std::to_string(o.resolution);
      } else {
        mask = isotet::formats::read_volume(c.path);
        isotet::SdmFromMaskOptions o;
        o.name = c.path;
        t0 = Clock::now();
        sdm = isotet::sdm_from_mask(mask, o);
        sdm_desc = "sdm_from_mask";
      }
      const double sdm_seconds = since(t0);
      std::vector<Row> rows;

      // Ours.
      isotet::TetmeshOptions o;
      o.name = c.name;
      o.measure = measure;
      o.target_tets = c.target;
      o.quality = false;
      o.log = [&](const std::string& line) { log(c.name + ": " + line); };
      t0 = Clock::now();
      double cpu0 = cpu_now();
      isotet::TetmeshResult ours = isotet::tetmesh_from_sdm(sdm, o);
      Row row;
      row.wall = since(t0);
      row.cpu = cpu_now() - cpu0;
      row.method = std::string("isotet r_") + isotet::covariance_measure_name(measure);
      row.note = "candidate " + fmt("%.1f", ours.candidate_seconds) + " s (" + std::to_string(ours.candidate_trials) +
                 " trials, h " + fmt("%.4g", ours.spacing) + "), compress " + fmt("%.1f", ours.compress_seconds) + " s";
      isotet::QualityOptions qo;
      qo.sdm = &ours.sdm;
      row.q = isotet::compute_quality(ours.mesh, qo);
      rows.push_back(row);
      std::string cgal_note;

#ifdef ISOTET_HAVE_CGAL
      try {
        isotet::bench::CgalMeshOptions co;
        co.name = c.name;
        co.target_tets = row.q.n_tets;
        co.log = [&](const std::string& line) { log(c.name + ": " + line); };
        isotet::bench::CgalMeshResult cg;
        std::string domain_desc;
        t0 = Clock::now();
        if (c.surface) {
          isotet::IsoSurfaceOptions iso;
          iso.clamp = 0.05;
          const isotet::TriMesh s = isotet::iso_surface(ours.sdm, iso);
          domain_desc = "Polyhedral_mesh_domain_3 on the SDM's zero iso-surface (" + std::to_string(s.triangles.size()) +
                        " triangles, " + fmt("%.1f", since(t0)) + " s)";
          cg = isotet::bench::cgal_mesh_surface(s, co);
        } else {
          domain_desc = "Labeled_mesh_domain_3 labeled image + weights (σ 1 voxel)";
          cg = isotet::bench::cgal_mesh_mask(mask, co);
        }
        Row crow;
        crow.method = isotet::bench::cgal_version() + " Mesh_3";
        crow.wall = cg.seconds;
        crow.cpu = cg.cpu_seconds;
        crow.q = isotet::compute_quality(cg.mesh, qo);
        crow.note = domain_desc + "; " + cg.criteria + "; refine " + fmt("%.1f", cg.refine_seconds) + " s, perturb " +
                    fmt("%.1f", cg.perturb_seconds) + " s, exude " + fmt("%.1f", cg.exude_seconds) + " s; size search " +
                    std::to_string(cg.trials) + " refinements, " + fmt("%.1f", cg.search_seconds) + " s more";
        rows.push_back(crow);
      } catch (const std::exception& e) {
        cgal_note = std::string("CGAL failed: ") + e.what();
      }
#else
      cgal_note = "CGAL rows: build with libcgal-dev installed (bench/CMakeLists.txt finds it).";
#endif

      std::printf("## %s (%s, %s, SDM %.1f s)\n\n", c.name.c_str(), file.c_str(), sdm_desc.c_str(), sdm_seconds);
      std::printf("| method | tets | MiDA | MaDA | MaAR | AvAR | MaRE | AvRE | max / mean \\|Φ\\| (vox) | closed manifold | wall s | CPU s |\n");
      std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
      for (const Row& r : rows) std::fputs(row_md(r).c_str(), stdout);
      std::printf("\n");
      for (const Row& r : rows) std::printf("- %s: %s\n", r.method.c_str(), r.note.c_str());
      if (!cgal_note.empty()) std::printf("- %s\n", cgal_note.c_str());
      std::printf("\n");
      std::fflush(stdout);
      if (json.is_open())
        for (const Row& r : rows)
          json << "{\"case\":\"" << c.name << "\",\"bench\":\"cgal_peer\",\"method\":\"" << r.method
               << "\",\"seconds\":" << r.wall << ",\"cpu_seconds\":" << r.cpu
               << ",\"report\":" << isotet::format_quality_json(c.name, r.q) << "}\n";
    } catch (const std::exception& e) {
      std::printf("## %s\n\nfailed: %s\n\n", c.name.c_str(), e.what());
      status = 1;
    }
  }
  std::printf("Threads: %u hardware (isotet: OpenMP; CGAL: sequential).\n", std::thread::hardware_concurrency());
  return status;
}
