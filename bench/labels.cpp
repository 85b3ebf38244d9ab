// bench_labels (issue 18): multi-label volumes meshed by isotet and by CGAL Mesh_3's labelled-image
// domain at the same tet count, both judged by the same code (`judge` below).
// Inputs (../shared/data, SOURCES.md there):
//   example_seg        ct/totalsegmentator/example_seg.nii.gz: 122×101×30 voxels of 3 mm, 41 labels
//   example_seg_dicom  ct/totalsegmentator/example_seg_dicom.nii.gz: 512×512×20 of 0.977×0.977×2 mm, 31 labels
//   brain              grey and white matter built here from brain/nii2mesh_fast/pve_1.nii.gz (grey) and
//                      pve_2.nii.gz (white), FSL FAST partial-volume maps on one oblique grid (uint8 with
//                      scl_slope 1/255, read as fractions 0..1): label 1 where pve_1 ≥ 0.5 and pve_1 ≥ pve_2,
//                      label 2 where pve_2 ≥ 0.5 and pve_2 > pve_1, else 0. Checked on these files: no
//                      voxel has both maps ≥ 0.5 (pve_1 + pve_2 ≤ 1 everywhere), so the tie rule never acts,
//                      and the labelled voxels (629,058 grey + 615,892 white) are exactly the 1,244,950 with
//                      pve_1 + pve_2 ≥ 0.5 (SOURCES.md's brain mask): no hole between the two tissues.
// Rows:
//   isotet  tetmesh_from_labels (lib/pipeline/tetmesh_pipeline.h, what `tetmesh --labels all --tets N`
//           runs), every label, r_eig, the library's defaults, options.quality off (the judge measures
//           the mesh); time = the whole call (per-label SDMs, candidate, labels, compression).
//   CGAL    cgal_mesh_labels (bench/cgal_mesh3.h): Labeled_mesh_domain_3 on the label image (uint8,
//           world spacing, mapped by the grid's origin and directions) with the label weights (max
//           over the labels of the Gaussian-blurred indicator, σ = 1 voxel: generate_label_weights
//           without ITK), facet_angle 25, facet_size = cell_size = s, facet_distance s/10, radius-edge 3,
//           s searched to the isotet row's tet count (±15 %, at most 6 trials from a first s twice the
//           masks' guess N ≈ 5·V/s³, as interfaces add tets), each refinement seeded in every
//           connected component of every label (CGAL's initialize_triangulation_from_labeled_image;
//           --cgal-random-init: make_mesh_3's own initial points, which missed the arms of
//           example_seg_dicom), then perturb + exude; in a
//           child process killed after --cgal-timeout s (default 360); time = domain + refine +
//           perturb + exude of the kept size (the discarded size trials are given beside).
// Judge: tets, inverted, MiDA, MaDA (lib/report/quality.h); conforming = no face in three or more tets;
// regions whose boundary is not a closed 2-manifold (lib/report/region_quality.h); labels of the volume
// with no tet; per label with ≥ 500 voxels its mesh volume against voxels × voxel volume: how many
// within 5 % and the worst relative error; the union's volume error (all tets against all labelled
// voxels). Prints one markdown table per input; --json FILE appends one JSON object (one line) per row.
// Figures, not a test: nothing is asserted.
//   bench_labels [example_seg|example_seg_dicom|brain ...] [--tets N] [--no-cgal] [--threads N]
//                [--cgal-timeout S] [--cgal-random-init] [--json FILE]   (default: every input, 200000 tets)
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "bench/bench_child.h"
#include "bench/bench_clock.h"
#include "formats/registry.h"
#include "lib/core/error.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "lib/report/quality.h"
#include "lib/report/region_quality.h"
#ifdef ISOTET_HAVE_CGAL
#include "bench/cgal_mesh3.h"
#endif

