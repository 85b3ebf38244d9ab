// quality-report: the mesh metrics of METHOD.md for one or more tet meshes (lib/quality.h).
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "formats/atomic_output.h"
#include "formats/registry.h"
#include "lib/error.h"
#include "lib/quality.h"
#include "lib/svg_plot.h"
#include "tools/tool_main.h"

using namespace isotet;

ISOTET_TOOL_MAIN(quality_report) {
  tools::Tool tool("quality-report",
                   "Mesh quality of tetrahedral meshes (VTK, Medit .mesh, TetGen .node/.ele; - = stdin), as defined in "
                   "METHOD.md: vertex/tet counts, inverted tets, MiDA/MaDA (min/max dihedral angle, degrees), "
                   "MaAR/AvAR (max/mean aspect ratio = longest edge / shortest altitude), MaRE/AvRE (max/mean "
                   "circumradius / shortest edge), a histogram of per-tet minimum dihedral angles, the boundary "
                   "(triangle count, closed 2-manifold, Euler characteristic, components) and the enclosed "
                   "volume.\nInverted tets (signed volume <= 0) are counted, and measured from |volume| like the "
                   "others; a zero-volume tet has AR = RE = inf (null in JSON) and dihedral angles 0 and 180.\n"
                   "One mesh prints a labelled list, several a side-by-side table (one column per mesh).",
                   "quality-report ours.vtk tetgen.1.node --min-dihedral 10 --plot ours.svg --annotate ours_q.vtk");
  CLI::App& app = tool.app();
  std::vector<std::string> inputs;
  bool json = false;
  std::string sdm_path, ref_path, annotate_path, plot_path;
  double min_dihedral = -1, max_dihedral = 181;
  int bins = 18;
  app.add_option("meshes", inputs, "Tet meshes to report on (- = stdin, at most once)")
      ->required()
      ->check(tools::ExistingFileOrDash);
  app.add_flag("--json", json,
               "One JSON object per mesh per line (keys file, n_vertices, n_tets, n_inverted, MiDA, MaDA, MaAR, AvAR, "
               "MaRE, AvRE, boundary_closed_manifold, euler, components, volume, min_dihedral_histogram, ...)");
  app.add_option("--sdm", sdm_path,
                 "Signed distance map (NRRD/NIfTI): report |phi| at boundary vertices, world and "
                 "voxel units")
      ->check(CLI::ExistingFile);
  app.add_option("--ref-surface", ref_path,
                 "Reference surface (PLY/OBJ/OFF/STL/glTF/VTK): two-sided Hausdorff and mean distance to the boundary")
      ->check(CLI::ExistingFile);
  app.add_option("--annotate", annotate_path,
                 "Write the (single) mesh with CELL_DATA min_dihedral, aspect_ratio, radius_edge, r_eig, r_log");
  app.add_option("--plot", plot_path, "Write the (single) mesh's min-dihedral histogram as an SVG picture");
  app.add_option("--bins", bins, "Histogram bins over 0..180 degrees (18 = 10-degree bins)")
      ->check(CLI::Range(1, 1800));
  app.add_option("--min-dihedral", min_dihedral, "Gate: exit 2 if MiDA < DEG (1e-9 degree slack for rounding)")
      ->type_name("DEG");
  app.add_option("--max-dihedral", max_dihedral, "Gate: exit 2 if MaDA > DEG (1e-9 degree slack)")->type_name("DEG");

  return tool.run(argc, argv, [&]() -> int {
    if (std::count(inputs.begin(), inputs.end(), "-") > 1) throw InputError("stdin (-) can be read only once");
    if ((!annotate_path.empty() || !plot_path.empty()) && inputs.size() != 1)
      throw InputError("--annotate and --plot take exactly one mesh");
    if (annotate_path == "-" || plot_path == "-")
      throw InputError("--annotate and --plot need a file (stdout carries the report)");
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
    int verdict = tools::kExitOk;
    for (const std::string& path : inputs) {
      const std::string name = path == "-" ? "<stdin>" : path;
      TetMesh mesh = formats::read_tet_mesh(path);
      if (mesh.tets.empty()) throw InputError(name + ": the mesh has no tets");
      reports.push_back(compute_quality(mesh, options));
      names.push_back(name);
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
    }
    if (!json) {
      const std::string table = format_quality_table(names, reports);
      formats::write_stdout(table.data(), table.size());
    }
    return verdict;
  });
}
