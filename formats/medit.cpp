// Medit .mesh reader and writer. The reader walks whitespace-separated tokens ('#' starts a
// comment to the end of the line); keywords are case-insensitive and may sit anywhere. Line
// numbers are computed only for error messages.
#include "formats/medit.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet::formats {

namespace {

bool is_space(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

class Tokens {
 public:
  Tokens(const std::string& bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  std::string_view next() {
    skip();
    start_ = pos_;
    while (pos_ < bytes_.size() && !is_space(bytes_[pos_]) && bytes_[pos_] != '#') ++pos_;
    return std::string_view(bytes_.data() + start_, pos_ - start_);
  }
  std::size_t start() const { return start_; }
  std::size_t left() const { return bytes_.size() - pos_; }

  std::string where(std::size_t pos) const {
    const auto line =
        1 + std::count(bytes_.begin(), bytes_.begin() + std::ptrdiff_t(std::min(pos, bytes_.size())), '\n');
    return name_ + ":" + std::to_string(line) + ": ";
  }
  [[noreturn]] void fail_at(std::size_t pos, const std::string& message) const {
    throw FormatError(where(pos) + message);
  }
  [[noreturn]] void fail(const std::string& message) const { fail_at(start_, message); }

  std::int64_t integer(const char* what) {
    const std::string_view t = next();
    if (t.empty()) fail(std::string("the file ends where ") + what + " was expected");
    std::int64_t value = 0;
    const char* first = t.data() + (t[0] == '+' ? 1 : 0);
    const auto [end, ec] = std::from_chars(first, t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size())
      fail(std::string("expected ") + what + " (an integer), found '" + std::string(t.substr(0, 40)) + "'");
    return value;
  }
  double real(const char* what) {
    const std::string_view t = next();
    if (t.empty()) fail(std::string("the file ends where ") + what + " was expected");
    double value = 0;
    const char* first = t.data() + (t[0] == '+' ? 1 : 0);
    const auto [end, ec] = std::from_chars(first, t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size())
      fail(std::string("expected ") + what + " (a number), found '" + std::string(t.substr(0, 40)) + "'");
    if (!std::isfinite(value)) fail(std::string(what) + " is " + std::string(t) + " (NaN or infinite)");
    return value;
  }

 private:
  void skip() {
    while (pos_ < bytes_.size()) {
      if (is_space(bytes_[pos_])) {
        ++pos_;
      } else if (bytes_[pos_] == '#') {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }
  const std::string& bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
  std::size_t start_ = 0;
};

// Sections isotet does not use, with the number of integers/reals per entry (Dimension 3).
int skipped_entry_size(const std::string& keyword) {
  struct Entry {
    const char* name;
    int size;
  };
  // clang-format off
  static const Entry table[] = {
      {"edges", 3},           {"corners", 1},          {"ridges", 1},
      {"requiredvertices", 1}, {"requirededges", 1},   {"requiredtriangles", 1},
      {"requiredquadrilaterals", 1}, {"requiredtetrahedra", 1}, {"normals", 3},
      {"tangents", 3},        {"normalatvertices", 2}, {"tangentatvertices", 2},
      {"tangentatedges", 3},  {"normalattrianglevertices", 3}, {"normalatquadrilateralvertices", 3},
      {"quadrilaterals", 5},  {"hexahedra", 9},        {"prisms", 7},
      {"pyramids", 6},        {"edgesp2", 4},          {"trianglesp2", 7},
      {"quadrilateralsq2", 10}, {"tetrahedrap2", 11},  {"hexahedraq2", 28},
  };
  // clang-format on
  for (const Entry& entry : table)
    if (keyword == entry.name) return entry.size;
  return 0;
}

// Reads `count` entries of `corners` 1-based indices followed by a ref.
template <std::size_t N>
void read_cells(Tokens& in, std::int64_t count, const char* what, std::vector<std::array<int, N>>& cells,
                std::vector<int>& refs, std::vector<std::size_t>& positions) {
  cells.resize(std::size_t(count));
  refs.resize(std::size_t(count));
  positions.resize(std::size_t(count));
  for (std::size_t c = 0; c < cells.size(); ++c) {
    for (std::size_t k = 0; k < N; ++k) {
      const std::int64_t v = in.integer("a vertex index");
      if (k == 0) positions[c] = in.start();
      if (v < 1 || v > std::numeric_limits<int>::max())
        in.fail(std::string(what) + " " + std::to_string(c + 1) + " refers to vertex " + std::to_string(v) +
                " (indices start at 1)");
      cells[c][k] = int(v - 1);
    }
    const std::int64_t ref = in.integer("a reference");
    if (ref < std::numeric_limits<int>::min() || ref > std::numeric_limits<int>::max())
      in.fail("reference " + std::to_string(ref) + " does not fit in an int");
    refs[c] = int(ref);
  }
}

void drop_if_all_zero(std::vector<int>& refs) {
  if (std::all_of(refs.begin(), refs.end(), [](int r) { return r == 0; })) refs.clear();
}

// Refuses, before allocating, a count whose entries cannot fit in the bytes left.
void check_count(Tokens& in, std::int64_t count, int per_entry, const std::string& keyword) {
  if (count < 0) in.fail(keyword + " count " + std::to_string(count) + " is negative");
  // Each number needs at least one character and one separator.
  if (double(count) * per_entry * 2.0 - 1.0 > double(in.left()) && count > 0)
    in.fail(keyword + " declares " + std::to_string(count) + " entries but only " + std::to_string(in.left()) +
            " bytes follow");
  if (count > std::numeric_limits<int>::max()) in.fail(keyword + " count " + std::to_string(count) + " is too large");
  check_allocation(double(count), 8.0 * per_entry, keyword);
}

template <std::size_t N>
void check_indices(const Tokens& in, const std::vector<std::array<int, N>>& cells,
                   const std::vector<std::size_t>& positions, std::size_t vertex_count, const char* what) {
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (int v : cells[c])
      if (std::size_t(v) >= vertex_count)
        in.fail_at(positions[c], std::string(what) + " " + std::to_string(c + 1) + " refers to vertex " +
                                     std::to_string(v + 1) + ", outside 1.." + std::to_string(vertex_count));
}

void put_real(std::string& out, double value) {
  char text[40];
  const auto result = std::to_chars(text, text + sizeof text, value, std::chars_format::general, 17);
  out.append(text, std::size_t(result.ptr - text));
}

void put_int(std::string& out, int value) {
  char text[16];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, std::size_t(result.ptr - text));
}

void flush_if_large(std::ostream& out, std::string& buffer) {
  if (buffer.size() > (1u << 20)) {
    out.write(buffer.data(), std::streamsize(buffer.size()));
    buffer.clear();
  }
}

}  // namespace

TetMesh read_medit(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw FormatError(name + ": file is empty");
  Tokens in(bytes, name);
  TetMesh mesh;
  bool have_version = false, have_dimension = false, have_vertices = false, have_tets = false, have_triangles = false;
  std::vector<std::size_t> tet_positions, triangle_positions;
  for (;;) {
    const std::string_view token = in.next();
    if (token.empty()) break;
    const std::string keyword = lower(token);
    if (keyword == "end") break;
    if (keyword == "meshversionformatted") {
      const std::int64_t version = in.integer("the version");
      if (version != 1 && version != 2)
        in.fail("MeshVersionFormatted " + std::to_string(version) + " is not supported (1 or 2)");
      have_version = true;
      continue;
    }
    if (!have_version) in.fail("expected 'MeshVersionFormatted 1|2' before '" + std::string(token.substr(0, 40)) + "'");
    if (keyword == "dimension") {
      const std::int64_t dimension = in.integer("the dimension");
      if (dimension != 3)
        in.fail("Dimension " + std::to_string(dimension) + " is not supported (isotet reads 3D meshes)");
      have_dimension = true;
      continue;
    }
    if (!have_dimension) in.fail("expected 'Dimension 3' before '" + std::string(token.substr(0, 40)) + "'");
    if (keyword == "vertices") {
      if (have_vertices) in.fail("Vertices appears twice");
      have_vertices = true;
      const std::int64_t count = in.integer("the number of vertices");
      check_count(in, count, 4, "Vertices");
      mesh.vertices.resize(std::size_t(count));
      mesh.vertex_labels.resize(std::size_t(count));
      for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
        for (int d = 0; d < 3; ++d) mesh.vertices[v][d] = in.real("a coordinate");
        const std::int64_t ref = in.integer("a vertex reference");
        if (ref < std::numeric_limits<int>::min() || ref > std::numeric_limits<int>::max())
          in.fail("reference " + std::to_string(ref) + " does not fit in an int");
        mesh.vertex_labels[v] = int(ref);
      }
    } else if (keyword == "tetrahedra") {
      if (have_tets) in.fail("Tetrahedra appears twice");
      have_tets = true;
      const std::int64_t count = in.integer("the number of tetrahedra");
      check_count(in, count, 5, "Tetrahedra");
      read_cells(in, count, "tetrahedron", mesh.tets, mesh.tet_labels, tet_positions);
    } else if (keyword == "triangles") {
      if (have_triangles) in.fail("Triangles appears twice");
      have_triangles = true;
      const std::int64_t count = in.integer("the number of triangles");
      check_count(in, count, 4, "Triangles");
      read_cells(in, count, "triangle", mesh.triangles, mesh.triangle_labels, triangle_positions);
    } else if (const int size = skipped_entry_size(keyword); size > 0) {
      const std::int64_t count = in.integer("the number of entries");
      check_count(in, count, size, std::string(token));
      for (std::int64_t i = 0; i < count * size; ++i)
        if (in.next().empty()) in.fail(std::string(token) + ": the file ends inside the section");
    } else {
      in.fail("unknown keyword '" + std::string(token.substr(0, 40)) + "'");
    }
  }
  if (!have_vertices) throw FormatError(name + ": the file has no Vertices section");
  check_indices(in, mesh.tets, tet_positions, mesh.vertices.size(), "tetrahedron");
  check_indices(in, mesh.triangles, triangle_positions, mesh.vertices.size(), "triangle");
  drop_if_all_zero(mesh.vertex_labels);
  drop_if_all_zero(mesh.tet_labels);
  drop_if_all_zero(mesh.triangle_labels);
  return mesh;
}

void write_medit(std::ostream& out, const TetMesh& mesh) {
  auto label = [](const std::vector<int>& labels, std::size_t i) { return labels.empty() ? 0 : labels[i]; };
  if (!mesh.vertex_labels.empty() && mesh.vertex_labels.size() != mesh.vertices.size())
    throw InputError("write_medit: vertex labels and vertices differ in number");
  if (!mesh.tet_labels.empty() && mesh.tet_labels.size() != mesh.tets.size())
    throw InputError("write_medit: tet labels and tets differ in number");
  if (!mesh.triangle_labels.empty() && mesh.triangle_labels.size() != mesh.triangles.size())
    throw InputError("write_medit: triangle labels and triangles differ in number");
  std::string buffer =
      "MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n" + std::to_string(mesh.vertices.size()) + "\n";
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (int d = 0; d < 3; ++d) {
      put_real(buffer, mesh.vertices[v][d]);
      buffer += ' ';
    }
    put_int(buffer, label(mesh.vertex_labels, v));
    buffer += '\n';
    flush_if_large(out, buffer);
  }
  if (!mesh.triangles.empty()) {
    buffer += "\nTriangles\n" + std::to_string(mesh.triangles.size()) + "\n";
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int v : mesh.triangles[t]) {
        put_int(buffer, v + 1);
        buffer += ' ';
      }
      put_int(buffer, label(mesh.triangle_labels, t));
      buffer += '\n';
      flush_if_large(out, buffer);
    }
  }
  buffer += "\nTetrahedra\n" + std::to_string(mesh.tets.size()) + "\n";
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    for (int v : mesh.tets[t]) {
      put_int(buffer, v + 1);
      buffer += ' ';
    }
    put_int(buffer, label(mesh.tet_labels, t));
    buffer += '\n';
    flush_if_large(out, buffer);
  }
  buffer += "\nEnd\n";
  out.write(buffer.data(), std::streamsize(buffer.size()));
}

}  // namespace isotet::formats
