// bench_scale: cost per tet of the whole tetmesh chain as the mesh grows (issue 19). For each
// shape (the torus R 1, r 0.4 from sdm_from_shape at voxel 0.02; the full dragon scan from its
// surface, SDM resolution 128 up to 100K tets, 256 up to 1M, 384 above, as in the table)
// and each target size, one child process runs lib/pipeline's tetmesh and reports per stage (SDM,
// candidate, compress, quality) the wall seconds per million tets and the peak resident memory
// during that stage in bytes per result tet (VmHWM, reset between stages through
// /proc/self/clear_refs), and the whole run's peak. Prints a Markdown table and writes an SVG
// line plot of seconds per million tets (total and compress) against tets.
// Usage: bench_scale [--shapes torus,dragon] [--sizes 50000,100000,500000,1000000,2000000]
//                    [--svg bench_scale.svg]
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_clock.h"
#include "bench/bench_data.h"
#include "lib/core/error.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "lib/sdm/sdm_from_shape.h"

namespace {

constexpr int kStages = 4;
const char* const kStageNames[kStages] = {"sdm", "candidate", "compress", "quality"};

// Peak resident set (VmHWM) in bytes, or -1.
double peak_rss_bytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) * 1024.0;
  return -1.0;
}

// Resets VmHWM to the current resident set (Linux ≥ 4.0); false if not possible.
bool reset_peak_rss() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  return bool(clear);
}

int stage_of(const std::string& stage) {
  if (stage.rfind("sdm", 0) == 0) return 0;
  if (stage.rfind("candidate", 0) == 0) return 1;
  if (stage.rfind("compress", 0) == 0) return 2;
  if (stage.rfind("quality", 0) == 0) return 3;
  return -1;
}

struct Row {
  std::string shape;
  std::size_t target = 0, tets = 0;
  double seconds[kStages] = {0, 0, 0, 0};
  double bytes[kStages] = {0, 0, 0, 0};  // peak during the stage, -1 = unknown
  double peak = 0;                        // whole run
  double mida = 0, mada = 0;
  std::string error;
};

// Runs in the child: one tetmesh, one result line "ok tets s0..s3 b0..b3 peak mida mada".
std::string run_one(const std::string& shape, std::size_t target) {
  isotet::TetmeshOptions o;
  o.target_tets = target;
  double stage_peak[kStages] = {-1, -1, -1, -1};
  int current = -1;
  auto close_stage = [&] {
    if (current >= 0) stage_peak[current] = std::max(stage_peak[current], peak_rss_bytes());
  };
  o.quality = true;
  o.progress = [&](const std::string& stage, double) {
    const int s = stage_of(stage);
    if (s < 0 || s == current) return;
    close_stage();
    reset_peak_rss();
    current = s;
  };
  current = 0;  // the SDM stage starts with the input (the surface read, or the shape's SDM)
  reset_peak_rss();
  isotet::TetmeshResult r;
  if (shape == "torus") {
    isotet::Shape torus;
    torus.kind = isotet::ShapeKind::Torus;
    torus.major = 1.0;
    torus.minor = 0.4;
    isotet::SdmFromShapeOptions so;
    so.voxel_size = 0.02;
    const auto start = isotet::bench::Clock::now();
    isotet::Sdm sdm = isotet::sdm_from_shape(torus, so);
    const double sdm_seconds = isotet::bench::since(start);
    r = isotet::tetmesh_from_sdm(std::move(sdm), o);
    r.sdm_seconds = sdm_seconds;
  } else if (shape == "dragon") {
    const isotet::TriMesh surface =
        isotet::bench::read_surface_inflated(std::string(ISOTET_SHARED_DATA_DIR) + "/dragon/dragon_vrip.ply.gz");
    o.resolution = target <= 100000 ? 128 : target <= 1000000 ? 256 : 384;
    r = isotet::tetmesh_from_surface(surface, o);
  } else {
    throw isotet::InputError("bench_scale: unknown shape '" + shape + "' (torus, dragon)");
  }
  close_stage();
  std::ostringstream line;
  line.precision(10);
  line << "ok " << r.mesh.tets.size() << ' ' << r.sdm_seconds << ' ' << r.candidate_seconds << ' '
       << r.compress_seconds << ' ' << r.quality_seconds;
  for (double b : stage_peak) line << ' ' << b;
  line << ' ' << peak_rss_bytes() << ' ' << r.compress.min_dihedral_deg << ' ' << r.compress.max_dihedral_deg;
  return line.str();
}

