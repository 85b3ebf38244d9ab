#include "lib/pipeline/tetmesh_estimate.h"

#include <doctest/doctest.h>

#include <cstdlib>

#include "lib/core/error.h"

using namespace isotet;

namespace {

// The unit cube [0,1]^3 as 12 outward triangles.
TriMesh unit_cube() {
  TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1));
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

}  // namespace

TEST_CASE("tetmesh_estimate: a surface's SDM grid, inside volume and supported tets by the formulas") {
  TetmeshOptions options;
  options.resolution = 8;
  options.target_tets = 1000;
  const TetmeshEstimate e = estimate_tetmesh(unit_cube(), options);
  CHECK(e.voxel == doctest::Approx(0.125));
  CHECK(e.sdm_size == std::array<double, 3>{41, 41, 41});  // 8 cells + 1 + 2·16 padding
  CHECK(e.sdm_samples == 41.0 * 41 * 41);
  CHECK(e.inside_volume == doctest::Approx(1.0));
  CHECK(e.max_tets == doctest::Approx(12.0 / (0.0625 * 0.0625 * 0.0625)));  // 49152
  CHECK(e.candidate_tets == 1000);
  CHECK(e.bytes == doctest::Approx(41.0 * 41 * 41 * kSdmBytesPerSample + 1000 * kBytesPerTet));
  CHECK_NOTHROW(check_tetmesh_estimate(e, options));
  // Without a target, --spacing h: 12·V/(h/2^levels)³.
  options.target_tets = 0;
  options.spacing = 0.4;
  options.levels = 2;
  CHECK(estimate_tetmesh(unit_cube(), options).candidate_tets == doctest::Approx(12.0 / (0.1 * 0.1 * 0.1)));
  // The resolution from the target, as tetmesh_from_surface picks it: 2.5·∛N clamped to 48..320.
  options = {};
  options.target_tets = 8000;
  CHECK(estimate_tetmesh(unit_cube(), options).resolution == 50);
  options.target_tets = 2000000000;
  CHECK(estimate_tetmesh(unit_cube(), options).resolution == 320);
}

TEST_CASE("tetmesh_estimate: a target beyond the SDM's resolution is an InputError saying what it supports") {
  TetmeshOptions options;
  options.resolution = 8;
  options.target_tets = 50000;  // > 49152
  options.name = "cube.ply";
  const TetmeshEstimate e = estimate_tetmesh(unit_cube(), options);
  CHECK_THROWS_AS(check_tetmesh_estimate(e, options), InputError);
  try {
    check_tetmesh_estimate(e, options);
  } catch (const InputError& error) {
    const std::string message = error.what();
    CHECK(message.find("cube.ply: --tets 50000 is more than the SDM at --resolution 8") == 0);
    CHECK(message.find("at most about 49152 tets") != std::string::npos);
  }
  options.target_tets = 49000;
  CHECK_NOTHROW(check_tetmesh_estimate(estimate_tetmesh(unit_cube(), options), options));
}

TEST_CASE("tetmesh_estimate: over the memory limit is a ResourceError with the estimate") {
  TetmeshOptions options;
  options.resolution = 4096;
  options.target_tets = 1000000000000ull;
  const TetmeshEstimate e = estimate_tetmesh(unit_cube(), options);
  CHECK(e.bytes == doctest::Approx(4129.0 * 4129 * 4129 * kSdmBytesPerSample + 1e12 * kBytesPerTet));
  CHECK_THROWS_AS(check_tetmesh_estimate(e, options), ResourceError);
}

TEST_CASE("tetmesh_estimate: a mask volume's inside is its object voxels times the voxel volume") {
  Volume mask;
  mask.grid.size = {10, 10, 10};
  mask.grid.spacing = Eigen::Vector3d(2, 2, 2);
  mask.type = ScalarType::UInt8;
  mask.values.assign(1000, 0.0);
  for (int k = 3; k < 7; ++k)
    for (int j = 3; j < 7; ++j)
      for (int i = 3; i < 7; ++i) mask.at(i, j, k) = 1;
  mask.at(0, 0, 0) = 5;  // another label
  TetmeshOptions options;
  options.label = 1.0;
  TetmeshEstimate e = estimate_tetmesh(mask, options);
  CHECK(e.inside_volume == doctest::Approx(64 * 8.0));
  CHECK(e.voxel == 2.0);
  CHECK(e.max_tets == doctest::Approx(12.0 * 512 / 1.0));
  CHECK(e.candidate_tets == doctest::Approx(12.0 * 512 / 64.0));  // default h_f = 2 voxels = 4
  options.label.reset();  // no rule: every non-zero voxel
  CHECK(estimate_tetmesh(mask, options).inside_volume == doctest::Approx(65 * 8.0));
  // An SDM (float, no label): negative samples.
  Volume sdm = mask;
  sdm.type = ScalarType::Float32;
  for (double& v : sdm.values) v = v == 1 ? -1.0 : 1.0;
  CHECK(estimate_tetmesh(sdm, options).inside_volume == doctest::Approx(64 * 8.0));
}
