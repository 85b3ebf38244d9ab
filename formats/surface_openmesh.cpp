#include "formats/surface_openmesh.h"

// MeshIO.hh first: it registers the reader/writer modules the IOManager dispatches to.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/exporter/BaseExporter.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/Mesh/BaseKernel.hh>

#include <Eigen/Geometry>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <set>
#include <sstream>
#include <streambuf>
#include <vector>

#include "formats/atomic_output.h"
#include "lib/core/error.h"

namespace isotet::formats {

namespace {

using OpenMesh::EdgeHandle;
using OpenMesh::FaceHandle;
using OpenMesh::HalfedgeHandle;
using OpenMesh::VertexHandle;
using OpenMesh::Vec2f;
using OpenMesh::Vec3d;
using OpenMesh::Vec3f;
using OpenMesh::Vec3uc;
using OpenMesh::Vec3ui;
using OpenMesh::Vec4f;
using OpenMesh::Vec4uc;
using OpenMesh::Vec4ui;
using StatusInfo = OpenMesh::Attributes::StatusInfo;

// OpenMesh's IOManager and its console streams are process-wide singletons.
std::mutex g_openmesh_mutex;

void silence_openmesh() {
  omerr().disable();
  omlog().disable();
  omout().disable();
}

std::string upper(std::string s) {
  for (auto& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

[[noreturn]] void cannot_read(const std::string& name, const std::string& ext, const std::string& detail = "") {
  throw FormatError(name + ": cannot read as " + upper(ext) + " (malformed or truncated)" +
                    (detail.empty() ? "" : ": " + detail));
}

// A stream over bytes already in memory, without the copy an istringstream makes (the full dragon
// scan is 31 MB of text); seekable, since reader modules may look back.
class ReadOnlyBuffer : public std::streambuf {
 public:
  explicit ReadOnlyBuffer(const std::string& bytes) {
    char* begin = const_cast<char*>(bytes.data());  // the get area is never written through
    setg(begin, begin, begin + bytes.size());
  }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    if (!(which & std::ios_base::in)) return pos_type(off_type(-1));
    const off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? gptr() - eback() : egptr() - eback();
    const off_type to = base + off;
    if (to < 0 || to > egptr() - eback()) return pos_type(off_type(-1));
    setg(eback(), eback() + to, egptr());
    return pos_type(to);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }
};

// ---------------------------------------------------------------------------------------------
// Importer: records vertices and polygons exactly as the reader module delivers them.

class SoupImporter : public OpenMesh::IO::BaseImporter {
 public:
  std::vector<Eigen::Vector3d> vertices;
  std::vector<int> corners;             // all polygons' vertex indices, concatenated
  std::vector<std::size_t> face_begin;  // start of each polygon in `corners`

  VertexHandle add_vertex(const Vec3f& p) override { return push(Eigen::Vector3d(p[0], p[1], p[2])); }
  VertexHandle add_vertex(const Vec3d& p) override { return push(Eigen::Vector3d(p[0], p[1], p[2])); }
  VertexHandle add_vertex() override { return push(Eigen::Vector3d::Zero()); }
  void set_point(VertexHandle v, const Vec3f& p) override {
    if (v.idx() >= 0 && std::size_t(v.idx()) < vertices.size()) vertices[v.idx()] = Eigen::Vector3d(p[0], p[1], p[2]);
  }
  // No reader may deliver more vertices, faces or corners than the input has bytes: past that,
  // OpenMesh's reader has lost its way (a fuzzed PLY made it push 2^29 corners after many
  // inputs), and the read stops with an error instead of exhausting the memory.
  std::size_t limit = std::size_t(-1);

  FaceHandle add_face(const VHandles& indices) override {
    if (face_begin.size() >= limit || corners.size() + indices.size() > limit)
      throw FormatError("the reader delivers more face corners than the file holds");
    face_begin.push_back(corners.size());
    for (const VertexHandle& v : indices) corners.push_back(v.idx());
    return FaceHandle(int(face_begin.size()) - 1);
  }
  std::size_t n_vertices() const override { return vertices.size(); }
  std::size_t n_faces() const override { return face_begin.size(); }
  std::size_t n_edges() const override { return 0; }

  // Everything else the readers may hand over (normals, colours, texture coordinates,
  // half-edge structure of the .om format) is not part of a TriMesh and is ignored.
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_normal(VertexHandle, const Vec3f&) override {}
  void set_normal(VertexHandle, const Vec3d&) override {}
  void set_color(VertexHandle, const Vec3uc&) override {}
  void set_color(VertexHandle, const Vec4uc&) override {}
  void set_color(VertexHandle, const Vec3f&) override {}
  void set_color(VertexHandle, const Vec4f&) override {}
  void set_texcoord(VertexHandle, const Vec2f&) override {}
  void set_status(VertexHandle, const StatusInfo&) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HalfedgeHandle, const Vec2f&) override {}
  void set_texcoord(VertexHandle, const Vec3f&) override {}
  void set_texcoord(HalfedgeHandle, const Vec3f&) override {}
  void set_status(HalfedgeHandle, const StatusInfo&) override {}
  void set_color(EdgeHandle, const Vec3uc&) override {}
  void set_color(EdgeHandle, const Vec4uc&) override {}
  void set_color(EdgeHandle, const Vec3f&) override {}
  void set_color(EdgeHandle, const Vec4f&) override {}
  void set_status(EdgeHandle, const StatusInfo&) override {}
  void set_normal(FaceHandle, const Vec3f&) override {}
  void set_normal(FaceHandle, const Vec3d&) override {}
  void set_color(FaceHandle, const Vec3uc&) override {}
  void set_color(FaceHandle, const Vec4uc&) override {}
  void set_color(FaceHandle, const Vec3f&) override {}
  void set_color(FaceHandle, const Vec4f&) override {}
  void set_status(FaceHandle, const StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}
  OpenMesh::BaseKernel* kernel() override { return &kernel_; }

 private:
  OpenMesh::BaseKernel kernel_;  // empty: readers that look for custom properties find none
  VertexHandle push(const Eigen::Vector3d& p) {
    if (vertices.size() >= limit) throw FormatError("the reader delivers more vertices than the file holds");
    vertices.push_back(p);
    return VertexHandle(int(vertices.size()) - 1);
  }
};

// Exporter: presents a TriMesh to OpenMesh's writer modules without building a half-edge mesh
// (which would refuse the faces at non-manifold edges).
class SoupExporter : public OpenMesh::IO::BaseExporter {
 public:
  explicit SoupExporter(const TriMesh& mesh) : mesh_(mesh) {}