namespace {

using isotet::bench::ChildOutcome;
using isotet::bench::Clock;
using isotet::bench::fmt;
using isotet::bench::run_in_child;
using isotet::bench::since;

constexpr std::size_t kBigLabelVoxels = 500;  // labels judged on their volume
constexpr double kVolumeTolerance = 0.05;

// Voxels per label (0 = background, not a label) and the volume of one voxel.
struct LabelVoxels {
  std::map<int, std::size_t> count;
  std::size_t total = 0;
  double voxel_volume = 0;
};

LabelVoxels count_labels(const isotet::Volume& v) {
  LabelVoxels c;
  for (double x : v.values)
    if (x != 0) {
      ++c.count[int(x)];
      ++c.total;
    }
  c.voxel_volume = v.grid.spacing.prod();
  return c;
}

struct Judgement {
  isotet::QualityReport quality;
  std::size_t faces_in_three = 0;  // distinct faces shared by three or more tets
  std::vector<isotet::RegionQuality> regions;
  std::size_t regions_open = 0;    // regions whose boundary is not a closed 2-manifold
  std::vector<int> missing;        // labels of the volume with no tet
  std::vector<int> unexpected;     // tet labels the volume does not have
  std::size_t big = 0, big_within = 0;
  int worst_label = 0;
  double worst_error = 0;          // relative, signed (mesh − voxels) / voxels
  double union_error = 0;
  std::vector<std::array<double, 4>> per_label;  // label, voxels, relative volume error (NaN: no tet), tets
};

std::size_t faces_in_three_or_more(const isotet::TetMesh& m) {
  std::vector<std::array<int, 3>> faces;
  faces.reserve(4 * m.tets.size());
  for (const auto& t : m.tets)
    for (const auto& f : isotet::kTetFaces) {
      std::array<int, 3> s{t[std::size_t(f[0])], t[std::size_t(f[1])], t[std::size_t(f[2])]};
      std::sort(s.begin(), s.end());
      faces.push_back(s);
    }
  std::sort(faces.begin(), faces.end());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i;
    while (j < faces.size() && faces[j] == faces[i]) ++j;
    bad += j - i >= 3;
    i = j;
  }
  return bad;
}

// "lo .. hi" of the mesh's vertices, world units: both rows must overlay the voxels (logged).
std::string bounds_text(const isotet::TetMesh& m) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& v : m.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  char b[160];
  std::snprintf(b, sizeof b, "(%.1f, %.1f, %.1f) .. (%.1f, %.1f, %.1f)", lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  return b;
}

// The same judge for every row.
Judgement judge(const isotet::TetMesh& mesh, const LabelVoxels& voxels) {
  Judgement j;
  j.quality = isotet::compute_quality(mesh);
  j.faces_in_three = faces_in_three_or_more(mesh);
  j.regions = isotet::region_quality(mesh);
  std::map<int, const isotet::RegionQuality*> by_label;
  double mesh_volume = 0;
  for (const auto& r : j.regions) {
    j.regions_open += !r.closed_manifold;
    by_label[r.label] = &r;
    mesh_volume += r.volume;
    if (!voxels.count.count(r.label)) j.unexpected.push_back(r.label);
  }
  double worst = -1;
  for (const auto& [label, n] : voxels.count) {
    const auto it = by_label.find(label);
    const double reference = double(n) * voxels.voxel_volume;
    const double error = it == by_label.end() ? NAN : (it->second->volume - reference) / reference;
    j.per_label.push_back({double(label), double(n), error, it == by_label.end() ? 0.0 : double(it->second->tets)});
    if (it == by_label.end()) j.missing.push_back(label);
    if (n < kBigLabelVoxels) continue;
    ++j.big;
    const double e = std::isnan(error) ? -1.0 : error;  // a missing big label: −100 %
    j.big_within += std::abs(e) <= kVolumeTolerance;
    if (std::abs(e) > worst) {
      worst = std::abs(e);
      j.worst_error = e;
      j.worst_label = label;
    }
  }
  const double union_reference = double(voxels.total) * voxels.voxel_volume;
  j.union_error = (mesh_volume - union_reference) / union_reference;
  return j;
}

