#include "lib/report/cutaway_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"
#include "lib/numerics/tet_measures.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace isotet {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBarMaxDeg = 70;  // the colour bar spans 0..70 degrees (regular tet: 70.53)
const char* const kFadeNote = "(surface faded)";

// ---------------------------------------------------------------------------------------------
// A 5 × 9 bitmap font (rows 0..6 body, 7..8 descenders), '#' = ink. Enough for titles, file
// names and the colour bar labels; characters not listed are drawn as '?'.
struct Glyph {
  const char* code;  // UTF-8 of the character
  const char* rows[9];
};

const Glyph kFont[] = {
    {" ", {}},
    {"!", {"..#..", "..#..", "..#..", "..#..", "..#..", ".....", "..#.."}},
    {"\"", {".#.#.", ".#.#."}},
    {"#", {".#.#.", ".#.#.", "#####", ".#.#.", "#####", ".#.#.", ".#.#."}},
    {"%", {"##...", "##..#", "...#.", "..#..", ".#...", "#..##", "...##"}},
    {"'", {"..#..", "..#.."}},
    {"(", {"...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."}},
    {")", {".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."}},
    {"*", {".....", "..#..", "#.#.#", ".###.", "#.#.#", "..#..", "....."}},
    {"+", {".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."}},
    {",", {".....", ".....", ".....", ".....", ".....", ".##..", "..#..", ".#..."}},
    {"-", {".....", ".....", ".....", "#####", ".....", ".....", "....."}},
    {".", {".....", ".....", ".....", ".....", ".....", ".##..", ".##.."}},
    {"/", {".....", "....#", "...#.", "..#..", ".#...", "#....", "....."}},
    {"0", {".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."}},
    {"1", {"..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {"2", {".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"}},
    {"3", {"#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."}},
    {"4", {"...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."}},
    {"5", {"#####", "#....", "####.", "....#", "....#", "#...#", ".###."}},
    {"6", {"..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."}},
    {"7", {"#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."}},
    {"8", {".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."}},
    {"9", {".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."}},
    {":", {".....", ".##..", ".##..", ".....", ".##..", ".##..", "....."}},
    {";", {".....", ".##..", ".##..", ".....", ".##..", "..#..", ".#..."}},
    {"<", {"...#.", "..#..", ".#...", "#....", ".#...", "..#..", "...#."}},
    {"=", {".....", ".....", "#####", ".....", "#####", ".....", "....."}},
    {">", {".#...", "..#..", "...#.", "....#", "...#.", "..#..", ".#..."}},
    {"?", {".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."}},
    {"[", {".###.", ".#...", ".#...", ".#...", ".#...", ".#...", ".###."}},
    {"]", {".###.", "...#.", "...#.", "...#.", "...#.", "...#.", ".###."}},
    {"_", {".....", ".....", ".....", ".....", ".....", ".....", ".....", "#####"}},
    {"\xC2\xB0", {".##..", "#..#.", "#..#.", ".##..", ".....", ".....", "....."}},
    {"\xE2\x89\xA4", {"...#.", "..#..", ".#...", "..#..", "...#.", ".....", ".####"}},  // ≤
    {"\xE2\x89\xA5", {".#...", "..#..", "...#.", "..#..", ".#...", ".....", "####."}},  // ≥
    {"\xC2\xB7", {".....", ".....", ".....", ".##..", ".##..", ".....", "....."}},      // ·
    {"\xE2\x80\x93", {".....", ".....", ".....", "#####", ".....", ".....", "....."}},  // –
    {"\xE2\x80\x94", {".....", ".....", ".....", "#####", ".....", ".....", "....."}},  // —
    {"A", {".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {"B", {"####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."}},
    {"C", {".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."}},
    {"D", {"###..", "#..#.", "#...#", "#...#", "#...#", "#..#.", "###.."}},
    {"E", {"#####", "#....", "#....", "####.", "#....", "#....", "#####"}},
    {"F", {"#####", "#....", "#....", "####.", "#....", "#....", "#...."}},
    {"G", {".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"}},
    {"H", {"#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {"I", {".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {"J", {"..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."}},
    {"K", {"#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"}},
    {"L", {"#....", "#....", "#....", "#....", "#....", "#....", "#####"}},
    {"M", {"#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"}},
    {"N", {"#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"}},
    {"O", {".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {"P", {"####.", "#...#", "#...#", "####.", "#....", "#....", "#...."}},
    {"Q", {".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"}},
    {"R", {"####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"}},
    {"S", {".####", "#....", "#....", ".###.", "....#", "....#", "####."}},
    {"T", {"#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
    {"U", {"#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {"V", {"#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
    {"W", {"#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."}},
    {"X", {"#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"}},
    {"Y", {"#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."}},
    {"Z", {"#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"}},
    {"a", {".....", ".....", ".###.", "....#", ".####", "#...#", ".####"}},
    {"b", {"#....", "#....", "#.##.", "##..#", "#...#", "#...#", "####."}},
    {"c", {".....", ".....", ".###.", "#....", "#....", "#...#", ".###."}},
    {"d", {"....#", "....#", ".##.#", "#..##", "#...#", "#...#", ".####"}},
    {"e", {".....", ".....", ".###.", "#...#", "#####", "#....", ".###."}},
    {"f", {"..##.", ".#..#", ".#...", "###..", ".#...", ".#...", ".#..."}},
    {"g", {".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", ".###."}},
    {"h", {"#....", "#....", "#.##.", "##..#", "#...#", "#...#", "#...#"}},
    {"i", {"..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."}},
    {"j", {"...#.", ".....", "..##.", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."}},
    {"k", {"#....", "#....", "#..#.", "#.#..", "##...", "#.#..", "#..#."}},
    {"l", {".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {"m", {".....", ".....", "##.#.", "#.#.#", "#.#.#", "#.#.#", "#.#.#"}},
    {"n", {".....", ".....", "#.##.", "##..#", "#...#", "#...#", "#...#"}},
    {"o", {".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."}},
    {"p", {".....", ".....", "####.", "#...#", "#...#", "#...#", "####.", "#....", "#...."}},
    {"q", {".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", "....#"}},
    {"r", {".....", ".....", "#.##.", "##..#", "#....", "#....", "#...."}},
    {"s", {".....", ".....", ".####", "#....", ".###.", "....#", "####."}},
    {"t", {".#...", ".#...", "###..", ".#...", ".#...", ".#..#", "..##."}},
    {"u", {".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#"}},
    {"v", {".....", ".....", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
    {"w", {".....", ".....", "#...#", "#...#", "#.#.#", "#.#.#", ".#.#."}},
    {"x", {".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#"}},
    {"y", {".....", ".....", "#...#", "#...#", "#...#", "#...#", ".####", "....#", ".###."}},
    {"z", {".....", ".....", "#####", "...#.", "..#..", ".#...", "#####"}},
};

const Glyph& glyph_at(const std::string& text, std::size_t& i) {
  for (const Glyph& g : kFont) {
    const std::size_t n = std::strlen(g.code);
    if (text.compare(i, n, g.code) == 0) {
      i += n;
      return g;
    }
  }
  // Unknown: skip one UTF-8 character, draw '?'.
  ++i;
  while (i < text.size() && (static_cast<unsigned char>(text[i]) & 0xC0) == 0x80) ++i;
  for (const Glyph& g : kFont)
    if (std::strcmp(g.code, "?") == 0) return g;
  return kFont[0];
}

int text_width(const std::string& text, int scale) {
  int n = 0;
  for (std::size_t i = 0; i < text.size();) {
    glyph_at(text, i);
    ++n;
  }
  return n * 6 * scale;
}

using Rgb = std::array<std::uint8_t, 3>;

struct Canvas {
  int width, height;
  std::vector<std::uint8_t>& rgb;
  void put(int x, int y, const Rgb& c) {
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    std::uint8_t* p = &rgb[(std::size_t(y) * width + x) * 3];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }
  void fill(int x0, int y0, int x1, int y1, const Rgb& c) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) put(x, y, c);
  }
  // Text with its top-left corner at (x, y).
  void text(int x, int y, const std::string& s, int scale, const Rgb& c) {
    for (std::size_t i = 0; i < s.size();) {
      const Glyph& g = glyph_at(s, i);
      for (int r = 0; r < 9; ++r) {
        if (!g.rows[r]) continue;
        for (int k = 0; k < 5; ++k)
          if (g.rows[r][k] == '#') fill(x + k * scale, y + r * scale, x + (k + 1) * scale, y + (r + 1) * scale, c);
      }
      x += 6 * scale;
    }
  }
};

// ---------------------------------------------------------------------------------------------

struct ExposedFace {
  std::array<int, 3> v;  // oriented away from its tet
  int tet;
  bool on_boundary;  // a face of the whole mesh's boundary (not of the cut)
};

struct Layout {
  int font = 1;                       // font scale
  int margin = 8;
  int title_lines = 0;
  int bar_x0 = 0, bar_x1 = 0, bar_y0 = 0, bar_y1 = 0;  // colour bar rectangle
  int legend_x = 0, legend_y = 0;
  int tick_step = 10;  // degrees between labelled ticks
  bool note = false;   // "surface faded" under the legend
  double region_x0 = 0, region_y0 = 0, region_x1 = 0, region_y1 = 0;  // picture area
};

// Everything both writers need: the faces facing the viewer, projected to the supersampled grid.
struct Scene {
  int W = 0, H = 0, s = 1;         // output size and supersampling
  Layout layout;
  std::vector<double> min_dihedral;  // per tet
  std::vector<ExposedFace> faces;    // front-facing exposed faces
  std::vector<std::array<double, 3>> sx, sy, depth;  // per face, per corner: samples, depth (larger = nearer)
  std::vector<Rgb> colour;           // per face: shaded colour
  std::vector<int> labels;           // by_region: the labels present, ascending
  CutawayImage stats;
};

// by_region's legend along the bottom: "region", then a swatch and the label per region, as many
// as fit before the right margin (the rest counted as "+N").
struct LegendEntry {
  int x = 0;  // swatch's left edge
  std::string text;
  Rgb colour{};
};

std::vector<LegendEntry> region_legend(const Layout& l, const std::vector<int>& labels, int width, int& text_x,
                                       std::string& rest) {
  const int f = l.font;
  std::vector<LegendEntry> out;
  int x = l.legend_x + text_width("region", f) + 10 * f;
  text_x = x;
  rest.clear();
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const std::string text = std::to_string(labels[i]);
    const int w = 10 * f + 3 * f + text_width(text, f) + 8 * f;
    const std::string more = "+" + std::to_string(labels.size() - i);
    if (x + w > width - l.margin - (i + 1 < labels.size() ? text_width(more, f) : 0)) {
      rest = more;
      break;
    }
    out.push_back({x, text, region_colour(i)});
    x += w;
  }
  text_x = x;
  return out;
}

std::string deg_label(int deg) { return std::to_string(deg) + "\xC2\xB0"; }

void check_options(const CutawayViewOptions& o) {
  if (o.axis < 0 || o.axis > 2) throw InputError("cut-away view: axis must be 0, 1 or 2 (x, y, z)");
  if (!std::isnan(o.offset) && !(o.offset >= 0 && o.offset <= 1))
    throw InputError("cut-away view: plane offset must be a fraction in [0, 1]");
  if (o.up_axis < -1 || o.up_axis > 2) throw InputError("cut-away view: up axis must be -1, 0, 1 or 2");
  if (o.up_axis == o.axis) throw InputError("cut-away view: the up axis cannot be the plane normal");
  if (!(std::abs(o.azimuth_deg) <= 89)) throw InputError("cut-away view: azimuth must be in [-89, 89] degrees");
  if (!(std::abs(o.elevation_deg) <= 89)) throw InputError("cut-away view: elevation must be in [-89, 89] degrees");
  if (o.width < 64 || o.width > 8192 || o.height < 64 || o.height > 8192)
    throw InputError("cut-away view: width and height must be in 64..8192 pixels");
  if (o.supersample < 1 || o.supersample > 4) throw InputError("cut-away view: supersample must be in 1..4");
  if (!std::isfinite(o.bad_deg) || !std::isfinite(o.good_deg) || !(o.good_deg > o.bad_deg))
    throw InputError("cut-away view: good_deg must be greater than bad_deg");
  if (!(o.surface_fade >= 0 && o.surface_fade <= 1))
    throw InputError("cut-away view: surface fade must be in [0, 1]");
  if (!(o.edge_width_px >= 0 && o.edge_width_px <= 8))
    throw InputError("cut-away view: edge width must be in [0, 8] pixels");
}

Layout make_layout(const CutawayViewOptions& o) {
  Layout l;
  l.font = std::max(1, int(std::lround(std::min(o.width / 1.333, double(o.height)) / 400.0)));
  const int f = l.font;
  l.margin = 8 * f;
  for (std::size_t i = 0; !o.title.empty();) {
    ++l.title_lines;
    i = o.title.find('\n', i);
    if (i == std::string::npos) break;
    ++i;
  }
  // Colour bar along the bottom: "min dihedral angle" then the bar, tick labels under it.
  const int bar_h = 10 * f;
  l.bar_y1 = o.height - l.margin - 12 * f;
  l.bar_y0 = l.bar_y1 - bar_h;
  const std::string legend = "min dihedral angle";
  l.legend_x = l.margin;
  l.legend_y = l.bar_y0 + (bar_h - 7 * f) / 2;
  l.bar_x0 = l.legend_x + text_width(legend, f) + 10 * f;
  l.bar_x1 = std::max(l.bar_x0 + 40, std::min(o.width - l.margin - 12 * f, l.bar_x0 + 420 * f));
  // Tick labels every 10 degrees if they fit, else every 20 or 70.
  const double per_10 = (l.bar_x1 - l.bar_x0) / (kBarMaxDeg / 10);
  const int label_w = text_width("70\xC2\xB0", f) + 6 * f;
  l.tick_step = per_10 >= label_w ? 10 : 2 * per_10 >= label_w ? 20 : 70;
  l.note = o.surface_fade > 0 && text_width(kFadeNote, f) <= l.bar_x0 - l.legend_x;
  l.region_x0 = l.margin;
  l.region_x1 = o.width - l.margin;
  l.region_y0 = l.margin + l.title_lines * 11 * f + (l.title_lines ? 4 * f : 0);
  l.region_y1 = l.bar_y0 - 6 * f;
  if (l.region_y1 - l.region_y0 < 16) l.region_y1 = l.region_y0 + 16;
  return l;
}

Scene build_scene(const TetMesh& mesh, const CutawayViewOptions& o) {
  check_options(o);
  if (mesh.tets.empty()) throw InputError("cut-away view: the mesh has no tets");
  Scene sc;
  sc.W = o.width;
  sc.H = o.height;
  sc.s = o.supersample;
  sc.layout = make_layout(o);
  const std::size_t T = mesh.tets.size();
  check_allocation(double(T), 4 * sizeof(ExposedFace) + 64, "cut-away view faces");
  if (o.by_region) {
    if (mesh.tet_labels.size() != T)
      throw InputError("cut-away view: colouring by region needs one label per tet (a multi-label mesh, e.g. tetmesh --labels)");
    sc.labels = mesh.tet_labels;
    std::sort(sc.labels.begin(), sc.labels.end());
    sc.labels.erase(std::unique(sc.labels.begin(), sc.labels.end()), sc.labels.end());
  }

  // Per-tet quality and orientation.
  sc.min_dihedral.assign(T, 0);
  std::vector<signed char> inverted(T, 0);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t t = 0; t < std::ptrdiff_t(T); ++t) {
    const auto& q = mesh.tets[t];
    const TetShape shape = tet_shape(mesh.vertices[q[0]], mesh.vertices[q[1]], mesh.vertices[q[2]], mesh.vertices[q[3]]);
    sc.min_dihedral[t] = shape.min_dihedral_deg;
    inverted[t] = shape.six_signed_volume < 0;
  }
  report(o.progress, "view-faces", 0.2);

  // Plane.
  const int a = o.axis;
  Eigen::Vector3d n = Eigen::Vector3d::Unit(a);
  if (o.flip) n = -n;
  Eigen::Vector3d centroid_sum = Eigen::Vector3d::Zero();
  for (const auto& q : mesh.tets)
    centroid_sum += 0.25 * (mesh.vertices[q[0]] + mesh.vertices[q[1]] + mesh.vertices[q[2]] + mesh.vertices[q[3]]);
  Eigen::Vector3d p = centroid_sum / double(T);
  if (!std::isnan(o.offset)) {
    double lo = mesh.vertices[0][a], hi = lo;
    for (const auto& v : mesh.vertices) {
      lo = std::min(lo, v[a]);
      hi = std::max(hi, v[a]);
    }
    p[a] = lo + o.offset * (hi - lo);
  }
  sc.stats.plane_point = p;
  sc.stats.plane_normal = n;
  const double plane = n.dot(p);
  std::vector<char> kept(T, 0);
  for (std::size_t t = 0; t < T; ++t) {
    const auto& q = mesh.tets[t];
    const Eigen::Vector3d c =
        0.25 * (mesh.vertices[q[0]] + mesh.vertices[q[1]] + mesh.vertices[q[2]] + mesh.vertices[q[3]]);
    if (n.dot(c) <= plane) {
      kept[t] = 1;
      ++sc.stats.kept_tets;
      if (sc.min_dihedral[t] <= o.bad_deg) ++sc.stats.bad_tets;
    }
  }

  // Exposed faces: sort (sorted triple, tet, local face) and keep the keys used once.
  struct Key {
    std::array<int, 3> sorted;
    int tet, face;
  };
  std::vector<Key> keys;
  keys.reserve(4 * T);
  for (std::size_t t = 0; t < T; ++t) {
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> k = {mesh.tets[t][kTetFaces[f][0]], mesh.tets[t][kTetFaces[f][1]], mesh.tets[t][kTetFaces[f][2]]};
      std::sort(k.begin(), k.end());
      keys.push_back({k, int(t), f});
    }
  }
  std::sort(keys.begin(), keys.end(), [](const Key& x, const Key& y) {
    if (x.sorted != y.sorted) return x.sorted < y.sorted;
    if (x.tet != y.tet) return x.tet < y.tet;
    return x.face < y.face;
  });
  // A face is exposed when exactly one of the tets using it is kept; it is on the mesh boundary
  // when that tet is its only user.
  std::vector<ExposedFace> exposed;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j].sorted == keys[i].sorted) ++j;
    std::size_t kept_users = 0, which = i;
    for (std::size_t m = i; m < j; ++m)
      if (kept[keys[m].tet]) {
        ++kept_users;
        which = m;
      }
    if (kept_users == 1) {
      const Key& k = keys[which];
      const auto& q = mesh.tets[k.tet];
      ExposedFace e{{q[kTetFaces[k.face][0]], q[kTetFaces[k.face][1]], q[kTetFaces[k.face][2]]}, k.tet, j == i + 1};
      if (inverted[k.tet]) std::swap(e.v[1], e.v[2]);
      exposed.push_back(e);
    }
    i = j;
  }
  std::sort(exposed.begin(), exposed.end(), [](const ExposedFace& x, const ExposedFace& y) {
    return x.tet != y.tet ? x.tet < y.tet : x.v < y.v;
  });
  sc.stats.exposed_faces = exposed.size();
  keys.clear();
  keys.shrink_to_fit();
  report(o.progress, "view-faces", 0.6);

  // Camera.
  const int up_axis = o.up_axis >= 0 ? o.up_axis : (a == 1 ? 2 : 1);
  Eigen::Vector3d u = Eigen::Vector3d::Unit(up_axis);
  u = (u - u.dot(n) * n).normalized();
  const Eigen::Vector3d side = u.cross(n);
  const double az = o.azimuth_deg * kPi / 180, el = o.elevation_deg * kPi / 180;
  const Eigen::Vector3d e = (std::cos(el) * (std::cos(az) * n + std::sin(az) * side) + std::sin(el) * u).normalized();
  const Eigen::Vector3d right = u.cross(e).normalized();
  const Eigen::Vector3d up = e.cross(right);
  const Eigen::Vector3d light = (e + 0.6 * up - 0.4 * right).normalized();

  // Fit the kept tets' vertices into the picture area.
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const ExposedFace& f : exposed)
    for (int v : f.v) {
      const double x = mesh.vertices[v].dot(right), y = mesh.vertices[v].dot(up);
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
      ymin = std::min(ymin, y);
      ymax = std::max(ymax, y);
    }
  const Layout& l = sc.layout;
  const double rw = l.region_x1 - l.region_x0, rh = l.region_y1 - l.region_y0;
  double scale = 1;
  if (!exposed.empty()) {
    const double dx = xmax - xmin, dy = ymax - ymin, tiny = 1e-12 * std::max(dx, dy);
    if (std::max(dx, dy) > 0) scale = std::min(rw / std::max(dx, tiny), rh / std::max(dy, tiny));
  }
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  const double ox = 0.5 * (l.region_x0 + l.region_x1), oy = 0.5 * (l.region_y0 + l.region_y1);

  for (const ExposedFace& f : exposed) {
    const Eigen::Vector3d& A = mesh.vertices[f.v[0]];
    const Eigen::Vector3d& B = mesh.vertices[f.v[1]];
    const Eigen::Vector3d& C = mesh.vertices[f.v[2]];
    Eigen::Vector3d normal = (B - A).cross(C - A);
    const double len = normal.norm();
    if (!(len > 0)) continue;
    normal /= len;
    if (!(normal.dot(e) > 0)) continue;  // turned away from the viewer
    std::array<double, 3> X, Y, Z;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& P = mesh.vertices[f.v[k]];
      X[k] = (ox + (P.dot(right) - cx) * scale) * sc.s;
      Y[k] = (oy - (P.dot(up) - cy) * scale) * sc.s;
      Z[k] = P.dot(e);
    }
    const double shade = 0.55 + 0.45 * std::max(0.0, normal.dot(light));
    Rgb base;
    double fade;
    if (o.by_region) {
      const int label = mesh.tet_labels[std::size_t(f.tet)];
      base = region_colour(std::size_t(std::lower_bound(sc.labels.begin(), sc.labels.end(), label) - sc.labels.begin()));
      fade = f.on_boundary ? o.surface_fade : 0;
    } else {
      base = quality_colour(sc.min_dihedral[f.tet], o.bad_deg, o.good_deg);
      fade = f.on_boundary && !(sc.min_dihedral[f.tet] <= o.bad_deg) ? o.surface_fade : 0;
    }
    Rgb c;
    for (int k = 0; k < 3; ++k)
      c[k] = std::uint8_t(std::lround(std::min(255.0, ((1 - fade) * base[k] + fade * 236) * shade)));
    sc.faces.push_back(f);
    sc.sx.push_back(X);
    sc.sy.push_back(Y);
    sc.depth.push_back(Z);
    sc.colour.push_back(c);
  }
  report(o.progress, "view-faces", 1);
  return sc;
}

// Z-buffer of face ids on the supersampled grid (−1 = background). Rows are rasterised in
// bands, each band by one thread over the faces touching it in face order; the winner of a
// sample is the nearest face, ties to the lower index, so the result does not depend on threads.
std::vector<int> rasterise_ids(const Scene& sc, const ProgressFn& progress) {
  const int SW = sc.W * sc.s, SH = sc.H * sc.s;
  check_allocation(double(SW) * SH, sizeof(int) + sizeof(float), "cut-away view buffers");
  std::vector<int> id(std::size_t(SW) * SH, -1);
  std::vector<float> zbuf(std::size_t(SW) * SH, -std::numeric_limits<float>::infinity());
  const int band = 32;
  const int bands = (SH + band - 1) / band;
  std::vector<std::vector<int>> binned(bands);
  for (std::size_t f = 0; f < sc.faces.size(); ++f) {
    const double y0 = std::min({sc.sy[f][0], sc.sy[f][1], sc.sy[f][2]});
    const double y1 = std::max({sc.sy[f][0], sc.sy[f][1], sc.sy[f][2]});
    const int b0 = std::max(0, int(std::floor(y0)) / band), b1 = std::min(bands - 1, int(std::ceil(y1)) / band);
    for (int b = b0; b <= b1; ++b) binned[b].push_back(int(f));
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (int b = 0; b < bands; ++b) {
    const int row0 = b * band, row1 = std::min(SH, row0 + band);
    for (int f : binned[b]) {
      const auto& X = sc.sx[f];
      const auto& Y = sc.sy[f];
      const auto& Z = sc.depth[f];
      double area = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
      if (area == 0) continue;
      const double sign = area > 0 ? 1 : -1;
      area *= sign;
      const int x0 = std::max(0, int(std::floor(std::min({X[0], X[1], X[2]}))));
      const int x1 = std::min(SW - 1, int(std::ceil(std::max({X[0], X[1], X[2]}))));
      const int y0 = std::max(row0, int(std::floor(std::min({Y[0], Y[1], Y[2]}))));
      const int y1 = std::min(row1 - 1, int(std::ceil(std::max({Y[0], Y[1], Y[2]}))));
      for (int y = y0; y <= y1; ++y) {
        const double py = y + 0.5;
        for (int x = x0; x <= x1; ++x) {
          const double px = x + 0.5;
          const double w0 = sign * ((X[2] - X[1]) * (py - Y[1]) - (Y[2] - Y[1]) * (px - X[1]));
          const double w1 = sign * ((X[0] - X[2]) * (py - Y[2]) - (Y[0] - Y[2]) * (px - X[2]));
          const double w2 = sign * ((X[1] - X[0]) * (py - Y[0]) - (Y[1] - Y[0]) * (px - X[0]));
          if (w0 < 0 || w1 < 0 || w2 < 0) continue;
          const float z = float((w0 * Z[0] + w1 * Z[1] + w2 * Z[2]) / area);
          const std::size_t i = std::size_t(y) * SW + x;
          if (z > zbuf[i] || (z == zbuf[i] && f < id[i])) {
            zbuf[i] = z;
            id[i] = f;
          }
        }
      }
    }
  }
  report(progress, "view-raster", 0.5);
  return id;
}

void draw_region_legend_png(Canvas& cv, const Layout& l, const std::vector<int>& labels) {
  const int f = l.font;
  const Rgb ink = {30, 30, 30};
  cv.text(l.legend_x, l.legend_y, "region", f, ink);
  int end_x = 0;
  std::string rest;
  for (const LegendEntry& e : region_legend(l, labels, cv.width, end_x, rest)) {
    cv.fill(e.x - 1, l.bar_y0 - 1, e.x + 10 * f + 1, l.bar_y1 + 1, ink);
    cv.fill(e.x, l.bar_y0, e.x + 10 * f, l.bar_y1, e.colour);
    cv.text(e.x + 13 * f, l.legend_y, e.text, f, ink);
  }
  if (!rest.empty()) cv.text(end_x, l.legend_y, rest, f, ink);
}

void draw_colour_bar_png(Canvas& cv, const Layout& l, const CutawayViewOptions& o) {
  const int f = l.font;
  const Rgb ink = {30, 30, 30};
  cv.text(l.legend_x, l.legend_y, "min dihedral angle", f, ink);
  if (l.note) cv.text(l.legend_x, l.bar_y1 + 4 * f, kFadeNote, f, {110, 110, 110});
  const int w = l.bar_x1 - l.bar_x0;
  for (int x = l.bar_x0; x < l.bar_x1; ++x) {
    const double deg = (x - l.bar_x0 + 0.5) / w * kBarMaxDeg;
    cv.fill(x, l.bar_y0, x + 1, l.bar_y1, quality_colour(deg, o.bad_deg, o.good_deg));
  }
  // Frame and ticks every 10 degrees.
  cv.fill(l.bar_x0 - 1, l.bar_y0 - 1, l.bar_x1 + 1, l.bar_y0, ink);
  cv.fill(l.bar_x0 - 1, l.bar_y1, l.bar_x1 + 1, l.bar_y1 + 1, ink);
  cv.fill(l.bar_x0 - 1, l.bar_y0, l.bar_x0, l.bar_y1, ink);
  cv.fill(l.bar_x1, l.bar_y0, l.bar_x1 + 1, l.bar_y1, ink);
  for (int deg = 0; deg <= int(kBarMaxDeg); deg += l.tick_step) {
    const int x = l.bar_x0 + int(std::lround(deg / kBarMaxDeg * w));
    cv.fill(x - (f > 1 ? 1 : 0), l.bar_y1, x + 1, l.bar_y1 + 3 * f, ink);
    const std::string label = deg_label(deg);
    cv.text(x - text_width(label, f) / 2 + f, l.bar_y1 + 4 * f, label, f, ink);
  }
}

std::string hex(const Rgb& c) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c[0], c[1], c[2]);
  return b;
}

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", x);
  return b;
}

Rgb darker(const Rgb& c) {
  return {std::uint8_t(c[0] * 0.45), std::uint8_t(c[1] * 0.45), std::uint8_t(c[2] * 0.45)};
}

}  // namespace

std::array<std::uint8_t, 3> region_colour(std::size_t rank) {
  // Matplotlib's tab20 order (dark then light of each hue): neighbours in rank stay distinct.
  static const std::uint8_t palette[20][3] = {
      {31, 119, 180},  {255, 127, 14},  {44, 160, 44},   {214, 39, 40},   {148, 103, 189},
      {140, 86, 75},   {227, 119, 194}, {127, 127, 127}, {188, 189, 34},  {23, 190, 207},
      {174, 199, 232}, {255, 187, 120}, {152, 223, 138}, {255, 152, 150}, {197, 176, 213},
      {196, 156, 148}, {247, 182, 210}, {199, 199, 199}, {219, 219, 141}, {158, 218, 229}};
  const auto& c = palette[rank % 20];
  return {c[0], c[1], c[2]};
}

std::array<std::uint8_t, 3> quality_colour(double deg, double bad_deg, double good_deg) {
  static const double stops[5][3] = {
      {215, 40, 40}, {245, 140, 40}, {240, 215, 60}, {100, 190, 90}, {60, 120, 210}};
  double t = (deg - bad_deg) / (good_deg - bad_deg);
  if (!(t > 0)) t = 0;  // NaN → bad
  if (t > 1) t = 1;
  const double x = t * 4;
  const int i = std::min(3, int(x));
  const double w = x - i;
  std::array<std::uint8_t, 3> c;
  for (int k = 0; k < 3; ++k) c[k] = std::uint8_t(std::lround(stops[i][k] + w * (stops[i + 1][k] - stops[i][k])));
  return c;
}

CutawayImage render_cutaway(const TetMesh& mesh, const CutawayViewOptions& o) {
  Scene sc = build_scene(mesh, o);
  const std::vector<int> id = rasterise_ids(sc, o.progress);
  const int s = sc.s, SW = sc.W * s;
  const double half = 0.5 * o.edge_width_px * s;  // line half width in samples
  CutawayImage img = sc.stats;
  img.width = sc.W;
  img.height = sc.H;
  img.rgb.assign(std::size_t(sc.W) * sc.H * 3, 255);
  std::vector<char> drawn(sc.faces.size(), 0);
  std::vector<double> inv_len(sc.faces.size() * 3);
  for (std::size_t f = 0; f < sc.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = (k + 1) % 3, b = (k + 2) % 3;
      inv_len[3 * f + k] = 1 / std::hypot(sc.sx[f][b] - sc.sx[f][a], sc.sy[f][b] - sc.sy[f][a]);
    }
#pragma omp parallel for schedule(static)
  for (int y = 0; y < sc.H; ++y) {
    for (int x = 0; x < sc.W; ++x) {
      int sum[3] = {0, 0, 0};
      for (int j = 0; j < s; ++j)
        for (int i = 0; i < s; ++i) {
          const int sxp = x * s + i, syp = y * s + j;
          const int f = id[std::size_t(syp) * SW + sxp];
          if (f < 0) {
            for (int k = 0; k < 3; ++k) sum[k] += 255;
            continue;
          }
          const Rgb& c = sc.colour[f];
          double alpha = 0;
          if (half > 0) {
            const double px = sxp + 0.5, py = syp + 0.5;
            const auto& X = sc.sx[f];
            const auto& Y = sc.sy[f];
            double d = 1e300;
            for (int k = 0; k < 3; ++k) {
              const int a = (k + 1) % 3, b = (k + 2) % 3;
              const double cross = (X[b] - X[a]) * (py - Y[a]) - (Y[b] - Y[a]) * (px - X[a]);
              d = std::min(d, std::abs(cross) * inv_len[3 * f + k]);
            }
            alpha = std::clamp(half + 0.5 - d, 0.0, 1.0);
          }
          const Rgb dark = darker(c);
          for (int k = 0; k < 3; ++k) sum[k] += int(std::lround(c[k] + alpha * (dark[k] - c[k])));
        }
      const int n = s * s;
      std::uint8_t* p = &img.rgb[(std::size_t(y) * sc.W + x) * 3];
      for (int k = 0; k < 3; ++k) p[k] = std::uint8_t((sum[k] + n / 2) / n);
    }
  }
  for (int f : id)
    if (f >= 0) drawn[f] = 1;
  img.drawn_faces = std::size_t(std::count(drawn.begin(), drawn.end(), 1));

  Canvas cv{img.width, img.height, img.rgb};
  const Layout& l = sc.layout;
  std::size_t line_start = 0;
  for (int line = 0; line < l.title_lines; ++line) {
    std::size_t end = o.title.find('\n', line_start);
    if (end == std::string::npos) end = o.title.size();
    cv.text(l.margin, l.margin + line * 11 * l.font, o.title.substr(line_start, end - line_start), l.font,
            {30, 30, 30});
    line_start = end + 1;
  }
  if (o.by_region) draw_region_legend_png(cv, l, sc.labels);
  else draw_colour_bar_png(cv, l, o);
  report(o.progress, "view-raster", 1);
  return img;
}

std::string cutaway_svg(const TetMesh& mesh, const CutawayViewOptions& o, CutawayImage* stats) {
  Scene sc = build_scene(mesh, o);
  const std::vector<int> id = rasterise_ids(sc, o.progress);
  std::vector<char> visible(sc.faces.size(), 0);
  for (int f : id)
    if (f >= 0) visible[f] = 1;
  std::vector<int> order;
  for (std::size_t f = 0; f < sc.faces.size(); ++f)
    if (visible[f]) order.push_back(int(f));
  std::vector<double> key(sc.faces.size());
  for (int f : order) key[f] = sc.depth[f][0] + sc.depth[f][1] + sc.depth[f][2];
  std::sort(order.begin(), order.end(), [&](int x, int y) { return key[x] != key[y] ? key[x] < key[y] : x < y; });
  if (stats) {
    *stats = sc.stats;
    stats->width = sc.W;
    stats->height = sc.H;
    stats->drawn_faces = order.size();
  }

  const Layout& l = sc.layout;
  const int fs = l.font;
  const double inv_s = 1.0 / sc.s;
  std::string out;
  out.reserve(order.size() * 90 + 4096);
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(sc.W) + "\" height=\"" +
         std::to_string(sc.H) + "\" viewBox=\"0 0 " + std::to_string(sc.W) + " " + std::to_string(sc.H) +
         "\" font-family=\"sans-serif\" font-size=\"" + std::to_string(10 * fs) + "\">\n";
  out += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  out += "<g stroke-width=\"" + num(o.edge_width_px) + "\" stroke-linejoin=\"round\">\n";
  for (int f : order) {
    const Rgb& c = sc.colour[f];
    out += "<polygon points=\"";
    for (int k = 0; k < 3; ++k) {
      if (k) out += ' ';
      out += num(sc.sx[f][k] * inv_s) + "," + num(sc.sy[f][k] * inv_s);
    }
    out += "\" fill=\"" + hex(c) + "\"";
    if (o.edge_width_px > 0) out += " stroke=\"" + hex(darker(c)) + "\"";
    out += "/>\n";
  }
  out += "</g>\n";
  std::size_t line_start = 0;
  for (int line = 0; line < l.title_lines; ++line) {
    std::size_t end = o.title.find('\n', line_start);
    if (end == std::string::npos) end = o.title.size();
    out += "<text x=\"" + std::to_string(l.margin) + "\" y=\"" + std::to_string(l.margin + line * 11 * fs + 8 * fs) +
           "\" fill=\"#1e1e1e\">" + xml_escape(o.title.substr(line_start, end - line_start)) + "</text>\n";
    line_start = end + 1;
  }
  if (o.by_region) {  // the region legend: swatches and labels
    out += "<text x=\"" + std::to_string(l.legend_x) + "\" y=\"" + std::to_string(l.legend_y + 7 * fs) +
           "\" fill=\"#1e1e1e\">region</text>\n";
    int end_x = 0;
    std::string rest;
    for (const LegendEntry& e : region_legend(l, sc.labels, sc.W, end_x, rest)) {
      out += "<rect x=\"" + std::to_string(e.x) + "\" y=\"" + std::to_string(l.bar_y0) + "\" width=\"" +
             std::to_string(10 * fs) + "\" height=\"" + std::to_string(l.bar_y1 - l.bar_y0) + "\" fill=\"" + hex(e.colour) +
             "\" stroke=\"#1e1e1e\"/>\n";
      out += "<text x=\"" + std::to_string(e.x + 13 * fs) + "\" y=\"" + std::to_string(l.legend_y + 7 * fs) +
             "\" fill=\"#1e1e1e\">" + e.text + "</text>\n";
    }
    if (!rest.empty())
      out += "<text x=\"" + std::to_string(end_x) + "\" y=\"" + std::to_string(l.legend_y + 7 * fs) +
             "\" fill=\"#1e1e1e\">" + rest + "</text>\n";
    out += "</svg>\n";
    return out;
  }
  // Colour bar: a gradient with the colour map's stops placed on 0..kBarMaxDeg.
  out += "<defs><linearGradient id=\"quality\" x1=\"0\" x2=\"1\" y1=\"0\" y2=\"0\">\n";
  for (int i = 0; i <= 70; ++i) {
    const double deg = i * kBarMaxDeg / 70;
    out += "<stop offset=\"" + num(100.0 * i / 70) + "%\" stop-color=\"" + hex(quality_colour(deg, o.bad_deg, o.good_deg)) +
           "\"/>\n";
  }
  out += "</linearGradient></defs>\n";
  out += "<text x=\"" + std::to_string(l.legend_x) + "\" y=\"" + std::to_string(l.legend_y + 7 * fs) +
         "\" fill=\"#1e1e1e\">min dihedral angle</text>\n";
  if (l.note)
    out += "<text x=\"" + std::to_string(l.legend_x) + "\" y=\"" + std::to_string(l.bar_y1 + 12 * fs) +
           "\" fill=\"#6e6e6e\">" + kFadeNote + "</text>\n";
  out += "<rect x=\"" + std::to_string(l.bar_x0) + "\" y=\"" + std::to_string(l.bar_y0) + "\" width=\"" +
         std::to_string(l.bar_x1 - l.bar_x0) + "\" height=\"" + std::to_string(l.bar_y1 - l.bar_y0) +
         "\" fill=\"url(#quality)\" stroke=\"#1e1e1e\"/>\n";
  for (int deg = 0; deg <= int(kBarMaxDeg); deg += l.tick_step) {
    const double x = l.bar_x0 + deg / kBarMaxDeg * (l.bar_x1 - l.bar_x0);
    out += "<line x1=\"" + num(x) + "\" x2=\"" + num(x) + "\" y1=\"" + std::to_string(l.bar_y1) + "\" y2=\"" +
           std::to_string(l.bar_y1 + 3 * fs) + "\" stroke=\"#1e1e1e\"/>\n";
    out += "<text x=\"" + num(x) + "\" y=\"" + std::to_string(l.bar_y1 + 12 * fs) +
           "\" text-anchor=\"middle\" fill=\"#1e1e1e\">" + deg_label(deg) + "</text>\n";
  }
  out += "</svg>\n";
  return out;
}

std::vector<std::uint8_t> encode_png(const CutawayImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != std::size_t(image.width) * std::size_t(image.height) * 3)
    throw InputError("encode_png: the image buffer does not match its width and height");
  // stb picks a filter per row; flat-shaded pictures often compress better unfiltered (dragon demo:
  // 290 KB against 322 KB), so for pictures up to 4 Mpixel both are tried and the smaller kept.
  auto sink = [](void* context, void* data, int size) {
    auto* out = static_cast<std::vector<std::uint8_t>*>(context);
    const auto* p = static_cast<const std::uint8_t*>(data);
    out->insert(out->end(), p, p + size);
  };
  stbi_write_png_compression_level = 9;
  std::vector<std::uint8_t> best;
  const bool try_all = double(image.width) * image.height <= 4e6;
  for (int filter : {-1, 0}) {
    if (filter == 0 && !try_all) break;
    stbi_write_force_png_filter = filter;
    std::vector<std::uint8_t> bytes;
    if (!stbi_write_png_to_func(sink, &bytes, image.width, image.height, 3, image.rgb.data(), image.width * 3))
      throw ResourceError("encode_png: the PNG encoder failed (out of memory?)");
    if (best.empty() || bytes.size() < best.size()) best.swap(bytes);
  }
  stbi_write_force_png_filter = -1;
  return best;
}

void parse_view_plane(const std::string& text, CutawayViewOptions& o) {
  std::string s = text;
  bool flip = false;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) {
    flip = s[0] == '-';
    s.erase(0, 1);
  }
  const std::string bad = "--view-plane: expected x, y or z, optionally with a leading - and :FRACTION in [0, 1] (e.g. "
                          "-y:0.4), got '" + text + "'";
  if (s.empty() || (s[0] != 'x' && s[0] != 'y' && s[0] != 'z')) throw InputError(bad);
  const int axis = s[0] - 'x';
  double offset = std::numeric_limits<double>::quiet_NaN();
  if (s.size() > 1) {
    if (s[1] != ':' || s.size() == 2) throw InputError(bad);
    const std::string number = s.substr(2);
    char* end = nullptr;
    offset = std::strtod(number.c_str(), &end);
    if (end != number.c_str() + number.size() || !(offset >= 0 && offset <= 1)) throw InputError(bad);
  }
  o.axis = axis;
  o.flip = flip;
  o.offset = offset;
}

void parse_view_size(const std::string& text, CutawayViewOptions& o) {
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 64 || w > 8192 || h < 64 || h > 8192)
    throw InputError("--view-size: expected WIDTHxHEIGHT, each 64..8192 pixels (e.g. 1200x900), got '" + text + "'");
  o.width = w;
  o.height = h;
}

}  // namespace isotet
