#include "lib/report/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "lib/core/error.h"

namespace isotet {

namespace {

std::string escape_xml(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string number(double x) {
  char buffer[32];
  if (x == std::floor(x) && std::abs(x) < 1e15)
    std::snprintf(buffer, sizeof buffer, "%.0f", x);  // counts: 1000000, not 1e+06
  else
    std::snprintf(buffer, sizeof buffer, "%.6g", x);
  return buffer;
}

std::string fixed(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", x);
  return buffer;
}

// Smallest step from {1, 2, 5}·10^k giving at most `max_ticks` ticks up to `top`.
double nice_step(double top, int max_ticks) {
  const double raw = top / max_ticks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw) return std::max(1.0, m * power);
  return std::max(1.0, 10 * power);
}

}  // namespace

std::string histogram_svg(const std::vector<std::size_t>& counts, const HistogramSvgOptions& o) {
  if (counts.empty()) throw InputError("histogram_svg: no bins to draw");
  if (!(o.bin_width > 0)) throw InputError("histogram_svg: bin width must be > 0");
  const int bins = int(counts.size());
  const double left = 70, right = 20, top = o.title.empty() ? 20 : 45, bottom = 60;
  const double plot_w = std::max(50.0, o.width - left - right);
  const double plot_h = std::max(50.0, o.height - top - bottom);
  const std::size_t max_count = *std::max_element(counts.begin(), counts.end());
  const double y_step = nice_step(std::max<double>(1.0, double(max_count)), 5);
  const double y_top = std::max(1.0, std::ceil(double(max_count) / y_step)) * y_step;
  const double bar_w = plot_w / bins;
  auto y_of = [&](double count) { return top + plot_h * (1.0 - count / y_top); };

  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(o.width) + "\" height=\"" +
       std::to_string(o.height) + "\" viewBox=\"0 0 " + std::to_string(o.width) + " " + std::to_string(o.height) +
       "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!o.title.empty())
    s += "<text x=\"" + fixed(left + plot_w / 2) + "\" y=\"25\" text-anchor=\"middle\" font-size=\"15\">" +
         escape_xml(o.title) + "</text>\n";
  // Horizontal grid lines and y tick labels.
  for (double y = 0; y <= y_top + 0.5 * y_step; y += y_step) {
    const std::string py = fixed(y_of(y));
    s += "<line x1=\"" + fixed(left) + "\" y1=\"" + py + "\" x2=\"" + fixed(left + plot_w) + "\" y2=\"" + py +
         "\" stroke=\"#dddddd\"/>\n";
    s += "<text x=\"" + fixed(left - 6) + "\" y=\"" + fixed(y_of(y) + 4) + "\" text-anchor=\"end\">" + number(y) +
         "</text>\n";
  }
  // Bars with their counts.
  for (int k = 0; k < bins; ++k) {
    const double x = left + k * bar_w;
    const double c = double(counts[k]);
    const std::string range = number(o.x_min + k * o.bin_width) + "–" + number(o.x_min + (k + 1) * o.bin_width);
    s += "<rect x=\"" + fixed(x + 1) + "\" y=\"" + fixed(y_of(c)) + "\" width=\"" + fixed(std::max(1.0, bar_w - 2)) +
         "\" height=\"" + fixed(top + plot_h - y_of(c)) + "\" fill=\"#4878a8\"><title>" + range + ": " +
         std::to_string(counts[k]) + "</title></rect>\n";
    if (counts[k] > 0)
      s += "<text x=\"" + fixed(x + bar_w / 2) + "\" y=\"" + fixed(y_of(c) - 4) +
           "\" text-anchor=\"middle\" font-size=\"10\">" + std::to_string(counts[k]) + "</text>\n";
  }
  // Axes, x ticks at bin edges (every `stride`-th labelled).
  const int stride = (bins + 11) / 12;
  s += "<line x1=\"" + fixed(left) + "\" y1=\"" + fixed(top + plot_h) + "\" x2=\"" + fixed(left + plot_w) + "\" y2=\"" +
       fixed(top + plot_h) + "\" stroke=\"black\"/>\n";
  s += "<line x1=\"" + fixed(left) + "\" y1=\"" + fixed(top) + "\" x2=\"" + fixed(left) + "\" y2=\"" +
       fixed(top + plot_h) + "\" stroke=\"black\"/>\n";
  for (int k = 0; k <= bins; k += stride) {
    const double x = left + k * bar_w;
    s += "<line x1=\"" + fixed(x) + "\" y1=\"" + fixed(top + plot_h) + "\" x2=\"" + fixed(x) + "\" y2=\"" +
         fixed(top + plot_h + 5) + "\" stroke=\"black\"/>\n";
    s += "<text x=\"" + fixed(x) + "\" y=\"" + fixed(top + plot_h + 18) + "\" text-anchor=\"middle\">" +
         number(o.x_min + k * o.bin_width) + "</text>\n";
  }
  s += "<text x=\"" + fixed(left + plot_w / 2) + "\" y=\"" + fixed(o.height - 15.0) + "\" text-anchor=\"middle\">" +
       escape_xml(o.x_label) + "</text>\n";
  s += "<text x=\"15\" y=\"" + fixed(top + plot_h / 2) + "\" text-anchor=\"middle\" transform=\"rotate(-90 15 " +
       fixed(top + plot_h / 2) + ")\">" + escape_xml(o.y_label) + "</text>\n";
  s += "</svg>\n";
  return s;
}

}  // namespace isotet
