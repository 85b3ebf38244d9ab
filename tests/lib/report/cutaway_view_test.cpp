#include "lib/report/cutaway_view.h"

#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "lib/core/error.h"

namespace {

using isotet::CutawayImage;
using isotet::CutawayViewOptions;
using isotet::TetMesh;

// [0, n]^3 in unit cubes, each cut into the 6 Kuhn tets along its main diagonal (min dihedral 45°).
TetMesh kuhn_cube(int n) {
  TetMesh m;
  auto id = [n](int i, int j, int k) { return (k * (n + 1) + j) * (n + 1) + i; };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.vertices.emplace_back(i, j, k);
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : perms) {
          int c[3] = {i, j, k};
          std::array<int, 4> t;
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[p[s]];
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          const Eigen::Vector3d a = m.vertices[t[0]], b = m.vertices[t[1]], cc = m.vertices[t[2]],
                                d = m.vertices[t[3]];
          if (isotet::six_signed_volume(a, b, cc, d) < 0) std::swap(t[2], t[3]);
          m.tets.push_back(t);
        }
  return m;
}

TetMesh one_tet(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                const Eigen::Vector3d& d) {
  TetMesh m;
  m.vertices = {a, b, c, d};
  m.tets = {{0, 1, 2, 3}};
  if (isotet::six_signed_volume(a, b, c, d) < 0) m.tets[0] = {0, 1, 3, 2};
  return m;
}

CutawayViewOptions small_view() {
  CutawayViewOptions o;
  o.width = 320;
  o.height = 240;
  return o;
}

const std::uint8_t* pixel(const CutawayImage& img, int x, int y) {
  return &img.rgb[(std::size_t(y) * img.width + x) * 3];
}
bool white(const std::uint8_t* p) { return p[0] == 255 && p[1] == 255 && p[2] == 255; }

// Rows above the colour bar: with a 320 × 240 picture and no title the bar starts at row 210.
constexpr int kPictureRows = 200;

// A flat-shaded pixel is the face colour times one shade factor: each channel within rounding.
bool has_hue_of(const std::uint8_t* p, const std::array<std::uint8_t, 3>& base) {
  const int k_max = base[0] >= base[1] && base[0] >= base[2] ? 0 : base[1] >= base[2] ? 1 : 2;
  const double r = double(p[k_max]) / base[k_max];  // the largest channel has the least rounding
  if (!(r > 0.3 && r <= 1.0001)) return false;
  for (int k = 0; k < 3; ++k)
    if (std::abs(p[k] - base[k] * r) > 1.5) return false;
  return true;
}

}  // namespace

TEST_CASE("cutaway_view: quality_colour runs red, orange, yellow, green, blue over bad..good degrees") {
  using isotet::quality_colour;
  using C = std::array<std::uint8_t, 3>;
  CHECK(quality_colour(0) == C{215, 40, 40});
  CHECK(quality_colour(10) == C{215, 40, 40});
  CHECK(quality_colour(22.5) == C{245, 140, 40});
  CHECK(quality_colour(35) == C{240, 215, 60});
  CHECK(quality_colour(45) == C{128, 195, 84});
  CHECK(quality_colour(47.5) == C{100, 190, 90});
  CHECK(quality_colour(60) == C{60, 120, 210});
  CHECK(quality_colour(70.5) == C{60, 120, 210});
  CHECK(quality_colour(28.75) == C{243, 178, 50});  // halfway orange → yellow, rounded to nearest
  CHECK(quality_colour(std::nan("")) == C{215, 40, 40});
  CHECK(quality_colour(20, 0, 40) == C{240, 215, 60});  // custom range
}

TEST_CASE("cutaway_view: a mesh entirely in front of the plane gives the background only") {
  const TetMesh cube = kuhn_cube(2);
  CutawayViewOptions o = small_view();
  o.offset = 0;  // plane at the box's x minimum: every tet centroid is in front
  const CutawayImage empty = isotet::render_cutaway(cube, o);
  CHECK(empty.width == 320);
  CHECK(empty.height == 240);
  REQUIRE(empty.rgb.size() == 320u * 240u * 3u);
  CHECK(empty.kept_tets == 0);
  CHECK(empty.exposed_faces == 0);
  CHECK(empty.drawn_faces == 0);
  int non_white = 0;
  for (int y = 0; y < kPictureRows; ++y)
    for (int x = 0; x < 320; ++x) non_white += !white(pixel(empty, x, y));
  CHECK(non_white == 0);
  // The colour bar is still there: its left end is red.
  int red = 0;
  for (int y = kPictureRows; y < 240; ++y)
    for (int x = 0; x < 320; ++x) red += has_hue_of(pixel(empty, x, y), {215, 40, 40}) && pixel(empty, x, y)[0] == 215;
  CHECK(red > 10);
  // The same mesh cut through its centroid does draw.
  o.offset = std::nan("");
  const CutawayImage cut = isotet::render_cutaway(cube, o);
  non_white = 0;
  for (int y = 0; y < kPictureRows; ++y)
    for (int x = 0; x < 320; ++x) non_white += !white(pixel(cut, x, y));
  CHECK(non_white > 320 * kPictureRows / 4);
}