  Vec3f point(VertexHandle v) const override {
    const Eigen::Vector3d& p = mesh_.vertices[v.idx()];
    return Vec3f(float(p.x()), float(p.y()), float(p.z()));
  }
  Vec3d pointd(VertexHandle v) const override {
    const Eigen::Vector3d& p = mesh_.vertices[v.idx()];
    return Vec3d(p.x(), p.y(), p.z());
  }
  bool is_point_double() const override { return true; }
  unsigned int get_vhandles(FaceHandle f, std::vector<VertexHandle>& out) const override {
    out.clear();
    for (int v : mesh_.triangles[f.idx()]) out.push_back(VertexHandle(v));
    return 3;
  }
  Vec3f normal(FaceHandle f) const override {
    const Vec3d n = normald(f);
    return Vec3f(float(n[0]), float(n[1]), float(n[2]));
  }
  Vec3d normald(FaceHandle f) const override {
    const auto& t = mesh_.triangles[f.idx()];
    Eigen::Vector3d n = (mesh_.vertices[t[1]] - mesh_.vertices[t[0]]).cross(mesh_.vertices[t[2]] - mesh_.vertices[t[0]]);
    const double length = n.norm();
    if (length > 0) n /= length;
    return Vec3d(n.x(), n.y(), n.z());
  }
  std::size_t n_vertices() const override { return mesh_.vertices.size(); }
  std::size_t n_faces() const override { return mesh_.triangles.size(); }
  std::size_t n_edges() const override { return 0; }
  bool is_triangle_mesh() const override { return true; }
  bool has_face_normals() const override { return true; }
  // The PLY writer walks the kernel's custom properties: an empty kernel has none.
  const OpenMesh::BaseKernel* kernel() override { return &kernel_; }