struct Row {
  std::string method;
  bool ok = false;
  std::string note;  // why there is no mesh (error, timeout)
  Judgement j;
  double seconds = 0;
  std::string extra_json;  // method-specific timings, ",\"key\":value..."
};

std::string list_text(const std::vector<int>& v) {
  std::string s;
  for (int x : v) s += (s.empty() ? "" : ",") + std::to_string(x);
  return s;
}

std::string markdown(const std::string& title, const std::vector<Row>& rows, const LabelVoxels& voxels) {
  std::string s = "#### " + title + "\n\n";
  s += "| method | tets | inverted | MiDA | MaDA | conforming | regions not closed | labels present | labels ≥ 500 voxels within 5 % | worst label volume error | union volume error | time (s) |\n";
  s += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    if (!r.ok) {
      s += "| " + r.method + " | " + r.note + " | | | | | | | | | | " + fmt("%.1f", r.seconds) + " |\n";
      continue;
    }
    const Judgement& j = r.j;
    s += "| " + r.method + " | " + std::to_string(j.quality.n_tets) + " | " + std::to_string(j.quality.n_inverted) + " | " +
         fmt("%.2f°", j.quality.MiDA) + " | " + fmt("%.2f°", j.quality.MaDA) + " | " +
         (j.faces_in_three == 0 ? std::string("yes") : "no (" + std::to_string(j.faces_in_three) + " faces in 3+ tets)") +
         " | " + std::to_string(j.regions_open) + " of " + std::to_string(j.regions.size()) + " | " +
         std::to_string(voxels.count.size() - j.missing.size()) + " of " + std::to_string(voxels.count.size()) +
         (j.missing.empty() ? std::string() : " (no tet: " + list_text(j.missing) + ")") +
         (j.unexpected.empty() ? std::string() : " (+ labels " + list_text(j.unexpected) + ")") + " | " +
         std::to_string(j.big_within) + " of " + std::to_string(j.big) + " | " + fmt("%+.1f %%", 100 * j.worst_error) +
         " (label " + std::to_string(j.worst_label) + ") | " + fmt("%+.2f %%", 100 * j.union_error) + " | " +
         fmt("%.1f", r.seconds) + " |\n";
  }
  return s + "\n";
}

std::string json_number(double x) { return std::isfinite(x) ? fmt("%.6g", x) : "null"; }

std::string json_line(const std::string& input, std::size_t target, const Row& r) {
  if (!r.ok) {  // no mesh: the reason (quotes and backslashes dropped)
    std::string note;
    for (char c : r.note)
      if (c != '"' && c != '\\' && c != '\n') note += c;
    return "{\"bench\":\"labels\",\"case\":\"" + input + "\",\"method\":\"" + r.method + "\",\"target_tets\":" +
           std::to_string(target) + ",\"seconds\":" + json_number(r.seconds) + ",\"note\":\"" + note + "\"}\n";
  }
  const Judgement& j = r.j;
  std::string s = "{\"bench\":\"labels\",\"case\":\"" + input + "\",\"method\":\"" + r.method +
                  "\",\"target_tets\":" + std::to_string(target) + ",\"seconds\":" + json_number(r.seconds) + r.extra_json +
                  ",\"conforming\":" + (j.faces_in_three == 0 ? "true" : "false") +
                  ",\"faces_in_3_tets\":" + std::to_string(j.faces_in_three) + ",\"regions\":" + std::to_string(j.regions.size()) +
                  ",\"regions_not_closed\":" + std::to_string(j.regions_open) + ",\"labels_missing\":[" + list_text(j.missing) +
                  "],\"labels_unexpected\":[" + list_text(j.unexpected) + "],\"labels_ge500\":" + std::to_string(j.big) +
                  ",\"labels_ge500_within_5pct\":" + std::to_string(j.big_within) +
                  ",\"worst_label\":" + std::to_string(j.worst_label) + ",\"worst_label_volume_error\":" + json_number(j.worst_error) +
                  ",\"union_volume_error\":" + json_number(j.union_error) + ",\"per_label\":[";
  for (std::size_t i = 0; i < j.per_label.size(); ++i) {
    const auto& p = j.per_label[i];
    s += std::string(i ? "," : "") + "{\"label\":" + fmt("%.0f", p[0]) + ",\"voxels\":" + fmt("%.0f", p[1]) +
         ",\"volume_error\":" + json_number(p[2]) + ",\"tets\":" + fmt("%.0f", p[3]);
    for (const auto& q : j.regions)
      if (q.label == int(p[0]))
        s += ",\"MiDA\":" + json_number(q.MiDA) + ",\"MaDA\":" + json_number(q.MaDA) + ",\"closed\":" + (q.closed_manifold ? "true" : "false");
    s += "}";
  }
  return s + "],\"report\":" + isotet::format_quality_json(input, j.quality) + "}\n";
}

