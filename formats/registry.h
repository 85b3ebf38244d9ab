// The one entry point tools use for files: picks the format by extension (writing, reading a
// named file) or by magic bytes (stdin), reads and validates, writes atomically.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "lib/core/region_interfaces.h"
#include "lib/core/tet_mesh.h"
#include "lib/core/tri_mesh.h"
#include "formats/input_file.h"
#include "lib/core/volume.h"

namespace isotet::formats {

/// Tet mesh formats: "vtk" (legacy, binary), "vtk-ascii", "mesh" (Medit), "tetgen" (.node/.ele
/// pair; named by the .node or .ele path or the base name), "msh" (Gmsh 4.1 binary; .msh),
/// "msh-ascii" (Gmsh 4.1 ASCII), "vtu" (VTK XML UnstructuredGrid, write only).
/// Reading "-" sniffs the content; TetGen pairs need a file name.
TetMesh read_tet_mesh(const std::string& path);
/// `format` empty: from the extension; "-" without a format writes binary VTK.
void write_tet_mesh(const std::string& path, const TetMesh& mesh, const std::string& format = "");

/// Triangle surfaces: PLY/OBJ/OFF/STL (OpenMesh), glTF/GLB (tinygltf), VTK POLYDATA, each also
/// gzip-compressed (x.ply.gz, or a gzip stream on stdin: the format is sniffed from the inflated
/// bytes), with the same checks; inflating is bounded by the memory limit (gunzip).
TriMesh read_surface(const std::string& path);
TriMesh read_surface(const InputFile& input);
void write_surface(const std::string& path, const TriMesh& surface, const std::string& format = "");

/// One surface per region (tetmesh --labels --surface): glTF/GLB write one file with one node per
/// region, named by `names` (else "region_L"); every other surface format writes one file per region,
/// region_surface_path(path, L). Returns the files written. When one fails, the files this call
/// already wrote are removed before the error is rethrown.
std::vector<std::string> write_region_surfaces(const std::string& path, const std::vector<RegionSurface>& regions,
                                               const std::map<int, std::string>& names, const std::string& format = "");
/// True when `path`/`format` is glTF/GLB: write_region_surfaces writes the one file `path`.
bool region_surfaces_in_one_file(const std::string& path, const std::string& format = "");
/// "organs.ply", 5 -> "organs_label_5.ply" (the extension kept; no extension: "_label_5" appended).
std::string region_surface_path(const std::string& path, int label);

/// Scalar volumes: NRRD (.nrrd, .nhdr) and NIfTI (.nii, .nii.gz). "-" without a format writes NRRD.
Volume read_volume(const std::string& path);
Volume read_volume(const InputFile& input);

/// What an input holds, from its extension (a trailing .gz ignored) or, for stdin and unknown
/// extensions, its magic bytes (inflating the first 4 KiB of gzip data): "surface", "volume",
/// "tet_mesh" or "" (unknown). A .vtk file is "tet_mesh" or "surface" by its DATASET line.
std::string input_kind(const InputFile& input);
void write_volume(const std::string& path, const Volume& volume, const std::string& format = "");

/// Formats each kind accepts, for --help texts and --format validation.
std::vector<std::string> tet_mesh_formats();
std::vector<std::string> surface_formats();
std::vector<std::string> volume_formats();

}  // namespace isotet::formats