Row run_in_child(const std::string& shape, std::size_t target) {
  Row row;
  row.shape = shape;
  row.target = target;
  int fd[2];
  if (pipe(fd) != 0) {
    row.error = "pipe failed";
    return row;
  }
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    std::string line;
    try {
      line = run_one(shape, target);
    } catch (const std::exception& e) {
      line = std::string("error ") + e.what();
    }
    line += "\n";
    if (write(fd[1], line.data(), line.size()) < 0) _exit(2);
    close(fd[1]);
    _exit(0);
  }
  close(fd[1]);
  std::string text;
  char buffer[4096];
  ssize_t n;
  while ((n = read(fd[0], buffer, sizeof buffer)) > 0) text.append(buffer, std::size_t(n));
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  std::istringstream in(text);
  std::string tag;
  in >> tag;
  if (tag != "ok") {
    row.error = text.empty() ? "child failed" : text.substr(0, text.find('\n'));
    return row;
  }
  in >> row.tets;
  for (double& s : row.seconds) in >> s;
  for (double& b : row.bytes) in >> b;
  in >> row.peak >> row.mida >> row.mada;
  return row;
}

// Log-x line plot of seconds per million tets: total and compress, one pair of lines per shape.
std::string plot_svg(const std::vector<Row>& rows) {
  const int width = 720, height = 420, left = 70, right = 170, top = 40, bottom = 50;
  double xmin = 1e300, xmax = 0, ymax = 0;
  for (const Row& r : rows) {
    if (!r.error.empty() || r.tets == 0) continue;
    double total = 0;
    for (double s : r.seconds) total += s;
    xmin = std::min(xmin, double(r.tets));
    xmax = std::max(xmax, double(r.tets));
    ymax = std::max(ymax, total / (double(r.tets) / 1e6));
  }
  if (!(xmax > 0)) return "";
  if (xmax <= xmin) xmax = xmin * 2;
  ymax *= 1.1;
  auto px = [&](double t) { return left + (std::log(t) - std::log(xmin)) / (std::log(xmax) - std::log(xmin)) * (width - left - right); };
  auto py = [&](double s) { return height - bottom - s / ymax * (height - top - bottom); };
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << "<text x=\"" << left << "\" y=\"24\" font-size=\"15\">tetmesh: wall seconds per million tets (bench_scale)</text>\n"
      << "<line x1=\"" << left << "\" y1=\"" << height - bottom << "\" x2=\"" << width - right << "\" y2=\""
      << height - bottom << "\" stroke=\"black\"/>\n<line x1=\"" << left << "\" y1=\"" << top << "\" x2=\"" << left
      << "\" y2=\"" << height - bottom << "\" stroke=\"black\"/>\n"
      << "<text x=\"" << (left + width - right) / 2 << "\" y=\"" << height - 12
      << "\" font-size=\"13\" text-anchor=\"middle\">tets (log scale)</text>\n"
      << "<text x=\"16\" y=\"" << (top + height - bottom) / 2 << "\" font-size=\"13\" transform=\"rotate(-90 16 "
      << (top + height - bottom) / 2 << ")\" text-anchor=\"middle\">s / M tets</text>\n";
  for (int k = 0; k <= 4; ++k) {
    const double s = ymax * k / 4;
    svg << "<text x=\"" << left - 6 << "\" y=\"" << py(s) + 4 << "\" font-size=\"11\" text-anchor=\"end\">"
        << isotet::bench::fmt("%.3g", s) << "</text>\n";
  }
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  std::map<std::string, std::vector<const Row*>> by_shape;
  for (const Row& r : rows)
    if (r.error.empty() && r.tets > 0) by_shape[r.shape].push_back(&r);
  int c = 0, legend = 0;
  for (const auto& [shape, list] : by_shape) {
    for (int kind = 0; kind < 2; ++kind) {
      std::ostringstream points;
      for (const Row* r : list) {
        double s = kind == 0 ? r->seconds[0] + r->seconds[1] + r->seconds[2] + r->seconds[3] : r->seconds[2];
        s /= double(r->tets) / 1e6;
        points << px(double(r->tets)) << ',' << py(s) << ' ';
        svg << "<circle cx=\"" << px(double(r->tets)) << "\" cy=\"" << py(s) << "\" r=\"3\" fill=\"" << colours[c % 4] << "\"/>\n";
        if (kind == 0)
          svg << "<text x=\"" << px(double(r->tets)) << "\" y=\"" << height - bottom + 16
              << "\" font-size=\"10\" text-anchor=\"middle\">" << r->tets << "</text>\n";
      }
      svg << "<polyline fill=\"none\" stroke=\"" << colours[c % 4] << "\"" << (kind ? " stroke-dasharray=\"5,3\"" : "")
          << " points=\"" << points.str() << "\"/>\n";
      svg << "<text x=\"" << width - right + 10 << "\" y=\"" << top + 16 * legend++ << "\" font-size=\"12\" fill=\""
          << colours[c % 4] << "\">" << shape << (kind ? " compress" : " total") << "</text>\n";
    }
    ++c;
  }
  svg << "</svg>\n";
  return svg.str();
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> shapes{"torus", "dragon"};
  std::vector<std::size_t> sizes{50000, 100000, 500000, 1000000, 2000000};
  std::string svg_path = "bench_scale.svg";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--shapes" && i + 1 < argc) {
      shapes = split(argv[++i]);
    } else if (a == "--sizes" && i + 1 < argc) {
      sizes.clear();
      for (const std::string& s : split(argv[++i])) {
        char* end = nullptr;
        const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
        if (!end || *end || v == 0 || v > 100000000ULL) {
          std::fprintf(stderr, "bench_scale: --sizes: '%s' is not a tet count in 1..1e8\n", s.c_str());
          return 100;
        }
        sizes.push_back(std::size_t(v));
      }
    } else if (a == "--svg" && i + 1 < argc) {
      svg_path = argv[++i];
    } else {
      std::fprintf(stderr, "usage: bench_scale [--shapes torus,dragon] [--sizes 50000,100000,...] [--svg FILE]\n");
      return a == "--help" || a == "-h" ? 0 : 100;
    }
  }
  std::vector<Row> rows;
  std::printf("| shape | target | tets | s/Mtet sdm | candidate | compress | quality | total | B/tet sdm | candidate | "
              "compress | quality | peak B/tet | MiDA | MaDA |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (const std::string& shape : shapes)
    for (std::size_t target : sizes) {
      const Row r = run_in_child(shape, target);
      rows.push_back(r);
      if (!r.error.empty()) {
        std::printf("| %s | %zu | %s |\n", shape.c_str(), target, r.error.c_str());
        std::fflush(stdout);
        continue;
      }
      const double mt = double(r.tets) / 1e6;
      double total = 0;
      for (double s : r.seconds) total += s;
      std::printf("| %s | %zu | %zu |", shape.c_str(), target, r.tets);
      for (double s : r.seconds) std::printf(" %.2f |", s / mt);
      std::printf(" %.2f |", total / mt);
      for (double b : r.bytes) std::printf(b < 0 ? " ? |" : " %.0f |", b / double(r.tets));
      std::printf(" %.0f | %.2f | %.2f |\n", r.peak / double(r.tets), r.mida, r.mada);
      std::fflush(stdout);
    }
  const std::string svg = plot_svg(rows);
  if (!svg.empty()) {
    std::ofstream out(svg_path);
    out << svg;
    if (!out) {
      std::fprintf(stderr, "bench_scale: %s: cannot write the plot\n", svg_path.c_str());
      return 1;
    }
    std::fprintf(stderr, "bench_scale: plot written to %s\n", svg_path.c_str());
  }
  return 0;
}
