// sdm-from-mask: binary / label / scalar volume -> sub-voxel accurate signed distance map.
#include <optional>
#include <string>

#include "formats/registry.h"
#include "lib/sdm/sdm_from_mask.h"
#include "tools/feature_file.h"
#include "tools/tool_main.h"

ISOTET_TOOL_MAIN(sdm_from_mask) {
  isotet::tools::Tool tool(
      "sdm-from-mask",
      "Signed distance map (world units, negative inside) of an object in a volume: a label, a\n"
      "threshold, or every non-zero voxel (paper §3.2: zero-crossing EDT, cubic B-spline fit,\n"
      "closest points). The output keeps the input grid, spacing and directions.",
      "sdm-from-mask samples/brain/mni152_brain_mask_2mm.nii.gz -o brain_sdm.nrrd --label 1");
  CLI::App& app = tool.app();
  std::string input = "-", output = "-", format;
  std::optional<double> label, threshold;
  isotet::SdmFromMaskOptions options;
  app.add_option("input", input, "Mask, label map or scalar volume (NRRD, NIfTI), - for stdin")
      ->check(isotet::tools::ExistingFileOrDash);
  app.add_option("-o,--output", output, "Output volume (" + isotet::tools::volume_formats_text() + "), - for stdout")
      ->check(isotet::tools::WritableOutput);
  app.add_option("--format", format, "Output format when it is not given by the name: nrrd, nii, nii.gz")
      ->check(CLI::IsMember({"nrrd", "nhdr", "nii", "nii.gz", "nifti"}));
  auto* label_option = app.add_option("--label", label, "Object = voxels equal to this value");
  app.add_option("--threshold", threshold, "Object = voxels >= this value (CT: -500 for the body)")
      ->excludes(label_option);
  app.add_option("--alpha", options.alpha, "Weight of the eikonal term (||grad I|| - 1)^2 in the fit")
      ->check(isotet::tools::non_negative())->capture_default_str();
  app.add_option("--smoothness", options.smoothness,
                 "Weight of the fit's curvature-continuity penalty (third differences of the spline)")
      ->check(isotet::tools::non_negative())->capture_default_str();
  app.add_option("--band", options.band, "Half width of the fitted band, voxels")
      ->check(isotet::tools::number_in(1.0, 50.0))->capture_default_str();
  app.add_option("--knot-spacing", options.knot_spacing, "B-spline knot distance, voxels (of the finest axis)")
      ->check(isotet::tools::integer_in(1, 4))->capture_default_str();
  app.add_flag("--largest-component", options.largest_component,
               "Keep only the largest 6-connected part of the object (CT: drops the table and stray voxels)");
  std::string features_out;
  app.add_option("--features", features_out,
                 "Also write the rim where the volume's box cuts the object (and the box edges inside it) as VTK polylines");
  app.add_flag("--raw", options.raw, "Write the half-voxel-shifted zero-crossing distance alone (no fit)");

  return tool.run(argc, argv, [&]() {
    isotet::tools::check_feature_path(features_out, output);
    const isotet::Volume mask = isotet::formats::read_volume(input);
    options.label = label;
    options.threshold = threshold;
    options.name = input == "-" ? "<stdin>" : input;
    options.progress = tool.progress();
    options.log = tool.log();
    const isotet::Sdm sdm = isotet::sdm_from_mask(mask, options);
    isotet::formats::write_volume(output, sdm, format);
    if (!features_out.empty()) {
      isotet::FeatureCurveOptions feature_options;
      feature_options.name = options.name;
      const isotet::FeatureCurves features = isotet::feature_curves_of_sdm(sdm, feature_options);
      isotet::log_line(tool.log(), std::to_string(features.curves.size()) + " feature curves, " +
                                       std::to_string(features.corners.size()) + " corners");
      isotet::tools::write_feature_curves(features_out, features);
    }
    return isotet::tools::kExitOk;
  });
}
