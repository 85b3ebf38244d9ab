#include "formats/gmsh_msh.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>
#include <unordered_map>
#include <vector>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet::formats {

namespace {

// ---------------------------------------------------------------------------------------------
// Writing

// Writes values as ASCII (space-separated, newline on request) or raw little-endian binary.
class MshWriter {
 public:
  MshWriter(std::ostream& out, bool binary) : out_(out), binary_(binary) {}
  void size(std::uint64_t v) {
    if (binary_)
      raw(v);
    else
      out_ << v << ' ';
  }
  void integer(std::int32_t v) {
    if (binary_)
      raw(v);
    else
      out_ << v << ' ';
  }
  void real(double v) {
    if (binary_) {
      raw(v);
    } else {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%.17g ", v);
      out_ << buffer;
    }
  }
  void newline() {
    if (!binary_) out_ << '\n';
  }
  // After a binary block, Gmsh puts a newline before the $End line.
  void end(const char* section) { out_ << (binary_ ? "\n" : "") << "$End" << section << "\n"; }

 private:
  template <typename T>
  void raw(T v) {
    out_.write(reinterpret_cast<const char*>(&v), sizeof v);
  }
  std::ostream& out_;
  bool binary_;
};

// `no_value` more entries (tags after the values') get NaN: the triangles of an $ElementData, since
// meshio needs a value for every element.
void write_field(MshWriter& w, std::ostream& out, const char* section, const std::string& name,
                 const std::vector<double>& values, const std::vector<std::size_t>& order, std::size_t no_value = 0) {
  std::string quoted = name;
  std::replace(quoted.begin(), quoted.end(), '"', '\'');
  out << "$" << section << "\n1\n\"" << quoted << "\"\n1\n0\n3\n0\n1\n" << values.size() + no_value << "\n";
  for (std::size_t k = 0; k < order.size(); ++k) {
    w.integer(std::int32_t(k + 1));
    w.real(values[order[k]]);
    w.newline();
  }
  for (std::size_t k = 0; k < no_value; ++k) {
    w.integer(std::int32_t(order.size() + k + 1));
    w.real(std::numeric_limits<double>::quiet_NaN());
    w.newline();
  }
  w.end(section);
}

}  // namespace

