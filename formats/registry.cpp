#include "formats/registry.h"

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>

#include "formats/atomic_output.h"
#include "formats/gltf.h"
#include "formats/gmsh_msh.h"
#include "formats/input_file.h"
#include "formats/medit.h"
#include "formats/nifti.h"
#include "formats/nrrd.h"
#include "formats/surface_openmesh.h"
#include "formats/tetgen_files.h"
#include "formats/vtk.h"
#include "formats/vtu.h"
#include "lib/core/error.h"

namespace isotet::formats {

namespace {

bool is_tetgen_path(const std::string& ext) { return ext == "node" || ext == "ele" || ext == "face"; }

std::string shown(const std::string& path) { return path == "-" ? "<stdin>" : path; }

// Refuse to pour binary data onto a terminal (vdb_tool's isatty guard).
void refuse_binary_to_terminal(const std::string& path, bool binary) {
  if (path == "-" && binary && isatty(STDOUT_FILENO))
    throw IoError("stdout: is a terminal; refusing to write binary data (use -o FILE or a pipe)");
}

std::string tet_format_for_writing(const std::string& path, const std::string& format) {
  if (!format.empty()) return format;
  if (path == "-") return "vtk";
  const std::string ext = file_extension(path);
  if (ext == "vtk") return "vtk";
  if (ext == "mesh") return "mesh";
  if (ext == "msh") return "msh";
  if (ext == "vtu") return "vtu";
  if (is_tetgen_path(ext)) return "tetgen";
  throw InputError(path + ": cannot tell the mesh format from the extension '" + ext +
                   "' (use .vtk, .mesh, .msh, .vtu, .node/.ele or --format)");
}

}  // namespace

std::vector<std::string> tet_mesh_formats() { return {"vtk", "vtk-ascii", "mesh", "tetgen", "msh", "msh-ascii", "vtu"}; }
std::vector<std::string> surface_formats() { return {"ply", "obj", "off", "stl", "gltf", "glb", "vtk"}; }
std::vector<std::string> volume_formats() { return {"nrrd", "nhdr", "nii", "nii.gz"}; }

TetMesh read_tet_mesh(const std::string& path) {
  const std::string ext = path == "-" ? "" : file_extension(path);
  TetMesh mesh;
  std::string name = shown(path);
  if (is_tetgen_path(ext)) {
    mesh = read_tetgen(path);
  } else {
    const InputFile input = read_input(path);
    if (input.bytes.empty()) throw FormatError(input.name + ": file is empty");
    std::string format = ext == "vtk" ? "vtk" : ext == "mesh" ? "medit" : ext == "msh" ? "msh" : sniff_format(input.bytes);
    if (format.empty() && input.bytes.compare(0, 11, "$MeshFormat") == 0) format = "msh";
    if (format == "msh")
      mesh = read_gmsh_msh(input.bytes, input.name);
    else if (format == "vtk")
      mesh = read_vtk_tet_mesh(input.bytes, input.name);
    else if (format == "medit")
      mesh = read_medit(input.bytes, input.name);
    else if (ext == "vtu")
      throw FormatError(input.name + ": .vtu is write-only in isotet (read .vtk, .mesh, .msh or .node/.ele; "
                        "convert with meshio or ParaView)");
    else if (ext.empty() && path != "-" && format.empty())
      mesh = read_tetgen(path);  // a TetGen base name given without extension
    else
      throw FormatError(input.name + ": not a tetrahedral mesh this tool reads (" +
                        (format.empty() ? std::string("unknown content") : "looks like " + format) +
                        "; expected VTK legacy, Medit .mesh, Gmsh .msh 4.1 or TetGen .node/.ele)");
  }
  mesh.validate(name);
  return mesh;
}

void write_tet_mesh(const std::string& path, const TetMesh& mesh, const std::string& format_in) {
  const std::string format = tet_format_for_writing(path, format_in);
  if (format == "tetgen") {
    if (path == "-") throw InputError("stdout: TetGen meshes are a .node/.ele pair and need a file name");
    write_tetgen(path, mesh);
    return;
  }
  const bool binary = format == "vtk" || format == "msh";
  refuse_binary_to_terminal(path, binary);
  AtomicOutput out(path);
  if (format == "vtk" || format == "vtk-ascii")
    write_vtk_tet_mesh(out.stream(), mesh, binary);
  else if (format == "mesh" || format == "medit")
    write_medit(out.stream(), mesh);
  else if (format == "msh" || format == "msh-ascii")
    write_gmsh_msh(out.stream(), mesh, format == "msh");
  else if (format == "vtu")
    write_vtu(out.stream(), mesh);
  else
    throw InputError("unknown mesh format '" + format + "' (use vtk, vtk-ascii, mesh, msh, msh-ascii, vtu or tetgen)");
  out.commit();
}

static std::string without_gz(const std::string& ext) {
  if (ext == "gz") return "";
  if (ext.size() > 3 && ext.compare(ext.size() - 3, 3, ".gz") == 0) return ext.substr(0, ext.size() - 3);
  return ext;
}

TriMesh read_surface(const std::string& path) { return read_surface(read_input(path)); }

TriMesh read_surface(const InputFile& raw) {
  if (raw.bytes.empty()) throw FormatError(raw.name + ": file is empty");
  const InputFile input = inflated(raw);
  if (input.bytes.empty()) throw FormatError(input.name + ": the gzip data inflates to nothing");
  std::string ext = input.from_stdin() ? "" : without_gz(file_extension(input.path));
  if (ext.empty()) ext = sniff_format(input.bytes);
  TriMesh surface;
  if (ext == "ply" || ext == "obj" || ext == "off" || ext == "stl")
    surface = read_openmesh_surface(input, ext);
  else if (ext == "gltf" || ext == "glb")
    surface = read_gltf(input);
  else if (ext == "vtk")
    surface = read_vtk_surface(input.bytes, input.name);
  else
    throw FormatError(input.name + ": not a surface format this tool reads (use PLY, OBJ, OFF, STL, glTF/GLB or VTK)");
  surface.validate(input.name);
  if (surface.triangles.empty()) throw FormatError(input.name + ": the surface has no triangles");
  return surface;
}

void write_surface(const std::string& path, const TriMesh& surface, const std::string& format_in) {
  std::string format = format_in.empty() ? (path == "-" ? "ply" : file_extension(path)) : format_in;
  if (format == "ply" || format == "obj" || format == "off" || format == "stl") {
    refuse_binary_to_terminal(path, format == "ply" || format == "stl");
    write_openmesh_surface(path, surface, format);
  } else if (format == "gltf" || format == "glb") {
    refuse_binary_to_terminal(path, format == "glb");
    write_gltf(path, surface, format == "glb");
  } else if (format == "vtk") {
    refuse_binary_to_terminal(path, true);
    AtomicOutput out(path);
    write_vtk_surface(out.stream(), surface, true);
    out.commit();
  } else {
    throw InputError(path + ": unknown surface format '" + format + "' (use ply, obj, off, stl, gltf, glb or vtk)");
  }
}

bool region_surfaces_in_one_file(const std::string& path, const std::string& format_in) {
  const std::string format = format_in.empty() ? (path == "-" ? "ply" : file_extension(path)) : format_in;
  return format == "gltf" || format == "glb";
}

std::string region_surface_path(const std::string& path, int label) {
  const std::string ext = file_extension(path);
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  const bool has_ext = !ext.empty() && dot != std::string::npos && (slash == std::string::npos || dot > slash);
  const std::string stem = has_ext ? path.substr(0, dot) : path;
  return stem + "_label_" + std::to_string(label) + (has_ext ? path.substr(dot) : "");
}

std::vector<std::string> write_region_surfaces(const std::string& path, const std::vector<RegionSurface>& regions,
                                               const std::map<int, std::string>& names, const std::string& format) {
  auto name_of = [&](int label) {
    const auto it = names.find(label);
    return it != names.end() ? it->second : "region_" + std::to_string(label);
  };
  if (regions.empty()) throw InputError(shown(path) + ": no region surface to write");
  if (region_surfaces_in_one_file(path, format)) {
    std::vector<NamedSurface> parts;
    for (const RegionSurface& r : regions) parts.push_back({name_of(r.label), r.surface});
    const std::string f = format.empty() ? file_extension(path) : format;
    refuse_binary_to_terminal(path, f == "glb");
    write_gltf(path, parts, f == "glb");
    return {path};
  }
  if (path == "-") throw InputError("stdout: one surface file per region needs a file name (or a .glb/.gltf)");
  std::vector<std::string> written;
  try {
    for (const RegionSurface& r : regions) {
      const std::string file = region_surface_path(path, r.label);
      write_surface(file, r.surface, format);
      written.push_back(file);
    }
  } catch (...) {
    for (const std::string& file : written) std::remove(file.c_str());
    throw;
  }
  return written;
}

Volume read_volume(const std::string& path) { return read_volume(read_input(path)); }

Volume read_volume(const InputFile& input) {
  if (input.bytes.empty()) throw FormatError(input.name + ": file is empty");
  const std::string ext = input.from_stdin() ? "" : file_extension(input.path);
  const std::string sniffed = sniff_format(input.bytes);
  Volume volume;
  if (ext == "nrrd" || ext == "nhdr" || sniffed == "nrrd")
    volume = read_nrrd(input);
  else if (ext == "nii" || ext == "nii.gz" || sniffed == "nifti" || sniffed == "gzip")
    volume = read_nifti(input);
  else
    throw FormatError(input.name + ": not a volume format this tool reads (use NRRD .nrrd/.nhdr or NIfTI .nii/.nii.gz)");
  return volume;
}

std::string input_kind(const InputFile& input) {
  std::string ext = input.from_stdin() ? "" : file_extension(input.path);
  if (ext == "nii.gz" || ext == "nrrd" || ext == "nhdr" || ext == "nii") return "volume";
  ext = without_gz(ext);
  for (const char* e : {"ply", "obj", "off", "stl", "gltf", "glb"})
    if (ext == e) return "surface";
  if (ext == "mesh" || ext == "msh" || is_tetgen_path(ext)) return "tet_mesh";
  const std::string head = is_gzip(input.bytes) ? gunzip(input.bytes, input.name, 4096) : input.bytes.substr(0, 4096);
  const std::string sniffed = sniff_format(head);
  if (sniffed == "nrrd" || sniffed == "nifti") return "volume";
  if (sniffed == "ply" || sniffed == "obj" || sniffed == "off" || sniffed == "stl" || sniffed == "gltf" || sniffed == "glb")
    return "surface";
  if (sniffed == "medit" || head.compare(0, 11, "$MeshFormat") == 0) return "tet_mesh";
  if (sniffed == "vtk") return head.find("POLYDATA") != std::string::npos ? "surface" : "tet_mesh";
  // Binary STL: the size is needed; a gzip stream's trailer holds it (mod 2^32).
  if (!is_gzip(input.bytes) && is_binary_stl(input.bytes, input.bytes.size())) return "surface";
  if (is_gzip(input.bytes) && input.bytes.size() >= 18) {
    std::uint32_t size = 0;
    for (int i = 3; i >= 0; --i) size = (size << 8) | std::uint8_t(input.bytes[input.bytes.size() - 4 + std::size_t(i)]);
    if (is_binary_stl(head, size)) return "surface";
  }
  return "";
}

void write_volume(const std::string& path, const Volume& volume, const std::string& format_in) {
  const std::string format = format_in.empty() ? (path == "-" ? "nrrd" : file_extension(path)) : format_in;
  refuse_binary_to_terminal(path, true);
  if (format == "nrrd" || format == "nhdr")
    write_nrrd(path, volume, true);
  else if (format == "nii" || format == "nii.gz" || format == "nifti")
    write_nifti(path, volume);
  else
    throw InputError(path + ": unknown volume format '" + format + "' (use .nrrd or .nii/.nii.gz)");
}

}  // namespace isotet::formats
