#include "lib/report/quality.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "lib/numerics/bspline.h"
#include "lib/numerics/covariance_measures.h"
#include "lib/core/error.h"
#include "lib/numerics/tet_measures.h"

namespace isotet {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Neumaier's compensated sum: exact enough that the mean does not depend on block sizes, and
// a fixed order of operations keeps it bit-identical across thread counts.
struct CompensatedSum {
  double sum = 0, compensation = 0;
  void add(double x) {
    const double t = sum + x;
    if (std::abs(sum) >= std::abs(x))
      compensation += (sum - t) + x;
    else
      compensation += (x - t) + sum;
    sum = t;
  }
  double value() const { return sum + compensation; }
};

// One block's share of the tet statistics.
struct BlockStats {
  double min_dihedral = kInf, max_dihedral = -kInf;
  double max_ar = -kInf, max_re = -kInf;
  CompensatedSum sum_ar, sum_re;
  std::size_t inverted = 0;
  std::vector<std::size_t> histogram;
};

// Step 1: per-tet measures, reduced per block in parallel, blocks combined in order.
void measure_tets(const TetMesh& mesh, int bins, QualityReport& report) {
  const std::size_t n = mesh.tets.size();
  const std::size_t blocks = (n + kQualityBlock - 1) / kQualityBlock;
  std::vector<BlockStats> stats(blocks);
#pragma omp parallel for schedule(dynamic, 4)
  for (std::ptrdiff_t b = 0; b < std::ptrdiff_t(blocks); ++b) {
    BlockStats& s = stats[b];
    s.histogram.assign(bins, 0);
    const std::size_t end = std::min(n, (std::size_t(b) + 1) * kQualityBlock);
    for (std::size_t t = std::size_t(b) * kQualityBlock; t < end; ++t) {
      const auto& tet = mesh.tets[t];
      const TetShape m =
          tet_shape(mesh.vertices[tet[0]], mesh.vertices[tet[1]], mesh.vertices[tet[2]], mesh.vertices[tet[3]]);
      if (m.six_signed_volume <= 0) ++s.inverted;
      s.min_dihedral = std::min(s.min_dihedral, m.min_dihedral_deg);
      s.max_dihedral = std::max(s.max_dihedral, m.max_dihedral_deg);
      s.max_ar = std::max(s.max_ar, m.aspect_ratio);
      s.max_re = std::max(s.max_re, m.radius_edge);
      s.sum_ar.add(m.aspect_ratio);
      s.sum_re.add(m.radius_edge);
      ++s.histogram[dihedral_histogram_bin(m.min_dihedral_deg, bins)];
    }
  }
  report.MiDA = kInf;
  report.MaDA = report.MaAR = report.MaRE = -kInf;
  CompensatedSum sum_ar, sum_re;
  report.min_dihedral_histogram.assign(bins, 0);
  for (const BlockStats& s : stats) {
    report.MiDA = std::min(report.MiDA, s.min_dihedral);
    report.MaDA = std::max(report.MaDA, s.max_dihedral);
    report.MaAR = std::max(report.MaAR, s.max_ar);
    report.MaRE = std::max(report.MaRE, s.max_re);
    // Adding both parts keeps the per-block compensation.
    sum_ar.add(s.sum_ar.sum);
    sum_ar.add(s.sum_ar.compensation);
    sum_re.add(s.sum_re.sum);
    sum_re.add(s.sum_re.compensation);
    report.n_inverted += s.inverted;
    for (int k = 0; k < bins; ++k) report.min_dihedral_histogram[k] += s.histogram[k];
  }
  report.AvAR = sum_ar.value() / double(n);
  report.AvRE = sum_re.value() / double(n);
  // inf − inf in the compensation would give NaN: a degenerate tet makes the mean +inf.
  if (report.MaAR == kInf) report.AvAR = kInf;
  if (report.MaRE == kInf) report.AvRE = kInf;
}

// Max and compensated mean of values computed in parallel, combined in index order.
struct MaxMean {
  double max = 0, mean = 0;
};
MaxMean max_and_mean(const std::vector<double>& values) {
  MaxMean r;
  CompensatedSum sum;
  for (double v : values) {
    r.max = std::max(r.max, v);
    sum.add(v);
  }
  r.mean = values.empty() ? 0.0 : sum.value() / double(values.size());
  return r;
}

// Step 3: |Φ| of the SDM's cubic B-spline at every boundary vertex.
SdmFidelity sdm_fidelity(const TetMesh& mesh, const std::vector<int>& boundary_vertices, const Sdm& sdm) {
  sdm.validate("SDM");
  const BsplineVolume spline(sdm);
  std::vector<double> phi(boundary_vertices.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(phi.size()); ++i)
    phi[i] = std::abs(spline.value(mesh.vertices[boundary_vertices[i]]));
  const MaxMean m = max_and_mean(phi);
  SdmFidelity f;
  f.computed = true;
  f.samples = phi.size();
  f.max_abs_phi = m.max;
  f.mean_abs_phi = m.mean;
  const double voxel = sdm.grid.min_spacing();
  f.max_abs_phi_voxels = m.max / voxel;
  f.mean_abs_phi_voxels = m.mean / voxel;
  return f;
}

}  // namespace