void write_gmsh_msh(std::ostream& out, const TetMesh& mesh, bool binary) {
  mesh.validate("msh output");
  const std::size_t nv = mesh.vertices.size(), nt = mesh.tets.size();
  if (nv > std::size_t(INT32_MAX) || nt > std::size_t(INT32_MAX))
    throw InputError("msh output: more than 2^31 vertices or tets (element data tags are int)");
  MshWriter w(out, binary);

  // Entities: one per distinct label (or one), tets grouped by label, stable.
  const bool labelled = !mesh.tet_labels.empty();
  std::vector<int> labels;
  if (labelled) {
    labels = mesh.tet_labels;
    std::sort(labels.begin(), labels.end());
    labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  } else {
    labels = {0};
  }
  const bool all_positive = labelled && labels.front() > 0;
  auto entity_of = [&](std::size_t t) {
    if (!labelled) return 0;
    return int(std::lower_bound(labels.begin(), labels.end(), mesh.tet_labels[t]) - labels.begin());
  };
  auto physical_tag = [&](int k) { return all_positive ? labels[std::size_t(k)] : k + 1; };
  std::vector<std::size_t> order(nt);
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return entity_of(a) < entity_of(b); });
  const std::size_t entities = labels.size();
  std::vector<std::size_t> block_size(entities, 0);
  std::vector<Eigen::AlignedBox3d> boxes(entities);
  for (std::size_t t = 0; t < nt; ++t) {
    const int e = entity_of(t);
    ++block_size[std::size_t(e)];
    for (int v : mesh.tets[t]) boxes[std::size_t(e)].extend(mesh.vertices[std::size_t(v)]);
  }
  // Triangles (interfaces, boundary faces): one surface entity per distinct label (or one), grouped.
  const std::size_t ntri = mesh.triangles.size();
  if (ntri > std::size_t(INT32_MAX) - nt) throw InputError("msh output: more than 2^31 elements");
  const bool triangles_labelled = !mesh.triangle_labels.empty();
  std::vector<int> surface_labels;
  if (triangles_labelled) {
    surface_labels = mesh.triangle_labels;
    std::sort(surface_labels.begin(), surface_labels.end());
    surface_labels.erase(std::unique(surface_labels.begin(), surface_labels.end()), surface_labels.end());
  } else if (ntri > 0) {
    surface_labels = {0};
  }
  const bool surface_tags_are_labels = triangles_labelled && surface_labels.front() > 0;
  auto surface_of = [&](std::size_t f) {
    if (!triangles_labelled) return 0;
    return int(std::lower_bound(surface_labels.begin(), surface_labels.end(), mesh.triangle_labels[f]) - surface_labels.begin());
  };
  auto surface_physical = [&](int k) { return surface_tags_are_labels ? surface_labels[std::size_t(k)] : k + 1; };
  std::vector<std::size_t> triangle_order(ntri);
  std::iota(triangle_order.begin(), triangle_order.end(), std::size_t(0));
  std::stable_sort(triangle_order.begin(), triangle_order.end(),
                   [&](std::size_t a, std::size_t b) { return surface_of(a) < surface_of(b); });
  const std::size_t surfaces = surface_labels.size();
  std::vector<std::size_t> surface_size(surfaces, 0);
  std::vector<Eigen::AlignedBox3d> surface_boxes(surfaces);
  for (std::size_t f = 0; f < ntri; ++f) {
    const int e = surface_of(f);
    ++surface_size[std::size_t(e)];
    for (int v : mesh.triangles[f]) surface_boxes[std::size_t(e)].extend(mesh.vertices[std::size_t(v)]);
  }

  out << "$MeshFormat\n4.1 " << (binary ? 1 : 0) << " 8\n";
  if (binary) {
    const std::int32_t one = 1;
    out.write(reinterpret_cast<const char*>(&one), 4);
    out << "\n";
  }
  out << "$EndMeshFormat\n";

  // Names: every region ("region_L" unless tet_label_names has one), named triangle labels only.
  auto quoted = [](std::string name) {
    std::replace(name.begin(), name.end(), '"', '\'');
    std::replace(name.begin(), name.end(), '\n', ' ');
    return "\"" + name + "\"";
  };
  std::vector<std::string> name_lines;
  if (labelled)
    for (std::size_t k = 0; k < entities; ++k) {
      const auto named = mesh.tet_label_names.find(labels[k]);
      name_lines.push_back("3 " + std::to_string(physical_tag(int(k))) + " " +
                           quoted(named != mesh.tet_label_names.end() ? named->second : "region_" + std::to_string(labels[k])));
    }
  if (triangles_labelled)
    for (std::size_t k = 0; k < surfaces; ++k) {
      const auto named = mesh.triangle_label_names.find(surface_labels[k]);
      if (named != mesh.triangle_label_names.end())
        name_lines.push_back("2 " + std::to_string(surface_physical(int(k))) + " " + quoted(named->second));
    }
  if (!name_lines.empty()) {
    out << "$PhysicalNames\n" << name_lines.size() << "\n";
    for (const std::string& line : name_lines) out << line << "\n";
    out << "$EndPhysicalNames\n";
  }

  out << "$Entities\n";
  w.size(0);
  w.size(0);
  w.size(surfaces);
  w.size(entities);
  w.newline();
  auto write_box = [&](const Eigen::AlignedBox3d& box) {
    for (int a = 0; a < 3; ++a) w.real(box.isEmpty() ? 0.0 : box.min()[a]);
    for (int a = 0; a < 3; ++a) w.real(box.isEmpty() ? 0.0 : box.max()[a]);
  };
  // One entity line: tag k + 1, its box, its physical tag if it has one, no bounding entities.
  auto write_entity = [&](std::size_t k, const Eigen::AlignedBox3d& box, bool has_physical, std::int32_t physical) {
    w.integer(std::int32_t(k + 1));
    write_box(box);
    w.size(has_physical ? 1 : 0);
    if (has_physical) w.integer(physical);
    w.size(0);
    w.newline();
  };
  for (std::size_t k = 0; k < surfaces; ++k)
    write_entity(k, surface_boxes[k], triangles_labelled, triangles_labelled ? surface_physical(int(k)) : 0);
  for (std::size_t k = 0; k < entities; ++k) write_entity(k, boxes[k], labelled, labelled ? physical_tag(int(k)) : 0);
  w.end("Entities");

  out << "$Nodes\n";
  w.size(1);
  w.size(nv);
  w.size(nv ? 1 : 0);
  w.size(nv);
  w.newline();
  w.integer(3);
  w.integer(1);
  w.integer(0);
  w.size(nv);
  w.newline();
  for (std::size_t v = 0; v < nv; ++v) {
    w.size(v + 1);
    w.newline();
  }
  for (const Eigen::Vector3d& p : mesh.vertices) {
    w.real(p.x());
    w.real(p.y());
    w.real(p.z());
    w.newline();
  }
  w.end("Nodes");

  out << "$Elements\n";
  std::size_t nonempty_blocks = 0;
  for (std::size_t size : block_size) nonempty_blocks += size > 0;
  for (std::size_t size : surface_size) nonempty_blocks += size > 0;
  w.size(nonempty_blocks);
  w.size(nt + ntri);
  w.size(nt + ntri ? 1 : 0);
  w.size(nt + ntri);
  w.newline();
  std::size_t next = 0;
  for (std::size_t k = 0; k < entities; ++k) {
    if (block_size[k] == 0) continue;
    w.integer(3);
    w.integer(std::int32_t(k + 1));
    w.integer(4);
    w.size(block_size[k]);
    w.newline();
    for (std::size_t i = 0; i < block_size[k]; ++i, ++next) {
      w.size(next + 1);
      for (int v : mesh.tets[order[next]]) w.size(std::uint64_t(v) + 1);
      w.newline();
    }
  }
  // Triangles after the tets: element tags nt+1.., so the tets' tags (and $ElementData) stay 1..nt.
  std::size_t next_triangle = 0;
  for (std::size_t k = 0; k < surfaces; ++k) {
    if (surface_size[k] == 0) continue;
    w.integer(2);
    w.integer(std::int32_t(k + 1));
    w.integer(2);
    w.size(surface_size[k]);
    w.newline();
    for (std::size_t i = 0; i < surface_size[k]; ++i, ++next_triangle) {
      w.size(nt + next_triangle + 1);
      for (int v : mesh.triangles[triangle_order[next_triangle]]) w.size(std::uint64_t(v) + 1);
      w.newline();
    }
  }
  w.end("Elements");

  std::vector<std::size_t> identity(nv);
  std::iota(identity.begin(), identity.end(), std::size_t(0));
  for (const NamedField& field : mesh.point_data) write_field(w, out, "NodeData", field.name, field.values, identity);
  for (const NamedField& field : mesh.cell_data) write_field(w, out, "ElementData", field.name, field.values, order, ntri);
}

