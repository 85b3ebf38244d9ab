// candidate-bcc: graded BCC candidate tet mesh of a signed distance map (lib/candidate/candidate_bcc.h).
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <string>

#include "formats/registry.h"
#include "lib/candidate/candidate_bcc.h"
#include "tools/tool_main.h"

ISOTET_TOOL_MAIN(candidate_bcc) {
  isotet::tools::Tool tool("candidate-bcc",
                           "Graded BCC candidate tetrahedral mesh of a signed distance map (negative inside),\n"
                           "red-green refined to the finest level in a layer around the surface, coarser inside\n"
                           "(Molino et al. 2003).\n"
                           "Cell data: level (0 = coarse), green (1 = green closure tet), green_pattern.",
                           "sdm-from-shape sphere -o ball.nrrd && candidate-bcc ball.nrrd -o candidate.vtk --cells 20 --levels 3");
  CLI::App& app = tool.app();
  std::string input = "-", output = "-", format;
  isotet::CandidateBccOptions options;
  app.add_option("input", input, "SDM volume (NRRD/NIfTI), - for stdin")->check(isotet::tools::ExistingFileOrDash);
  app.add_option("-o,--output", output, "Output tet mesh (" + isotet::tools::tet_formats_text() + "; by extension), - for stdout")
      ->check(isotet::tools::WritableOutput)
      ->capture_default_str();
  app.add_option("--format", format, "Output format when it cannot come from the name: " + isotet::tools::tet_formats_text())
      ->check(CLI::IsMember(isotet::formats::tet_mesh_formats()));
  auto* spacing = app.add_option("--spacing", options.spacing,
                                 "Coarse lattice spacing h, world units (default, without --cells: 2^levels * 2 voxels)")
                      ->check(isotet::tools::positive());
  app.add_option("--cells", options.cells, "Coarse cells along the longest axis of the SDM box (instead of --spacing)")
      ->check(isotet::tools::integer_in(1, 4096))
      ->excludes(spacing);
  isotet::tools::add_levels_option(app, options.levels, "Red refinement levels near the surface");
  app.add_option("--curvature", options.curvature_threshold,
                 "0: boundary layer at the finest level everywhere; K > 0: the layer's level is the coarsest\n"
                 "with max |principal curvature| * h <= K (at most --levels)")
      ->check(isotet::tools::non_negative())
      ->capture_default_str();
  // --max-error E / --max-error-voxels V: the error-bounded sizing rule (lib/candidate/sizing.h).
  const CLI::Validator finite_positive = tools::finite_positive();
  double max_error_voxels = 0;
  auto* max_error = app.add_option("--max-error", options.max_error,
                                   "Error-bounded boundary layer: chord error (sagitta kappa*h^2/8) <= E world units and\n"
                                   "h <= thickness/k, level per region (at most --levels); sets h unless --cells")
                        ->check(finite_positive)
                        ->excludes(spacing)
                        ->type_name("E");
  app.add_option("--max-error-voxels", max_error_voxels, "--max-error in SDM voxels (the smallest spacing)")
      ->check(finite_positive)
      ->excludes(spacing)
      ->excludes(max_error)
      ->type_name("V");
  app.add_option("--thickness-tets", options.thickness_tets, "With --max-error: k of h <= thickness/k")
      ->check(finite_positive)
      ->capture_default_str();
  app.add_flag("--uniform", options.uniform, "Boundary layer at the finest level everywhere (same as --curvature 0)");
  app.add_option("--min-layer-level", options.layer_min_level, "With --curvature: the boundary layer's coarsest level")
      ->check(isotet::tools::integer_in(0, 10))
      ->capture_default_str();
  bool no_outside_refinement = false;
  app.add_flag("--no-outside-refinement", no_outside_refinement,
               "Keep interior vertices that the clean-up leaves outside the surface on coarse tets (default: refine "
               "there one level more and build again)");
  app.add_option("--layer", options.boundary_layer, "Width of the finest-level layer inside the surface, finest spacings")
      ->check(isotet::tools::non_negative())
      ->capture_default_str();
  app.add_option("--outside", options.outside_layer, "Width of the finest-level layer outside the surface, finest spacings")
      ->check(isotet::tools::non_negative())
      ->capture_default_str();
  std::string keep = "vertex";
  app.add_option("--keep", keep, "Tets kept before the clean-up: vertex (a vertex inside), centroid (centroid inside),\n"
                                 "possibly (a vertex inside or may cross the surface)")
      ->check(CLI::IsMember({"vertex", "centroid", "possibly"}))
      ->capture_default_str();

  return tool.run(argc, argv, [&] {
    options.name = input == "-" ? "<stdin>" : input;
    options.keep = keep == "centroid"   ? isotet::CandidateKeep::CentroidInside
                   : keep == "possibly" ? isotet::CandidateKeep::PossiblyInside
                                        : isotet::CandidateKeep::VertexInside;
    options.progress = tool.progress();
    options.log = tool.log();
    options.refine_outside_interior = !no_outside_refinement;
    const isotet::Sdm sdm = isotet::formats::read_volume(input);
    if (max_error_voxels > 0) options.max_error = max_error_voxels * sdm.grid.min_spacing();
    const isotet::CandidateBccResult result = isotet::candidate_bcc(sdm, options);
    isotet::log_line(tool.log(), std::to_string(result.mesh.vertices.size()) + " vertices, " +
                                     std::to_string(result.mesh.tets.size()) + " tets (" +
                                     std::to_string(result.red_tets) + " red, " + std::to_string(result.green_tets) +
                                     " green), spacing " + std::to_string(result.spacing) + " .. " +
                                     std::to_string(result.finest_spacing));
    isotet::formats::write_tet_mesh(output, result.mesh, format);
    return isotet::tools::kExitOk;
  });
}