TEST_CASE("cutaway_view: the cut of a Kuhn cube keeps half the tets and exposes the half-box's faces") {
  const TetMesh cube = kuhn_cube(2);  // [0,2]^3, 48 tets, centroid x = 1
  CutawayViewOptions o = small_view();
  const CutawayImage img = isotet::render_cutaway(cube, o);
  CHECK(img.plane_point.isApprox(Eigen::Vector3d(1, 1, 1)));
  CHECK(img.plane_normal == Eigen::Vector3d(1, 0, 0));
  CHECK(img.kept_tets == 24);
  // The slab [0,1]×[0,2]² has 16 unit squares on its boundary, 2 triangles each.
  CHECK(img.exposed_faces == 32);
  // Seen from +x, +y and −z (azimuth toward s = y × x): the x = 1, y = 2 and z = 0 sides.
  CHECK(img.drawn_faces == 8 + 4 + 4);
  CHECK(img.bad_tets == 0);
  // Flipped: the other half, through the same plane.
  o.flip = true;
  const CutawayImage other = isotet::render_cutaway(cube, o);
  CHECK(other.kept_tets == 24);
  CHECK(other.plane_normal == Eigen::Vector3d(-1, 0, 0));
  CHECK(other.exposed_faces == 32);
  // A plane at 3/4 of the box (x = 1.5) keeps the i = 0 cubes and, of each i = 1 cube, the 4 tets whose
  // centroid x offset within the cube is 1/4 or 1/2 (Kuhn tets: offsets 1/4, 1/2, 3/4, two tets each).
  o.flip = false;
  o.offset = 0.75;
  const CutawayImage three_quarters = isotet::render_cutaway(cube, o);
  CHECK(three_quarters.kept_tets == 24 + 4 * 4);
}

TEST_CASE("cutaway_view: the cube's cut shows the 45-degree colour at the picture centre") {
  const TetMesh cube = kuhn_cube(4);
  CutawayViewOptions o = small_view();
  o.supersample = 1;
  o.edge_width_px = 0;
  const CutawayImage img = isotet::render_cutaway(cube, o);
  // Picture area rows 8..204 (colour bar below), so its centre is (160, 106).
  const std::uint8_t* p = pixel(img, 160, 106);
  CHECK_FALSE(white(p));
  CHECK(has_hue_of(p, isotet::quality_colour(45)));
  CHECK_FALSE(has_hue_of(p, isotet::quality_colour(70)));
  // The centre shows the cut, which is never faded; the mesh's own boundary is.
  o.surface_fade = 1;
  const CutawayImage faded = isotet::render_cutaway(cube, o);
  CHECK(has_hue_of(pixel(faded, 160, 106), isotet::quality_colour(45)));
  int grey = 0;
  for (int y = 0; y < kPictureRows; ++y)
    for (int x = 0; x < 320; ++x) {
      const std::uint8_t* q = pixel(faded, x, y);
      grey += !white(q) && q[0] == q[1] && q[1] == q[2];
    }
  CHECK(grey > 2000);
  // With edges drawn, some pixels of the picture are dark (edge lines), none are white inside.
  o.edge_width_px = 1.5;
  const CutawayImage edged = isotet::render_cutaway(cube, o);
  int dark = 0;
  for (int y = 0; y < kPictureRows; ++y)
    for (int x = 0; x < 320; ++x) dark += pixel(edged, x, y)[1] < 70;
  CHECK(dark > 200);
}

