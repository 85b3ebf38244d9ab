// bench_paper: regenerates the paper's Tables 1-2 (METHOD.md "The paper's results to beat") for
// the torus, the dragon, the brain mask and the CT body (threshold -500): our meshes with r_eig
// and r_log beside the paper's figures, plus surface fidelity and time; and the same SDMs meshed
// by TetGen (-pq1.2 and -pq1.1/15) from our boundary surface, or with --tetgen-iso from the
// SDM's zero iso-surface (lib/numerics/marching_cubes.h), when built with ISOTET_WITH_TETGEN; and by CGAL
// Mesh_3 (bench/cgal_mesh3.h, when CGAL is found; --no-cgal skips it): Polyhedral_mesh_domain_3
// on the SDM's zero iso-surface for the torus and the dragon, the labeled image of the mask for
// the brain and the CT, perturb + exude on, sized to our r_eig tet count, in a child process with
// --cgal-timeout. Prints Markdown on stdout; --json FILE appends one JSON object per mesh (one line each).
//   bench_paper                     the paper's sizes, data from ../shared/data (a few minutes)
//   bench_paper --quick             the small samples/ inputs (seconds)
//   bench_paper --only brain --json out.jsonl
#include <sys/wait.h>
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_child.h"
#include "bench/bench_clock.h"
#include "formats/registry.h"
#include "lib/core/error.h"
#include "lib/numerics/marching_cubes.h"
#include "lib/report/quality.h"
#include "lib/sdm/sdm_from_mask.h"
#include "lib/sdm/sdm_from_mesh.h"
#include "lib/sdm/sdm_from_shape.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#ifdef ISOTET_WITH_TETGEN
#include "lib/pipeline/tetgen_adapter.h"
#endif
#ifdef ISOTET_HAVE_CGAL
#include "bench/cgal_mesh3.h"
#endif