int dihedral_histogram_bin(double angle_deg, int bins) {
  const double width = 180.0 / bins;
  const double x = std::floor((angle_deg + 1e-9) / width);
  if (!(x > 0)) return 0;  // also NaN
  return x >= bins ? bins - 1 : int(x);
}

QualityReport compute_quality(const TetMesh& mesh, const QualityOptions& options) {
  if (mesh.tets.empty()) throw InputError("the mesh has no tets to measure");
  if (options.histogram_bins < 1 || options.histogram_bins > 1800)
    throw InputError("histogram_bins must be in 1..1800, got " + std::to_string(options.histogram_bins));
  QualityReport result;
  result.n_vertices = mesh.vertices.size();
  result.n_tets = mesh.tets.size();
  result.histogram_bin_deg = 180.0 / options.histogram_bins;

  report(options.progress, "measures", 0.0);
  measure_tets(mesh, options.histogram_bins, result);
  report(options.progress, "measures", 1.0);

  report(options.progress, "boundary", 0.0);
  const auto faces = boundary_faces(mesh);
  result.boundary_triangles = faces.size();
  result.boundary = surface_topology(faces);
  result.volume = mesh_volume(mesh);
  report(options.progress, "boundary", 1.0);

  if (options.sdm) {
    report(options.progress, "fidelity", 0.0);
    result.fidelity = sdm_fidelity(mesh, boundary_vertices(faces), *options.sdm);
    report(options.progress, "fidelity", 1.0);
  }
  if (options.reference) {
    report(options.progress, "hausdorff", 0.0);
    TriMesh boundary;
    boundary.vertices = mesh.vertices;
    boundary.triangles = faces;
    result.distance = surface_fidelity(boundary, result.volume, *options.reference, options.reference_options);
    report(options.progress, "hausdorff", 1.0);
  }
  return result;
}

void annotate_quality(TetMesh& mesh) {
  const std::size_t n = mesh.tets.size();
  std::vector<double> min_dihedral(n), aspect_ratio(n), radius_edge(n), eig(n), log(n);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t t = 0; t < std::ptrdiff_t(n); ++t) {
    const auto& tet = mesh.tets[t];
    const TetShape m =
        tet_shape(mesh.vertices[tet[0]], mesh.vertices[tet[1]], mesh.vertices[tet[2]], mesh.vertices[tet[3]]);
    min_dihedral[t] = m.min_dihedral_deg;
    aspect_ratio[t] = m.aspect_ratio;
    radius_edge[t] = m.radius_edge;
    TetCorners corners;
    for (int c = 0; c < 4; ++c) corners.col(c) = mesh.vertices[tet[c]];
    eig[t] = r_eig(corners);
    log[t] = r_log(corners);
  }
  auto set_field = [&](const std::string& name, std::vector<double>&& values) {
    for (NamedField& field : mesh.cell_data)
      if (field.name == name) {
        field.values = std::move(values);
        return;
      }
    mesh.cell_data.push_back({name, std::move(values)});
  };
  set_field("min_dihedral", std::move(min_dihedral));
  set_field("aspect_ratio", std::move(aspect_ratio));
  set_field("radius_edge", std::move(radius_edge));
  set_field("r_eig", std::move(eig));
  set_field("r_log", std::move(log));
}

