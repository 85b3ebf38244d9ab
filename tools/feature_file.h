// The --features / --feature-angle options shared by tetmesh and sdm-from-*: the curves file
// (ASCII VTK POLYDATA: corners as VERTICES, curves as LINES; formats/vtk.h) and the angle check.
#pragma once
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "formats/atomic_output.h"
#include "formats/input_file.h"
#include "formats/vtk.h"
#include "lib/core/error.h"
#include "lib/features/feature_curves.h"

namespace isotet::tools {

/// A command-line value outside its allowed range, reported as a usage error (exit 105, CLI11's
/// validation code; tool_main maps CLI::ValidationError itself to 1, for missing input files).
struct OutOfRangeError : CLI::ParseError {
  explicit OutOfRangeError(const std::string& message)
      : CLI::ParseError("OutOfRangeError", message, CLI::ExitCodes::ValidationError) {}
};

/// `option`'s value: an angle in degrees strictly between 0 and 180 (--feature-angle).
inline CLI::Validator open_angle_degrees(const std::string& option) {
  return CLI::Validator(
      [option](std::string& text) -> std::string {
        double value = 0;
        std::size_t used = 0;
        try {
          value = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size()) throw OutOfRangeError(option + ": not a number: " + text);
        if (!(value > 0.0 && value < 180.0))
          throw OutOfRangeError(option + ": must be in (0, 180) degrees, got " + text);
        return {};
      },
      "DEGREES in (0, 180)", "OpenAngle");
}

/// Refuses, before any work is done, a --features name that is not .vtk, or "-" when the main
/// output (`output`) goes to stdout too.
inline void check_feature_path(const std::string& path, const std::string& output) {
  if (path == "-" && output == "-") throw InputError("--features -: stdout already carries the main output");
  if (!path.empty() && path != "-" && formats::file_extension(path) != "vtk")
    throw InputError(path + ": --features writes VTK polylines: use a .vtk name");
}

/// Writes the curves and corners of `features` to `path` (.vtk or - for stdout), all or nothing.
inline void write_feature_curves(const std::string& path, const FeatureCurves& features) {
  std::vector<std::vector<Eigen::Vector3d>> lines;
  std::vector<bool> closed;
  for (const auto& c : features.curves) {
    lines.push_back(c.points);
    closed.push_back(c.closed);
  }
  formats::AtomicOutput out(path);
  formats::write_vtk_polylines(out.stream(), lines, closed, features.corners);
  out.commit();
}

}  // namespace isotet::tools