// Grey (1) and white (2) matter from the FAST partial-volume maps (the rule in the header).
isotet::Volume brain_tissues(const std::string& dir) {
  const isotet::Volume grey = isotet::formats::read_volume(dir + "/pve_1.nii.gz");
  const isotet::Volume white = isotet::formats::read_volume(dir + "/pve_2.nii.gz");
  const isotet::Grid& a = grey.grid;
  const isotet::Grid& b = white.grid;
  if (a.size != b.size || !a.origin.isApprox(b.origin, 1e-9) || !a.spacing.isApprox(b.spacing, 1e-9) ||
      !a.directions.isApprox(b.directions, 1e-9))
    throw isotet::InputError(dir + ": pve_1 and pve_2 are not on the same grid");
  isotet::Volume labels;
  labels.grid = a;
  labels.type = isotet::ScalarType::UInt8;
  labels.values.resize(grey.values.size());
  for (std::size_t i = 0; i < labels.values.size(); ++i) {
    const double g = grey.values[i], w = white.values[i];
    labels.values[i] = g >= 0.5 && g >= w ? 1 : w >= 0.5 && w > g ? 2 : 0;
  }
  return labels;
}

#ifdef ISOTET_HAVE_CGAL
// Runs `work` in a child process (CGAL cannot be interrupted); its string comes back, "OK " first,
// or the error / timeout in row.note.
Row run_bounded(const std::string& method, double timeout, const std::function<std::string()>& work) {
  Row row;
  row.method = method;
  // stdout carries the tables; CGAL's image initialization prints.
  const ChildOutcome child = run_in_child(timeout, work, /*quiet_stdout=*/true);
  row.ok = child.ok;
  row.seconds = child.seconds;
  row.note = child.text;
  return row;
}
#endif