// ---------------------------------------------------------------------------------------------
// Reading

namespace {

// Nodes per element for the Gmsh element types (0: unknown).
int nodes_per_element(int type) {
  static const int kNodes[] = {0,  2,  3,  4,  4,  8,  6,  5,  3,  6,  9,  10, 27, 18, 14, 1,  8,  20, 15, 13,
                               9,  10, 12, 15, 15, 21, 4,  5,  6,  20, 35, 56, 0,  0,  0,  0,  16, 25, 36, 0};
  if (type > 0 && type < int(sizeof kNodes / sizeof kNodes[0])) return kNodes[type];
  return 0;
}

class MshCursor {
 public:
  MshCursor(const std::string& bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  bool binary = false;
  int data_size = 8;

  std::string where(const std::string& message) const {
    if (binary) return name_ + ": " + message;
    return name_ + ":" + std::to_string(item_line_) + ": " + message;
  }
  [[noreturn]] void fail(const std::string& message) const { throw FormatError(where(message)); }
  std::size_t remaining() const { return bytes_.size() - pos_; }

  // Skips whitespace; false at the end of the input.
  bool skip_space() {
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) {
      if (bytes_[pos_] == '\n') ++line_;
      ++pos_;
    }
    return pos_ < bytes_.size();
  }
  // The rest of the current line (without '\r'), consuming its '\n'.
  std::string line() {
    item_line_ = line_;
    const std::size_t end = bytes_.find('\n', pos_);
    const std::size_t stop = end == std::string::npos ? bytes_.size() : end;
    std::string out = bytes_.substr(pos_, stop - pos_);
    if (!out.empty() && out.back() == '\r') out.pop_back();
    pos_ = end == std::string::npos ? bytes_.size() : end + 1;
    ++line_;
    return out;
  }
  // Consumes spaces up to and including the end of the line (before binary data).
  void end_of_line() {
    while (pos_ < bytes_.size() && (bytes_[pos_] == ' ' || bytes_[pos_] == '\t' || bytes_[pos_] == '\r')) ++pos_;
    if (pos_ < bytes_.size() && bytes_[pos_] == '\n') {
      ++pos_;
      ++line_;
    }
  }
  std::string token() {
    if (!skip_space()) fail("unexpected end of file");
    item_line_ = line_;
    const std::size_t start = pos_;
    while (pos_ < bytes_.size() && !std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
    return bytes_.substr(start, pos_ - start);
  }
  long long ascii_integer() {
    const std::string t = token();
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(t.c_str(), &end, 10);
    if (*end != '\0' || t.empty() || errno == ERANGE) fail("'" + t + "' is not an integer");
    return v;
  }
  double ascii_real() {
    const std::string t = token();
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (*end != '\0' || t.empty()) fail("'" + t + "' is not a number");
    return v;
  }
  // A quoted string (physical or view name) on the current line.
  std::string quoted() {
    if (!skip_space()) fail("unexpected end of file");
    std::string l = line();
    const auto a = l.find('"'), b = l.rfind('"');
    if (a == std::string::npos || b == a) return l;
    return l.substr(a + 1, b - a - 1);
  }

  std::uint64_t size_value() {
    if (!binary) {
      const long long v = ascii_integer();
      if (v < 0) fail("negative count or tag " + std::to_string(v));
      return std::uint64_t(v);
    }
    if (data_size == 4) return raw<std::uint32_t>();
    return raw<std::uint64_t>();
  }
  int int_value() {
    if (!binary) {
      const long long v = ascii_integer();
      if (v < INT32_MIN || v > INT32_MAX) fail("integer " + std::to_string(v) + " out of range");
      return int(v);
    }
    return raw<std::int32_t>();
  }
  double real_value() { return binary ? raw<double>() : ascii_real(); }

  // Checks that `count` items of at least `ascii_bytes` / `binary_bytes` each can be present.
  void check_count(std::uint64_t count, double ascii_bytes, double binary_bytes, const std::string& what) {
    if (double(count) * (binary ? binary_bytes : ascii_bytes) > double(remaining()))
      fail(what + ": " + std::to_string(count) + " declared, more than the remaining " + std::to_string(remaining()) +
           " bytes can hold (truncated?)");
  }

  void expect_end(const std::string& section) {
    if (!skip_space()) fail("unexpected end of file in $" + section);
    const std::string l = line();
    if (l.compare(0, 4 + section.size(), "$End" + section) != 0) fail("expected $End" + section + ", found '" + l.substr(0, 40) + "'");
  }
  void skip_section(const std::string& section) {
    const std::string end = "$End" + section;
    while (skip_space()) {
      if (line().compare(0, end.size(), end) == 0) return;
    }
    fail("$" + section + " is not closed by " + end);
  }

 private:
  template <typename T>
  T raw() {
    if (remaining() < sizeof(T)) fail("the binary data ends early (truncated)");
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }

  const std::string& bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int item_line_ = 1;  // line of the last token or line read, for messages
};

struct Field {
  std::string name;
  std::vector<std::pair<std::uint64_t, double>> values;  // (tag, value)
};

void read_data_section(MshCursor& c, const std::string& section, std::vector<Field>& fields) {
  Field field;
  // Every tag takes at least two bytes: counts beyond that are malformed (and must not spin).
  auto tag_count = [&](const char* what) {
    const long long n = c.ascii_integer();
    if (n < 0 || double(n) * 2 > double(c.remaining())) c.fail("$" + section + ": bad number of " + what + " tags");
    return n;
  };
  const long long strings = tag_count("string");
  c.end_of_line();
  for (long long s = 0; s < strings; ++s) {
    const std::string q = c.quoted();
    if (s == 0) field.name = q;
  }
  const long long reals = tag_count("real");
  for (long long r = 0; r < reals; ++r) c.ascii_real();
  const long long integers = tag_count("integer");
  std::vector<long long> tags;
  for (long long i = 0; i < integers; ++i) tags.push_back(c.ascii_integer());
  c.end_of_line();
  if (tags.size() < 3 || tags[1] < 1 || tags[2] < 0) c.fail("$" + section + " needs integer tags: step, components, count");
  const std::uint64_t components = std::uint64_t(tags[1]), count = std::uint64_t(tags[2]);
  c.check_count(count, 2.0 * double(1 + components), 4.0 + 8.0 * double(components), "$" + section + " values");
  for (std::uint64_t k = 0; k < count; ++k) {
    const std::uint64_t tag = c.binary ? std::uint64_t(std::uint32_t(c.int_value())) : c.size_value();
    double first = c.real_value();
    for (std::uint64_t extra = 1; extra < components; ++extra) c.real_value();
    if (components == 1) field.values.emplace_back(tag, first);
  }
  c.expect_end(section);
  if (components == 1) fields.push_back(std::move(field));
}

// Index lookup for tags that may be sparse.
class TagMap {
 public:
  void reserve_dense(std::uint64_t max_tag) {
    if (max_tag < std::uint64_t(1) << 28) dense_.assign(std::size_t(max_tag) + 1, -1);
  }
  void set(std::uint64_t tag, int index) {
    if (tag < dense_.size())
      dense_[std::size_t(tag)] = index;
    else
      sparse_[tag] = index;
  }
  int find(std::uint64_t tag) const {
    if (tag < dense_.size()) return dense_[std::size_t(tag)];
    const auto it = sparse_.find(tag);
    return it == sparse_.end() ? -1 : it->second;
  }