  // Attributes a TriMesh does not have.
  Vec3f normal(VertexHandle) const override { return Vec3f(0, 0, 0); }
  Vec3d normald(VertexHandle) const override { return Vec3d(0, 0, 0); }
  bool is_normal_double() const override { return false; }
  Vec3uc color(VertexHandle) const override { return Vec3uc(0, 0, 0); }
  Vec4uc colorA(VertexHandle) const override { return Vec4uc(0, 0, 0, 0); }
  Vec3ui colori(VertexHandle) const override { return Vec3ui(0, 0, 0); }
  Vec4ui colorAi(VertexHandle) const override { return Vec4ui(0, 0, 0, 0); }
  Vec3f colorf(VertexHandle) const override { return Vec3f(0, 0, 0); }
  Vec4f colorAf(VertexHandle) const override { return Vec4f(0, 0, 0, 0); }
  Vec2f texcoord(VertexHandle) const override { return Vec2f(0, 0); }
  Vec2f texcoord(HalfedgeHandle) const override { return Vec2f(0, 0); }
  StatusInfo status(VertexHandle) const override { return StatusInfo(); }
  HalfedgeHandle getHeh(FaceHandle, VertexHandle) const override { return HalfedgeHandle(); }
  unsigned int get_face_texcoords(std::vector<Vec2f>&) const override { return 0; }
  Vec3uc color(FaceHandle) const override { return Vec3uc(0, 0, 0); }
  Vec4uc colorA(FaceHandle) const override { return Vec4uc(0, 0, 0, 0); }
  Vec3ui colori(FaceHandle) const override { return Vec3ui(0, 0, 0); }
  Vec4ui colorAi(FaceHandle) const override { return Vec4ui(0, 0, 0, 0); }
  Vec3f colorf(FaceHandle) const override { return Vec3f(0, 0, 0); }
  Vec4f colorAf(FaceHandle) const override { return Vec4f(0, 0, 0, 0); }
  StatusInfo status(FaceHandle) const override { return StatusInfo(); }
  Vec3uc color(EdgeHandle) const override { return Vec3uc(0, 0, 0); }
  Vec4uc colorA(EdgeHandle) const override { return Vec4uc(0, 0, 0, 0); }
  Vec3ui colori(EdgeHandle) const override { return Vec3ui(0, 0, 0); }
  Vec4ui colorAi(EdgeHandle) const override { return Vec4ui(0, 0, 0, 0); }
  Vec3f colorf(EdgeHandle) const override { return Vec3f(0, 0, 0); }
  Vec4f colorAf(EdgeHandle) const override { return Vec4f(0, 0, 0, 0); }
  StatusInfo status(EdgeHandle) const override { return StatusInfo(); }
  int get_halfedge_id(VertexHandle) override { return -1; }
  int get_halfedge_id(FaceHandle) override { return -1; }
  int get_next_halfedge_id(HalfedgeHandle) override { return -1; }
  int get_to_vertex_id(HalfedgeHandle) override { return -1; }
  int get_face_id(HalfedgeHandle) override { return -1; }
  StatusInfo status(HalfedgeHandle) const override { return StatusInfo(); }

 private:
  const TriMesh& mesh_;
  OpenMesh::BaseKernel kernel_;
};

// ---------------------------------------------------------------------------------------------
// PLY: header parse and a walk over the body, so OpenMesh only ever sees complete data.

struct PlyProperty {
  bool list = false;
  int count_size = 0;  // bytes of a list's length (binary)
  bool count_signed = false;
  int value_size = 0;  // bytes of a scalar or of each list entry (binary)
};

struct PlyElement {
  std::string name;
  unsigned long long count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  enum Format { kAscii, kBinaryLittle, kBinaryBig } format = kAscii;
  std::vector<PlyElement> elements;
  std::size_t body = 0;  // offset of the first byte after end_header's line
  const PlyElement* find(const std::string& name) const {
    for (const PlyElement& e : elements)
      if (e.name == name) return &e;
    return nullptr;
  }
};

// Size in bytes of a PLY scalar type, 0 if unknown.
int ply_type_size(const std::string& type, bool* is_signed = nullptr) {
  struct Entry {
    const char* name;
    int size;
    bool is_signed;
  };
  static const Entry kTypes[] = {{"char", 1, true},    {"int8", 1, true},     {"uchar", 1, false},
                                 {"uint8", 1, false},  {"short", 2, true},    {"int16", 2, true},
                                 {"ushort", 2, false}, {"uint16", 2, false},  {"int", 4, true},
                                 {"int32", 4, true},   {"uint", 4, false},    {"uint32", 4, false},
                                 {"float", 4, true},   {"float32", 4, true},  {"double", 8, true},
                                 {"float64", 8, true}};
  for (const Entry& e : kTypes)
    if (type == e.name) {
      if (is_signed) *is_signed = e.is_signed;
      return e.size;
    }
  return 0;
}

PlyHeader parse_ply_header(const std::string& bytes, const std::string& name) {
  PlyHeader header;
  LineReader lines(bytes, name);
  std::string line;
  if (!lines.next(line) || line != "ply") cannot_read(name, "ply", "it does not start with the line 'ply'");
  bool have_format = false;
  while (true) {
    if (!lines.next(line)) cannot_read(name, "ply", "the header has no end_header line");
    // OpenMesh's own header parser can loop forever on odd bytes: accept printable ASCII only.
    for (char ch : line)
      if ((static_cast<unsigned char>(ch) < 0x20 && ch != '\t') || static_cast<unsigned char>(ch) >= 0x7f)
        throw FormatError(lines.where("the PLY header has a non-printable byte"));
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "end_header") break;
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      std::string format, version;
      words >> format >> version;
      if (format == "ascii")
        header.format = PlyHeader::kAscii;
      else if (format == "binary_little_endian")
        header.format = PlyHeader::kBinaryLittle;
      else if (format == "binary_big_endian")
        header.format = PlyHeader::kBinaryBig;
      else
        throw FormatError(lines.where("unknown PLY format '" + format + "'"));
      // OpenMesh's header parser loops forever on a malformed version: accept only PLY 1.0.
      std::string extra;
      if (version != "1.0" || (words >> extra)) throw FormatError(lines.where("expected 'format " + format + " 1.0'"));
      have_format = true;
    } else if (keyword == "element") {
      PlyElement element;
      std::string count, extra;
      words >> element.name >> count;
      char* end = nullptr;
      errno = 0;
      element.count = std::strtoull(count.c_str(), &end, 10);
      if (count.empty() || count.find_first_not_of("0123456789") != std::string::npos || *end != '\0' ||
          errno == ERANGE || (words >> extra))
        throw FormatError(lines.where("bad element count '" + count + "'"));
      header.elements.push_back(element);
    } else if (keyword == "property") {
      if (header.elements.empty()) throw FormatError(lines.where("property before any element"));
      PlyProperty property;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, value_type;
        words >> count_type >> value_type;
        property.list = true;
        property.count_size = ply_type_size(count_type, &property.count_signed);
        property.value_size = ply_type_size(value_type);
        if (property.count_size == 0 || property.value_size == 0 || count_type.find("float") != std::string::npos ||
            count_type == "double")
          throw FormatError(lines.where("bad list property types '" + count_type + " " + value_type + "'"));
      } else {
        property.value_size = ply_type_size(type);
        if (property.value_size == 0) throw FormatError(lines.where("unknown property type '" + type + "'"));
      }
      // OpenMesh's header parser loops forever on a property without a name: exactly one name.
      std::string property_name, extra;
      if (!(words >> property_name) || (words >> extra))
        throw FormatError(lines.where("a property needs exactly one name after its type"));
      header.elements.back().properties.push_back(property);
    } else {
      throw FormatError(lines.where("unknown PLY header keyword '" + keyword + "'"));
    }
  }
  if (!have_format) cannot_read(name, "ply", "the header has no format line");
  header.body = lines.offset();
  return header;
}

