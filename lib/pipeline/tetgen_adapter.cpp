#include "lib/pipeline/tetgen_adapter.h"

#include <tetgen.h>

#include <cstdio>
#include <sstream>
#include <vector>

#include "lib/core/error.h"

namespace isotet {

std::string TetgenOptions::switches() const {
  std::ostringstream s;
  s << "p";
  if (quality) {
    s << "q" << max_radius_edge;
    if (min_dihedral_deg > 0) s << "/" << min_dihedral_deg;
  }
  if (max_volume > 0) s << "a" << max_volume;
  if (preserve_surface) s << "Y";
  s << "Q" << extra_switches;
  return s.str();
}

namespace {

// TetGen's terminatetetgen() codes (tetgen.h), thrown as int when built as a library.
[[noreturn]] void throw_tetgen_code(int code) {
  switch (code) {
    case 1: throw ResourceError("TetGen: out of memory");
    case 2: throw NumericalError("TetGen: internal error (code 2)");
    case 3: throw InputError("TetGen: the surface intersects itself (code 3)");
    case 4: throw InputError("TetGen: a very small input feature was detected (code 4; try extra switch T)");
    case 5: throw InputError("TetGen: two very close input facets were detected (code 5; try preserve_surface)");
    case 10: throw InputError("TetGen: input error (code 10)");
    default: throw NumericalError("TetGen failed with code " + std::to_string(code));
  }
}

void load_surface(const TriMesh& surface, tetgenio& in) {
  in.firstnumber = 0;
  in.numberofpoints = int(surface.vertices.size());
  in.pointlist = new REAL[3 * surface.vertices.size()];
  for (std::size_t v = 0; v < surface.vertices.size(); ++v)
    for (int axis = 0; axis < 3; ++axis) in.pointlist[3 * v + axis] = surface.vertices[v][axis];
  in.numberoffacets = int(surface.triangles.size());
  in.facetlist = new tetgenio::facet[surface.triangles.size()];
  in.facetmarkerlist = new int[surface.triangles.size()];
  for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
    tetgenio::facet& facet = in.facetlist[t];
    facet.numberofpolygons = 1;
    facet.polygonlist = new tetgenio::polygon[1];
    facet.numberofholes = 0;
    facet.holelist = nullptr;
    facet.polygonlist[0].numberofvertices = 3;
    facet.polygonlist[0].vertexlist = new int[3];
    for (int c = 0; c < 3; ++c) facet.polygonlist[0].vertexlist[c] = surface.triangles[t][c];
    in.facetmarkerlist[t] = 1;
  }
}

TetMesh unload_mesh(const tetgenio& out) {
  TetMesh mesh;
  mesh.vertices.resize(std::size_t(out.numberofpoints));
  for (int v = 0; v < out.numberofpoints; ++v)
    mesh.vertices[v] = {out.pointlist[3 * v], out.pointlist[3 * v + 1], out.pointlist[3 * v + 2]};
  const int corners = out.numberofcorners;
  mesh.tets.resize(std::size_t(out.numberoftetrahedra));
  for (int t = 0; t < out.numberoftetrahedra; ++t) {
    auto& tet = mesh.tets[t];
    for (int c = 0; c < 4; ++c) tet[c] = out.tetrahedronlist[corners * t + c] - out.firstnumber;
    // TetGen's orientation agrees with isotet's (det[v1-v0, v2-v0, v3-v0] > 0; checked on its
    // .ele output and asserted in tests/lib/pipeline/tetgen_adapter_test.cpp), so no reordering is needed.
  }
  mesh.triangles.resize(std::size_t(out.numberoftrifaces));
  for (int f = 0; f < out.numberoftrifaces; ++f)
    for (int c = 0; c < 3; ++c) mesh.triangles[f][c] = out.trifacelist[3 * f + c] - out.firstnumber;
  return mesh;
}

}  // namespace

TetMesh tetgen_tetrahedralize(const TriMesh& surface, const TetgenOptions& options) {
  if (surface.triangles.empty()) throw InputError("TetGen: the surface has no triangles");
  surface.validate("TetGen input surface");
  tetgenio in, out;
  load_surface(surface, in);
  std::string switches = options.switches();
  std::vector<char> switch_buffer(switches.begin(), switches.end());
  switch_buffer.push_back('\0');
  try {
    tetrahedralize(switch_buffer.data(), &in, &out);
  } catch (int code) {
    throw_tetgen_code(code);
  }
  return unload_mesh(out);
}

}  // namespace isotet
