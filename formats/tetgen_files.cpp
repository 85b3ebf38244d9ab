// TetGen .node/.ele/.face reader and writer (line-oriented; '#' starts a comment anywhere).
// Orientation: the tetgen 1.5.0 binary writes tets with det[v1-v0, v2-v0, v3-v0] > 0, isotet's
// convention, so tets are read and written unchanged (see tetgen_files.h).
#include "formats/tetgen_files.h"

#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include "formats/atomic_output.h"
#include "formats/input_file.h"
#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet::formats {

namespace {

bool ends_with(const std::string& s, const char* suffix) {
  const std::size_t n = std::char_traits<char>::length(suffix);
  return s.size() > n && s.compare(s.size() - n, n, suffix) == 0;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

bool file_exists(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

// One TetGen file: data lines split into tokens, comments and blank lines skipped.
class TetgenFile {
 public:
  explicit TetgenFile(InputFile input) : input_(std::move(input)), lines_(input_.bytes, input_.name) {
    if (input_.bytes.empty()) throw FormatError(input_.name + ": file is empty");
  }
  const std::string& name() const { return input_.name; }

  /// Next non-blank line's tokens; false at the end of the file.
  bool next(std::vector<std::string_view>& tokens) {
    tokens.clear();
    while (lines_.next(line_)) {
      const std::size_t hash = line_.find('#');
      if (hash != std::string::npos) line_.resize(hash);
      std::size_t p = 0;
      while (p < line_.size()) {
        while (p < line_.size() && is_space(line_[p])) ++p;
        const std::size_t begin = p;
        while (p < line_.size() && !is_space(line_[p])) ++p;
        if (p > begin) tokens.emplace_back(line_.data() + begin, p - begin);
      }
      if (!tokens.empty()) return true;
    }
    return false;
  }
  /// Next data line, which must have exactly `count` tokens (or `alternative`, when not 0).
  void record(std::vector<std::string_view>& tokens, std::size_t count, const std::string& what, std::size_t index,
              std::size_t total, std::size_t alternative = 0) {
    if (!next(tokens))
      throw FormatError(lines_.where("the file ends after " + std::to_string(index) + " of " + std::to_string(total) +
                                     " " + what + " records"));
    if (tokens.size() != count && (alternative == 0 || tokens.size() != alternative))
      fail(what + " line has " + std::to_string(tokens.size()) + " values; the header implies " +
           std::to_string(count));
  }
  [[noreturn]] void fail(const std::string& message) const { throw FormatError(lines_.where(message)); }
  std::size_t bytes_left() const { return input_.bytes.size() - lines_.offset(); }

  std::int64_t integer(std::string_view t, const char* what) const {
    std::int64_t value = 0;
    const char* first = t.data() + (!t.empty() && t[0] == '+' ? 1 : 0);
    const auto [end, ec] = std::from_chars(first, t.data() + t.size(), value);
    if (t.empty() || ec != std::errc() || end != t.data() + t.size())
      fail(std::string("expected ") + what + " (an integer), found '" + std::string(t.substr(0, 40)) + "'");
    return value;
  }
  double real(std::string_view t, const char* what) const {
    double value = 0;
    const char* first = t.data() + (!t.empty() && t[0] == '+' ? 1 : 0);
    const auto [end, ec] = std::from_chars(first, t.data() + t.size(), value);
    if (t.empty() || ec != std::errc() || end != t.data() + t.size())
      fail(std::string("expected ") + what + " (a number), found '" + std::string(t.substr(0, 40)) + "'");
    if (!std::isfinite(value)) fail(std::string(what) + " is " + std::string(t) + " (NaN or infinite)");
    return value;
  }
  /// A header count, checked against the bytes left before anything is allocated.
  std::size_t count(std::string_view t, const char* what, std::size_t tokens_per_record) const {
    const std::int64_t n = integer(t, what);
    if (n < 0) fail(std::string(what) + " " + std::to_string(n) + " is negative");
    // Each record needs at least one character and one separator per value.
    if (n > 0 && double(n) * double(tokens_per_record) * 2.0 - 1.0 > double(bytes_left()))
      fail("the header declares " + std::to_string(n) + " " + what + " but only " + std::to_string(bytes_left()) +
           " bytes follow");
    if (n > std::numeric_limits<int>::max()) fail(std::string(what) + " " + std::to_string(n) + " is too large");
    check_allocation(double(n), 8.0 * double(tokens_per_record), name() + ": " + what);
    return std::size_t(n);
  }

 private:
  InputFile input_;
  LineReader lines_;
  std::string line_;
};

int to_label(const TetgenFile& file, double value, const char* what) {
  const double rounded = std::round(value);
  if (rounded < double(std::numeric_limits<int>::min()) || rounded > double(std::numeric_limits<int>::max()))
    file.fail(std::string(what) + " " + std::to_string(value) + " does not fit in an int label");
  return int(rounded);
}

// Reads the .node file; returns the index base (the first node's index).
int read_nodes(TetgenFile& file, TetMesh& mesh) {
  std::vector<std::string_view> t;
  if (!file.next(t)) file.fail("no header line");
  if (t.size() < 1 || t.size() > 4) file.fail("the header must be '<#points> <dimension> <#attributes> <#markers>'");
  const std::int64_t dimension = t.size() > 1 ? file.integer(t[1], "the dimension") : 3;
  const std::int64_t attributes = t.size() > 2 ? file.integer(t[2], "the number of attributes") : 0;
  const std::int64_t markers = t.size() > 3 ? file.integer(t[3], "the number of boundary markers") : 0;
  if (dimension != 3) file.fail("dimension " + std::to_string(dimension) + " is not supported (3 expected)");
  if (attributes < 0 || attributes > 1000) file.fail("invalid number of attributes " + std::to_string(attributes));
  if (markers != 0 && markers != 1)
    file.fail("the number of boundary markers must be 0 or 1, not " + std::to_string(markers));
  const std::size_t per_record = 4 + std::size_t(attributes) + std::size_t(markers);
  const std::size_t n = file.count(t[0], "points", per_record);
  if (n == 0) file.fail("the .node file has no points (points in a .poly file are not supported)");
  mesh.vertices.resize(n);
  if (markers) mesh.vertex_labels.resize(n);
  int base = 0;
  for (std::size_t v = 0; v < n; ++v) {
    file.record(t, per_record, "point", v, n);
    const std::int64_t index = file.integer(t[0], "a point index");
    if (v == 0) {
      if (index != 0 && index != 1)
        file.fail("the first point index is " + std::to_string(index) + "; TetGen files start at 0 or 1");
      base = int(index);
    }
    if (index != std::int64_t(v) + base)
      file.fail("point index " + std::to_string(index) + " is out of sequence (expected " + std::to_string(v + base) +
                ")");
    for (int d = 0; d < 3; ++d) mesh.vertices[v][d] = file.real(t[1 + d], "a coordinate");
    if (markers) mesh.vertex_labels[v] = int(file.integer(t[per_record - 1], "a boundary marker"));
  }
  return base;
}

int vertex_index(const TetgenFile& file, std::string_view token, int base, std::size_t vertex_count, const char* what,
                 std::size_t item) {
  const std::int64_t v = file.integer(token, "a node index");
  if (v < base || v >= std::int64_t(vertex_count) + base)
    file.fail(std::string(what) + " " + std::to_string(item + std::size_t(base)) + " refers to node " +
              std::to_string(v) + ", outside " + std::to_string(base) + ".." +
              std::to_string(std::int64_t(vertex_count) + base - 1));
  return int(v - base);
}

void read_elements(TetgenFile& file, int base, TetMesh& mesh) {
  std::vector<std::string_view> t;
  if (!file.next(t)) file.fail("no header line");
  if (t.size() < 1 || t.size() > 3) file.fail("the header must be '<#tetrahedra> <nodes per tet> <#attributes>'");
  const std::int64_t corners = t.size() > 1 ? file.integer(t[1], "the number of nodes per tet") : 4;
  const std::int64_t attributes = t.size() > 2 ? file.integer(t[2], "the number of attributes") : 0;
  if (corners != 4 && corners != 10) file.fail("nodes per tet must be 4 or 10, not " + std::to_string(corners));
  if (attributes < 0 || attributes > 1000) file.fail("invalid number of attributes " + std::to_string(attributes));
  const std::size_t per_record = 1 + std::size_t(corners) + std::size_t(attributes);
  const std::size_t n = file.count(t[0], "tetrahedra", per_record);
  mesh.tets.resize(n);
  if (attributes > 0) mesh.tet_labels.resize(n);
  for (std::size_t e = 0; e < n; ++e) {
    file.record(t, per_record, "tetrahedron", e, n);
    const std::int64_t index = file.integer(t[0], "a tetrahedron index");
    if (index != std::int64_t(e) + base)
      file.fail("tetrahedron index " + std::to_string(index) + " is out of sequence (expected " +
                std::to_string(e + std::size_t(base)) + ")");
    for (int k = 0; k < 4; ++k)
      mesh.tets[e][k] = vertex_index(file, t[1 + std::size_t(k)], base, mesh.vertices.size(), "tetrahedron", e);
    for (std::size_t k = 4; k < std::size_t(corners); ++k)  // second-order nodes: checked, not kept
      vertex_index(file, t[1 + k], base, mesh.vertices.size(), "tetrahedron", e);
    if (attributes > 0)
      mesh.tet_labels[e] = to_label(file, file.real(t[1 + std::size_t(corners)], "an attribute"), "attribute");
  }
}

void read_faces(TetgenFile& file, int base, TetMesh& mesh) {
  std::vector<std::string_view> t;
  if (!file.next(t)) file.fail("no header line");
  if (t.size() < 1 || t.size() > 2) file.fail("the header must be '<#faces> <#boundary markers>'");
  const std::int64_t markers = t.size() > 1 ? file.integer(t[1], "the number of boundary markers") : 0;
  if (markers != 0 && markers != 1)
    file.fail("the number of boundary markers must be 0 or 1, not " + std::to_string(markers));
  const std::size_t per_record = 4 + std::size_t(markers);
  const std::size_t n = file.count(t[0], "faces", per_record);
  mesh.triangles.resize(n);
  if (markers) mesh.triangle_labels.resize(n);
  for (std::size_t f = 0; f < n; ++f) {
    file.record(t, per_record, "face", f, n, per_record + 2);  // `tetgen -nn` appends the two adjacent tets
    const std::int64_t index = file.integer(t[0], "a face index");
    if (index != std::int64_t(f) + base)
      file.fail("face index " + std::to_string(index) + " is out of sequence (expected " +
                std::to_string(f + std::size_t(base)) + ")");
    for (int k = 0; k < 3; ++k)
      mesh.triangles[f][k] = vertex_index(file, t[1 + std::size_t(k)], base, mesh.vertices.size(), "face", f);
    if (markers) mesh.triangle_labels[f] = int(file.integer(t[4], "a boundary marker"));
  }
}

void expect_end(TetgenFile& file) {
  std::vector<std::string_view> t;
  if (file.next(t)) file.fail("unexpected data after the last record the header declares");
}

void put_real(std::string& out, double value) {
  char text[40];
  const auto result = std::to_chars(text, text + sizeof text, value, std::chars_format::general, 17);
  out.append(text, std::size_t(result.ptr - text));
}

void put_int(std::string& out, long long value) {
  char text[24];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, std::size_t(result.ptr - text));
}

void flush_if_large(std::ostream& out, std::string& buffer, bool force = false) {
  if (force || buffer.size() > (1u << 20)) {
    out.write(buffer.data(), std::streamsize(buffer.size()));
    buffer.clear();
  }
}

}  // namespace

std::string tetgen_base(const std::string& path) {
  for (const char* ext : {".node", ".ele", ".face"})
    if (ends_with(path, ext)) return path.substr(0, path.size() - std::char_traits<char>::length(ext));
  return path;
}

TetMesh read_tetgen(const std::string& path) {
  const std::string base = tetgen_base(path);
  TetMesh mesh;
  TetgenFile nodes(read_input(base + ".node"));
  const int index_base = read_nodes(nodes, mesh);
  expect_end(nodes);
  TetgenFile elements(read_input(base + ".ele"));
  read_elements(elements, index_base, mesh);
  expect_end(elements);
  if (file_exists(base + ".face")) {
    TetgenFile faces(read_input(base + ".face"));
    read_faces(faces, index_base, mesh);
    expect_end(faces);
  }
  return mesh;
}

void write_tetgen(const std::string& path, const TetMesh& mesh) {
  if (!mesh.vertex_labels.empty() && mesh.vertex_labels.size() != mesh.vertices.size())
    throw InputError("write_tetgen: vertex labels and vertices differ in number");
  if (!mesh.tet_labels.empty() && mesh.tet_labels.size() != mesh.tets.size())
    throw InputError("write_tetgen: tet labels and tets differ in number");
  if (!mesh.triangle_labels.empty() && mesh.triangle_labels.size() != mesh.triangles.size())
    throw InputError("write_tetgen: triangle labels and triangles differ in number");
  const std::string base = tetgen_base(path);
  std::string buffer;

  AtomicOutput node_out(base + ".node");
  std::ostream& node = node_out.stream();
  const bool markers = !mesh.vertex_labels.empty();
  buffer = std::to_string(mesh.vertices.size()) + "  3  0  " + (markers ? "1" : "0") + "\n";
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    put_int(buffer, (long long)v);
    for (int d = 0; d < 3; ++d) {
      buffer += ' ';
      put_real(buffer, mesh.vertices[v][d]);
    }
    if (markers) {
      buffer += ' ';
      put_int(buffer, mesh.vertex_labels[v]);
    }
    buffer += '\n';
    flush_if_large(node, buffer);
  }
  buffer += "# written by isotet\n";
  flush_if_large(node, buffer, true);