std::uint64_t read_unsigned(const char* p, int size, bool big_endian) {
  std::uint64_t value = 0;
  for (int i = 0; i < size; ++i) {
    const int byte = big_endian ? i : size - 1 - i;
    value = (value << 8) | static_cast<unsigned char>(p[byte]);
  }
  return value;
}

// Checks that the body holds every element the header declares, before anything is allocated.
void check_ply_body(const PlyHeader& header, const std::string& bytes, const std::string& name) {
  const bool binary = header.format != PlyHeader::kAscii;
  const bool big = header.format == PlyHeader::kBinaryBig;
  const std::size_t size = bytes.size();
  // Quick refusal of impossible counts: every item needs at least this many bytes.
  double needed = 0;
  for (const PlyElement& e : header.elements) {
    double item = 0;
    for (const PlyProperty& p : e.properties) item += binary ? (p.list ? p.count_size : p.value_size) : 2;
    needed += double(e.count) * item;
    if (needed > double(size - header.body))
      throw FormatError(name + ": cannot read as PLY (malformed or truncated): the header declares " +
                        std::to_string(e.count) + " " + e.name + " elements, needing at least " +
                        std::to_string(static_cast<unsigned long long>(needed)) + " bytes, but only " +
                        std::to_string(size - header.body) + " bytes follow the header");
  }
  if (const PlyElement* v = header.find("vertex"); v && v->count > unsigned(INT_MAX))
    throw FormatError(name + ": PLY declares " + std::to_string(v->count) + " vertices, more than isotet indexes");
  if (const PlyElement* f = header.find("face"); f && f->count > unsigned(INT_MAX))
    throw FormatError(name + ": PLY declares " + std::to_string(f->count) + " faces, more than isotet indexes");

  std::size_t pos = header.body;
  auto truncated = [&](const PlyElement& e, unsigned long long item) {
    cannot_read(name, "ply", "the data ends inside " + e.name + " " + std::to_string(item) + " of " +
                                 std::to_string(e.count));
  };
  if (binary) {
    for (const PlyElement& e : header.elements) {
      bool has_list = false;
      std::size_t fixed = 0;
      for (const PlyProperty& p : e.properties) {
        has_list = has_list || p.list;
        fixed += std::size_t(p.value_size);
      }
      if (!has_list) {
        if (double(e.count) * double(fixed) > double(size - pos)) truncated(e, (size - pos) / std::max<std::size_t>(fixed, 1));
        pos += std::size_t(e.count) * fixed;
        continue;
      }
      for (unsigned long long item = 0; item < e.count; ++item)
        for (const PlyProperty& p : e.properties) {
          if (!p.list) {
            if (size - pos < std::size_t(p.value_size)) truncated(e, item);
            pos += std::size_t(p.value_size);
            continue;
          }
          if (size - pos < std::size_t(p.count_size)) truncated(e, item);
          std::uint64_t n = read_unsigned(bytes.data() + pos, p.count_size, big);
          if (p.count_signed && (n >> (8 * p.count_size - 1)) != 0)
            cannot_read(name, "ply", e.name + " " + std::to_string(item) + " has a negative list length");
          pos += std::size_t(p.count_size);
          if (double(n) * p.value_size > double(size - pos)) truncated(e, item);
          pos += std::size_t(n) * std::size_t(p.value_size);
        }
    }
    return;
  }
  // ASCII: count whitespace-separated tokens; every token must be a number.
  char token[128];
  auto next_token = [&](const PlyElement& e, unsigned long long item) -> double {
    while (pos < size && std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    if (pos >= size) truncated(e, item);
    std::size_t length = 0;
    while (pos < size && !std::isspace(static_cast<unsigned char>(bytes[pos]))) {
      if (length + 1 >= sizeof token) cannot_read(name, "ply", "a value in " + e.name + " " + std::to_string(item) + " is too long");
      token[length++] = bytes[pos++];
    }
    token[length] = '\0';
    char* end = nullptr;
    const double value = std::strtod(token, &end);
    if (*end != '\0')
      cannot_read(name, "ply", "'" + std::string(token) + "' in " + e.name + " " + std::to_string(item) + " is not a number");
    // NaN/inf are refused here: OpenMesh's ASCII reader takes minutes to give up on them.
    if (!std::isfinite(value))
      cannot_read(name, "ply", "'" + std::string(token) + "' in " + e.name + " " + std::to_string(item) + " is not finite");
    return value;
  };
  for (const PlyElement& e : header.elements)
    for (unsigned long long item = 0; item < e.count; ++item)
      for (const PlyProperty& p : e.properties) {
        const double value = next_token(e, item);
        if (!p.list) continue;
        if (!(value >= 0) || value != std::floor(value) || value > double(size - pos))
          cannot_read(name, "ply", e.name + " " + std::to_string(item) + " has a bad list length '" + token + "'");
        for (long long k = 0; k < static_cast<long long>(value); ++k) next_token(e, item);
      }
}

// ---------------------------------------------------------------------------------------------
// OFF and STL pre-checks.

struct OffCheck {
  long long vertices = -1, faces = -1;
  // The file in canonical form for OpenMesh's OFF reader, which neither skips comments nor copes
  // with every variant: "OFF", counts, "x y z" per vertex, "n i1 .. in" per face.
  std::string clean;
};

// Validates an ASCII OFF line by line: keyword, counts, #V vertex lines (>= 3 numbers; colour
// or normal values may follow), #F face lines ("n i1 .. in", colour values may follow).
OffCheck check_off(const std::string& bytes, const std::string& name) {
  OffCheck check;
  LineReader lines(bytes, name);
  std::string line;
  std::vector<std::string> words;
  // Next non-blank line without its comment, split into words; false at the end.
  auto next_words = [&]() {
    while (lines.next(line)) {
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      std::istringstream in(line);
      words.clear();
      for (std::string w; in >> w;) words.push_back(w);
      if (!words.empty()) return true;
    }
    return false;
  };
  auto number = [&](const std::string& w, bool integer) {
    char* end = nullptr;
    const double value = std::strtod(w.c_str(), &end);
    if (*end != '\0' || (integer && value != std::floor(value)))
      throw FormatError(lines.where("'" + w + "' is not " + (integer ? "an integer" : "a number")));
    return value;
  };
  if (!next_words()) cannot_read(name, "off", "no OFF keyword");
  const std::string keyword = words[0];
  if (keyword.size() < 3 || keyword.compare(keyword.size() - 3, 3, "OFF") != 0)
    cannot_read(name, "off", "it does not start with an OFF keyword");
  if (keyword.find('4') != std::string::npos || keyword.find('n') != std::string::npos)
    throw FormatError(name + ": " + keyword + " (non-3D OFF) is not supported");
  std::vector<std::string> counts(words.begin() + 1, words.end());
  if (!counts.empty() && counts[0] == "BINARY")
    throw FormatError(name + ": binary OFF is not supported (convert it to PLY or ASCII OFF)");
  if (counts.empty()) {
    if (!next_words()) cannot_read(name, "off", "no vertex and face counts");
    counts = words;
  } else {
    // OpenMesh reads the counts from the line after the keyword: move them there (it looped
    // forever on "OFF 0 0", found by fuzz_surface).
    check.clean = keyword + "\n";
    for (const std::string& w : counts) check.clean += w + ' ';
    check.clean += '\n';
  }
  if (counts.size() < 2) throw FormatError(lines.where("expected '#vertices #faces #edges'"));
  const double nv = number(counts[0], true), nf = number(counts[1], true);
  if (nv < 0 || nf < 0 || nv > INT_MAX || nf > INT_MAX || 6.0 * nv + 8.0 * nf > double(bytes.size()))
    throw FormatError(name + ": cannot read as OFF (malformed or truncated): it declares " + counts[0] +
                      " vertices and " + counts[1] + " faces, more than its " + std::to_string(bytes.size()) +
                      " bytes can hold");
  check.vertices = static_cast<long long>(nv);
  check.faces = static_cast<long long>(nf);
  check.clean.reserve(bytes.size());
  check.clean = "OFF\n" + std::to_string(check.vertices) + " " + std::to_string(check.faces) + " 0\n";
  for (long long v = 0; v < check.vertices; ++v) {
    if (!next_words()) cannot_read(name, "off", "the data ends at vertex " + std::to_string(v) + " of " + counts[0]);
    if (words.size() < 3) throw FormatError(lines.where("a vertex needs 3 coordinates"));
    for (std::size_t k = 0; k < words.size(); ++k) {
      const double value = number(words[k], false);
      if (k >= 3) continue;  // colour, normal or texture values
      if (!std::isfinite(value)) throw FormatError(lines.where("a vertex has a NaN or infinite coordinate"));
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%.17g%c", value, k < 2 ? ' ' : '\n');
      check.clean += buffer;
    }
  }
  for (long long f = 0; f < check.faces; ++f) {
    if (!next_words()) cannot_read(name, "off", "the data ends at face " + std::to_string(f) + " of " + counts[1]);
    const double n = number(words[0], true);
    if (n < 3) throw FormatError(lines.where("a face needs at least 3 vertices"));
    if (n + 1 > double(words.size())) throw FormatError(lines.where("the face lists fewer vertices than it declares"));
    check.clean += std::to_string(static_cast<long long>(n));
    for (std::size_t k = 1; k <= std::size_t(n); ++k) {
      const double index = number(words[k], true);
      if (index < 0 || index >= nv)
        throw FormatError(lines.where("face " + std::to_string(f) + " refers to vertex " + words[k] + ", outside 0.." +
                                      std::to_string(check.vertices - 1)));
      check.clean += ' ' + std::to_string(static_cast<long long>(index));
    }
    check.clean += '\n';
  }
  return check;
}

struct ObjCheck {
  long long vertices = 0, faces = 0;
  // The geometry in canonical form for OpenMesh's OBJ reader: "v x y z" lines, then "f i j k .."
  // lines with positive absolute indices. Its reader asserts (aborts the process, not an
  // exception) on a face line without a vertex it can parse — found by fuzz_surface — so it only
  // ever sees this form.
  std::string clean;
};

// Validates an OBJ line by line: '#' starts a comment, a trailing backslash continues the line;
// "v" needs 3 finite coordinates (a weight or colour may follow), "f" at least 3 vertex
// references i, i/t, i/t/n or i//n, where i is 1-based, or negative = relative to the vertices read
// so far; the other statements of the format (texture, normals, groups, materials, curves) are
// skipped; anything else is an error naming the line.
ObjCheck check_obj(const std::string& bytes, const std::string& name) {
  static const std::set<std::string> kSkipped = {
      "vt", "vn", "vp", "l", "p", "o", "g", "s", "usemtl", "mtllib", "cstype", "deg", "bmat", "step",
      "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con", "mg", "maplib",
      "usemap", "lod", "ctech", "stech", "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj"};
  ObjCheck check;
  LineReader lines(bytes, name);
  std::string vertex_lines, face_lines;
  std::vector<std::vector<long long>> faces;
  std::vector<int> face_line;
  for (std::string line; lines.next(line);) {
    for (std::string more; !line.empty() && line.back() == '\\' && lines.next(more);) line = line.substr(0, line.size() - 1) + ' ' + more;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream in(line);
    std::string keyword;
    if (!(in >> keyword)) continue;
    std::vector<std::string> words;
    for (std::string w; in >> w;) words.push_back(w);
    if (keyword == "v") {
      if (words.size() < 3) throw FormatError(lines.where("a vertex needs 3 coordinates"));
      char buffer[80];
      double xyz[3];
      for (int k = 0; k < 3; ++k) {
        char* end = nullptr;
        xyz[k] = std::strtod(words[std::size_t(k)].c_str(), &end);
        if (*end != '\0') throw FormatError(lines.where("'" + words[std::size_t(k)] + "' is not a number"));
        if (!std::isfinite(xyz[k])) throw FormatError(lines.where("a vertex has a NaN or infinite coordinate"));
      }
      std::snprintf(buffer, sizeof buffer, "v %.17g %.17g %.17g\n", xyz[0], xyz[1], xyz[2]);
      vertex_lines += buffer;
      ++check.vertices;
    } else if (keyword == "f") {
      if (words.size() < 3) throw FormatError(lines.where("a face needs at least 3 vertices"));
      std::vector<long long> refs;
      for (const std::string& w : words) {
        const std::string index = w.substr(0, w.find('/'));
        char* end = nullptr;
        const long long i = std::strtoll(index.c_str(), &end, 10);
        if (index.empty() || *end != '\0' || i == 0)
          throw FormatError(lines.where("'" + w + "' is not a vertex reference (i, i/t, i/t/n or i//n with i nonzero)"));
        const long long absolute = i > 0 ? i : check.vertices + i + 1;
        if (absolute < 1) throw FormatError(lines.where("'" + w + "' refers to a vertex before the first"));
        refs.push_back(absolute);
      }
      faces.push_back(std::move(refs));
      face_line.push_back(lines.line_number());
    } else if (kSkipped.count(keyword) == 0) {
      throw FormatError(lines.where("'" + keyword.substr(0, 40) + "' is not an OBJ statement"));
    }
  }
  check.clean = std::move(vertex_lines);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    check.clean += 'f';
    for (long long i : faces[f]) {
      if (i > check.vertices)
        throw FormatError(name + ":" + std::to_string(face_line[f]) + ": face refers to vertex " + std::to_string(i) +
                          ", the file has " + std::to_string(check.vertices));
      check.clean += ' ' + std::to_string(i);
    }
    check.clean += '\n';
  }
  check.faces = static_cast<long long>(faces.size());
  return check;
}

