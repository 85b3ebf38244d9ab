#include "lib/report/svg_plot.h"

#include <doctest/doctest.h>

#include "lib/core/error.h"

TEST_CASE("svg_plot: a histogram has one bar per bin, its counts, labels and escaped text") {
  isotet::HistogramSvgOptions options;
  options.title = "mesh <a&b>";
  options.x_label = "minimum dihedral angle (degrees)";
  options.bin_width = 10;
  std::vector<std::size_t> counts(18, 0);
  counts[4] = 6;
  counts[7] = 123;
  const std::string svg = isotet::histogram_svg(counts, options);
  CHECK(svg.rfind("<?xml", 0) == 0);
  CHECK(svg.find("</svg>\n") == svg.size() - 7);
  std::size_t bars = 0;
  for (std::size_t at = svg.find("fill=\"#4878a8\""); at != std::string::npos;
       at = svg.find("fill=\"#4878a8\"", at + 1))
    ++bars;
  CHECK(bars == 18);
  CHECK(svg.find(">123</text>") != std::string::npos);
  CHECK(svg.find(">6</text>") != std::string::npos);
  CHECK(svg.find("mesh &lt;a&amp;b&gt;") != std::string::npos);
  CHECK(svg.find("minimum dihedral angle (degrees)") != std::string::npos);
  CHECK(svg.find(">180</text>") != std::string::npos);
  CHECK(svg.find("<title>40–50: 6</title>") != std::string::npos);
  CHECK(svg == isotet::histogram_svg(counts, options));  // deterministic
  counts[7] = 2000000;                                   // y ticks are written as integers
  const std::string big = isotet::histogram_svg(counts, options);
  CHECK(big.find(">2000000</text>") != std::string::npos);
  CHECK(big.find("e+06") == std::string::npos);
}

TEST_CASE("svg_plot: empty histograms and bad widths are rejected, all-zero counts still draw") {
  isotet::HistogramSvgOptions options;
  CHECK_THROWS_AS(isotet::histogram_svg({}, options), isotet::InputError);
  options.bin_width = 0;
  CHECK_THROWS_AS(isotet::histogram_svg({1, 2}, options), isotet::InputError);
  options.bin_width = 5;
  CHECK(isotet::histogram_svg({0, 0, 0}, options).find("</svg>") != std::string::npos);
}
