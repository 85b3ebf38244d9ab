// tetmesh: one command from a surface mesh, a mask/label volume or an SDM to a quality tet mesh
// (lib/pipeline/tetmesh_pipeline.h: sdm → candidate-bcc → compress, then the quality report).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "formats/input_file.h"
#include "formats/registry.h"
#include "lib/core/error.h"
#include "lib/pipeline/tetmesh_estimate.h"
#include "lib/pipeline/tetmesh_pipeline.h"
#include "formats/label_names.h"
#include "tools/feature_file.h"
#include "tools/region_output.h"
#include "tools/tool_main.h"

ISOTET_TOOL_MAIN(tetmesh) {
  namespace tools = isotet::tools;
  isotet::tools::Tool tool(
      "tetmesh",
      "Mesh a surface (PLY, OBJ, OFF, STL, glTF/GLB, also gzip-compressed: .ply.gz, ...), a mask or\n"
      "label volume (NIfTI/NRRD of an integer type, or any volume with --label/--threshold) or a\n"
      "signed distance map (NRRD/NIfTI float, negative inside) into a quality tet mesh in one\n"
      "process: SDM, graded BCC candidate, compression onto the surface. Input - reads stdin (the\n"
      "kind sniffed, through gzip). Progress per stage goes to stderr; the quality table with\n"
      "--report (--json: one JSON line); the mesh to -o or to stdout as binary VTK. Requests whose\n"
      "estimated memory exceeds the limit are refused before the work, with the estimate.",
      "tetmesh samples/dragon/dragon_vrip_res4.ply --tets 50000 -o dragon.msh --surface dragon.glb --report");
  std::string input, output = "-", format, surface_out, measure = "eig";
  isotet::TetmeshOptions options;
  double label = 0, threshold = 0;
  std::size_t tets = 0;
  auto& app = tool.app();
  app.add_option("input", input, "Surface, mask/label volume or SDM file, - for stdin")->required()->check(tools::ExistingFileOrDash);
  app.add_option("-o,--output", output, "Output tet mesh (" + tools::tet_formats_text() + "; by extension), - for stdout")
      ->check(tools::WritableOutput);
  app.add_option("--format", format, "Output format: " + tools::tet_formats_text() + " (default: from -o)")
      ->check(CLI::IsMember(isotet::formats::tet_mesh_formats()));
  auto* tets_opt = tools::add_tets_option(app, tets, "Target size: about this many tets (0: the candidate's default spacing)");
  auto* spacing = app.add_option("--spacing", options.spacing, "Coarse lattice spacing h, world units (instead of --tets)")
                      ->check(tools::positive());
  const CLI::Validator finite_positive = tools::finite_positive();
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
  tools::add_levels_option(app, options.levels, "Red refinement levels near the surface");
  tools::add_voxel_option(app, options.voxel_size, "Surface input: SDM voxel size, world units");
  tools::add_resolution_option(app, options.resolution, "Surface input: SDM cells along the longest axis (0 or unset: 128, or from --tets)");
  auto* label_opt = app.add_option("--label", label, "Volume input: object = voxels equal to this value");
  auto* threshold_opt =
      app.add_option("--threshold", threshold, "Volume input: object = voxels >= this value (CT body: -500)");
  label_opt->excludes(threshold_opt);
  app.add_flag("--largest-component", options.largest_component,
               "Volume input: keep only the largest 6-connected part of the object (CT: drops the table)");
  std::string labels_text, merge_text;
  int background = 0;
  auto* labels_opt = app.add_option("--labels", labels_text,
                                    "Label volume: one region per label, tet labels = the tissue (all, or 1,2,5 / 1-5,7);\n"
                                    "interfaces shared exactly. E.g. tetmesh seg.nii.gz --labels all --tets 200000 -o seg.msh\n"
                                    "The interface triangles of each label pair (a, b), a < b (b = the background outside) go\n"
                                    "to .msh (physical groups interface_a_b / boundary_a), .mesh (Triangles) and TetGen .face\n"
                                    "with the marker a*B+b, B the power of ten above every label (labels <= 9: 1|2 = 12,\n"
                                    "boundary of 5 = 5); .vtk/.vtu hold the tets only (use --surface for the interfaces)")
                         ->type_name("LIST");
  app.add_option("--merge", merge_text, "With --labels: join labels first (2,3:2 turns 3 into 2; groups separated by ';')")
      ->needs(labels_opt)
      ->type_name("FROM:TO");
  app.add_option("--background", background, "With --labels: the value that is no region (default 0)")->needs(labels_opt);
  std::string names_file;
  app.add_option("--names", names_file,
                 "With --labels: region names, one 'LABEL NAME' a line ('5 liver', '5,liver', ITK-SNAP or Slicer\n"
                 "label files; # comments): the .msh physical groups and glTF nodes get them, .vtk/.vtu a FIELD\n"
                 "region_names (one int array per name); .mesh/.node refs stay numeric.\n"
                 "E.g. tetmesh seg.nii.gz --labels all --names labels.txt -o seg.msh --surface seg.glb")
      ->needs(labels_opt)
      ->check(tools::ExistingFileOrDash)
      ->type_name("FILE");
  labels_opt->excludes(label_opt)->excludes(threshold_opt);
  tools::add_measure_option(app, measure);
  tools::add_gamma_option(app, options.gamma);
  app.add_option("--surface", surface_out,
                 "Also write the boundary surface (" + tools::surface_formats_text() + "); with --labels one closed\n"
                 "surface per region, outward: .glb/.gltf one node per region, other formats one file per\n"
                 "region, STEM_label_L.EXT (seg.ply -> seg_label_5.ply, seg_label_7.ply, ...)")
      ->check(tools::WritableOutput);
  bool json = false, report = false;
  app.add_flag("--report", report, "Print the quality table on stderr (also under -q)");
  app.add_flag("--json", json, "Print the quality report as one JSON line on stderr (also under -q)");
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
  tets_opt->excludes(spacing);
  return tool.run(argc, argv, [&] {
    options.target_tets = tets;
    options.measure = isotet::parse_covariance_measure(measure);
    if (*label_opt) options.label = label;
    if (*threshold_opt) options.threshold = threshold;
    options.name = input == "-" ? "<stdin>" : input;
    options.progress = tool.progress();
    options.log = tool.log();
    options.features = !no_features;
    isotet::tools::check_feature_path(features_out, output);
    options.quality = report || json;
    if (!surface_out.empty()) {
      const isotet::formats::InputFile name_only{surface_out, surface_out, ""};
      if (isotet::formats::input_kind(name_only) != "surface" && isotet::formats::file_extension(surface_out) != "vtk")
        throw isotet::InputError(surface_out + ": --surface needs a surface file name (" + tools::surface_formats_text() + ")");
    }
    if (format.empty() && output != "-") {  // fail before meshing, not after
      const std::string ext = isotet::formats::file_extension(output);
      if (ext != "vtk" && ext != "mesh" && ext != "msh" && ext != "vtu" && ext != "node" && ext != "ele")
        isotet::formats::write_tet_mesh(output, isotet::TetMesh{}, "");  // throws the registry's message
    }
    const std::map<int, std::string> names = names_file.empty() ? std::map<int, std::string>{}
                                                                 : isotet::formats::read_label_names(names_file);
    const isotet::formats::InputFile in = isotet::formats::read_input(input);
    const std::string kind = isotet::formats::input_kind(in);
    isotet::TetmeshResult result;
    if (*labels_opt && kind != "volume")
      throw isotet::InputError(options.name + ": --labels needs a label volume (NIfTI/NRRD), not " +
                               (kind.empty() ? std::string("unknown content") : "a " + kind));
    if (kind == "surface") {
      const isotet::TriMesh surface = isotet::formats::read_surface(in);
      isotet::check_tetmesh_estimate(isotet::estimate_tetmesh(surface, options), options);
      result = isotet::tetmesh_from_surface(surface, options);
    } else if (kind == "volume") {
      const isotet::Volume volume = isotet::formats::read_volume(in);
      if (!isotet::volume_is_mask(volume, options) && options.voxel_size > 0)
        throw isotet::InputError(options.name + ": --voxel applies to surface inputs (an SDM keeps its own grid)");
      isotet::check_tetmesh_estimate(isotet::estimate_tetmesh(volume, options), options);
      if (*labels_opt) {
        options.regions = isotet::parse_label_selection(labels_text, merge_text, background);
        isotet::tools::check_region_outputs(volume, options.regions, options.name);
        result = isotet::tetmesh_from_labels(volume, options);
      } else {
        result = isotet::tetmesh_from_volume(volume, options);
      }
    } else {
      throw isotet::FormatError(options.name + ": neither a surface nor a volume this tool reads (" +
                                (kind.empty() ? std::string("unknown content") : "a " + kind) +
                                "; expected PLY, OBJ, OFF, STL, glTF/GLB (also .gz), NRRD or NIfTI)");
    }
    // A label thinner than the tets has no region: said even under -q (the mesh is still written).
    for (int empty : result.regions.empty_labels)
      std::fprintf(stderr, "tetmesh: %s: label %d is too small to mesh at this size (no tet; finer --tets or --spacing may keep it)\n",
                   options.name.c_str(), empty);
    if (*labels_opt) isotet::tools::add_region_outputs(result.mesh, background, names, names_file);
    isotet::formats::write_tet_mesh(output, result.mesh, format);
    if (!surface_out.empty() && *labels_opt)
      isotet::formats::write_region_surfaces(surface_out, isotet::region_surfaces(result.mesh, background), names);
    else if (!surface_out.empty())
      isotet::formats::write_surface(surface_out, isotet::boundary_surface(result.mesh));
    if (!features_out.empty()) isotet::tools::write_feature_curves(features_out, result.features);
    if (auto log = tool.log()) {
      char line[256];
      std::snprintf(line, sizeof line, "%s input: %zu tets; sdm %.2f s, candidate %.2f s, compress %.2f s, quality %.2f s",
                    result.input_kind.c_str(), result.mesh.tets.size(), result.sdm_seconds, result.candidate_seconds,
                    result.compress_seconds, result.quality_seconds);
      log(line);
    }
    // The table is the result of --report / --json, printed even under -q (stdout may carry the mesh).
    if (report || json) {
      const std::string text = json ? isotet::format_quality_json(options.name, result.quality) + "\n"
                                    : isotet::format_quality_table({options.name}, {result.quality});
      std::fputs(text.c_str(), stderr);
    }
    return isotet::tools::kExitOk;
  });
}