// True for binary STL, false for ASCII; throws when it is neither.
bool check_stl(const std::string& bytes, const std::string& name) {
  if (bytes.size() >= 84) {
    const std::uint64_t triangles = read_unsigned(bytes.data() + 80, 4, false);
    const double expected = 84.0 + 50.0 * double(triangles);
    if (double(bytes.size()) == expected) return true;
    if (bytes.compare(0, 5, "solid") != 0) {
      if (double(bytes.size()) > expected) return true;  // binary with trailing bytes
      throw FormatError(name + ": cannot read as STL (malformed or truncated): the binary header declares " +
                        std::to_string(triangles) + " triangles, needing " +
                        std::to_string(static_cast<unsigned long long>(expected)) + " bytes, but the file has " +
                        std::to_string(bytes.size()));
    }
  }
  if (bytes.compare(0, 5, "solid") == 0) return false;
  cannot_read(name, "stl", "neither ASCII ('solid ...') nor a complete binary STL");
}

// Fan-triangulates the recorded polygons, checking indices; drops zero-area fan triangles that
// repeat a vertex index.
TriMesh to_tri_mesh(SoupImporter& soup, const std::string& name) {
  TriMesh mesh;
  mesh.vertices = std::move(soup.vertices);
  const long long nv = static_cast<long long>(mesh.vertices.size());
  mesh.triangles.reserve(soup.face_begin.size());
  for (std::size_t f = 0; f < soup.face_begin.size(); ++f) {
    const std::size_t begin = soup.face_begin[f];
    const std::size_t end = f + 1 < soup.face_begin.size() ? soup.face_begin[f + 1] : soup.corners.size();
    if (end - begin < 3)
      throw FormatError(name + ": face " + std::to_string(f) + " has " + std::to_string(end - begin) +
                        " vertices; a face needs at least 3");
    for (std::size_t c = begin; c < end; ++c)
      if (soup.corners[c] < 0 || soup.corners[c] >= nv)
        throw FormatError(name + ": face " + std::to_string(f) + " refers to vertex " + std::to_string(soup.corners[c]) +
                          ", outside 0.." + std::to_string(nv - 1));
    for (std::size_t c = begin + 1; c + 1 < end; ++c) {
      const std::array<int, 3> t{soup.corners[begin], soup.corners[c], soup.corners[c + 1]};
      if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) mesh.triangles.push_back(t);
    }
  }
  return mesh;
}

