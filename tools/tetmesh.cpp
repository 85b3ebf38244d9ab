// tetmesh: one command from a surface mesh, a mask/label volume or an SDM to a quality tet mesh
// (lib/pipeline/tetmesh_pipeline.h: sdm → candidate-bcc → compress, then the quality report).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "formats/input_file.h"
#include "formats/registry.h"
#include "lib/core/error.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "tools/feature_file.h"
#include "tools/tool_main.h"

namespace {

bool is_surface_path(const std::string& path) {
  const std::string ext = isotet::formats::file_extension(path);
  for (const std::string& f : isotet::formats::surface_formats())
    if (ext == f && ext != "vtk") return true;
  return false;
}

}  // namespace

ISOTET_TOOL_MAIN(tetmesh) {
  isotet::tools::Tool tool(
      "tetmesh",
      "Mesh a surface (PLY, OBJ, OFF, STL, glTF/GLB), a mask or label volume (NIfTI/NRRD of an\n"
      "integer type, or any volume with --label/--threshold) or a signed distance map (NRRD/NIfTI\n"
      "float, negative inside) into a quality tet mesh in one process: SDM, graded BCC candidate,\n"
      "compression onto the surface. Progress per stage and the quality table go to stderr; the\n"
      "mesh goes to -o (.vtk, .mesh, .msh, .vtu, .node) or to stdout as binary VTK.",
      "tetmesh samples/dragon/dragon_vrip_res4.ply --tets 50000 -o dragon.msh --surface dragon.glb");
  std::string input, output = "-", format, surface_out, measure = "eig";
  isotet::TetmeshOptions options;
  double label = 0, threshold = 0;
  std::size_t tets = 0;
  auto& app = tool.app();
  app.add_option("input", input, "Surface, mask/label volume or SDM file")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--output", output, "Output tet mesh (.vtk, .mesh, .msh, .vtu, .node), - for stdout");
  app.add_option("--format", format, "Output format: vtk, vtk-ascii, mesh, msh, msh-ascii, vtu, tetgen (default: from -o)");
  auto* tets_opt = app.add_option("--tets", tets, "Target size: about this many tets (0: the candidate's default spacing)")
      ->capture_default_str();
  auto* spacing = app.add_option("--spacing", options.spacing, "Coarse lattice spacing h, world units (instead of --tets)")
                      ->check(CLI::PositiveNumber);
  const CLI::Validator finite_positive(
      [](std::string& text) {
        const double x = std::strtod(text.c_str(), nullptr);
        return std::isfinite(x) && x > 0 ? std::string() : "must be a finite number > 0, got " + text;
      },
      "> 0");
  auto* max_error = app.add_option("--max-error", options.max_error,
                                   "Error-bounded boundary layer: chord error (sagitta kappa*h^2/8) <= E world units and\n"
                                   "h <= thickness/2, the level chosen per region (instead of --tets/--spacing)")
                        ->check(finite_positive)
                        ->excludes(spacing)
                        ->excludes(tets_opt)
                        ->type_name("E");
  app.add_option("--max-error-voxels", options.max_error_voxels, "--max-error in SDM voxels")
      ->check(finite_positive)
      ->excludes(spacing)
      ->excludes(tets_opt)
      ->excludes(max_error)
      ->type_name("V");
  app.add_flag("--error-sizing", options.error_sizing,
               "With --tets: search the error bound E of --max-error instead of a uniform boundary layer's spacing "
               "(resolution where the surface bends; its candidate builds are slower)");
  app.add_option("--levels", options.levels, "Red refinement levels near the surface")->capture_default_str();
  app.add_option("--voxel", options.voxel_size, "Surface input: SDM voxel size, world units")->check(CLI::PositiveNumber);
  app.add_option("--resolution", options.resolution, "Surface input: SDM cells along the longest axis (default 128)")
      ->check(CLI::Range(8, 4096));
  auto* label_opt = app.add_option("--label", label, "Volume input: object = voxels equal to this value");
  auto* threshold_opt =
      app.add_option("--threshold", threshold, "Volume input: object = voxels >= this value (CT body: -500)");
  label_opt->excludes(threshold_opt);
  app.add_flag("--largest-component", options.largest_component,
               "Volume input: keep only the largest 6-connected part of the object (CT: drops the table)");
  app.add_option("--measure", measure, "Quality regulariser: eig, log or tr")
      ->check(CLI::IsMember({"eig", "log", "tr"}))
      ->capture_default_str();
  app.add_option("--gamma", options.gamma, "Weight of the quality term (> 0)")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--surface", surface_out, "Also write the boundary surface (.glb, .gltf, .ply, .obj, .stl, .off)");
  std::string features_out;
  auto* features_opt = app.add_option("--features", features_out,
      "Write the detected feature curves and corners (sharp edges, hole rims, rims cut by the volume's box) as VTK polylines");
  auto* angle_opt = app.add_option("--feature-angle", options.feature_options.feature_angle,
      "Surface input: an edge is sharp when its faces' normals deviate by more than this (degrees)")
      ->check(isotet::tools::open_angle_degrees("--feature-angle"))->capture_default_str();
  bool no_features = false;
  auto* no_features_opt =
      app.add_flag("--no-features", no_features, "Do not detect feature curves")->excludes(features_opt)->excludes(angle_opt);
  app.add_flag("--sharp", options.keep_features,
               "Keep the detected corners, curves and flat patches exactly (good on boxes and cylinders; "
               "the tets next to small curves can flatten)")
      ->excludes(no_features_opt);
  bool json = false;
  app.add_flag("--json", json, "Print the quality report as one JSON line on stderr instead of the table");
  tets_opt->excludes(spacing);
  return tool.run(argc, argv, [&] {
    options.target_tets = tets;
    options.measure = isotet::parse_covariance_measure(measure);
    if (*label_opt) options.label = label;
    if (*threshold_opt) options.threshold = threshold;
    options.name = input;
    options.progress = tool.progress();
    options.log = tool.log();
    options.features = !no_features;
    isotet::tools::check_feature_path(features_out, output);
    if (!surface_out.empty() && !is_surface_path(surface_out))
      throw isotet::InputError(surface_out + ": --surface needs a surface file name (.glb, .gltf, .ply, .obj, .stl, .off)");
    if (format.empty() && output != "-") {  // fail before meshing, not after
      const std::string ext = isotet::formats::file_extension(output);
      if (ext != "vtk" && ext != "mesh" && ext != "msh" && ext != "vtu" && ext != "node" && ext != "ele")
        isotet::formats::write_tet_mesh(output, isotet::TetMesh{}, "");  // throws the registry's message
    }
    isotet::TetmeshResult result;
    if (is_surface_path(input)) {
      result = isotet::tetmesh_from_surface(isotet::formats::read_surface(input), options);
    } else {
      const isotet::Volume volume = isotet::formats::read_volume(input);
      if (!isotet::volume_is_mask(volume, options) && options.voxel_size > 0)
        throw isotet::InputError(input + ": --voxel applies to surface inputs (an SDM keeps its own grid)");
      result = isotet::tetmesh_from_volume(volume, options);
    }
    isotet::formats::write_tet_mesh(output, result.mesh, format);
    if (!surface_out.empty()) isotet::formats::write_surface(surface_out, isotet::boundary_surface(result.mesh));
    if (!features_out.empty()) isotet::tools::write_feature_curves(features_out, result.features);
    if (auto log = tool.log()) {
      char line[256];
      std::snprintf(line, sizeof line, "%s input: %zu tets; sdm %.2f s, candidate %.2f s, compress %.2f s, quality %.2f s",
                    result.input_kind.c_str(), result.mesh.tets.size(), result.sdm_seconds, result.candidate_seconds,
                    result.compress_seconds, result.quality_seconds);
      log(line);
    }
    // The table is the tool's result, printed even under -q (stdout may carry the mesh).
    const std::string text = json ? isotet::format_quality_json(input, result.quality) + "\n"
                                  : isotet::format_quality_table({input}, {result.quality});
    std::fputs(text.c_str(), stderr);
    return isotet::tools::kExitOk;
  });
}