namespace {

std::string printf_number(const char* format, double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  if (std::isnan(x)) return "nan";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, x);
  return buffer;
}
std::string fixed4(double x) { return printf_number("%.4f", x); }
std::string general6(double x) { return printf_number("%.6g", x); }
std::string json_number(double x) { return std::isfinite(x) ? printf_number("%.17g", x) : "null"; }

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (unsigned char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += char(c);
    } else if (c < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
      out += buffer;
    } else {
      out += char(c);
    }
  }
  return out + "\"";
}

std::string bin_label(const QualityReport& q, int k) {
  const int bins = int(q.min_dihedral_histogram.size());
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "min dihedral [%g,%g%c", k * q.histogram_bin_deg, (k + 1) * q.histogram_bin_deg,
                k + 1 == bins ? ']' : ')');
  return buffer;
}

}  // namespace

std::string format_quality_table(const std::vector<std::string>& names, const std::vector<QualityReport>& reports) {
  using Row = std::pair<std::string, std::vector<std::string>>;
  std::vector<Row> rows;
  auto add = [&](const std::string& label, auto&& cell) {
    Row row{label, {}};
    for (const QualityReport& q : reports) row.second.push_back(cell(q));
    rows.push_back(std::move(row));
  };
  auto count = [](std::size_t n) { return std::to_string(n); };
  add("file", [&](const QualityReport& q) { return names[&q - reports.data()]; });
  add("vertices", [&](const QualityReport& q) { return count(q.n_vertices); });
  add("tets", [&](const QualityReport& q) { return count(q.n_tets); });
  add("inverted tets", [&](const QualityReport& q) { return count(q.n_inverted); });
  add("MiDA (deg)", [](const QualityReport& q) { return fixed4(q.MiDA); });
  add("MaDA (deg)", [](const QualityReport& q) { return fixed4(q.MaDA); });
  add("MaAR", [](const QualityReport& q) { return fixed4(q.MaAR); });
  add("AvAR", [](const QualityReport& q) { return fixed4(q.AvAR); });
  add("MaRE", [](const QualityReport& q) { return fixed4(q.MaRE); });
  add("AvRE", [](const QualityReport& q) { return fixed4(q.AvRE); });
  add("boundary triangles", [&](const QualityReport& q) { return count(q.boundary_triangles); });
  add("closed 2-manifold",
      [](const QualityReport& q) { return std::string(q.boundary.closed_manifold() ? "yes" : "no"); });
  add("Euler characteristic", [](const QualityReport& q) { return std::to_string(q.boundary.euler_characteristic); });
  add("components", [](const QualityReport& q) { return std::to_string(q.boundary.components); });
  add("volume", [](const QualityReport& q) { return general6(q.volume); });
  const bool any_fidelity = std::any_of(reports.begin(), reports.end(), [](auto& q) { return q.fidelity.computed; });
  const bool any_distance = std::any_of(reports.begin(), reports.end(), [](auto& q) { return q.distance.computed; });
  auto optional = [](bool present, double x) { return present ? general6(x) : std::string("-"); };
  if (any_fidelity) {
    add("|phi| max", [&](const QualityReport& q) { return optional(q.fidelity.computed, q.fidelity.max_abs_phi); });
    add("|phi| mean", [&](const QualityReport& q) { return optional(q.fidelity.computed, q.fidelity.mean_abs_phi); });
    add("|phi| max (voxels)",
        [&](const QualityReport& q) { return optional(q.fidelity.computed, q.fidelity.max_abs_phi_voxels); });
    add("|phi| mean (voxels)",
        [&](const QualityReport& q) { return optional(q.fidelity.computed, q.fidelity.mean_abs_phi_voxels); });
  }
  if (any_distance) {
    auto d = [&](auto field) {
      return [&, field](const QualityReport& q) { return optional(q.distance.computed, field(q.distance)); };
    };
    using F = const SurfaceFidelity&;
    add("Hausdorff", d([](F f) { return f.hausdorff; }));
    add("  mesh -> ref max", d([](F f) { return f.mesh_to_reference.max; }));
    add("  mesh -> ref p99.9", d([](F f) { return f.mesh_to_reference.p999; }));
    add("  mesh -> ref mean", d([](F f) { return f.mesh_to_reference.mean; }));
    add("  ref -> mesh max", d([](F f) { return f.reference_to_mesh.max; }));
    add("  ref -> mesh p99.9", d([](F f) { return f.reference_to_mesh.p999; }));
    add("  ref -> mesh mean", d([](F f) { return f.reference_to_mesh.mean; }));
    add("mean distance", d([](F f) { return 0.5 * (f.mesh_to_reference.mean + f.reference_to_mesh.mean); }));
    add("reference diagonal", d([](F f) { return f.diagonal; }));
    add("  mesh -> ref max / diag", d([](F f) { return f.rel(f.mesh_to_reference.max); }));
    add("  mesh -> ref p99.9 / diag", d([](F f) { return f.rel(f.mesh_to_reference.p999); }));
    add("  mesh -> ref mean / diag", d([](F f) { return f.rel(f.mesh_to_reference.mean); }));
    add("  ref -> mesh max / diag", d([](F f) { return f.rel(f.reference_to_mesh.max); }));
    add("  ref -> mesh p99.9 / diag", d([](F f) { return f.rel(f.reference_to_mesh.p999); }));
    add("  ref -> mesh mean / diag", d([](F f) { return f.rel(f.reference_to_mesh.mean); }));
    add("reference volume", d([](F f) { return f.reference_volume; }));
    add("volume error (relative)", d([](F f) { return f.volume_error; }));
    auto text = [&](auto field) {
      return [&, field](const QualityReport& q) { return q.distance.computed ? field(q.distance) : std::string("-"); };
    };
    add("reference components", text([](F f) { return std::to_string(f.reference_components); }));
    add("reference Euler characteristic", text([](F f) { return std::to_string(f.reference_euler); }));
    add("topology kept", text([](F f) { return std::string(f.topology_kept ? "yes" : "NO (a gap or thin part not resolved)"); }));
    // Where each direction's largest distance is (a bridged gap, a part cut off or thinned).
    auto point = [](const Eigen::Vector3d& p) {
      char b[96];
      std::snprintf(b, sizeof b, "(%.6g, %.6g, %.6g)", p.x(), p.y(), p.z());
      return std::string(b);
    };
    add("  mesh -> ref max at", text([point](F f) { return point(f.mesh_to_reference.max_at); }));
    add("  ref -> mesh max at", text([point](F f) { return point(f.reference_to_mesh.max_at); }));
    if (std::any_of(reports.begin(), reports.end(), [](auto& q) { return q.distance.voxel_size > 0; }))
      add("reference voxel", d([](F f) { return f.voxel_size; }));
  }
  if (!reports.empty())
    for (int k = 0; k < int(reports[0].min_dihedral_histogram.size()); ++k)
      add(bin_label(reports[0], k), [&](const QualityReport& q) { return count(q.min_dihedral_histogram[k]); });

  std::size_t label_width = 0;
  std::vector<std::size_t> widths(reports.size(), 0);
  for (const Row& row : rows) {
    label_width = std::max(label_width, row.first.size());
    for (std::size_t c = 0; c < widths.size(); ++c) widths[c] = std::max(widths[c], row.second[c].size());
  }
  std::string out;
  for (const Row& row : rows) {
    out += row.first + std::string(label_width - row.first.size(), ' ');
    for (std::size_t c = 0; c < widths.size(); ++c)
      out += "  " + std::string(widths[c] - row.second[c].size(), ' ') + row.second[c];
    out += '\n';
  }
  return out;
}