TEST_CASE("cutaway_view: a regular tet is drawn blue, a flat tet red, in every drawn pixel") {
  auto check_tet = [](const TetMesh& m, const std::array<std::uint8_t, 3>& expected, std::size_t bad) {
    CutawayViewOptions o = small_view();
    o.offset = 1;  // keep everything
    o.supersample = 1;
    o.edge_width_px = 0;
    o.surface_fade = 0;  // all four faces are on the mesh boundary
    const CutawayImage img = isotet::render_cutaway(m, o);
    CHECK(img.kept_tets == 1);
    CHECK(img.exposed_faces == 4);
    CHECK(img.bad_tets == bad);
    int drawn = 0, matching = 0;
    for (int y = 0; y < kPictureRows; ++y)
      for (int x = 0; x < 320; ++x)
        if (!white(pixel(img, x, y))) {
          ++drawn;
          matching += has_hue_of(pixel(img, x, y), expected);
        }
    CHECK(drawn > 1000);
    CHECK(matching == drawn);
    // Fully faded, the boundary faces of a good tet are grey; a bad tet keeps its colour.
    o.surface_fade = 1;
    const CutawayImage faded = isotet::render_cutaway(m, o);
    int grey = 0, still = 0, faded_drawn = 0;
    for (int y = 0; y < kPictureRows; ++y)
      for (int x = 0; x < 320; ++x)
        if (!white(pixel(faded, x, y))) {
          ++faded_drawn;
          const std::uint8_t* p = pixel(faded, x, y);
          grey += p[0] == p[1] && p[1] == p[2];
          still += has_hue_of(p, expected);
        }
    CHECK(faded_drawn == drawn);
    CHECK(grey == (bad ? 0 : drawn));
    CHECK(still == (bad ? drawn : 0));
  };
  const double s = 1 / std::sqrt(2.0);
  check_tet(one_tet({1, 0, -s}, {-1, 0, -s}, {0, 1, s}, {0, -1, s}), {60, 120, 210}, 0);
  check_tet(one_tet({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.3, 0.3, 0.05}), {215, 40, 40}, 1);
}

TEST_CASE("cutaway_view: PNG bytes have the signature, IHDR size and IEND") {
  const TetMesh cube = kuhn_cube(2);
  CutawayViewOptions o = small_view();
  const std::vector<std::uint8_t> png = isotet::encode_png(isotet::render_cutaway(cube, o));
  REQUIRE(png.size() > 33);
  const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  CHECK(std::equal(signature, signature + 8, png.begin()));
  CHECK(std::string(png.begin() + 12, png.begin() + 16) == "IHDR");
  auto be32 = [&](std::size_t at) {
    return (std::uint32_t(png[at]) << 24) | (std::uint32_t(png[at + 1]) << 16) | (std::uint32_t(png[at + 2]) << 8) |
           png[at + 3];
  };
  CHECK(be32(16) == 320);
  CHECK(be32(20) == 240);
  CHECK(int(png[24]) == 8);  // bit depth
  CHECK(int(png[25]) == 2);  // RGB
  CHECK(std::string(png.end() - 8, png.end() - 4) == "IEND");
  CutawayImage broken;
  broken.width = 4;
  broken.height = 4;
  broken.rgb.assign(10, 0);
  CHECK_THROWS_AS(isotet::encode_png(broken), isotet::InputError);
}

TEST_CASE("cutaway_view: pictures are bit-identical across runs and thread counts") {
  const TetMesh cube = kuhn_cube(5);
  CutawayViewOptions o = small_view();
  o.title = "cube \xC2\xB0 test";
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const CutawayImage one = isotet::render_cutaway(cube, o);
  const std::string svg_one = isotet::cutaway_svg(cube, o);
  omp_set_num_threads(std::max(2, threads));
  const CutawayImage two = isotet::render_cutaway(cube, o);
  const std::string svg_two = isotet::cutaway_svg(cube, o);
  omp_set_num_threads(threads);
  CHECK(one.rgb == two.rgb);
  CHECK(isotet::encode_png(one) == isotet::encode_png(two));
  CHECK(svg_one == svg_two);
  CHECK(one.drawn_faces == two.drawn_faces);
}

TEST_CASE("cutaway_view: the SVG holds the visible faces only, a colour bar and the escaped title") {
  const TetMesh cube = kuhn_cube(2);
  CutawayViewOptions o = small_view();
  o.title = "a<b & c";
  CutawayImage stats;
  const std::string svg = isotet::cutaway_svg(cube, o, &stats);
  CHECK(svg.rfind("<?xml", 0) == 0);
  CHECK(svg.find("</svg>\n") == svg.size() - 7);
  std::size_t polygons = 0;
  for (std::size_t at = svg.find("<polygon"); at != std::string::npos; at = svg.find("<polygon", at + 1)) ++polygons;
  CHECK(stats.exposed_faces == 32);
  CHECK(stats.drawn_faces == 16);
  CHECK(polygons == 16);
  CHECK(svg.find("linearGradient") != std::string::npos);
  CHECK(svg.find(">a&lt;b &amp; c</text>") != std::string::npos);
  CHECK(svg.find(">60\xC2\xB0</text>") != std::string::npos);
  o.offset = 0;
  const std::string empty = isotet::cutaway_svg(cube, o);
  CHECK(empty.find("<polygon") == std::string::npos);
}

