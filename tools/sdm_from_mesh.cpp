// sdm-from-mesh: signed distance map (negative inside) of a triangle surface, as a float32 volume.
#include "formats/registry.h"
#include "lib/sdm/sdm_from_mesh.h"
#include "tools/feature_file.h"
#include "tools/tool_main.h"

ISOTET_TOOL_MAIN(sdm_from_mesh) {
  using namespace isotet;
  tools::Tool tool("sdm-from-mesh",
                   "Signed distance map of a triangle surface (PLY/OBJ/OFF/STL/glTF/VTK, also .gz): float32 NRRD or NIfTI,\n"
                   "negative inside, world units, on a grid of cubic voxels over the bounding box plus padding.\n"
                   "Exact distances within --band voxels of the surface, elsewhere an upper bound (within a voxel);\n"
                   "sign from the generalised winding number (robust to holes and duplicate faces).",
                   "sdm-from-mesh samples/dragon/dragon_vrip_res4.ply -o dragon.nrrd --resolution 256");
  CLI::App& app = tool.app();
  std::string input = "-", output = "-";
  SdmFromMeshOptions options;
  app.add_option("input", input, "Surface file, or - for stdin (format sniffed)")->check(tools::ExistingFileOrDash);
  app.add_option("-o,--output", output, "Output volume (" + tools::volume_formats_text() + "); - = NRRD on stdout")
      ->check(tools::WritableOutput);
  CLI::Option* voxel = tools::add_voxel_option(app, options.voxel_size, "Voxel size h, world units");
  tools::add_resolution_option(app, options.resolution, "Cells along the longest bounding-box axis (when no --voxel)")
      ->excludes(voxel);
  tools::add_padding_option(app, options.padding, "Voxels added beyond the bounding box on each side");
  app.add_option("--band", options.band, "Voxels: distances exact within band·h of the surface (>= 1)")
      ->capture_default_str()
      ->check(tools::number_in(1.0, 1e6));
  app.add_flag("--exact", options.exact, "Exact distances everywhere (slower)");
  std::string features_out;
  FeatureCurveOptions feature_options;
  app.add_option("--features", features_out, "Also write the surface's feature curves and corners (sharp edges, hole rims) as VTK polylines");
  app.add_option("--feature-angle", feature_options.feature_angle,
                 "With --features: an edge is sharp when its faces' normals deviate by more than this (degrees)")
      ->check(tools::open_angle_degrees("--feature-angle"))->capture_default_str();

  return tool.run(argc, argv, [&] {
    tools::check_feature_path(features_out, output);
    const TriMesh mesh = formats::read_surface(input);
    options.name = input == "-" ? "<stdin>" : input;
    options.progress = tool.progress();
    const Sdm sdm = sdm_from_mesh(mesh, options);
    log_line(tool.log(), std::to_string(mesh.triangles.size()) + " triangles -> " + std::to_string(sdm.grid.size[0]) + "x" +
                             std::to_string(sdm.grid.size[1]) + "x" + std::to_string(sdm.grid.size[2]) + " samples, voxel " +
                             std::to_string(sdm.grid.spacing[0]));
    formats::write_volume(output, sdm);
    if (!features_out.empty()) {
      feature_options.name = options.name;
      const FeatureCurves features = feature_curves_of_surface(mesh, feature_options);
      log_line(tool.log(), std::to_string(features.curves.size()) + " feature curves, " +
                               std::to_string(features.corners.size()) + " corners");
      tools::write_feature_curves(features_out, features);
    }
    return tools::kExitOk;
  });
}
