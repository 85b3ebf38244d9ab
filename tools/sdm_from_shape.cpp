// sdm-from-shape: exact analytic signed distance maps (sphere, box, capsule, torus, ellipsoid).
#include <vector>

#include "formats/registry.h"
#include "lib/sdm/sdm_from_shape.h"
#include "tools/tool_main.h"

ISOTET_TOOL_MAIN(sdm_from_shape) {
  using namespace isotet;
  tools::Tool tool("sdm-from-shape",
                   "Exact signed distance map (negative inside, float32) of an analytic solid on a grid of cubic\n"
                   "voxels over its bounding box plus padding. Torus around z; capsule along z.",
                   "sdm-from-shape torus --major 1 --minor 0.4 --voxel 0.02 -o torus.nrrd");
  CLI::App& app = tool.app();
  std::string kind = "sphere", output = "-";
  Shape shape;
  SdmFromShapeOptions options;
  std::vector<double> centre{0, 0, 0}, size{1, 1, 1}, radii{1, 0.6, 0.4};
  app.add_option("shape", kind, "sphere | box | capsule | torus | ellipsoid")
      ->required()
      ->check(CLI::IsMember({"sphere", "box", "capsule", "torus", "ellipsoid"}));
  app.add_option("-o,--output", output, "Output volume (" + tools::volume_formats_text() + "); - = NRRD on stdout")
      ->check(tools::WritableOutput);
  tools::add_voxel_option(app, options.voxel_size, "Voxel size h, world units")->capture_default_str();
  tools::add_padding_option(app, options.padding, "Voxels beyond the bounding box on each side");
  app.add_option("--centre,--center", centre, "Centre X Y Z")->expected(3)->capture_default_str();
  app.add_option("--radius", shape.radius, "Sphere / capsule radius")->check(tools::positive())->capture_default_str();
  app.add_option("--size", size, "Box edge lengths X Y Z")->expected(3)->capture_default_str();
  app.add_option("--length", shape.length, "Capsule axis length (without the caps)")->check(tools::non_negative())->capture_default_str();
  app.add_option("--major", shape.major, "Torus major radius")->check(tools::positive())->capture_default_str();
  app.add_option("--minor", shape.minor, "Torus minor (tube) radius")->check(tools::positive())->capture_default_str();
  app.add_option("--radii", radii, "Ellipsoid semi-axes A B C")->expected(3)->capture_default_str();

  return tool.run(argc, argv, [&] {
    shape.kind = shape_kind_from_name(kind);
    shape.centre = Eigen::Vector3d(centre[0], centre[1], centre[2]);
    shape.size = Eigen::Vector3d(size[0], size[1], size[2]);
    shape.radii = Eigen::Vector3d(radii[0], radii[1], radii[2]);
    options.progress = tool.progress();
    const Sdm sdm = sdm_from_shape(shape, options);
    log_line(tool.log(), kind + ": " + std::to_string(sdm.grid.size[0]) + "x" + std::to_string(sdm.grid.size[1]) + "x" +
                             std::to_string(sdm.grid.size[2]) + " samples");
    formats::write_volume(output, sdm);
    return tools::kExitOk;
  });
}