struct Input {
  std::string name, title;
  std::function<isotet::Volume()> read;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string shared = ISOTET_SHARED_DATA_DIR;
  const std::string seg = shared + "/ct/totalsegmentator/";
  const std::vector<Input> inputs = {
      {"example_seg", "example_seg (ct/totalsegmentator/example_seg.nii.gz, 3 mm, 41 labels)",
       [seg] { return isotet::formats::read_volume(seg + "example_seg.nii.gz"); }},
      {"example_seg_dicom", "example_seg_dicom (ct/totalsegmentator/example_seg_dicom.nii.gz, 0.977 × 0.977 × 2 mm, 31 labels)",
       [seg] { return isotet::formats::read_volume(seg + "example_seg_dicom.nii.gz"); }},
      {"brain", "brain tissues (brain/nii2mesh_fast pve_1 / pve_2 ≥ 0.5: 1 grey, 2 white; 1 mm, oblique)",
       [shared] { return brain_tissues(shared + "/brain/nii2mesh_fast"); }},
  };
  std::vector<std::string> wanted;
  std::size_t target = 200000;
  bool cgal = true, cgal_image_init = true;
  double cgal_timeout = 360;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--tets" && i + 1 < argc) {
      target = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--no-cgal") {
      cgal = false;
    } else if (a == "--cgal-random-init") {
      cgal_image_init = false;
    } else if (a == "--threads" && i + 1 < argc) {
      const int threads = std::atoi(argv[++i]);
#ifdef _OPENMP
      if (threads > 0) omp_set_num_threads(threads);
#else
      (void)threads;
#endif
    } else if (a == "--cgal-timeout" && i + 1 < argc) {
      cgal_timeout = std::atof(argv[++i]);
    } else if (a == "--json" && i + 1 < argc) {
      json_path = argv[++i];
    } else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "usage: bench_labels [example_seg|example_seg_dicom|brain ...] [--tets N] [--no-cgal] [--threads N] [--cgal-timeout S] [--cgal-random-init] [--json FILE]\n");
      return 100;
    } else {
      wanted.push_back(a);
    }
  }
  for (const auto& w : wanted)
    if (std::none_of(inputs.begin(), inputs.end(), [&](const Input& in) { return in.name == w; })) {
      std::fprintf(stderr, "bench_labels: unknown input %s (example_seg, example_seg_dicom, brain)\n", w.c_str());
      return 100;
    }
#ifndef ISOTET_HAVE_CGAL
  (void)cgal, (void)cgal_timeout, (void)cgal_image_init;  // no CGAL rows in this build
#endif
  std::ofstream json;
  if (!json_path.empty()) json.open(json_path, std::ios::app);

  for (const Input& in : inputs) {
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), in.name) == wanted.end()) continue;
    auto log = [&in](const std::string& line) { std::fprintf(stderr, "[%s] %s\n", in.name.c_str(), line.c_str()); };
    std::vector<Row> rows;
    isotet::Volume volume;
    LabelVoxels voxels;
    try {
      volume = in.read();
      voxels = count_labels(volume);
    } catch (const std::exception& e) {
      std::printf("#### %s\n\nskipped: %s\n\n", in.title.c_str(), e.what());
      continue;
    }
    {
      isotet::TetMesh box;  // the labelled voxels' centres
      std::size_t at = 0;
      const auto& n = volume.grid.size;
      for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
          for (int i = 0; i < n[0]; ++i, ++at)
            if (volume.values[at] != 0) box.vertices.push_back(volume.grid.world(i, j, k));
      log(std::to_string(voxels.count.size()) + " labels, " + std::to_string(voxels.total) +
          " labelled voxels, centres in " + bounds_text(box));
    }

    // isotet: the library's multi-label entry point, what `tetmesh --labels all` calls.
    Row ours;
    ours.method = "isotet";
    try {
      isotet::TetmeshOptions o;
      o.target_tets = target;
      o.regions = isotet::parse_label_selection("all");
      o.quality = false;  // judged below, with the CGAL row's code
      o.name = in.name;
      o.log = log;
      const auto start = Clock::now();
      const isotet::TetmeshResult r = isotet::tetmesh_from_labels(volume, o);
      ours.seconds = since(start);
      ours.ok = true;
      ours.j = judge(r.mesh, voxels);
      log("isotet mesh in " + bounds_text(r.mesh));
      ours.extra_json = ",\"sdm_seconds\":" + json_number(r.sdm_seconds) + ",\"candidate_seconds\":" +
                        json_number(r.candidate_seconds) + ",\"compress_seconds\":" + json_number(r.compress_seconds) +
                        ",\"candidate_tets\":" + std::to_string(r.candidate_tets) +
                        ",\"clean_up_violations_left\":" + std::to_string(r.regions.remaining.total());
    } catch (const std::exception& e) {
      ours.note = e.what();
    }
    rows.push_back(ours);
    if (json.is_open()) json << json_line(in.name, target, ours) << std::flush;