namespace {

using isotet::bench::ChildOutcome;
using isotet::bench::Clock;
using isotet::bench::fmt;
using isotet::bench::run_in_child;
using isotet::bench::since;

struct Paper {  // the paper's r_eig figures (METHOD.md); negative = not reported
  const char* tets;
  double mida, mada, mare, avre, maar, avar;
};

struct Row {
  std::string method;
  bool ok = false;
  std::string note;  // error / timeout
  isotet::QualityReport q;
  double seconds = 0;
};

struct Case {
  std::string name;
  std::size_t target = 0;
  Paper paper;
  std::function<isotet::Sdm(double&)> make_sdm;  // returns the SDM, sets its time
  std::vector<Row> rows;
  double sdm_seconds = 0;
  std::string sdm_desc;
  std::string mask_path;                 // mask cases: CGAL meshes this volume's labeled image
  std::optional<double> mask_threshold;  // object = voxels >= this (else non-zero voxels)
};


// Runs `work` in a child process (TetGen cannot be interrupted), returning its JSON quality line
// and time; gives up after `timeout` seconds.
bool g_no_fork = false;  // --no-fork: run TetGen in this process (debugging; no timeout)

Row run_bounded(const std::string& method, double timeout, const std::function<std::string()>& work) {
  Row row;
  row.method = method;
  if (g_no_fork) {
    const auto start = Clock::now();
    row.note = work();
    row.ok = true;
    row.seconds = since(start);
    return row;
  }
  const ChildOutcome child = run_in_child(timeout, work);
  row.ok = child.ok;
  row.seconds = child.seconds;
  row.note = child.text;  // ok: the payload, parsed by the caller
  return row;
}

// A peer's child process wrote its mesh to `tmp`: the row gets its quality against `sdm` (or the
// reading error), and the file is removed.
void score_child_mesh(Row& row, const std::string& tmp, const isotet::Sdm& sdm) {
  try {
    const isotet::TetMesh mesh = isotet::formats::read_tet_mesh(tmp);
    isotet::QualityOptions qo;
    qo.sdm = &sdm;
    row.q = isotet::compute_quality(mesh, qo);
  } catch (const std::exception& e) {
    row.ok = false;
    row.note = e.what();
  }
  std::remove(tmp.c_str());
}

std::string markdown(const std::vector<Case>& cases) {
  std::string s;
  for (const Case& c : cases) {
    s += "### " + c.name + " (" + c.sdm_desc + ", SDM " + fmt("%.1f", c.sdm_seconds) + " s)\n\n";
    s += "| method | tets | MiDA | MaDA | MaRE / AvRE | MaAR / AvAR | max / mean \\|Φ\\| (voxels) | time (s) |\n";
    s += "|---|---|---|---|---|---|---|---|\n";
    const Paper& p = c.paper;
    s += std::string("| paper, r_eig | ") + p.tets + " | " + fmt("%.0f°", p.mida) + " | " + fmt("%.0f°", p.mada) + " | " +
         fmt("%.1f", p.mare) + " / " + fmt("%.1f", p.avre) + " | " + fmt("%.1f", p.maar) + " / " + fmt("%.1f", p.avar) +
         " | – | – |\n";
    for (const Row& r : c.rows) {
      if (!r.ok) {
        s += "| " + r.method + " | " + r.note + " | | | | | | " + fmt("%.1f", r.seconds) + " |\n";
        continue;
      }
      const auto& q = r.q;
      s += "| " + r.method + " | " + std::to_string(q.n_tets) + (q.n_inverted ? " (" + std::to_string(q.n_inverted) + " inverted)" : "") +
           " | " + fmt("%.1f°", q.MiDA) + " | " + fmt("%.1f°", q.MaDA) + " | " + fmt("%.2f", q.MaRE) + " / " +
           fmt("%.2f", q.AvRE) + " | " + fmt("%.2f", q.MaAR) + " / " + fmt("%.2f", q.AvAR) + " | " +
           fmt("%.3f", q.fidelity.max_abs_phi_voxels) + " / " + fmt("%.3f", q.fidelity.mean_abs_phi_voxels) + " | " +
           fmt("%.1f", r.seconds) + " |\n";
    }
    s += "\n";
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, tetgen_iso = false;
  std::string only, json_path;
  double tetgen_timeout = 90;
  double cgal_timeout = -1;  // default: 120 s with --quick, 900 s otherwise
  bool no_cgal = false;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--quick") quick = true;
    else if (arg == "--tetgen-iso") tetgen_iso = true;
    else if (arg == "--no-fork") g_no_fork = true;
    else if (arg == "--only" && a + 1 < argc) only = argv[++a];
    else if (arg == "--json" && a + 1 < argc) json_path = argv[++a];
    else if (arg == "--tetgen-timeout" && a + 1 < argc) tetgen_timeout = std::atof(argv[++a]);
    else if (arg == "--cgal-timeout" && a + 1 < argc) cgal_timeout = std::atof(argv[++a]);
    else if (arg == "--no-cgal") no_cgal = true;
    else {
      std::fprintf(stderr, "usage: bench_paper [--quick] [--only torus|dragon|brain|ct] [--json FILE] [--tetgen-timeout S] [--tetgen-iso] [--cgal-timeout S] [--no-cgal]\n");
      return 1;
    }
  }
  if (cgal_timeout < 0) cgal_timeout = quick ? 120 : 900;
  (void)no_cgal, (void)tetgen_iso, (void)tetgen_timeout;  // unused without CGAL / TetGen
  const std::string shared = ISOTET_SHARED_DATA_DIR, samples = ISOTET_SAMPLES_DIR;
  auto log = [](const std::string& line) { std::fprintf(stderr, "bench_paper: %s\n", line.c_str()); };

  std::vector<Case> cases;
  {
    Case c;
    c.name = "torus";
    c.target = quick ? 15000 : 60000;
    c.paper = {"–", 36, 144, 1.1, 0.8, 3.1, 1.8};
    const double voxel = quick ? 0.04 : 0.02;
    c.sdm_desc = "sdm_from_shape torus R 1, r 0.4, voxel " + fmt("%g", voxel);
    c.make_sdm = [voxel](double& t) {
      const auto s = Clock::now();
      isotet::Shape torus;
      torus.kind = isotet::ShapeKind::Torus;
      isotet::SdmFromShapeOptions o;
      o.voxel_size = voxel;
      isotet::Sdm sdm = isotet::sdm_from_shape(torus, o);
      t = since(s);
      return sdm;
    };
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "dragon";
    c.target = quick ? 30000 : 540000;
    c.paper = {"540K", 19, 159, 2.4, 0.8, 6.4, 1.9};
    const std::string path = quick ? samples + "/dragon/dragon_vrip_res4.ply" : shared + "/dragon/dragon_vrip_res3.ply";
    const int resolution = quick ? 96 : 256;
    c.sdm_desc = path.substr(path.rfind('/') + 1) + ", sdm_from_mesh resolution " + std::to_string(resolution);
    c.make_sdm = [path, resolution](double& t) {
      const isotet::TriMesh surface = isotet::formats::read_surface(path);
      const auto s = Clock::now();
      isotet::SdmFromMeshOptions o;
      o.resolution = resolution;
      o.name = path;
      isotet::Sdm sdm = isotet::sdm_from_mesh(surface, o);
      t = since(s);
      return sdm;
    };
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "brain";
    c.target = quick ? 20000 : 80000;
    c.paper = {"80K", 27, 144, 1.3, 0.8, 3.9, 1.8};
    const std::string path = quick ? samples + "/brain/mni152_brain_mask_2mm.nii.gz"
                                   : shared + "/brain/fsl_mni152/MNI152_T1_1mm_brain_mask.nii.gz";
    c.sdm_desc = path.substr(path.rfind('/') + 1) + ", sdm_from_mask";
    c.mask_path = path;
    c.make_sdm = [path](double& t) {
      const isotet::Volume mask = isotet::formats::read_volume(path);
      const auto s = Clock::now();
      isotet::SdmFromMaskOptions o;
      o.name = path;
      isotet::Sdm sdm = isotet::sdm_from_mask(mask, o);
      t = since(s);
      return sdm;
    };
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "ct";
    c.target = quick ? 20000 : 280000;
    c.paper = {"280K (pig back)", 16, 163, 2.3, 0.8, 7.9, 2.0};
    const std::string path = quick ? samples + "/ct/example_ct_crop.nii.gz" : shared + "/ct/totalsegmentator/example_ct.nii.gz";
    c.sdm_desc = path.substr(path.rfind('/') + 1) + ", sdm_from_mask threshold -500";
    c.mask_path = path;
    c.mask_threshold = -500;
    c.make_sdm = [path](double& t) {
      const isotet::Volume ct = isotet::formats::read_volume(path);
      const auto s = Clock::now();
      isotet::SdmFromMaskOptions o;
      o.threshold = -500;
      o.name = path;
      isotet::Sdm sdm = isotet::sdm_from_mask(ct, o);
      t = since(s);
      return sdm;
    };
    cases.push_back(c);
  }

  std::ofstream json;
  if (!json_path.empty()) json.open(json_path, std::ios::app);  // appends, as bench_labels does: one file for every run
  std::vector<Case> done;
  for (Case& c : cases) {
    if (!only.empty() && c.name != only) continue;
    try {
      log(c.name + ": SDM");
      const isotet::Sdm sdm = c.make_sdm(c.sdm_seconds);
      double spacing = 0;
      isotet::TriMesh our_boundary;
      isotet::Sdm grown;  // the SDM as the pipeline used it (grown where the object meets the border)
      for (const auto measure : {isotet::CovarianceMeasure::Eig, isotet::CovarianceMeasure::Log}) {
        isotet::TetmeshOptions o;
        o.name = c.name;
        o.measure = measure;
        if (spacing > 0)
          o.spacing = spacing;  // the same candidate for r_log
        else
          o.target_tets = c.target;
        // Within 5% of the paper's sizes (more candidate trials than the tools' default 15%).
        o.size_tolerance = 0.05;
        o.size_trials = 6;
        o.log = [&](const std::string& line) { log(c.name + ": " + line); };
        const auto s = Clock::now();
        isotet::TetmeshResult r = isotet::tetmesh_from_sdm(sdm, o);
        Row row;
        row.method = std::string("isotet, r_") + isotet::covariance_measure_name(measure);
        row.ok = true;
        row.q = r.quality;
        row.seconds = since(s);
        spacing = r.spacing;
        if (our_boundary.triangles.empty()) {
          our_boundary = isotet::boundary_surface(r.mesh);
          grown = std::move(r.sdm);
        }
        c.rows.push_back(row);
        if (json.is_open())
          json << "{\"case\":\"" << c.name << "\",\"method\":\"" << row.method << "\",\"seconds\":" << row.seconds
               << ",\"report\":" << isotet::format_quality_json(c.name, r.quality) << "}\n";
      }
#ifdef ISOTET_WITH_TETGEN
      // TetGen's input surface: by default the boundary of our r_eig mesh (on Φ = 0, well-shaped
      // triangles); with --tetgen-iso the SDM's zero iso-surface by marching tetrahedra sampled
      // every h/2 (its sliver triangles make TetGen refine heavily: see bench/RESULTS.md).
      auto make_iso = [&] {
        isotet::IsoSurfaceOptions iso;
        iso.clamp = 0.15;  // no surface edge much shorter than the rest (TetGen refines to the shortest)
        iso.stride = std::max(1, int(std::lround(spacing / 2 / sdm.grid.min_spacing())));
        isotet::TriMesh m = isotet::iso_surface(grown, iso);  // closed also where the object meets the border
        log(c.name + ": iso-surface stride " + std::to_string(iso.stride) + ", " + std::to_string(m.triangles.size()) +
            " triangles");
        return m;
      };
      isotet::TriMesh iso_surface_mesh;
      if (tetgen_iso) iso_surface_mesh = make_iso();
      const isotet::TriMesh& surface = tetgen_iso ? iso_surface_mesh : our_boundary;
      struct Style {
        const char* name;
        double re, dihedral;
      };
      for (const Style st : {Style{"TetGen -pq1.2", 1.2, 0.0}, Style{"TetGen -pq1.1/15", 1.1, 15.0}}) {
        log(c.name + ": " + st.name);
        // The child process only runs TetGen (serial) and writes the mesh; quality is computed here.
        const std::string tmp = "/tmp/bench_paper_" + std::to_string(getpid()) + ".vtk";
        auto mesh_with = [&](const isotet::TriMesh& input, const Style& style) {
          isotet::TetgenOptions to;
          to.max_radius_edge = style.re;
          to.min_dihedral_deg = style.dihedral;
          const auto s = Clock::now();
          const isotet::TetMesh mesh = isotet::tetgen_tetrahedralize(input, to);
          const double seconds = since(s);
          isotet::formats::write_tet_mesh(tmp, mesh, "vtk");
          return fmt("%.3f", seconds);
        };
        Row row = run_bounded(st.name, tetgen_timeout, [&] { return mesh_with(surface, st); });
        if (!row.ok && row.note.rfind("crashed", 0) == 0 && !tetgen_iso) {
          // libtet 1.5 crashes (SIGSEGV in freememory) instead of reporting a self-intersecting
          // input; our boundary can self-intersect where compression folded it (tetgen -d finds
          // the face pairs). Then TetGen gets the marching-tets iso-surface, which cannot.
          if (iso_surface_mesh.triangles.empty()) iso_surface_mesh = make_iso();
          row = run_bounded(st.name, tetgen_timeout, [&] { return mesh_with(iso_surface_mesh, st); });
          row.method += " (iso-surface input)";
        }
        if (row.ok) {
          row.seconds = std::strtod(row.note.c_str(), nullptr);
          row.note.clear();
        }
        if (row.ok) {
          score_child_mesh(row, tmp, grown);
          if (json.is_open() && row.ok)
            json << "{\"case\":\"" << c.name << "\",\"method\":\"" << row.method << "\",\"seconds\":" << row.seconds
                 << ",\"report\":" << isotet::format_quality_json(c.name, row.q) << "}\n";
        }
        c.rows.push_back(row);
      }
#endif
#ifdef ISOTET_HAVE_CGAL
      if (!no_cgal) {
        // CGAL Mesh_3 at our r_eig tet count; the child writes the mesh, quality is computed here.
        const std::size_t ours = c.rows.empty() ? c.target : c.rows.front().q.n_tets;
        const std::string tmp = "/tmp/bench_paper_cgal_" + std::to_string(getpid()) + ".vtk";
        isotet::TriMesh cgal_surface;
        isotet::Volume cgal_mask;
        if (c.mask_path.empty()) {
          isotet::IsoSurfaceOptions iso;
          iso.clamp = 0.05;
          cgal_surface = isotet::iso_surface(grown, iso);
        } else {
          cgal_mask = isotet::formats::read_volume(c.mask_path);
        }
        std::string method = isotet::bench::cgal_version() + " Mesh_3" +
                             (c.mask_path.empty() ? " (polyhedral, iso-surface)" : " (labeled image)");
        log(c.name + ": " + method);
        Row row = run_bounded(method, cgal_timeout, [&] {
          isotet::bench::CgalMeshOptions co;
          co.name = c.name;
          co.target_tets = ours;
          co.threshold = c.mask_threshold;
          co.log = [&](const std::string& line) { log(c.name + ": " + line); };
          const isotet::bench::CgalMeshResult r = c.mask_path.empty() ? isotet::bench::cgal_mesh_surface(cgal_surface, co)
                                                                      : isotet::bench::cgal_mesh_mask(cgal_mask, co);
          isotet::formats::write_tet_mesh(tmp, r.mesh, "vtk");
          return fmt("%.3f", r.seconds) + " " + fmt("%.3f", r.cpu_seconds) + " " + fmt("%.3f", r.search_seconds);
        });
        double cpu = 0, search = 0;
        if (row.ok) {
          char* end = nullptr;
          row.seconds = std::strtod(row.note.c_str(), &end);
          cpu = std::strtod(end, &end);
          search = std::strtod(end, nullptr);
          row.note.clear();
          score_child_mesh(row, tmp, grown);
          if (json.is_open() && row.ok)
            json << "{\"case\":\"" << c.name << "\",\"method\":\"" << row.method << "\",\"seconds\":" << row.seconds
                 << ",\"cpu_seconds\":" << cpu << ",\"size_search_seconds\":" << search
                 << ",\"report\":" << isotet::format_quality_json(c.name, row.q) << "}\n";
        }
        c.rows.push_back(row);
      }
#endif
    } catch (const std::exception& e) {
      Row row;
      row.method = "isotet";
      row.note = e.what();
      c.rows.push_back(row);
    }
    done.push_back(c);
    std::fputs(markdown({c}).c_str(), stdout);
    std::fflush(stdout);
  }
#ifndef ISOTET_WITH_TETGEN
  std::puts("(TetGen rows: build with ISOTET_WITH_TETGEN and link bench_paper with isotet_tetgen.)");
#endif
#ifndef ISOTET_HAVE_CGAL
  std::puts("(No CGAL Mesh_3 rows: this build was configured without -DISOTET_WITH_CGAL_BENCH=ON or without libcgal-dev; ./run bench sets both.)");
#endif
  std::printf("Threads: %u hardware. |Φ| is the SDM's cubic B-spline at the boundary vertices, in voxels.\n",
              std::thread::hardware_concurrency());
  return 0;
}
