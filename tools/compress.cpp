// compress: move a candidate mesh's boundary onto the SDM's zero level set, keeping tets well
// shaped with a covariance quality regulariser (lib/compress/compress.h, METHOD.md "Compression").
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "formats/registry.h"
#include "lib/compress/compress.h"
#include "lib/core/error.h"
#include "tools/tool_main.h"

ISOTET_TOOL_MAIN(compress) {
  isotet::tools::Tool tool(
      "compress",
      "Compress a candidate tet mesh onto the surface of a signed distance map (negative inside):\n"
      "minimise sum (phi/h)^2 over boundary vertices + gamma * sum r(T) over tets with L-BFGS,\n"
      "then project the boundary onto phi = 0 and relax the interior. A progress bar on stderr;\n"
      "with --verbose one line per L-BFGS iteration: F, max |phi| at the boundary in voxels, MiDA, MaDA.",
      "sdm-from-shape sphere -o d.nrrd && candidate-bcc d.nrrd | compress --sdm d.nrrd -o final.vtk");
  std::string input = "-", output = "-", format, sdm_path, measure = "eig";
  isotet::CompressOptions options;
  auto& app = tool.app();
  app.add_option("input", input, "Candidate tet mesh (VTK, Medit, TetGen), or - for stdin")
      ->check(isotet::tools::ExistingFileOrDash);
  app.add_option("--sdm", sdm_path, "Signed distance map (NRRD, NIfTI), world units, negative inside")
      ->required()
      ->check(isotet::tools::ExistingInputFile);
  app.add_option("-o,--output", output, "Output mesh (" + isotet::tools::tet_formats_text() + "; by extension), or - for stdout")
      ->check(isotet::tools::WritableOutput);
  app.add_option("--format", format, "Output format: " + isotet::tools::tet_formats_text() + " (default: from -o)")
      ->check(CLI::IsMember(isotet::formats::tet_mesh_formats()));
  isotet::tools::add_measure_option(app, measure);
  isotet::tools::add_gamma_option(app, options.gamma);
  app.add_option("--iterations", options.max_iterations, "L-BFGS iteration limit per solve")
      ->check(isotet::tools::integer_in(1, 1000000))
      ->capture_default_str();
  app.add_option("--tolerance", options.tolerance, "Stop a solve when F drops by less than this fraction for 5 iterations")
      ->capture_default_str();
  app.add_option("--rounds", options.rounds, "Continuation rounds (fidelity weight x10 each)")
      ->check(isotet::tools::integer_in(1, 100))
      ->capture_default_str();
  app.add_option("--spacing", options.spacing, "Lattice spacing h, world units (0: from the candidate)")
      ->check(isotet::tools::non_negative())
      ->capture_default_str();
  app.add_option("--interior-margin", options.interior_margin,
                 "Inward phase: push interior vertices this many h inside the surface first (0: skip)")
      ->capture_default_str();
  app.add_option("--interior-weight", options.interior_weight, "Weight of the inward phase's penalty")
      ->capture_default_str();
  app.add_option("--relax-power", options.relax_power, "Relaxation minimises sum r^P (P > 1 favours the worst tets)")
      ->capture_default_str();
  app.add_option("--slide-fidelity", options.slide_fidelity,
                 "Sliding solve's fidelity weight, as a multiple of the last round's")
      ->capture_default_str();
  app.add_option("--slide-iterations", options.slide_iterations, "Sliding solve's iteration limit (0: --iterations)")
      ->check(isotet::tools::integer_in(0, 1000000))
      ->capture_default_str();
  tool.add_verbose();
  bool no_slide = false;
  app.add_flag("--no-slide", no_slide, "Skip the sliding solve (sum r^P with the boundary free) before the projection");
  bool no_projection = false;
  app.add_flag("--no-projection", no_projection, "Skip the final projection onto phi = 0 and the interior relaxation");
  bool no_smoothing = false;
  app.add_flag("--no-worst-smoothing", no_smoothing,
               "Skip the last step, local smoothing of the worst tets by aspect ratio and dihedral angle");
  app.add_option("--joint-rounds", options.joint_rounds,
                 "Worst-tet smoothing's joint rounds at most (the worst tets' vertices and their neighbours moved together; 0: off)")
      ->check(CLI::Range(0, 1000));
  bool no_precondition = false;
  app.add_flag("--no-precondition", no_precondition,
               "Start L-BFGS from a scalar instead of the per-vertex metric (slower sliding; for comparisons)");
  return tool.run(argc, argv, [&] {
    options.measure = isotet::parse_covariance_measure(measure);
    options.project_boundary = !no_projection;
    options.slide = !no_slide;
    options.smooth_worst_tets = !no_smoothing;
    options.precondition = !no_precondition;
    options.mesh_name = input == "-" ? "stdin" : input;
    options.sdm_name = sdm_path;
    options.progress = tool.progress();
    options.log = tool.log();
    if (options.log && !tool.verbose()) {  // per-iteration lines ("slide iteration 7: F ...") only with --verbose
      options.log = [log = options.log](const std::string& line) {
        if (line.find(" iteration ") != std::string::npos && line.find(": F ") != std::string::npos) return;
        log(line);
      };
    }
    if (!(options.gamma > 0.0) || !std::isfinite(options.gamma)) {
      char got[32];
      std::snprintf(got, sizeof got, "%g", options.gamma);
      throw isotet::InputError(std::string("--gamma must be positive (got ") + got + ")");
    }
    const isotet::TetMesh candidate = isotet::formats::read_tet_mesh(input);
    const isotet::Sdm sdm = isotet::formats::read_volume(sdm_path);
    const auto start = std::chrono::steady_clock::now();
    const isotet::CompressResult result = isotet::compress(candidate, sdm, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    isotet::formats::write_tet_mesh(output, result.mesh, format);
    if (auto log = tool.log()) {
      char line[320];
      std::snprintf(line, sizeof line,
                    "%zu tets, %zu boundary vertices, h %.4g: MiDA %.2f deg, MaDA %.2f deg, max |phi| %.4f voxel, "
                    "mean %.4f voxel, %d iterations, %d evaluations, %.2f s",
                    result.mesh.tets.size(), result.boundary_vertices, result.spacing, result.min_dihedral_deg,
                    result.max_dihedral_deg, result.max_abs_phi_voxels, result.mean_abs_phi_voxels, result.iterations,
                    result.evaluations, seconds);
      log(line);
    }
    return isotet::tools::kExitOk;
  });
}