 private:
  std::vector<int> dense_;
  std::unordered_map<std::uint64_t, int> sparse_;
};

int label_from_name(const std::string& name, int fallback) {
  if (name.compare(0, 7, "region_") != 0 || name.size() == 7) return fallback;
  char* end = nullptr;
  const long v = std::strtol(name.c_str() + 7, &end, 10);
  if (*end != '\0' || v < INT32_MIN || v > INT32_MAX) return fallback;
  return int(v);
}

}  // namespace

TetMesh read_gmsh_msh(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw FormatError(name + ": file is empty");
  MshCursor c(bytes, name);
  TetMesh mesh;
  bool have_format = false, have_nodes = false, have_elements = false;
  std::map<std::pair<int, int>, std::string> physical_names;  // (dim, tag) -> name
  std::map<int, std::vector<int>> volume_physicals;           // volume entity tag -> physical tags
  TagMap node_index;
  std::vector<int> tet_entity;
  std::vector<int> triangle_entity;
  std::map<int, std::vector<int>> surface_physicals;
  TagMap element_to_tet;
  std::vector<Field> node_fields, element_fields;

  while (c.skip_space()) {
    const std::string header = c.line();
    if (header.empty() || header[0] != '$') c.fail("expected a $Section, found '" + header.substr(0, 40) + "'");
    const std::string section = header.substr(1, header.find_first_of(" \t") - 1);
    if (!have_format && section != "MeshFormat") c.fail("the file must start with $MeshFormat");
    if (section == "MeshFormat") {
      const std::string version = c.token();
      const long long file_type = c.ascii_integer();
      const long long data_size = c.ascii_integer();
      if (version != "4.1") c.fail("MSH version " + version + " is not read (only 4.1; re-save with Gmsh -format msh41)");
      if (file_type != 0 && file_type != 1) c.fail("file-type must be 0 (ASCII) or 1 (binary)");
      if (data_size != 4 && data_size != 8) c.fail("data-size must be 4 or 8");
      c.end_of_line();
      if (file_type == 1) {
        c.binary = true;
        c.data_size = int(data_size);
        const int one = c.int_value();
        if (one != 1) c.fail("big-endian binary MSH is not read");
      }
      c.expect_end("MeshFormat");
      have_format = true;
    } else if (section == "PhysicalNames") {
      const long long count = c.ascii_integer();
      if (count < 0 || double(count) * 6 > double(c.remaining())) c.fail("bad $PhysicalNames count");
      for (long long k = 0; k < count; ++k) {
        const long long dim = c.ascii_integer(), tag = c.ascii_integer();
        physical_names[{int(dim), int(tag)}] = c.quoted();
      }
      c.expect_end("PhysicalNames");
    } else if (section == "Entities") {
      std::uint64_t counts[4];
      for (auto& n : counts) n = c.size_value();
      for (int dim = 0; dim < 4; ++dim) {
        c.check_count(counts[dim], 8, 4 + 24, "$Entities");
        for (std::uint64_t k = 0; k < counts[dim]; ++k) {
          const int tag = c.int_value();
          for (int b = 0; b < (dim == 0 ? 3 : 6); ++b) c.real_value();
          const std::uint64_t physicals = c.size_value();
          c.check_count(physicals, 2, 4, "physical tags");
          std::vector<int> tags;
          for (std::uint64_t p = 0; p < physicals; ++p) tags.push_back(c.int_value());
          if (dim == 3) volume_physicals[tag] = tags;
          if (dim == 2) surface_physicals[tag] = tags;
          if (dim > 0) {
            const std::uint64_t bounding = c.size_value();
            c.check_count(bounding, 2, 4, "bounding entities");
            for (std::uint64_t b = 0; b < bounding; ++b) c.int_value();
          }
        }
      }
      c.expect_end("Entities");
    } else if (section == "Nodes") {
      if (have_nodes) c.fail("a second $Nodes section");
      have_nodes = true;
      const std::uint64_t blocks = c.size_value(), count = c.size_value();
      c.size_value();
      const std::uint64_t max_tag = c.size_value();
      c.check_count(count, 8, double(c.data_size) + 24, "nodes");
      if (count > std::uint64_t(INT32_MAX)) c.fail("more than 2^31 nodes");
      check_allocation(double(count), sizeof(Eigen::Vector3d) + sizeof(int), name + ": nodes");
      mesh.vertices.reserve(std::size_t(count));
      if (max_tag <= 4 * count + 16) node_index.reserve_dense(max_tag);
      for (std::uint64_t b = 0; b < blocks; ++b) {
        c.int_value();
        c.int_value();
        const int parametric = c.int_value();
        const std::uint64_t in_block = c.size_value();
        if (in_block > count - mesh.vertices.size()) c.fail("node blocks hold more nodes than declared");
        std::vector<std::uint64_t> tags(static_cast<std::size_t>(in_block));
        for (auto& t : tags) t = c.size_value();
        for (std::uint64_t k = 0; k < in_block; ++k) {
          Eigen::Vector3d p;
          for (int a = 0; a < 3; ++a) p[a] = c.real_value();
          if (parametric) c.fail("parametric nodes are not read");
          if (node_index.find(tags[std::size_t(k)]) >= 0) c.fail("node tag " + std::to_string(tags[std::size_t(k)]) + " appears twice");
          node_index.set(tags[std::size_t(k)], int(mesh.vertices.size()));
          mesh.vertices.push_back(p);
        }
      }
      if (mesh.vertices.size() != count)
        c.fail("$Nodes declares " + std::to_string(count) + " nodes, its blocks hold " + std::to_string(mesh.vertices.size()));
      c.expect_end("Nodes");
    } else if (section == "Elements") {
      if (!have_nodes) c.fail("$Elements before $Nodes");
      if (have_elements) c.fail("a second $Elements section");
      have_elements = true;
      const std::uint64_t blocks = c.size_value(), count = c.size_value();
      c.size_value();
      c.size_value();
      c.check_count(count, 4, 2.0 * c.data_size, "elements");
      std::uint64_t seen = 0;
      for (std::uint64_t b = 0; b < blocks; ++b) {
        const int dim = c.int_value(), entity = c.int_value(), type = c.int_value();
        const std::uint64_t in_block = c.size_value();
        const int npe = nodes_per_element(type);
        if (npe == 0) c.fail("element type " + std::to_string(type) + " is unknown");
        if (in_block > count - seen) c.fail("element blocks hold more elements than declared");
        c.check_count(in_block, 2.0 * (npe + 1), double(c.data_size) * (npe + 1), "elements of the block");
        seen += in_block;
        for (std::uint64_t k = 0; k < in_block; ++k) {
          const std::uint64_t tag = c.size_value();
          int nodes[64];
          for (int n = 0; n < npe; ++n) {
            const std::uint64_t node_tag = c.size_value();
            const int index = node_index.find(node_tag);
            if (index < 0)
              c.fail("element " + std::to_string(tag) + " refers to node " + std::to_string(node_tag) + ", which $Nodes does not define");
            nodes[n] = index;
          }
          if (type == 4 && dim == 3) {
            if (mesh.tets.size() >= std::size_t(INT32_MAX)) c.fail("more than 2^31 tets");
            element_to_tet.set(tag, int(mesh.tets.size()));
            mesh.tets.push_back({nodes[0], nodes[1], nodes[2], nodes[3]});
            tet_entity.push_back(entity);
          } else if (type == 2 && dim == 2) {
            mesh.triangles.push_back({nodes[0], nodes[1], nodes[2]});
            triangle_entity.push_back(entity);
          }
        }
      }
      if (seen != count) c.fail("$Elements declares " + std::to_string(count) + " elements, its blocks hold " + std::to_string(seen));
      c.expect_end("Elements");
    } else if (section == "NodeData") {
      read_data_section(c, section, node_fields);
    } else if (section == "ElementData") {
      read_data_section(c, section, element_fields);
    } else {
      c.skip_section(section);
    }
  }
  if (!have_format) throw FormatError(name + ": not a Gmsh MSH file (no $MeshFormat)");
  if (!have_elements) throw FormatError(name + ": no $Elements section");

  // Labels: physical group of each tet's entity (or the entity tag).
  auto label_of = [&](const std::map<int, std::vector<int>>& physicals, int dim, int entity) {
    const auto it = physicals.find(entity);
    if (it == physicals.end() || it->second.empty()) return entity;
    const int physical = it->second.front();
    const auto named = physical_names.find({dim, physical});
    return named == physical_names.end() ? physical : label_from_name(named->second, physical);
  };
  bool any_physical = false;
  for (const auto& [tag, physicals] : volume_physicals) any_physical = any_physical || !physicals.empty();
  const bool one_entity =
      tet_entity.empty() || std::all_of(tet_entity.begin(), tet_entity.end(), [&](int e) { return e == tet_entity[0]; });
  if (any_physical || !one_entity) {
    mesh.tet_labels.reserve(tet_entity.size());
    for (int e : tet_entity) mesh.tet_labels.push_back(label_of(volume_physicals, 3, e));
  }
  if (!mesh.triangles.empty() && !surface_physicals.empty())
    for (int e : triangle_entity) mesh.triangle_labels.push_back(label_of(surface_physicals, 2, e));
  // Names of the labels: every 2D physical name, the 3D ones other than the default "region_<label>".
  for (const auto& [key, group] : physical_names) {
    const auto& [dim, tag] = key;
    const int label = label_from_name(group, tag);
    if (dim == 3 && !mesh.tet_labels.empty() && group != "region_" + std::to_string(label))
      mesh.tet_label_names[label] = group;
    if (dim == 2 && !mesh.triangle_labels.empty()) mesh.triangle_label_names[label] = group;
  }

  // Fields, kept when they give a value to every tet / node.
  auto attach = [&](const std::vector<Field>& fields, const TagMap& index, std::size_t count,
                    std::vector<NamedField>& out) {
    for (const Field& field : fields) {
      std::vector<double> values(count, std::numeric_limits<double>::quiet_NaN());
      std::vector<char> set(count, 0);
      std::size_t filled = 0;
      for (const auto& [tag, value] : field.values) {
        const int i = index.find(tag);
        if (i < 0 || set[std::size_t(i)]) continue;
        values[std::size_t(i)] = value;
        set[std::size_t(i)] = 1;
        ++filled;
      }
      if (filled != count) continue;
      auto same = std::find_if(out.begin(), out.end(), [&](const NamedField& f) { return f.name == field.name; });
      if (same != out.end())
        same->values = std::move(values);
      else
        out.push_back({field.name, std::move(values)});
    }
  };
  attach(node_fields, node_index, mesh.vertices.size(), mesh.point_data);
  attach(element_fields, element_to_tet, mesh.tets.size(), mesh.cell_data);
  mesh.validate(name);
  return mesh;
}

}  // namespace isotet::formats
