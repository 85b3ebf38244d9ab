#include "formats/vtu.h"

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace isotet::formats {

namespace {

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

// Streams base64 without holding the encoded text in memory.
class Base64Writer {
 public:
  explicit Base64Writer(std::ostream& out) : out_(out) {}
  void write(const void* data, std::size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      pending_[count_++] = bytes[i];
      if (count_ == 3) flush_group();
    }
  }
  void finish() {
    if (count_ == 0) return;
    const std::size_t n = count_;
    for (std::size_t i = n; i < 3; ++i) pending_[i] = 0;
    char group[4];
    encode(group);
    if (n < 3) group[3] = '=';
    if (n < 2) group[2] = '=';
    out_.write(group, 4);
    count_ = 0;
  }

 private:
  void encode(char* group) const {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const std::uint32_t v = (std::uint32_t(pending_[0]) << 16) | (std::uint32_t(pending_[1]) << 8) | pending_[2];
    group[0] = k[(v >> 18) & 63];
    group[1] = k[(v >> 12) & 63];
    group[2] = k[(v >> 6) & 63];
    group[3] = k[v & 63];
  }
  void flush_group() {
    char group[4];
    encode(group);
    out_.write(group, 4);
    count_ = 0;
  }
  std::ostream& out_;
  unsigned char pending_[3] = {0, 0, 0};
  std::size_t count_ = 0;
};

// One DataArray; `values` are converted to T element by element.
template <typename T, typename Source>
void data_array(std::ostream& out, const char* type, const std::string& name, int components,
                const Source& values, std::size_t count, const char* indent, bool field_data = false) {
  out << indent << "<DataArray type=\"" << type << "\"";
  if (!name.empty()) out << " Name=\"" << xml_escape(name) << "\"";
  if (components != 1) out << " NumberOfComponents=\"" << components << "\"";
  if (field_data) out << " NumberOfTuples=\"" << count << "\"";
  out << " format=\"binary\">\n" << indent << "  ";
  Base64Writer b64(out);
  const std::uint64_t bytes = std::uint64_t(count) * sizeof(T);
  b64.write(&bytes, sizeof bytes);
  for (std::size_t i = 0; i < count; ++i) {
    const T v = values(i);
    b64.write(&v, sizeof v);
  }
  b64.finish();
  out << "\n" << indent << "</DataArray>\n";
}

}  // namespace

void write_vtu(std::ostream& out, const TetMesh& mesh) {
  mesh.validate("vtu output");
  const std::size_t nv = mesh.vertices.size(), nt = mesh.tets.size();
  const char* in4 = "        ";
  out << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      << "  <UnstructuredGrid>\n";
  if (!mesh.tet_label_names.empty()) {  // as the legacy writer's FIELD region_names: one Int32 per named label
    out << "    <FieldData>\n";
    for (const auto& [label, name] : mesh.tet_label_names)
      data_array<std::int32_t>(out, "Int32", name, 1, [label = label](std::size_t) { return std::int32_t(label); }, 1, "      ", true);
    out << "    </FieldData>\n";
  }
  out
      << "    <Piece NumberOfPoints=\"" << nv << "\" NumberOfCells=\"" << nt << "\">\n";

  out << "      <PointData>\n";
  if (!mesh.vertex_labels.empty())
    data_array<std::int32_t>(out, "Int32", "vertex_labels", 1, [&](std::size_t i) { return std::int32_t(mesh.vertex_labels[i]); }, nv, in4);
  for (const NamedField& field : mesh.point_data)
    data_array<double>(out, "Float64", field.name, 1, [&](std::size_t i) { return field.values[i]; }, nv, in4);
  out << "      </PointData>\n";

  out << "      <CellData" << (mesh.tet_labels.empty() ? "" : " Scalars=\"region\"") << ">\n";
  if (!mesh.tet_labels.empty())
    data_array<std::int32_t>(out, "Int32", "region", 1, [&](std::size_t i) { return std::int32_t(mesh.tet_labels[i]); }, nt, in4);
  for (const NamedField& field : mesh.cell_data)
    data_array<double>(out, "Float64", field.name, 1, [&](std::size_t i) { return field.values[i]; }, nt, in4);
  out << "      </CellData>\n";

  out << "      <Points>\n";
  data_array<double>(out, "Float64", "Points", 3, [&](std::size_t i) { return mesh.vertices[i / 3][int(i % 3)]; }, 3 * nv, in4);
  out << "      </Points>\n";

  out << "      <Cells>\n";
  data_array<std::int64_t>(out, "Int64", "connectivity", 1, [&](std::size_t i) { return std::int64_t(mesh.tets[i / 4][i % 4]); }, 4 * nt, in4);
  data_array<std::int64_t>(out, "Int64", "offsets", 1, [&](std::size_t i) { return std::int64_t(4 * (i + 1)); }, nt, in4);
  data_array<std::uint8_t>(out, "UInt8", "types", 1, [](std::size_t) { return std::uint8_t(10); }, nt, in4);
  out << "      </Cells>\n";

  out << "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
}

}  // namespace isotet::formats