std::string format_quality_json(const std::string& name, const QualityReport& q) {
  std::string s = "{";
  auto key = [&](const char* k) { s += std::string(s.size() > 1 ? "," : "") + json_string(k) + ":"; };
  auto number = [&](const char* k, double x) {
    key(k);
    s += json_number(x);
  };
  auto integer = [&](const char* k, long long x) {
    key(k);
    s += std::to_string(x);
  };
  key("file");
  s += json_string(name);
  integer("n_vertices", (long long)q.n_vertices);
  integer("n_tets", (long long)q.n_tets);
  integer("n_inverted", (long long)q.n_inverted);
  number("MiDA", q.MiDA);
  number("MaDA", q.MaDA);
  number("MaAR", q.MaAR);
  number("AvAR", q.AvAR);
  number("MaRE", q.MaRE);
  number("AvRE", q.AvRE);
  integer("boundary_triangles", (long long)q.boundary_triangles);
  key("boundary_closed_manifold");
  s += q.boundary.closed_manifold() ? "true" : "false";
  integer("euler", q.boundary.euler_characteristic);
  integer("components", q.boundary.components);
  integer("boundary_edges", (long long)q.boundary.boundary_edges);
  integer("nonmanifold_edges", (long long)q.boundary.nonmanifold_edges);
  integer("nonmanifold_vertices", (long long)q.boundary.nonmanifold_vertices);
  number("volume", q.volume);
  number("histogram_bin_deg", q.histogram_bin_deg);
  key("min_dihedral_histogram");
  s += "[";
  for (std::size_t k = 0; k < q.min_dihedral_histogram.size(); ++k)
    s += (k ? "," : "") + std::to_string(q.min_dihedral_histogram[k]);
  s += "]";
  if (q.fidelity.computed) {
    number("phi_max", q.fidelity.max_abs_phi);
    number("phi_mean", q.fidelity.mean_abs_phi);
    number("phi_max_voxels", q.fidelity.max_abs_phi_voxels);
    number("phi_mean_voxels", q.fidelity.mean_abs_phi_voxels);
  }
  if (q.distance.computed) {
    const SurfaceFidelity& f = q.distance;
    number("hausdorff", f.hausdorff);
    number("hausdorff_mesh_to_ref", f.mesh_to_reference.max);
    number("hausdorff_ref_to_mesh", f.reference_to_mesh.max);
    number("mean_distance", 0.5 * (f.mesh_to_reference.mean + f.reference_to_mesh.mean));
    number("mean_distance_mesh_to_ref", f.mesh_to_reference.mean);
    number("mean_distance_ref_to_mesh", f.reference_to_mesh.mean);
    number("p999_mesh_to_ref", f.mesh_to_reference.p999);
    number("p999_ref_to_mesh", f.reference_to_mesh.p999);
    number("reference_diagonal", f.diagonal);
    number("hausdorff_mesh_to_ref_rel", f.rel(f.mesh_to_reference.max));
    number("hausdorff_ref_to_mesh_rel", f.rel(f.reference_to_mesh.max));
    number("mean_distance_mesh_to_ref_rel", f.rel(f.mesh_to_reference.mean));
    number("mean_distance_ref_to_mesh_rel", f.rel(f.reference_to_mesh.mean));
    number("p999_mesh_to_ref_rel", f.rel(f.mesh_to_reference.p999));
    number("p999_ref_to_mesh_rel", f.rel(f.reference_to_mesh.p999));
    auto vec = [&](const char* name, const Eigen::Vector3d& p) {
      key(name);
      s += "[";
      for (int a = 0; a < 3; ++a) s += (a ? "," : "") + json_number(p[a]);
      s += "]";
    };
    vec("mesh_to_ref_max_at", f.mesh_to_reference.max_at);
    vec("ref_to_mesh_max_at", f.reference_to_mesh.max_at);
    number("reference_volume", f.reference_volume);
    number("volume_error", f.volume_error);
    integer("reference_components", f.reference_components);
    integer("reference_euler", f.reference_euler);
    key("topology_kept");
    s += f.topology_kept ? "true" : "false";
    if (f.voxel_size > 0) number("reference_voxel", f.voxel_size);
  }
  return s + "}";
}

}  // namespace isotet