TEST_CASE("cutaway_view: --view-plane and --view-size parsing, option and input checks") {
  CutawayViewOptions o;
  isotet::parse_view_plane("-y:0.25", o);
  CHECK(o.axis == 1);
  CHECK(o.flip);
  CHECK(o.offset == 0.25);
  isotet::parse_view_plane("z", o);
  CHECK(o.axis == 2);
  CHECK_FALSE(o.flip);
  CHECK(std::isnan(o.offset));
  isotet::parse_view_plane("x:1", o);
  CHECK(o.axis == 0);
  CHECK(o.offset == 1);
  for (const char* bad : {"", "w", "-", "x:", "x:1.5", "x:-0.1", "x:0.5abc", "xy", "x:nan"})
    CHECK_THROWS_AS(isotet::parse_view_plane(bad, o), isotet::InputError);
  isotet::parse_view_size("800x600", o);
  CHECK(o.width == 800);
  CHECK(o.height == 600);
  for (const char* bad : {"800", "10x10", "800x600x", "x600", "9000x600", "800x600 "})
    CHECK_THROWS_AS(isotet::parse_view_size(bad, o), isotet::InputError);

  const TetMesh cube = kuhn_cube(1);
  CutawayViewOptions v = small_view();
  v.up_axis = 0;  // the plane normal
  CHECK_THROWS_AS(isotet::render_cutaway(cube, v), isotet::InputError);
  v = small_view();
  v.width = 10;
  CHECK_THROWS_AS(isotet::render_cutaway(cube, v), isotet::InputError);
  v = small_view();
  v.good_deg = 5;
  CHECK_THROWS_AS(isotet::cutaway_svg(cube, v), isotet::InputError);
  v = small_view();
  v.supersample = 0;
  CHECK_THROWS_AS(isotet::render_cutaway(cube, v), isotet::InputError);
  CHECK_THROWS_AS(isotet::render_cutaway(TetMesh{}, small_view()), isotet::InputError);
}

TEST_CASE("cutaway_view: by region, each drawn pixel has its tet's region colour, both regions show") {
  // A Kuhn cube whose tets are labelled by the side of x = 2 their centroid is on (labels 7 and 3:
  // ranks 1 and 0), cut along z through the centroid so that the cut shows both.
  TetMesh cube = kuhn_cube(4);
  for (const auto& t : cube.tets) {
    const double cx = (cube.vertices[t[0]].x() + cube.vertices[t[1]].x() + cube.vertices[t[2]].x() + cube.vertices[t[3]].x()) / 4;
    cube.tet_labels.push_back(cx < 2 ? 7 : 3);
  }
  CutawayViewOptions o = small_view();
  o.axis = 2;
  o.supersample = 1;
  o.edge_width_px = 0;
  o.surface_fade = 0;
  o.by_region = true;
  const CutawayImage img = isotet::render_cutaway(cube, o);
  const auto colour_3 = isotet::region_colour(0), colour_7 = isotet::region_colour(1);
  CHECK(colour_3 != colour_7);
  int drawn = 0, of_3 = 0, of_7 = 0;
  for (int y = 0; y < kPictureRows; ++y)
    for (int x = 0; x < 320; ++x)
      if (!white(pixel(img, x, y))) {
        ++drawn;
        of_3 += has_hue_of(pixel(img, x, y), colour_3);
        of_7 += has_hue_of(pixel(img, x, y), colour_7);
      }
  CHECK(of_3 > 1000);
  CHECK(of_7 > 1000);
  CHECK(of_3 + of_7 == drawn);
  // The legend row below the picture holds both swatches, unshaded.
  int swatch_3 = 0, swatch_7 = 0;
  for (int y = kPictureRows; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const std::uint8_t* p = pixel(img, x, y);
      swatch_3 += p[0] == colour_3[0] && p[1] == colour_3[1] && p[2] == colour_3[2];
      swatch_7 += p[0] == colour_7[0] && p[1] == colour_7[1] && p[2] == colour_7[2];
    }
  CHECK(swatch_3 > 20);
  CHECK(swatch_7 > 20);
  // By quality, the same view shows the 45-degree colour at the centre instead.
  o.by_region = false;
  const CutawayImage by_quality = isotet::render_cutaway(cube, o);
  CHECK(has_hue_of(pixel(by_quality, 160, 106), isotet::quality_colour(45)));
  // SVG: the two region colours as fills; a mesh without labels is refused.
  o.by_region = true;
  const std::string svg = isotet::cutaway_svg(cube, o);
  char hex3[8], hex7[8];
  std::snprintf(hex3, sizeof hex3, "#%02x%02x%02x", colour_3[0], colour_3[1], colour_3[2]);
  std::snprintf(hex7, sizeof hex7, "#%02x%02x%02x", colour_7[0], colour_7[1], colour_7[2]);
  CHECK(svg.find(std::string("fill=\"") + hex3) != std::string::npos);
  CHECK(svg.find(std::string("fill=\"") + hex7) != std::string::npos);
  CHECK(svg.find(">region</text>") != std::string::npos);
  cube.tet_labels.clear();
  CHECK_THROWS_AS(isotet::render_cutaway(cube, o), isotet::InputError);
}
