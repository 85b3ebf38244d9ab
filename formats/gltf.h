// glTF 2.0 (.gltf JSON + embedded buffers, .glb binary) through tinygltf (libtinygltf-dev):
// triangle meshes in (every TRIANGLES primitive of every mesh, node transforms applied),
// boundary surfaces out (one mesh, positions + normals), so any web viewer shows them.
#pragma once
#include <string>
#include <vector>

#include "formats/input_file.h"
#include "lib/core/tri_mesh.h"

namespace isotet::formats {

/// Reads GLB (content starting with the magic "glTF") or glTF JSON. Collects every primitive
/// whose mode is TRIANGLES (4, the default) of every mesh instanced by the nodes of the default
/// scene (scene 0 if none is marked; all root nodes if there are no scenes), with each node's
/// global transform (its matrix, or T*R*S, composed down the hierarchy) applied to POSITION
/// (float VEC3). Indices may be unsigned byte/short/int; without indices the vertices are taken
/// three by three. Primitives of other modes (points, lines, strips, fans) are skipped. A mesh
/// instanced by several nodes contributes one copy per node. Triangles that repeat a vertex index
/// (zero area) are dropped. External buffer URIs are resolved beside a named file; images are
/// never decoded. Vertices are not welded across primitives.
/// Throws FormatError "<name>: <tinygltf error>" when tinygltf refuses the file, and
/// "<name>: mesh M primitive P: ..." for a bad accessor (wrong type, out of its buffer), an index
/// outside the primitive's vertices, an index count not a multiple of 3, or a node cycle.
TriMesh read_gltf(const InputFile& input);

/// Binary GLB when `binary`, else .gltf with the buffer embedded as a base64 data URI.
/// One mesh, one TRIANGLES primitive: POSITION (float32 VEC3, with the min/max the spec requires),
/// NORMAL (float32, per vertex, the area-weighted average of the incident triangles' normals;
/// (0,0,1) for a vertex no triangle uses) and uint32 indices; asset.version "2.0", generator
/// "isotet". Coordinates are stored as float32. Through AtomicOutput (path "-" = stdout).
/// Throws InputError for an empty surface (glTF accessors need count >= 1), IoError on failure.
void write_gltf(const std::string& path, const TriMesh& surface, bool binary);

/// A surface with the name its glTF mesh and node get (e.g. a region's name).
struct NamedSurface {
  std::string name;
  TriMesh surface;
};
/// Several surfaces in one file: per part one mesh and one node named `name` (in a viewer's
/// outline, one entry per region), in order, all in one buffer and the one scene. Otherwise as
/// above; InputError for no part or an empty one.
void write_gltf(const std::string& path, const std::vector<NamedSurface>& parts, bool binary);

}  // namespace isotet::formats
