// bench_fidelity (issue 20): how far the mesh boundary is from the input surface, against the tet
// count, for isotet and CGAL Mesh_3 at the same count, judged by the same code.
// Per case and size: `tetmesh` (lib/pipeline, the library's defaults, or `--error-sizing`: the
// error-bounded layer) at the target count, then the two-sided sampled distance between its
// boundary and the input surface itself (lib/report/fidelity.h: 9 samples per face both ways;
// mesh→input and input→mesh max, p99.9, mean, relative to the input's bounding-box diagonal),
// tets, MiDA, MaDA, time. Built with the CGAL peer (-DISOTET_WITH_CGAL_BENCH=ON), each isotet row
// is followed by CGAL Mesh_3 (Polyhedral_mesh_domain_3 over the zero level of isotet's own SDM —
// the raw scan is not a closed manifold, bench/cgal_mesh3.h — facet_angle 25, facet_size =
// cell_size = s searched to isotet's count, facet_distance s/10, radius-edge 3, perturb + exude),
// judged against the same input. Figures, not a test: nothing is asserted.
//   bench_fidelity [case ...] [--sizes N,N,...] [--error-sizing] [--no-cgal] [--json FILE] [--svg FILE]
//   cases: dragon (the full scan, SDM resolution 256), screwdriver (default sizes 50000,480000 and
//   100000); --svg plots tets against mesh→input p99.9 (log-log), one line per case and mesher.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_clock.h"
#include "bench/bench_data.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "lib/report/fidelity.h"
#include "lib/report/quality.h"
#ifdef ISOTET_HAVE_CGAL
#include "bench/cgal_mesh3.h"
#endif

