// quality-report: the mesh metrics of METHOD.md for one or more tet meshes (lib/report/quality.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "formats/atomic_output.h"
#include "formats/registry.h"
#include "lib/report/cutaway_view.h"
#include "lib/core/error.h"
#include "lib/report/quality.h"
#include "lib/report/region_quality.h"
#include "lib/report/svg_plot.h"
#include "tools/tool_main.h"

using namespace isotet;

namespace {

// --view: the cut-away picture, titled with the file name and its quality (lib/report/cutaway_view.h).
void write_view(const std::string& path, bool png, const std::string& name, const TetMesh& mesh,
                const QualityReport& q, CutawayViewOptions view, const ProgressFn& progress) {
  char plane[64], line[256];
  if (std::isnan(view.offset))
    std::snprintf(plane, sizeof plane, "through the centroid");
  else
    std::snprintf(plane, sizeof plane, "at %.2f of the box", view.offset);
  std::snprintf(line, sizeof line, "%zu tets, MiDA %.1f\xC2\xB0, MaDA %.1f\xC2\xB0; cut %s%c %s", q.n_tets, q.MiDA,
                q.MaDA, view.flip ? "-" : "", char('x' + view.axis), plane);
  view.title = name + "\n" + line;
  view.progress = progress;
  formats::AtomicOutput out(path);
  if (png) {
    const std::vector<std::uint8_t> bytes = encode_png(render_cutaway(mesh, view));
    out.stream().write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  } else {
    out.stream() << cutaway_svg(mesh, view);
  }
  out.commit();
}

}  // namespace

