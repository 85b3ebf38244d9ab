#include "lib/sdm/sdm_from_labels.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "lib/core/error.h"

using namespace isotet;

namespace {

// A label volume of n³ voxels, spacing `s`, origin `o`, with axis-aligned voxel boxes of labels.
struct VoxelBox {
  int label;
  std::array<int, 3> lo, hi;  // inclusive voxel ranges
};
Volume label_volume(std::array<int, 3> size, const std::vector<VoxelBox>& boxes, Eigen::Vector3d spacing = {1, 1, 1},
                    Eigen::Vector3d origin = {0, 0, 0}) {
  Volume v;
  v.grid.size = size;
  v.grid.spacing = spacing;
  v.grid.origin = origin;
  v.type = ScalarType::UInt8;
  v.values.assign(v.grid.sample_count(), 0.0);
  for (const VoxelBox& b : boxes)
    for (int k = b.lo[2]; k <= b.hi[2]; ++k)
      for (int j = b.lo[1]; j <= b.hi[1]; ++j)
        for (int i = b.lo[0]; i <= b.hi[0]; ++i) v.at(i, j, k) = b.label;
  return v;
}

// Exact signed distance to the world box [lo, hi].
double box_distance(const Eigen::Vector3d& x, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d c = 0.5 * (lo + hi), r = 0.5 * (hi - lo);
  const Eigen::Vector3d q = (x - c).cwiseAbs() - r;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

const LabelRegion& region_of(const SdmFromLabelsResult& r, int label) {
  for (const LabelRegion& region : r.regions)
    if (region.label == label) return region;
  FAIL("label " << label << " missing");
  return r.regions.front();
}

}  // namespace

TEST_CASE("sdm_from_labels: selection lists, ranges, 'all' and merges parse, bad text names itself") {
  CHECK(parse_label_selection("1,2,5").labels == std::vector<int>{1, 2, 5});
  CHECK(parse_label_selection("7,1-3").labels == std::vector<int>{1, 2, 3, 7});
  CHECK(parse_label_selection("all").labels.empty());
  const LabelSelection m = parse_label_selection("all", "2,3:2;8-9:8", 4);
  REQUIRE(m.merges.size() == 2);
  CHECK(m.merges[0].first == std::vector<int>{2, 3});
  CHECK(m.merges[0].second == 2);
  CHECK(m.merges[1].first == std::vector<int>{8, 9});
  CHECK(m.background == 4);
  CHECK_THROWS_WITH_AS(parse_label_selection("1,x"), doctest::Contains("\"x\" is not a label"), InputError);
  CHECK_THROWS_WITH_AS(parse_label_selection("5-3"), doctest::Contains("runs backwards"), InputError);
  CHECK_THROWS_WITH_AS(parse_label_selection("-2"), doctest::Contains("is not a label"), InputError);
  CHECK_THROWS_WITH_AS(parse_label_selection("1,"), doctest::Contains("\"\" is not a label"), InputError);
  CHECK_THROWS_WITH_AS(parse_label_selection("all", "2,3"), doctest::Contains("is not FROM,...:TO"), InputError);
  CHECK_THROWS_WITH_AS(parse_label_selection("all", "2,3:2;3,4:4"), doctest::Contains("label 3 is merged twice"),
                       InputError);
}

TEST_CASE("sdm_from_labels: two touching boxes get one SDM each, on their own box, exact at the faces and "
          "equal at the shared interface") {
  // Label 1 occupies voxels i 4..11, label 2 i 12..19; both j, k 5..14. Spacing 0.5, so the
  // objects are the world boxes [1.75, 5.75] and [5.75, 9.75] along x, [2.25, 7.25] along y and z.
  const Eigen::Vector3d s(0.5, 0.5, 0.5), origin(0, 0, 0);
  const Volume v = label_volume({28, 20, 20}, {{1, {4, 5, 5}, {11, 14, 14}}, {2, {12, 5, 5}, {19, 14, 14}}}, s, origin);
  SdmFromLabelsOptions o;
  o.margin = 5;
  const SdmFromLabelsResult r = sdm_from_labels(v, o);
  REQUIRE(r.regions.size() == 2);
  const LabelRegion& a = region_of(r, 1);
  const LabelRegion& b = region_of(r, 2);
  CHECK(a.voxels == 8 * 10 * 10);
  CHECK(b.voxels == 8 * 10 * 10);
  // Each crop is the label's box plus the margin (clamped to the volume), placed in the world.
  CHECK(a.box_first == std::array<int, 3>{0, 0, 0});
  CHECK(a.sdm.grid.size == std::array<int, 3>{17, 20, 20});
  // (the crop's start rounded down to a multiple of the knot distance, 2 voxels)
  CHECK(b.box_first == std::array<int, 3>{6, 0, 0});
  CHECK(b.sdm.grid.size == std::array<int, 3>{19, 20, 20});
  CHECK((b.sdm.grid.world(0, 0, 0) - v.grid.world(6, 0, 0)).norm() == doctest::Approx(0.0));
  CHECK(b.sdm.grid.spacing == s);

  // Near the middle of each face within half a voxel of the exact box distance: the mask says only
  // that the face lies between two voxel centres, and the fit (which rounds the box's edges, two
  // voxels away here) is free in that interval (METHOD.md's dead zone ±s/2).
  const Eigen::Vector3d lo_a(1.75, 2.25, 2.25), hi_a(5.75, 7.25, 7.25), lo_b(5.75, 2.25, 2.25), hi_b(9.75, 7.25, 7.25);
  double worst = 0;
  int checked = 0;
  for (const LabelRegion* region : {&a, &b}) {
    const Eigen::Vector3d& lo = region == &a ? lo_a : lo_b;
    const Eigen::Vector3d& hi = region == &a ? hi_a : hi_b;
    const Grid& g = region->sdm.grid;
    for (int k = 0; k < g.size[2]; ++k)
      for (int j = 0; j < g.size[1]; ++j)
        for (int i = 0; i < g.size[0]; ++i) {
          const Eigen::Vector3d x = g.world(i, j, k);
          const double exact = box_distance(x, lo, hi);
          if (std::abs(exact) > 1.0) continue;  // within 2 voxels of the surface
          // at least 1 world unit (2 voxels) from every edge of the face
          const Eigen::Vector3d q = (x - 0.5 * (lo + hi)).cwiseAbs() - 0.5 * (hi - lo);
          int near_faces = 0;
          for (int c = 0; c < 3; ++c) near_faces += q[c] > -1.0;
          if (near_faces != 1) continue;
          worst = std::max(worst, std::abs(region->sdm.at(i, j, k) - exact));
          ++checked;
        }
  }
  CHECK(checked > 400);
  CHECK(worst < 0.5 * 0.5);
  // The shared face x = 5.75 (between voxels 11 and 12): each label's fit is free within its dead
  // zone, but the interface, the zero of Φ₁ − Φ₂, lies within a quarter voxel of the face (measured:
  // 0.03-0.05, a tenth of a voxel; the two fits' knots are not mirror images, so not exactly 5.75).
  for (int j = 8; j <= 11; ++j)
    for (int k = 8; k <= 11; ++k) {
      const double a_in = a.sdm.at(11, j, k), a_out = a.sdm.at(12, j, k);
      const double b_in = b.sdm.at(12 - 6, j, k), b_out = b.sdm.at(11 - 6, j, k);
      CHECK(a_in < 0);
      CHECK(a_out > 0);
      CHECK(b_in < 0);
      CHECK(b_out > 0);
      const double d_left = a_in - b_out, d_right = a_out - b_in;  // Φ₁ − Φ₂ at x 5.5 and 6.0
      CHECK(std::abs(5.5 + 0.5 * d_left / (d_left - d_right) - 5.75) < 0.25 * 0.5);
    }
}

TEST_CASE("sdm_from_labels: the crop gives the full volume's SDM near the label") {
  // A ball of label 3 with a neighbouring slab of label 1: label 3's crop is a fraction of the volume,
  // and its SDM must agree with sdm_from_mask over the whole volume within 0.05 voxel in the band.
  Volume v = label_volume({40, 36, 32}, {{1, {2, 2, 2}, {37, 6, 29}}});
  const Eigen::Vector3d centre(20, 20, 16);
  for (int k = 0; k < 32; ++k)
    for (int j = 0; j < 36; ++j)
      for (int i = 0; i < 40; ++i)
        if ((Eigen::Vector3d(i, j, k) - centre).norm() <= 7.3) v.at(i, j, k) = 3;
  SdmFromLabelsOptions o;
  o.selection = parse_label_selection("3");
  const SdmFromLabelsResult r = sdm_from_labels(v, o);
  REQUIRE(r.regions.size() == 1);
  const LabelRegion& ball = r.regions[0];
  CHECK(ball.label == 3);
  CHECK(ball.sdm.grid.sample_count() < v.grid.sample_count() / 2);
  SdmFromMaskOptions mo;
  mo.label = 3;
  const Sdm full = sdm_from_mask(v, mo);
  double worst = 0;
  for (int k = 0; k < ball.sdm.grid.size[2]; ++k)
    for (int j = 0; j < ball.sdm.grid.size[1]; ++j)
      for (int i = 0; i < ball.sdm.grid.size[0]; ++i) {
        const double f = full.at(i + ball.box_first[0], j + ball.box_first[1], k + ball.box_first[2]);
        if (std::abs(f) <= 3) worst = std::max(worst, std::abs(ball.sdm.at(i, j, k) - f));
      }
  CHECK(worst < 0.05);
}

TEST_CASE("sdm_from_labels: merges join labels before selection, background and absent labels are errors") {
  const Volume v = label_volume({24, 16, 16}, {{2, {3, 3, 3}, {8, 12, 12}}, {3, {9, 3, 3}, {12, 12, 12}},
                                              {5, {15, 3, 3}, {20, 12, 12}}});
  SdmFromLabelsOptions o;
  o.selection = parse_label_selection("all", "2,3:2");
  const SdmFromLabelsResult r = sdm_from_labels(v, o);
  REQUIRE(r.regions.size() == 2);
  CHECK(r.regions[0].label == 2);
  CHECK(r.regions[0].voxels == (6 + 4) * 10 * 10);
  CHECK(r.regions[1].label == 5);
  // Inside the merged box, also where label 3 was, the merged label's SDM is negative.
  CHECK(r.regions[0].sdm.at(11 - r.regions[0].box_first[0], 8, 8) < 0);

  o.selection = parse_label_selection("2,4");
  o.name = "seg.nii.gz";
  CHECK_THROWS_WITH_AS(sdm_from_labels(v, o), "seg.nii.gz: label 4 is not in the volume", InputError);
  o.selection = parse_label_selection("0");
  CHECK_THROWS_WITH_AS(sdm_from_labels(v, o), "seg.nii.gz: label 0 is the background", InputError);
  o.selection = parse_label_selection("all");
  o.selection.background = 2;  // label 2 is background now; 0, 3 and 5 are labels
  const SdmFromLabelsResult other_background = sdm_from_labels(v, o);
  REQUIRE(other_background.regions.size() == 3);
  CHECK(other_background.regions[0].label == 0);
  CHECK(other_background.regions[0].voxels == 24 * 16 * 16 - (6 + 4 + 6) * 10 * 10);

  Volume floats = v;
  floats.values[5] = 0.5;
  CHECK_THROWS_WITH_AS(sdm_from_labels(floats, o), doctest::Contains("non-integer values"), InputError);
  const Volume empty = label_volume({8, 8, 8}, {});
  o.selection = LabelSelection{};
  CHECK_THROWS_WITH_AS(sdm_from_labels(empty, o), doctest::Contains("no label other than the background 0"),
                       InputError);
}

TEST_CASE("sdm_from_labels: a one-voxel label gets an SDM negative only around its voxel") {
  const Volume v = label_volume({16, 16, 16}, {{1, {3, 3, 3}, {10, 10, 10}}, {9, {13, 8, 8}, {13, 8, 8}}});
  const SdmFromLabelsResult r = sdm_from_labels(v, {});
  const LabelRegion& dot = region_of(r, 9);
  CHECK(dot.voxels == 1);
  const Eigen::Vector3d centre = v.grid.world(13, 8, 8);
  int negative = 0;
  const Grid& g = dot.sdm.grid;
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i)
        if (dot.sdm.at(i, j, k) < 0) {
          ++negative;
          CHECK((g.world(i, j, k) - centre).norm() < 0.5);
        }
  CHECK(negative == 1);
}