void write_text_surface(std::ostream& out, const TriMesh& surface, bool obj) {
  char buffer[96];
  if (obj) {
    out << "# isotet surface: " << surface.vertices.size() << " vertices, " << surface.triangles.size() << " triangles\n";
  } else {
    out << "OFF\n" << surface.vertices.size() << ' ' << surface.triangles.size() << " 0\n";
  }
  for (const Eigen::Vector3d& v : surface.vertices) {
    std::snprintf(buffer, sizeof buffer, "%s%.17g %.17g %.17g\n", obj ? "v " : "", v.x(), v.y(), v.z());
    out << buffer;
  }
  for (const auto& t : surface.triangles) {
    if (obj)
      out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
    else
      out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  }
}

}  // namespace

TriMesh read_openmesh_surface(const InputFile& input, const std::string& extension_in) {
  std::string ext = extension_in;
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  const std::string& name = input.name;
  const std::string& bytes = input.bytes;
  if (bytes.empty()) throw FormatError(name + ": file is empty");

  OpenMesh::IO::Options options;
  long long expected_vertices = -1, expected_faces = -1;
  std::string clean_text;  // OFF and OBJ: the checked file rewritten in the form OpenMesh's reader copes with
  if (ext == "ply") {
    const PlyHeader header = parse_ply_header(bytes, name);
    if (!header.find("vertex")) cannot_read(name, "ply", "the header declares no vertex element");
    check_ply_body(header, bytes, name);
    expected_vertices = static_cast<long long>(header.find("vertex")->count);
    expected_faces = header.find("face") ? static_cast<long long>(header.find("face")->count) : 0;
    if (header.format != PlyHeader::kAscii) options += OpenMesh::IO::Options::Binary;
    if (header.format == PlyHeader::kBinaryBig) options += OpenMesh::IO::Options::MSB;
  } else if (ext == "off") {
    OffCheck off = check_off(bytes, name);
    expected_vertices = off.vertices;
    expected_faces = off.faces;
    clean_text = std::move(off.clean);
  } else if (ext == "stl") {
    if (check_stl(bytes, name)) options += OpenMesh::IO::Options::Binary;
  } else if (ext == "obj") {
    ObjCheck obj = check_obj(bytes, name);
    expected_vertices = obj.vertices;
    expected_faces = obj.faces;
    clean_text = std::move(obj.clean);
  } else {
    throw InputError(name + ": '" + ext + "' is not a surface format OpenMesh reads here (ply, obj, off, stl)");
  }

  // The bytes are already in memory (and checked): hand them to the reader module as a stream,
  // the same way for a named file and for stdin.
  SoupImporter soup;
  soup.limit = (ext == "off" || ext == "obj" ? clean_text : bytes).size();
  bool ok = false;
  {
    std::lock_guard<std::mutex> lock(g_openmesh_mutex);
    silence_openmesh();
    ReadOnlyBuffer buffer(ext == "off" || ext == "obj" ? clean_text : bytes);
    std::istream stream(&buffer);
    try {
      ok = OpenMesh::IO::IOManager().read(stream, "." + ext, soup, options);
    } catch (const std::bad_alloc&) {
      throw ResourceError(name + ": out of memory while reading");
    } catch (const std::exception& e) {
      cannot_read(name, ext, e.what());
    }
  }
  if (!ok) cannot_read(name, ext);
  if (expected_vertices >= 0 && static_cast<long long>(soup.vertices.size()) != expected_vertices)
    cannot_read(name, ext, "read " + std::to_string(soup.vertices.size()) + " vertices, the header declares " +
                               std::to_string(expected_vertices));
  if (expected_faces >= 0 && static_cast<long long>(soup.face_begin.size()) != expected_faces)
    cannot_read(name, ext, "read " + std::to_string(soup.face_begin.size()) + " faces, the header declares " +
                               std::to_string(expected_faces));
  if (ext == "obj" && soup.vertices.empty()) cannot_read(name, ext, "no vertices ('v x y z' lines)");
  TriMesh mesh = to_tri_mesh(soup, name);
  mesh.validate(name);
  return mesh;
}

