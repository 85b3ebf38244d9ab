#include "lib/numerics/marching_cubes.h"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "lib/core/error.h"
#include "lib/sdm/sdm_from_shape.h"
#include "lib/core/tet_mesh.h"

namespace {

// Enclosed volume of a closed, outward oriented surface (divergence theorem).
double enclosed_volume(const isotet::TriMesh& s) {
  double v = 0;
  for (const auto& t : s.triangles) v += s.vertices[t[0]].dot(s.vertices[t[1]].cross(s.vertices[t[2]])) / 6.0;
  return v;
}

isotet::Sdm sphere_sdm(double radius, double voxel) {
  isotet::Shape sphere;
  sphere.radius = radius;
  isotet::SdmFromShapeOptions o;
  o.voxel_size = voxel;
  return isotet::sdm_from_shape(sphere, o);
}

}  // namespace

TEST_CASE("marching_cubes: a sphere's zero level set is a closed, outward sphere of the right volume") {
  const isotet::Sdm sdm = sphere_sdm(1.0, 0.1);
  const isotet::TriMesh s = isotet::iso_surface(sdm);
  const auto topo = isotet::surface_topology(s.triangles);
  CHECK(topo.closed_manifold());
  CHECK(topo.components == 1);
  CHECK(topo.euler_characteristic == 2);
  CHECK(enclosed_volume(s) == doctest::Approx(4.0 / 3.0 * M_PI).epsilon(0.02));
  double worst = 0;
  for (const auto& v : s.vertices) worst = std::max(worst, std::abs(v.norm() - 1.0));
  CHECK(worst < 0.01);  // linear interpolation of an exact SDM: error ≪ one voxel
}

TEST_CASE("marching_cubes: a stride of 2 gives a coarser closed surface") {
  const isotet::Sdm sdm = sphere_sdm(1.0, 0.1);
  isotet::IsoSurfaceOptions o;
  const std::size_t fine = isotet::iso_surface(sdm, o).triangles.size();
  o.stride = 2;
  const isotet::TriMesh coarse = isotet::iso_surface(sdm, o);
  CHECK(isotet::surface_topology(coarse.triangles).closed_manifold());
  CHECK(coarse.triangles.size() * 3 < fine);
  CHECK(enclosed_volume(coarse) == doctest::Approx(4.0 / 3.0 * M_PI).epsilon(0.05));
}

TEST_CASE("marching_cubes: a volume with no crossing gives no triangles, bad options throw") {
  isotet::Volume v;
  v.grid.size = {3, 3, 3};
  v.values.assign(27, 1.0);
  CHECK(isotet::iso_surface(v).triangles.empty());
  isotet::IsoSurfaceOptions o;
  o.stride = 0;
  CHECK_THROWS_AS(isotet::iso_surface(v, o), isotet::InputError);
  o.stride = 3;  // leaves one sample per axis
  CHECK_THROWS_AS(isotet::iso_surface(v, o), isotet::InputError);
  o.stride = 1;
  o.clamp = 0.5;
  CHECK_THROWS_AS(isotet::iso_surface(v, o), isotet::InputError);
}