ISOTET_TOOL_MAIN(quality_report) {
  tools::Tool tool("quality-report",
                   "Mesh quality of tetrahedral meshes (VTK, Medit .mesh, Gmsh .msh, TetGen .node/.ele; - = stdin; "
                   ".vtu is write-only), as defined in "
                   "METHOD.md: vertex/tet counts, inverted tets, MiDA/MaDA (min/max dihedral angle, degrees), "
                   "MaAR/AvAR (max/mean aspect ratio = longest edge / shortest altitude), MaRE/AvRE (max/mean "
                   "circumradius / shortest edge), a histogram of per-tet minimum dihedral angles, the boundary "
                   "(triangle count, closed 2-manifold, Euler characteristic, components) and the enclosed "
                   "volume.\nInverted tets (signed volume <= 0) are counted, and measured from |volume| like the "
                   "others; a zero-volume tet has AR = RE = inf (null in JSON) and dihedral angles 0 and 180.\n"
                   "One mesh prints a labelled list, several a side-by-side table (one column per mesh).",
                   "quality-report samples/meshes/cube6.vtk samples/tetgen/cube.1.node --min-dihedral 10");
  CLI::App& app = tool.app();
  std::vector<std::string> inputs;
  bool json = false;
  std::string sdm_path, ref_path, annotate_path, plot_path;
  double min_dihedral = -1, max_dihedral = 181;
  int bins = 18;
  app.add_option("meshes", inputs, "Tet meshes to report on (- = stdin, at most once)")
      ->required()
      ->check(tools::ExistingFileOrDash);
  auto* json_opt = app.add_flag("--json", json,
               "One JSON object per mesh per line (keys file, n_vertices, n_tets, n_inverted, MiDA, MaDA, MaAR, AvAR, "
               "MaRE, AvRE, boundary_closed_manifold, euler, components, volume, min_dihedral_histogram, ...)");
  bool by_region = false;
  app.add_flag("--by-region", by_region,
               "After the table, one per mesh by tet label: tets, MiDA, MaDA, volume, closed-manifold region boundary, Euler "
               "(a multi-label mesh: tetmesh --labels)")
      ->excludes(json_opt);
  app.add_option("--sdm", sdm_path,
                 "Signed distance map (NRRD/NIfTI): report |phi| at boundary vertices, world and "
                 "voxel units")
      ->check(tools::ExistingInputFile);
  app.add_option("--ref-surface", ref_path,
                 "Reference surface (PLY/OBJ/OFF/STL/glTF/VTK, also .gz): distances between the boundary and it, 9 samples per face both ways (max, p99.9, mean; world and / bbox diagonal), Hausdorff, volume error")
      ->check(tools::ExistingInputFile);
  app.add_option("--annotate", annotate_path,
                 "Write the (single) mesh with CELL_DATA min_dihedral, aspect_ratio, radius_edge, r_eig, r_log (" +
                     tools::tet_formats_text() + ")")
      ->check(tools::WritableOutput);
  app.add_option("--plot", plot_path, "Write the (single) mesh's min-dihedral histogram as an SVG picture")
      ->check(tools::WritableOutput);
  std::string view_path, view_plane = "x", view_size = "1200x900", view_up;
  app.add_option("--view", view_path,
                 "Write a cut-away picture of the (single) mesh, .png or .svg: the tets behind a plane, faces "
                 "coloured by their tet's min dihedral angle (red <= 10 deg .. blue >= 60 deg), the outer "
                 "surface faded")
      ->type_name("FILE")
      ->check(tools::WritableOutput);
  app.add_option("--view-plane", view_plane,
                 "Clipping plane normal x|y|z (default x), '-' in front flips it, ':F' puts it at fraction F of the "
                 "bounding box (default: through the centroid); the tets on the normal's side are removed")
      ->type_name("[-]AXIS[:F]");
  app.add_option("--view-size", view_size, "Picture size in pixels (default 1200x900)")->type_name("WxH");
  app.add_option("--view-up", view_up, "Axis pointing up in the picture (default y; z when the plane is y)")
      ->check(CLI::IsMember({"x", "y", "z"}));
  std::string view_by = "quality";
  app.add_option("--view-by", view_by,
                 "Colour of the cut-away's faces: quality (min dihedral angle, the default) or region (the tet's "
                 "label, a multi-label mesh from tetmesh --labels; a legend of the labels)")
      ->check(CLI::IsMember({"quality", "region"}));
  app.add_option("--bins", bins, "Histogram bins over 0..180 degrees (18 = 10-degree bins)")
      ->check(tools::integer_in(1, 1800));
  app.add_option("--min-dihedral", min_dihedral, "Gate: exit 2 if MiDA < DEG (1e-9 degree slack for rounding)")
      ->type_name("DEG");
  app.add_option("--max-dihedral", max_dihedral, "Gate: exit 2 if MaDA > DEG (1e-9 degree slack)")->type_name("DEG");

  return tool.run(argc, argv, [&]() -> int {
    if (std::count(inputs.begin(), inputs.end(), "-") > 1) throw InputError("stdin (-) can be read only once");
    for (const auto& [option, path] : {std::pair<const char*, const std::string&>{"--annotate", annotate_path},
                                       std::pair<const char*, const std::string&>{"--plot", plot_path}}) {
      if (path.empty()) continue;
      if (inputs.size() != 1)
        throw InputError(std::string(option) + " takes exactly one mesh (" + std::to_string(inputs.size()) + " given)");
      if (path == "-") throw InputError(std::string(option) + " needs a file (stdout carries the report)");
    }
    CutawayViewOptions view;
    const std::string view_ext = view_path.size() >= 4 ? view_path.substr(view_path.size() - 4) : "";
    if (!view_path.empty()) {
      if (inputs.size() != 1) throw InputError("--view takes exactly one mesh");
      if (view_ext != ".png" && view_ext != ".svg")
        throw InputError(view_path + ": --view writes a .png or .svg picture (by the file's extension)");
      parse_view_plane(view_plane, view);
      parse_view_size(view_size, view);
      if (!view_up.empty()) view.up_axis = view_up[0] - 'x';
      view.by_region = view_by == "region";
    }
    Volume sdm;
    TriMesh reference;
    QualityOptions options;
    options.histogram_bins = bins;
    options.progress = tool.progress();
    if (!sdm_path.empty()) {
      sdm = formats::read_volume(sdm_path);
      options.sdm = &sdm;
    }
    if (!ref_path.empty()) {
      reference = formats::read_surface(ref_path);
      options.reference = &reference;
    }
    std::vector<std::string> names;
    std::vector<QualityReport> reports;
    std::string region_tables;
    int verdict = tools::kExitOk;
    for (const std::string& path : inputs) {
      const std::string name = path == "-" ? "<stdin>" : path;
      TetMesh mesh = formats::read_tet_mesh(path);
      if (mesh.tets.empty()) throw InputError(name + ": the mesh has no tets");
      reports.push_back(compute_quality(mesh, options));
      names.push_back(name);
      if (by_region) region_tables += "\n" + format_region_quality_table(name, region_quality(mesh));
      const QualityReport& q = reports.back();
      if (json) {
        const std::string line = format_quality_json(name, q) + "\n";
        formats::write_stdout(line.data(), line.size());
      }
      auto gate = [&](bool failed, const char* what, double value, const char* op, double limit) {
        if (!failed) return;
        std::fprintf(stderr, "quality-report: %s: gate failed: %s %.4f %s %.4f\n", name.c_str(), what, value, op,
                     limit);
        verdict = tools::kExitGateFailed;
      };
      // 1e-9 degree slack: a BCC mesh (MiDA 59.999999999999993 by rounding) passes --min-dihedral 60.
      gate(!(q.MiDA >= min_dihedral - 1e-9), "MiDA", q.MiDA, "<", min_dihedral);
      gate(!(q.MaDA <= max_dihedral + 1e-9), "MaDA", q.MaDA, ">", max_dihedral);
      if (!annotate_path.empty()) {
        annotate_quality(mesh);
        formats::write_tet_mesh(annotate_path, mesh);
      }
      if (!plot_path.empty()) {
        HistogramSvgOptions plot;
        plot.title = "Minimum dihedral angle per tet: " + name;
        plot.x_label = "minimum dihedral angle (degrees)";
        plot.bin_width = q.histogram_bin_deg;
        formats::AtomicOutput out(plot_path);
        out.stream() << histogram_svg(q.min_dihedral_histogram, plot);
        out.commit();
      }
      if (!view_path.empty()) write_view(view_path, view_ext == ".png", name, mesh, q, view, tool.progress());
    }
    if (!json) {
      const std::string table = format_quality_table(names, reports) + region_tables;
      formats::write_stdout(table.data(), table.size());
    }
    return verdict;
  });
}