  AtomicOutput ele_out(base + ".ele");
  std::ostream& ele = ele_out.stream();
  const bool attributes = !mesh.tet_labels.empty();
  buffer = std::to_string(mesh.tets.size()) + "  4  " + (attributes ? "1" : "0") + "\n";
  for (std::size_t e = 0; e < mesh.tets.size(); ++e) {
    put_int(buffer, (long long)e);
    for (int v : mesh.tets[e]) {
      buffer += ' ';
      put_int(buffer, v);
    }
    if (attributes) {
      buffer += ' ';
      put_int(buffer, mesh.tet_labels[e]);
    }
    buffer += '\n';
    flush_if_large(ele, buffer);
  }
  buffer += "# written by isotet\n";
  flush_if_large(ele, buffer, true);

  std::unique_ptr<AtomicOutput> face_out;
  if (!mesh.triangles.empty()) {
    face_out = std::make_unique<AtomicOutput>(base + ".face");
    std::ostream& face = face_out->stream();
    const bool face_markers = !mesh.triangle_labels.empty();
    buffer = std::to_string(mesh.triangles.size()) + "  " + (face_markers ? "1" : "0") + "\n";
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      put_int(buffer, (long long)f);
      for (int v : mesh.triangles[f]) {
        buffer += ' ';
        put_int(buffer, v);
      }
      if (face_markers) {
        buffer += ' ';
        put_int(buffer, mesh.triangle_labels[f]);
      }
      buffer += '\n';
      flush_if_large(face, buffer);
    }
    buffer += "# written by isotet\n";
    flush_if_large(face, buffer, true);
  }
  // All files are complete: only now replace the targets. SIGINT/SIGTERM are held back across
  // the renames so an interrupt cannot pair a new .node with an old .ele.
  sigset_t interrupts, previous;
  sigemptyset(&interrupts);
  sigaddset(&interrupts, SIGINT);
  sigaddset(&interrupts, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &interrupts, &previous);
  try {
    node_out.commit();
    ele_out.commit();
    if (face_out)
      face_out->commit();
    else if (file_exists(base + ".face"))
      std::remove((base + ".face").c_str());  // a .face left from an earlier mesh would be read with this one
  } catch (...) {
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    throw;
  }
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);  // a held-back signal is delivered here
}

}  // namespace isotet::formats