#ifdef ISOTET_HAVE_CGAL
    if (cgal) {
      const std::size_t cgal_target = ours.ok ? ours.j.quality.n_tets : target;
      const std::string tmp = "/tmp/bench_labels_cgal_" + std::to_string(getpid()) + ".vtk";
      const std::string method =
          isotet::bench::cgal_version() + " Mesh_3 (labeled image" + (cgal_image_init ? "" : ", random initial points") + ")";
      log(method + ", target " + std::to_string(cgal_target) + " tets");
      Row row = run_bounded(method, cgal_timeout, [&] {
        isotet::bench::CgalMeshOptions co;
        co.name = in.name;
        co.target_tets = cgal_target;
        // The search starts coarse: 5·V/s³ (the masks' rule) leaves out the interfaces, which
        // dominate here (brain at 72K: that first guess gave 663K tets, example_seg 2.3×); coarse
        // trials are cheap, and the secant takes it from there.
        co.first_size = 2 * std::cbrt(5.0 * double(voxels.total) * voxels.voxel_volume / double(cgal_target));
        co.size_trials = 6;
        co.image_initialization = cgal_image_init;
        co.log = log;
        const isotet::bench::CgalMeshResult r = isotet::bench::cgal_mesh_labels(volume, co);
        isotet::formats::write_tet_mesh(tmp, r.mesh, "vtk");
        return fmt("%.17g", r.domain_seconds) + " " + fmt("%.17g", r.refine_seconds) + " " + fmt("%.17g", r.perturb_seconds) +
               " " + fmt("%.17g", r.exude_seconds) + " " + fmt("%.17g", r.search_seconds) + " " + std::to_string(r.trials) +
               " " + fmt("%.17g", r.size) + " " + r.criteria;
      });
      if (row.ok) {
        char* end = nullptr;
        const char* p = row.note.c_str();
        const double domain = std::strtod(p, &end), refine = std::strtod(end, &end), perturb = std::strtod(end, &end),
                     exude = std::strtod(end, &end), search = std::strtod(end, &end);
        const long trials = std::strtol(end, &end, 10);
        const double size = std::strtod(end, &end);
        const std::string criteria = *end == ' ' ? std::string(end + 1) : std::string(end);
        row.seconds = domain + refine + perturb + exude;
        row.extra_json = ",\"domain_seconds\":" + json_number(domain) + ",\"refine_seconds\":" + json_number(refine) +
                         ",\"perturb_seconds\":" + json_number(perturb) + ",\"exude_seconds\":" + json_number(exude) +
                         ",\"size_search_seconds\":" + json_number(search) + ",\"size_trials\":" + std::to_string(trials) +
                         ",\"size\":" + json_number(size) + ",\"criteria\":\"" + criteria + "\"";
        row.note.clear();
        try {
          const isotet::TetMesh mesh = isotet::formats::read_tet_mesh(tmp);
          row.j = judge(mesh, voxels);
          log("CGAL mesh in " + bounds_text(mesh));
        } catch (const std::exception& e) {
          row.ok = false;
          row.note = e.what();
        }
        log("CGAL: size " + fmt("%.4g", size) + " (" + std::to_string(trials) + " trials, discarded ones " + fmt("%.1f", search) +
            " s); " + criteria);
      }
      std::remove(tmp.c_str());
      rows.push_back(row);
      if (json.is_open()) json << json_line(in.name, target, row) << std::flush;
    }
#endif
    std::fputs(markdown(in.title + ", target " + std::to_string(target) + " tets", rows, voxels).c_str(), stdout);
    std::fflush(stdout);
  }
#ifndef ISOTET_HAVE_CGAL
  std::puts("(No CGAL Mesh_3 rows: this build was configured without -DISOTET_WITH_CGAL_BENCH=ON or without libcgal-dev.)");
#endif
  return 0;
}