void write_openmesh_surface(const std::string& path, const TriMesh& surface, const std::string& extension_in) {
  std::string ext = extension_in;
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  const std::string shown = path == "-" ? "stdout" : path;
  if (ext != "ply" && ext != "stl" && ext != "obj" && ext != "off")
    throw InputError(shown + ": '" + ext + "' is not a surface format OpenMesh writes here (ply, obj, off, stl)");
  surface.validate(shown);
  AtomicOutput out(path);
  if (ext == "obj" || ext == "off") {
    // OpenMesh's OBJ/OFF writers print float values; these plain text formats are written here
    // with 17 significant digits so that double coordinates round-trip exactly.
    write_text_surface(out.stream(), surface, ext == "obj");
    out.commit();
    return;
  }
  OpenMesh::IO::Options options = OpenMesh::IO::Options::Binary;
  const std::string& temp = out.temp_path("." + ext);
  SoupExporter exporter(surface);
  bool ok = false;
  {
    std::lock_guard<std::mutex> lock(g_openmesh_mutex);
    silence_openmesh();
    try {
      ok = OpenMesh::IO::IOManager().write(temp, exporter, options);
    } catch (const std::exception& e) {
      throw IoError(shown + ": write failed: " + e.what());
    }
  }
  if (!ok) throw IoError(shown + ": write failed (OpenMesh could not write " + upper(ext) + ")");
  out.commit();
}

}  // namespace isotet::formats
