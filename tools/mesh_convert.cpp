// mesh-convert: convert tetrahedral meshes between VTK, Medit and TetGen (and surfaces between
// PLY/OBJ/OFF/STL/glTF/VTK), choosing formats by extension or --format; stdin/stdout with "-".
#include "formats/registry.h"
#include "tools/tool_main.h"

ISOTET_TOOL_MAIN(mesh_convert) {
  isotet::tools::Tool tool("mesh-convert",
                           "Convert a tetrahedral mesh (or, with --surface, a triangle surface, also .gz) between formats.\n"
                           "Tet meshes: " + isotet::tools::tet_formats_text() + " (vtu written only). Surfaces: " +
                           isotet::tools::surface_formats_text() + ".\n"
                           "Input format from the extension or, for '-', from the content; output from the\n"
                           "extension or --format (stdout defaults to binary VTK / PLY).",
                           "mesh-convert samples/meshes/cube6.vtk -o cube6.msh   # or: cat a.vtk | mesh-convert - -o a.node");
  std::string input = "-", output = "-", format;
  bool surface = false, boundary = false;
  auto& app = tool.app();
  app.add_option("input", input, "Input mesh, or - for stdin")->check(isotet::tools::ExistingFileOrDash);
  app.add_option("-o,--output", output, "Output file (by extension), or - for stdout")->check(isotet::tools::WritableOutput);
  app.add_option("--format", format, "Output format: " + isotet::tools::tet_formats_text() + "; with --surface or --boundary: " +
                                         isotet::tools::surface_formats_text());
  app.add_flag("--surface", surface, "Convert a triangle surface instead of a tet mesh");
  app.add_flag("--boundary", boundary, "Write the boundary surface of the tet mesh (format from -o or --format)");
  return tool.run(argc, argv, [&] {
    if (surface) {
      isotet::formats::write_surface(output, isotet::formats::read_surface(input), format);
    } else if (boundary) {
      isotet::formats::write_surface(output, isotet::boundary_surface(isotet::formats::read_tet_mesh(input)), format);
    } else {
      isotet::formats::write_tet_mesh(output, isotet::formats::read_tet_mesh(input), format);
    }
    return isotet::tools::kExitOk;
  });
}