namespace {

using isotet::bench::Clock;

struct Case {
  std::string name, path;
  int resolution;                  // SDM cells along the longest side (tetmesh --resolution); 0 = default
  std::vector<std::size_t> sizes;  // default target counts
};

struct Row {
  std::string case_name, mesher;
  std::size_t target = 0, tets = 0;
  double mida = 0, mada = 0, seconds = 0;
  isotet::SurfaceFidelity d;
};

void print_header() {
  std::printf("%-12s %-7s %8s %8s %6s %7s %10s %10s %10s %10s %10s %8s\n", "case", "mesher", "target", "tets", "MiDA",
              "MaDA", "m->i max", "m->i p999", "m->i mean", "i->m p999", "i->m mean", "seconds");
  std::printf("%-12s %-7s %8s %8s %6s %7s %10s %10s %10s %10s %10s %8s\n", "", "", "", "", "deg", "deg", "/diag", "/diag",
              "/diag", "/diag", "/diag", "");
}

void print_row(const Row& r) {
  const auto& d = r.d;
  std::printf("%-12s %-7s %8zu %8zu %6.2f %7.2f %10.3e %10.3e %10.3e %10.3e %10.3e %8.1f\n", r.case_name.c_str(),
              r.mesher.c_str(), r.target, r.tets, r.mida, r.mada, d.rel(d.mesh_to_reference.max),
              d.rel(d.mesh_to_reference.p999), d.rel(d.mesh_to_reference.mean), d.rel(d.reference_to_mesh.p999),
              d.rel(d.reference_to_mesh.mean), r.seconds);
  std::fflush(stdout);
}

std::string json_line(const Row& r) {
  const auto& d = r.d;
  std::ostringstream s;
  s.precision(6);
  s << "{\"bench\":\"fidelity\",\"case\":\"" << r.case_name << "\",\"mesher\":\"" << r.mesher << "\",\"target_tets\":"
    << r.target << ",\"tets\":" << r.tets << ",\"MiDA\":" << r.mida << ",\"MaDA\":" << r.mada << ",\"seconds\":" << r.seconds
    << ",\"diagonal\":" << d.diagonal << ",\"mesh_to_input\":{\"max\":" << d.mesh_to_reference.max
    << ",\"p999\":" << d.mesh_to_reference.p999 << ",\"mean\":" << d.mesh_to_reference.mean
    << "},\"input_to_mesh\":{\"max\":" << d.reference_to_mesh.max << ",\"p999\":" << d.reference_to_mesh.p999
    << ",\"mean\":" << d.reference_to_mesh.mean << "},\"volume_error\":" << d.volume_error << "}";
  return s.str();
}

// Tets (x) against mesh→input p99.9 / diagonal (y), both log scale; one polyline per case and mesher.
std::string plot_svg(const std::vector<Row>& rows) {
  const double width = 760, height = 460, left = 80, right = 170, top = 30, bottom = 50;
  double x0 = INFINITY, x1 = 0, y0 = INFINITY, y1 = 0;
  for (const Row& r : rows) {
    const double y = r.d.rel(r.d.mesh_to_reference.p999);
    if (!(y > 0) || r.tets == 0) continue;
    x0 = std::min(x0, double(r.tets)), x1 = std::max(x1, double(r.tets));
    y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  if (!(x1 > 0)) return "";
  const double lx0 = std::floor(std::log10(x0)), lx1 = std::ceil(std::log10(x1) + 1e-9);
  const double ly0 = std::floor(std::log10(y0)), ly1 = std::ceil(std::log10(y1) + 1e-9);
  auto px = [&](double x) { return left + (std::log10(x) - lx0) / std::max(lx1 - lx0, 1.0) * (width - left - right); };
  auto py = [&](double y) { return top + (ly1 - std::log10(y)) / std::max(ly1 - ly0, 1.0) * (height - top - bottom); };
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << "<text x=\"" << left << "\" y=\"18\" font-size=\"13\">mesh to input p99.9 / bbox diagonal against tets (bench_fidelity)</text>\n";
  for (double e = lx0; e <= lx1; ++e)
    svg << "<line x1=\"" << px(std::pow(10, e)) << "\" y1=\"" << top << "\" x2=\"" << px(std::pow(10, e)) << "\" y2=\""
        << height - bottom << "\" stroke=\"#ddd\"/>\n<text x=\"" << px(std::pow(10, e)) << "\" y=\"" << height - bottom + 16
        << "\" font-size=\"11\" text-anchor=\"middle\">1e" << int(e) << "</text>\n";
  for (double e = ly0; e <= ly1; ++e)
    svg << "<line x1=\"" << left << "\" y1=\"" << py(std::pow(10, e)) << "\" x2=\"" << width - right << "\" y2=\""
        << py(std::pow(10, e)) << "\" stroke=\"#ddd\"/>\n<text x=\"" << left - 6 << "\" y=\"" << py(std::pow(10, e)) + 4
        << "\" font-size=\"11\" text-anchor=\"end\">1e" << int(e) << "</text>\n";
  svg << "<text x=\"" << (left + width - right) / 2 << "\" y=\"" << height - 12 << "\" font-size=\"12\" text-anchor=\"middle\">tets</text>\n";
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e"};
  std::vector<std::string> series;
  for (const Row& r : rows)
    if (std::find(series.begin(), series.end(), r.case_name + " " + r.mesher) == series.end())
      series.push_back(r.case_name + " " + r.mesher);
  for (std::size_t k = 0; k < series.size(); ++k) {
    std::ostringstream points;
    for (const Row& r : rows) {
      const double y = r.d.rel(r.d.mesh_to_reference.p999);
      if (r.case_name + " " + r.mesher != series[k] || !(y > 0)) continue;
      points << px(double(r.tets)) << "," << py(y) << " ";
      svg << "<circle cx=\"" << px(double(r.tets)) << "\" cy=\"" << py(y) << "\" r=\"3\" fill=\"" << colours[k % 4] << "\"/>\n";
    }
    svg << "<polyline fill=\"none\" stroke=\"" << colours[k % 4] << "\" points=\"" << points.str() << "\"/>\n"
        << "<text x=\"" << width - right + 10 << "\" y=\"" << top + 16 * (k + 1) << "\" font-size=\"12\" fill=\""
        << colours[k % 4] << "\">" << series[k] << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

std::vector<std::size_t> parse_sizes(const std::string& list) {
  std::vector<std::size_t> out;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(std::strtoull(item.c_str(), nullptr, 10));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string shared = ISOTET_SHARED_DATA_DIR;
  const std::vector<Case> cases = {
      {"dragon", shared + "/dragon/dragon_vrip.ply.gz", 256, {50000, 480000}},
      {"screwdriver", shared + "/sharp/screwdriver.off", 0, {100000}},
  };
  std::vector<std::string> wanted;
  std::vector<std::size_t> sizes;
  bool error_sizing = false, cgal = true;
  std::string json_path, svg_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sizes" && i + 1 < argc) sizes = parse_sizes(argv[++i]);
    else if (a == "--error-sizing") error_sizing = true;
    else if (a == "--no-cgal") cgal = false;
    else if (a == "--json" && i + 1 < argc) json_path = argv[++i];
    else if (a == "--svg" && i + 1 < argc) svg_path = argv[++i];
    else wanted.push_back(a);
  }
#ifndef ISOTET_HAVE_CGAL
  (void)cgal;  // no CGAL rows in this build
#endif
  print_header();
  std::vector<Row> rows;
  for (const Case& c : cases) {
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), c.name) == wanted.end()) continue;
    isotet::TriMesh input;
    try {
      input = isotet::bench::read_surface_inflated(c.path);
    } catch (const std::exception& e) {
      std::printf("%-12s skipped: %s\n", c.name.c_str(), e.what());
      continue;
    }
    for (std::size_t target : sizes.empty() ? c.sizes : sizes) {
      Row ours;
      ours.case_name = c.name;
      ours.mesher = error_sizing ? "isotet-e" : "isotet";
      ours.target = target;
      isotet::TetmeshResult r;
      try {
        isotet::TetmeshOptions o;
        o.target_tets = target;
        o.error_sizing = error_sizing;
        if (c.resolution > 0) o.resolution = c.resolution;
        o.name = c.path;
        const auto start = Clock::now();
        r = isotet::tetmesh_from_surface(input, o);  // its quality report measures the distance to `input`
        ours.seconds = isotet::bench::since(start);
      } catch (const std::exception& e) {
        std::printf("%-12s %-7s %8zu skipped: %s\n", c.name.c_str(), ours.mesher.c_str(), target, e.what());
        continue;
      }
      ours.tets = r.mesh.tets.size();
      ours.mida = r.quality.MiDA;
      ours.mada = r.quality.MaDA;
      ours.d = r.quality.distance;
      print_row(ours);
      rows.push_back(ours);
#ifdef ISOTET_HAVE_CGAL
      if (!cgal) continue;
      Row peer;
      peer.case_name = c.name;
      peer.mesher = "cgal";
      peer.target = ours.tets;
      try {
        isotet::bench::CgalMeshOptions co;
        co.target_tets = ours.tets;
        co.name = c.path;
        const isotet::bench::CgalMeshResult m = isotet::bench::cgal_mesh_surface(isotet::sdm_zero_level(r.sdm), co);
        isotet::QualityOptions q;
        q.reference = &input;
        const isotet::QualityReport report = isotet::compute_quality(m.mesh, q);
        peer.tets = m.mesh.tets.size();
        peer.mida = report.MiDA;
        peer.mada = report.MaDA;
        peer.d = report.distance;
        peer.seconds = m.seconds + m.search_seconds;
        print_row(peer);
        rows.push_back(peer);
      } catch (const std::exception& e) {
        std::printf("%-12s %-7s %8zu skipped: %s\n", c.name.c_str(), "cgal", ours.tets, e.what());
      }
#endif
    }
  }
  if (!json_path.empty()) {
    std::ofstream out(json_path, std::ios::app);
    for (const Row& r : rows) out << json_line(r) << "\n";
  }
  if (!svg_path.empty()) std::ofstream(svg_path) << plot_svg(rows);
  return 0;
}
