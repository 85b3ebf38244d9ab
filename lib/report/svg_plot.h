// Self-contained SVG bar charts (no scripts, fonts or external files), for quality-report --plot.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace isotet {

struct HistogramSvgOptions {
  std::string title;    ///< drawn above the plot; empty = none
  std::string x_label;  ///< e.g. "minimum dihedral angle (degrees)"
  std::string y_label = "tets";
  double x_min = 0;               ///< value at the left edge of bin 0 (x axis units)
  double bin_width = 1;           ///< x axis units per bin, > 0
  int width = 720, height = 420;  ///< pixels
};

/// One bar per count, its count written above it, x ticks at bin edges (thinned to at most ~12
/// labels), a y axis with "nice" ticks. The text is deterministic (integers as integers, others %.6g).
/// Title and labels are XML-escaped. Throws InputError if `counts` is empty or bin_width ≤ 0.
std::string histogram_svg(const std::vector<std::size_t>& counts, const HistogramSvgOptions& options);

}  // namespace isotet
