// VTK legacy reader and writer. The reader parses the whole file in one pass over the bytes:
// header lines are tokenised in place; array values (big-endian binary via memcpy + byte swap,
// ASCII via std::from_chars) go straight into their final arrays with no per-value streams and
// no intermediate copies (a tet grid's connectivity becomes TetMesh::tets as is). Line numbers
// are computed only when an error is reported (by counting newlines up to the offending byte).
#include "formats/vtk.h"

#include "lib/core/error.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet::formats {

namespace {

// ---------------------------------------------------------------------------------------------
// Data types and big-endian conversion

enum class Kind { Int, UInt, Float };

struct DataType {
  Kind kind = Kind::Int;
  int size = 0;  // bytes per value in BINARY files
  std::string name;
};

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

// The type names VTK's legacy reader accepts; "long" is 8 bytes as VTK writes it on LP64 systems.
bool parse_data_type(std::string_view token, DataType& type) {
  struct Entry {
    const char* name;
    Kind kind;
    int size;
  };
  // clang-format off
  static const Entry table[] = {
      {"char", Kind::Int, 1},          {"signed_char", Kind::Int, 1},    {"unsigned_char", Kind::UInt, 1},
      {"short", Kind::Int, 2},         {"unsigned_short", Kind::UInt, 2}, {"int", Kind::Int, 4},
      {"unsigned_int", Kind::UInt, 4}, {"long", Kind::Int, 8},           {"unsigned_long", Kind::UInt, 8},
      {"float", Kind::Float, 4},       {"double", Kind::Float, 8},       {"vtkidtype", Kind::Int, 8},
      {"vtktypeint8", Kind::Int, 1},   {"vtktypeuint8", Kind::UInt, 1},  {"vtktypeint16", Kind::Int, 2},
      {"vtktypeuint16", Kind::UInt, 2}, {"vtktypeint32", Kind::Int, 4},  {"vtktypeuint32", Kind::UInt, 4},
      {"vtktypeint64", Kind::Int, 8},  {"vtktypeuint64", Kind::UInt, 8}, {"vtktypefloat32", Kind::Float, 4},
      {"vtktypefloat64", Kind::Float, 8},
  };
  // clang-format on
  const std::string key = lower(token);
  for (const Entry& entry : table)
    if (key == entry.name) {
      type = {entry.kind, entry.size, std::string(token)};
      return true;
    }
  return false;
}

inline std::uint16_t bswap(std::uint16_t v) { return __builtin_bswap16(v); }
inline std::uint32_t bswap(std::uint32_t v) { return __builtin_bswap32(v); }
inline std::uint64_t bswap(std::uint64_t v) { return __builtin_bswap64(v); }

constexpr bool kLittleEndianHost = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

// ---------------------------------------------------------------------------------------------
// The cursor: position in the bytes, tokens, and error messages with lazily computed lines.

class Cursor {
 public:
  Cursor(const std::string& bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  const std::string& name() const { return name_; }
  std::size_t pos() const { return pos_; }
  void set_pos(std::size_t pos) { pos_ = pos; }
  std::size_t left() const { return bytes_.size() - pos_; }
  const char* data() const { return bytes_.data(); }
  std::size_t size() const { return bytes_.size(); }

  int line_at(std::size_t pos) const {
    return 1 + int(std::count(bytes_.begin(), bytes_.begin() + std::ptrdiff_t(std::min(pos, bytes_.size())), '\n'));
  }
  std::string where(std::size_t pos) const { return name_ + ":" + std::to_string(line_at(pos)) + ": "; }
  [[noreturn]] void fail_at(std::size_t pos, const std::string& message) const {
    throw FormatError(where(pos) + message);
  }
  /// Error on the line of the last token read.
  [[noreturn]] void fail(const std::string& message) const { fail_at(token_start_, message); }
  [[noreturn]] void fail_binary(const std::string& message) const { throw FormatError(name_ + ": " + message); }

  void skip_space() {
    while (pos_ < bytes_.size() && is_space(bytes_[pos_])) ++pos_;
  }
  /// Next whitespace-separated token; empty at the end of the input.
  std::string_view token() {
    skip_space();
    token_start_ = pos_;
    const std::size_t begin = pos_;
    while (pos_ < bytes_.size() && !is_space(bytes_[pos_])) ++pos_;
    return std::string_view(bytes_.data() + begin, pos_ - begin);
  }
  /// A token that must be present on the current header line (`what` names it in the message).
  std::string_view required(const char* what) {
    if (!line_has_more()) fail_at(pos_, std::string("expected ") + what);
    return token();
  }
  std::uint64_t count(const char* what) {
    const std::string_view t = required(what);
    std::uint64_t value = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size())
      fail(std::string("expected ") + what + " (a non-negative integer), found '" + std::string(t) + "'");
    return value;
  }
  /// True when the current line still has a token.
  bool line_has_more() {
    std::size_t p = pos_;
    while (p < bytes_.size() && (bytes_[p] == ' ' || bytes_[p] == '\t' || bytes_[p] == '\r')) ++p;
    return p < bytes_.size() && bytes_[p] != '\n';
  }
  /// Consumes the rest of a header line (which must be blank) and its newline: binary data
  /// starts right after it.
  void end_line() {
    while (pos_ < bytes_.size() && (bytes_[pos_] == ' ' || bytes_[pos_] == '\t' || bytes_[pos_] == '\r')) ++pos_;
    if (pos_ < bytes_.size() && bytes_[pos_] != '\n') {
      const std::string_view extra = token();
      fail("unexpected '" + std::string(extra) + "' at the end of the line");
    }
    if (pos_ < bytes_.size()) ++pos_;
  }
  std::string_view rest_of_line() {
    const std::size_t begin = pos_;
    token_start_ = pos_;
    while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
    std::size_t end = pos_;
    if (pos_ < bytes_.size()) ++pos_;
    while (end > begin && (bytes_[end - 1] == '\r' || bytes_[end - 1] == ' ' || bytes_[end - 1] == '\t')) --end;
    return std::string_view(bytes_.data() + begin, end - begin);
  }
  /// Looks at the next token without consuming it.
  bool next_token_is(const char* keyword) {
    const std::size_t saved = pos_, saved_token = token_start_;
    const bool match = iequals(token(), keyword);
    pos_ = saved;
    token_start_ = saved_token;
    return match;
  }
  /// Offset of the k-th whitespace-separated token from `from` (for ASCII error positions).
  std::size_t ascii_token_pos(std::size_t from, std::size_t k) const {
    std::size_t p = from;
    for (std::size_t i = 0;; ++i) {
      while (p < bytes_.size() && is_space(bytes_[p])) ++p;
      if (i == k || p >= bytes_.size()) return p;
      while (p < bytes_.size() && !is_space(bytes_[p])) ++p;
    }
  }

  static bool is_space(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

 private:
  const std::string& bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
  std::size_t token_start_ = 0;
};

// Where an array's values start and how they are stored, to locate a bad value in messages.
struct Section {
  std::size_t start = 0;  // offset of the first value
  bool binary = false;
  std::string what;  // "CELLS", "CELL_TYPES", ...
};

// "<name>:<line>: " for a value of an ASCII section, "<name>: " for a binary one.
std::string where_value(const Cursor& in, const Section& section, std::size_t index) {
  if (section.binary) return in.name() + ": ";
  return in.where(in.ascii_token_pos(section.start, index));
}

// Refuses, before allocating, a declared count that cannot fit in the bytes left.
void check_room(Cursor& in, std::size_t header_pos, std::uint64_t count, bool binary, int size,
                const std::string& what) {
  // An ASCII value needs at least one character and one separator (the last may end the file).
  const double need = binary ? double(count) * size : 2.0 * double(count) - 1.0;
  if (count > 0 && need > double(in.left()))
    in.fail_at(header_pos, what + " declares " + std::to_string(count) + " values but only " +
                               std::to_string(in.left()) + " bytes follow");
  check_allocation(double(count), 8.0, in.name() + ": " + what);
}

// Reads the values of one array in order, from big-endian binary or ASCII text, without
// intermediate buffers (the caller stores them where they belong).
class ValueSource {
 public:
  ValueSource(Cursor& in, std::size_t header_pos, std::uint64_t count, const DataType& type, bool binary,
              std::string what)
      : in_(in), type_(type), binary_(binary), count_(count), what_(std::move(what)) {
    check_room(in, header_pos, count, binary, type.size, what_);
    section_ = {in.pos(), binary, what_};
    p_ = last_ = in.pos();
    code_ = type.size * 4 + int(type.kind);
  }
  const Section& section() const { return section_; }
  std::uint64_t count() const { return count_; }
  std::uint64_t remaining() const { return count_ - index_; }
  /// "<name>:<line>: " of the value read last (ASCII) or "<name>: " (binary).
  std::string where_last() const { return binary_ ? in_.name() + ": " : in_.where(last_); }
  /// Moves the cursor past the array.
  void finish() { in_.set_pos(p_); }

  double next_double() {
    ++index_;
    if (binary_) return binary_value<double>();
    const char* first = ascii_start();
    double value = 0;
    const auto result = std::from_chars(first, in_.data() + in_.size(), value);
    ascii_end(result, "a number");
    return value;
  }
  std::int64_t next_int() {
    ++index_;
    if (binary_) {
      if (type_.kind == Kind::Float) {
        const double value = binary_value<double>();
        if (!(value == std::floor(value) && std::fabs(value) < 9e18))
          throw FormatError(where_last() + what_ + ": " + std::to_string(value) + " is not an integer");
        return std::int64_t(value);
      }
      return binary_value<std::int64_t>();
    }
    const char* first = ascii_start();
    std::int64_t value = 0;
    if (type_.kind == Kind::Float) {
      double real = 0;
      const auto result = std::from_chars(first, in_.data() + in_.size(), real);
      ascii_end(result, "an integer");
      if (!(real == std::floor(real) && std::fabs(real) < 9e18))
        throw FormatError(where_last() + what_ + ": " + std::to_string(real) + " is not an integer");
      return std::int64_t(real);
    }
    const auto result = std::from_chars(first, in_.data() + in_.size(), value);
    ascii_end(result, "an integer");
    return value;
  }
  /// An integer that must fit in an int (indices, cell types, labels).
  int next_int32() {
    const std::int64_t value = next_int();
    if (value < std::numeric_limits<int>::min() || value > std::numeric_limits<int>::max())
      throw FormatError(where_last() + what_ + ": value " + std::to_string(value) + " does not fit in 32 bits");
    return int(value);
  }

 private:
  template <class Out>
  Out binary_value() {
    const char* s = in_.data() + p_;
    p_ += std::size_t(type_.size);
    switch (code_) {
      case 1 * 4 + int(Kind::Int): return Out(load<std::int8_t, std::uint8_t>(s));
      case 1 * 4 + int(Kind::UInt): return Out(load<std::uint8_t, std::uint8_t>(s));
      case 2 * 4 + int(Kind::Int): return Out(load<std::int16_t, std::uint16_t>(s));
      case 2 * 4 + int(Kind::UInt): return Out(load<std::uint16_t, std::uint16_t>(s));
      case 4 * 4 + int(Kind::Int): return Out(load<std::int32_t, std::uint32_t>(s));
      case 4 * 4 + int(Kind::UInt): return Out(load<std::uint32_t, std::uint32_t>(s));
      case 8 * 4 + int(Kind::Int): return Out(load<std::int64_t, std::uint64_t>(s));
      case 8 * 4 + int(Kind::UInt): {
        const std::uint64_t value = load<std::uint64_t, std::uint64_t>(s);
        // Values above INT64_MAX are no valid index or label; clamp so range checks catch them.
        if (!std::is_floating_point_v<Out> && value > std::uint64_t(std::numeric_limits<std::int64_t>::max()))
          return std::numeric_limits<Out>::max();
        return Out(value);
      }
      case 4 * 4 + int(Kind::Float): return Out(load<float, std::uint32_t>(s));
      default: return Out(load<double, std::uint64_t>(s));
    }
  }
  template <class Raw, class Bits>
  static Raw load(const char* s) {
    Bits bits;
    std::memcpy(&bits, s, sizeof bits);
    if constexpr (kLittleEndianHost && sizeof(Bits) > 1) bits = bswap(bits);
    Raw value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }
  const char* ascii_start() {
    const char* base = in_.data();
    const std::size_t size = in_.size();
    while (p_ < size && Cursor::is_space(base[p_])) ++p_;
    last_ = p_;
    if (p_ >= size)
      throw FormatError(in_.where(p_) + what_ + ": the file ends after " + std::to_string(index_ - 1) + " of " +
                        std::to_string(count_) + " values");
    return base + p_ + (base[p_] == '+' ? 1 : 0);
  }
  void ascii_end(std::from_chars_result result, const char* expected) {
    const char* base = in_.data();
    const char* last = base + in_.size();
    if (result.ec != std::errc() || (result.ptr < last && !Cursor::is_space(*result.ptr))) {
      std::size_t end = p_;
      while (end < in_.size() && !Cursor::is_space(base[end])) ++end;
      throw FormatError(in_.where(p_) + what_ + ": expected " + expected + " (" + type_.name + "), found '" +
                        std::string(base + p_, std::min<std::size_t>(end - p_, 40)) + "'");
    }
    p_ = std::size_t(result.ptr - base);
  }

  Cursor& in_;
  DataType type_;
  bool binary_;
  std::uint64_t count_;
  std::string what_;
  Section section_;
  std::size_t p_ = 0, last_ = 0;
  std::uint64_t index_ = 0;
  int code_ = 0;
};

// Reads a whole array of integers (OFFSETS) into int64 values.
Section read_int64s(Cursor& in, std::size_t header_pos, std::uint64_t count, const DataType& type, bool binary,
                    const std::string& what, std::vector<std::int64_t>& out) {
  ValueSource source(in, header_pos, count, type, binary, what);
  out.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) out.push_back(source.next_int());
  source.finish();
  return source.section();
}

// Skips `count` values without storing them (VECTORS, NORMALS, lookup tables...).
void skip_values(Cursor& in, std::size_t header_pos, std::uint64_t count, int binary_size, bool binary,
                 const std::string& what) {
  check_room(in, header_pos, count, binary, binary_size, what);
  if (binary) {
    in.set_pos(in.pos() + count * std::size_t(binary_size));
    return;
  }
  for (std::uint64_t i = 0; i < count; ++i)
    if (in.token().empty())
      in.fail_at(in.pos(),
                 what + ": the file ends after " + std::to_string(i) + " of " + std::to_string(count) + " values");
}

// VTK encodes special characters in array names as %XX.
std::string decode_name(std::string_view raw) {
  std::string out;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] == '%' && i + 2 < raw.size() && std::isxdigit(static_cast<unsigned char>(raw[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(raw[i + 2]))) {
      out += char(std::stoi(std::string(raw.substr(i + 1, 2)), nullptr, 16));
      i += 2;
    } else {
      out += raw[i];
    }
  }
  return out;
}

std::string encode_name(const std::string& name) {
  static const char hex[] = "0123456789ABCDEF";
  std::string out;
  for (const char ch : name) {
    const auto c = static_cast<unsigned char>(ch);
    if (c <= ' ' || c > '~' || c == '%' || c == '"') {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += ch;
    }
  }
  return out.empty() ? std::string("unnamed") : out;
}

// ---------------------------------------------------------------------------------------------
// The parsed file, before it becomes a TetMesh or TriMesh.

struct CellBlock {
  bool present = false;
  std::size_t cell_count = 0;
  int uniform = -1;                   // points per cell when all cells have the same number, else -1
  std::vector<std::int64_t> offsets;  // #cells + 1 into connectivity (only when uniform < 0)
  std::vector<int> connectivity;
  // When every cell has 4 points (a tet mesh) they are stored here instead of `connectivity`,
  // so that they become TetMesh::tets without another pass over memory.
  std::vector<std::array<int, 4>> quads;
  bool quad_storage = false;
  Section section;      // where the connectivity values are
  bool classic = true;  // classic layout interleaves the counts with the indices
  std::size_t header_pos = 0;

  std::size_t cells() const { return cell_count; }
  std::int64_t begin(std::size_t c) const { return uniform >= 0 ? std::int64_t(c) * uniform : offsets[c]; }
  std::int64_t size(std::size_t c) const { return begin(c + 1) - begin(c); }
  const int* points(std::size_t c) const { return quad_storage ? quads[c].data() : connectivity.data() + begin(c); }
  /// Leaves the 4-points-per-cell storage when a cell of another size turns up.
  void to_flat(std::size_t capacity) {
    connectivity.reserve(capacity);
    for (const auto& q : quads) connectivity.insert(connectivity.end(), q.begin(), q.end());
    quads = {};
    quad_storage = false;
  }
  /// Index of connectivity entry `k` of cell `c` among the section's values.
  std::size_t value_index(std::size_t c, std::size_t k) const {
    return std::size_t(begin(c)) + k + (classic ? c + 1 : 0);
  }
};

struct Field {
  std::string name;
  bool is_int = false;  // values in `ints` (integer types that fit an int), else in `values`
  std::vector<int> ints;
  std::vector<double> values;
  Section section;
  double value(std::size_t i) const { return is_int ? double(ints[i]) : values[i]; }
};

struct VtkFile {
  std::string dataset;  // upper case
  bool binary = false;
  bool has_points = false;
  std::vector<Eigen::Vector3d> points;
  Section points_section;
  CellBlock cells, vertices, lines, polygons, strips;
  bool has_cell_types = false;
  std::vector<std::uint8_t> cell_types;  // VTK cell types are 1..~80
  Section cell_types_section;
  std::size_t cell_types_header = 0;
  std::vector<Field> cell_fields, point_fields;
  std::vector<Field> region_names;  // dataset-level FIELD region_names: one int per named label
  std::int64_t cell_data_count = -1, point_data_count = -1;
  std::size_t cell_data_header = 0, point_data_header = 0;
};

enum class Attribute { None, Cell, Point };

const DataType kInt32{Kind::Int, 4, "int"};

// CELLS / POLYGONS / ... in either layout.
void read_cell_block(Cursor& in, VtkFile& file, const std::string& keyword, CellBlock& block) {
  const std::size_t header = in.pos();
  if (block.present) in.fail(keyword + " appears twice");
  block.present = true;
  block.header_pos = header;
  const std::uint64_t first = in.count("a cell count");
  const std::uint64_t second = in.count("a size");
  in.end_line();
  if (in.next_token_is("OFFSETS")) {
    // VTK 5.1: "CELLS n+1 m", then OFFSETS and CONNECTIVITY arrays.
    block.classic = false;
    in.token();
    const std::size_t offsets_header = in.pos();
    const std::string_view type_token = in.required("the OFFSETS data type");
    DataType type;
    if (!parse_data_type(type_token, type) || type.kind == Kind::Float)
      in.fail("unknown or non-integer OFFSETS data type '" + std::string(type_token) + "'");
    in.end_line();
    const Section offsets_section = read_int64s(in, offsets_header, first, type, file.binary, keyword, block.offsets);
    if (!in.next_token_is("CONNECTIVITY")) in.fail_at(in.pos(), keyword + ": expected CONNECTIVITY after OFFSETS");
    in.token();
    const std::size_t conn_header = in.pos();
    const std::string_view conn_token = in.required("the CONNECTIVITY data type");
    if (!parse_data_type(conn_token, type) || type.kind == Kind::Float)
      in.fail("unknown or non-integer CONNECTIVITY data type '" + std::string(conn_token) + "'");
    in.end_line();
    ValueSource source(in, conn_header, second, type, file.binary, keyword);
    block.section = source.section();
    bool all_four = first > 1 && second == 4 * (first - 1);
    for (std::size_t c = 0; all_four && c < block.offsets.size(); ++c)
      all_four = block.offsets[c] == std::int64_t(4 * c);
    if (all_four) {
      block.quad_storage = true;
      block.uniform = 4;
      block.cell_count = first - 1;
      block.offsets = {};
      block.quads.reserve(first - 1);
      for (std::uint64_t c = 0; c + 1 < first; ++c) {
        std::array<int, 4> q;
        for (int& v : q) v = source.next_int32();
        block.quads.push_back(q);
      }
      source.finish();
      return;
    }
    block.connectivity.reserve(second);
    for (std::uint64_t i = 0; i < second; ++i) block.connectivity.push_back(source.next_int32());
    source.finish();
    if (block.offsets.empty()) block.offsets.push_back(0);
    block.cell_count = block.offsets.size() - 1;
    if (block.offsets[0] != 0)
      throw FormatError(where_value(in, offsets_section, 0) + keyword + ": the first offset is " +
                        std::to_string(block.offsets[0]) + ", not 0");
    for (std::size_t c = 1; c < block.offsets.size(); ++c)
      if (block.offsets[c] < block.offsets[c - 1] || block.offsets[c] > std::int64_t(second))
        throw FormatError(where_value(in, offsets_section, c) + keyword + ": offset " + std::to_string(c) + " (" +
                          std::to_string(block.offsets[c]) + ") is outside " + std::to_string(block.offsets[c - 1]) +
                          ".." + std::to_string(second));
    if (block.offsets.back() != std::int64_t(second))
      throw FormatError(where_value(in, offsets_section, block.offsets.size() - 1) + keyword + ": the last offset is " +
                        std::to_string(block.offsets.back()) + " but CONNECTIVITY has " + std::to_string(second) +
                        " values");
    return;
  }
  // Classic: "CELLS n size", then per cell "k i0 .. ik-1".
  if (first > second)
    in.fail_at(header,
               keyword + " declares " + std::to_string(first) + " cells in only " + std::to_string(second) + " values");
  ValueSource source(in, header, second, kInt32, file.binary, keyword);
  block.section = source.section();
  block.cell_count = first;
  if (first > 0 && second == 5 * first) {  // probably all tets
    block.quad_storage = true;
    block.quads.reserve(first);
  } else {
    block.connectivity.reserve(second - first);
  }
  for (std::size_t c = 0; c < first; ++c) {
    if (source.remaining() == 0)
      in.fail_at(header, keyword + ": the data ends at cell " + std::to_string(c) + " of " + std::to_string(first) +
                             " (size " + std::to_string(second) + " is too small)");
    const std::int64_t k = source.next_int();
    if (k < 0 || std::uint64_t(k) > source.remaining())
      throw FormatError(source.where_last() + keyword + ": cell " + std::to_string(c) + " declares " +
                        std::to_string(k) + " points, more than the " + std::to_string(source.remaining()) +
                        " values left of the declared size " + std::to_string(second));
    if (block.quad_storage && k != 4) block.to_flat(second - first);
    if (c == 0) {
      block.uniform = int(k);
    } else if (block.uniform >= 0 && k != block.uniform) {
      // First cell of a different size: switch to explicit offsets.
      block.offsets.reserve(first + 1);
      for (std::size_t i = 0; i <= c; ++i) block.offsets.push_back(std::int64_t(i) * block.uniform);
      block.uniform = -1;
    }
    if (block.quad_storage) {
      std::array<int, 4> q;
      for (int& v : q) v = source.next_int32();
      block.quads.push_back(q);
      continue;
    }
    for (std::int64_t j = 0; j < k; ++j) block.connectivity.push_back(source.next_int32());
    if (block.uniform < 0) block.offsets.push_back(std::int64_t(block.connectivity.size()));
  }
  if (first == 0) block.uniform = 0;
  if (source.remaining() != 0)
    in.fail_at(header, keyword + ": size " + std::to_string(second) + " disagrees with the " + std::to_string(first) +
                           " cells, which use " + std::to_string(second - source.remaining()) + " values");
  source.finish();
}

// "METADATA" blocks (VTK 9) end at a blank line.
void skip_metadata(Cursor& in) {
  in.end_line();
  while (in.left() > 0) {
    const std::string_view line = in.rest_of_line();
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) return;
  }
}

// One-component values of a SCALARS or FIELD array.
Field read_field_values(Cursor& in, std::size_t header, const std::string& name, std::uint64_t count,
                        const DataType& type, bool binary, const std::string& what) {
  Field field;
  field.name = name;
  field.is_int = type.kind != Kind::Float && (type.size <= 2 || (type.size == 4 && type.kind == Kind::Int));
  ValueSource source(in, header, count, type, binary, what);
  field.section = source.section();
  if (field.is_int) {
    field.ints.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i) field.ints.push_back(int(source.next_int()));
  } else {
    field.values.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i) field.values.push_back(source.next_double());
  }
  source.finish();
  return field;
}

void read_scalars(Cursor& in, VtkFile& file, Attribute attribute, std::int64_t count) {
  const std::size_t header = in.pos();
  const std::string name = decode_name(in.required("the SCALARS name"));
  const std::string_view type_token = in.required("the SCALARS data type");
  DataType type;
  if (!parse_data_type(type_token, type)) in.fail("unknown SCALARS data type '" + std::string(type_token) + "'");
  std::uint64_t components = 1;
  if (in.line_has_more()) components = in.count("the number of components");
  if (components < 1 || components > 4)
    in.fail("SCALARS '" + name + "' has " + std::to_string(components) + " components (VTK allows 1..4)");
  in.end_line();
  if (in.next_token_is("LOOKUP_TABLE")) {
    in.token();
    in.required("the lookup table name");
    in.end_line();
  }
  if (components != 1) {  // not one scalar per item: read past it
    skip_values(in, header, std::uint64_t(count) * components, type.size, file.binary, "SCALARS " + name);
    return;
  }
  Field field = read_field_values(in, header, name, std::uint64_t(count), type, file.binary, "SCALARS " + name);
  (attribute == Attribute::Cell ? file.cell_fields : file.point_fields).push_back(std::move(field));
}

void read_field(Cursor& in, VtkFile& file, Attribute attribute, std::int64_t count) {
  const std::size_t header = in.pos();
  const std::string_view field_name = in.required("the FIELD name");
  const bool names = attribute == Attribute::None && iequals(field_name, "region_names");
  const std::uint64_t arrays = in.count("the number of arrays");
  in.end_line();
  if (arrays > in.left())
    in.fail_at(header, "FIELD declares " + std::to_string(arrays) + " arrays, more than the file holds");
  for (std::uint64_t a = 0; a < arrays; ++a) {
    const std::string_view raw_name = in.token();
    if (raw_name.empty())
      in.fail_at(in.pos(),
                 "FIELD: the file ends before array " + std::to_string(a + 1) + " of " + std::to_string(arrays));
    const std::size_t array_header = in.pos();
    if (iequals(raw_name, "NULL_ARRAY")) {
      in.end_line();
      continue;
    }
    const std::string name = decode_name(raw_name);
    const std::uint64_t components = in.count("the number of components");
    const std::uint64_t tuples = in.count("the number of tuples");
    const std::string_view type_token = in.required("the array data type");
    DataType type;
    if (!parse_data_type(type_token, type))
      in.fail("unknown data type '" + std::string(type_token) + "' of field array '" + name + "'");
    in.end_line();
    if (double(components) * double(tuples) > double(std::numeric_limits<std::uint64_t>::max() / 16))
      in.fail_at(array_header, "field array '" + name + "' declares too many values");
    const bool keep = attribute != Attribute::None && components == 1 && std::int64_t(tuples) == count;
    if (names && components == 1 && tuples == 1) {
      file.region_names.push_back(read_field_values(in, array_header, name, 1, type, file.binary, "field array " + name));
    } else if (keep) {
      Field field = read_field_values(in, array_header, name, tuples, type, file.binary, "field array " + name);
      (attribute == Attribute::Cell ? file.cell_fields : file.point_fields).push_back(std::move(field));
    } else {
      skip_values(in, array_header, components * tuples, type.size, file.binary, "field array " + name);
    }
    if (in.next_token_is("METADATA")) {
      in.token();
      skip_metadata(in);
    }
  }
}

std::int64_t attribute_count(Cursor& in, const char* keyword) {
  const std::uint64_t n = in.count((std::string("the ") + keyword + " count").c_str());
  if (n > std::uint64_t(std::numeric_limits<int>::max()))
    in.fail(std::string(keyword) + " count " + std::to_string(n) + " is too large");
  in.end_line();
  return std::int64_t(n);
}

void read_points(Cursor& in, VtkFile& file, std::size_t header) {
  if (file.has_points) in.fail("POINTS appears twice");
  file.has_points = true;
  const std::uint64_t n = in.count("the number of points");
  if (n > std::uint64_t(std::numeric_limits<int>::max()))
    in.fail("POINTS " + std::to_string(n) + " is more than 32-bit indices allow");
  const std::string_view type_token = in.required("the POINTS data type");
  DataType type;
  if (!parse_data_type(type_token, type)) in.fail("unknown POINTS data type '" + std::string(type_token) + "'");
  in.end_line();
  ValueSource source(in, header, 3 * n, type, file.binary, "POINTS");
  file.points_section = source.section();
  file.points.reserve(n);
  for (std::uint64_t v = 0; v < n; ++v) {
    double xyz[3];
    for (double& x : xyz) {
      x = source.next_double();
      if (!std::isfinite(x))
        throw FormatError(source.where_last() + "point " + std::to_string(v) + " has a NaN or infinite coordinate");
    }
    file.points.emplace_back(xyz[0], xyz[1], xyz[2]);
  }
  source.finish();
}

// Attributes isotet does not use (VECTORS, NORMALS, lookup tables...): read past them by size.
void skip_attribute(Cursor& in, const VtkFile& file, const std::string& keyword, std::string_view raw,
                    std::size_t header, std::int64_t items) {
  in.required("the attribute name");
  std::uint64_t per = keyword == "vectors" || keyword == "normals" ? 3
                      : keyword == "tensors"                       ? 9
                      : keyword == "tensors6"                      ? 6
                                                                   : 1;
  int size = 1;  // COLOR_SCALARS and LOOKUP_TABLE: unsigned char in BINARY, floats in ASCII
  std::uint64_t count = std::uint64_t(items);
  if (keyword == "texture_coordinates") per = in.count("the texture dimension");
  if (keyword == "color_scalars") per = in.count("the number of color values");
  if (keyword == "lookup_table") {
    count = in.count("the lookup table size");
    per = 4;
  }
  if (keyword != "color_scalars" && keyword != "lookup_table") {
    const std::string_view type_token = in.required("the data type");
    DataType type;
    if (!parse_data_type(type_token, type)) in.fail("unknown data type '" + std::string(type_token) + "'");
    size = type.size;
  }
  in.end_line();
  if (per > 64 || count > std::uint64_t(std::numeric_limits<std::uint32_t>::max()))
    in.fail_at(header, std::string(raw) + " declares too many values");
  skip_values(in, header, count * per, size, file.binary, std::string(raw));
  if (in.next_token_is("METADATA")) {
    in.token();
    skip_metadata(in);
  }
}

// Checks everything that relates sections to each other once the whole file is read.
void check_consistency(const Cursor& in, const VtkFile& file) {
  const bool poly = file.dataset == "POLYDATA";
  if (!file.has_points) throw FormatError(in.name() + ": the file has no POINTS section");
  const std::size_t point_count = file.points.size();
  if (file.point_data_count >= 0 && std::size_t(file.point_data_count) != point_count)
    in.fail_at(file.point_data_header, "POINT_DATA " + std::to_string(file.point_data_count) + " disagrees with the " +
                                           std::to_string(point_count) + " points");
  for (const CellBlock* block : {&file.cells, &file.vertices, &file.lines, &file.polygons, &file.strips}) {
    const int* v = block->quad_storage ? block->quads.data()->data() : block->connectivity.data();
    const std::size_t n = block->quad_storage ? 4 * block->quads.size() : block->connectivity.size();
    bool ok = true;
    for (std::size_t i = 0; i < n; ++i) ok &= unsigned(v[i]) < point_count;
    if (ok) continue;
    for (std::size_t c = 0; c < block->cells(); ++c)
      for (std::int64_t k = 0; k < block->size(c); ++k) {
        const int index = block->points(c)[k];
        if (index < 0 || std::size_t(index) >= point_count)
          throw FormatError(where_value(in, block->section, block->value_index(c, std::size_t(k))) +
                            block->section.what + ": cell " + std::to_string(c) + " refers to point " +
                            std::to_string(index) + ", outside 0.." + std::to_string(point_count) + "-1");
      }
  }
  const std::size_t cell_count =
      poly ? file.vertices.cells() + file.lines.cells() + file.polygons.cells() + file.strips.cells()
           : file.cells.cells();
  if (cell_count > std::size_t(std::numeric_limits<int>::max()))
    in.fail_at(file.cells.header_pos, "too many cells for 32-bit indices");
  if (!poly && file.cells.present && !file.has_cell_types)
    in.fail_at(file.cells.header_pos, "CELLS without CELL_TYPES");
  if (!poly && file.has_cell_types && file.cell_types.size() != cell_count)
    in.fail_at(file.cell_types_header, "CELL_TYPES has " + std::to_string(file.cell_types.size()) + " entries for " +
                                           std::to_string(cell_count) + " cells");
  if (file.cell_data_count >= 0 && std::size_t(file.cell_data_count) != cell_count)
    in.fail_at(file.cell_data_header, "CELL_DATA " + std::to_string(file.cell_data_count) + " disagrees with the " +
                                          std::to_string(cell_count) + " cells");
}

VtkFile parse_vtk(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw FormatError(name + ": file is empty");
  Cursor in(bytes, name);
  VtkFile file;
  // Header: version line, title, ASCII|BINARY, DATASET type.
  const std::string_view version = in.rest_of_line();
  if (!iequals(version.substr(0, 22), "# vtk DataFile Version"))
    in.fail_at(0, "not a VTK legacy file (the first line must be '# vtk DataFile Version x.y')");
  if (in.left() == 0) in.fail_at(in.pos(), "the file ends after the version line (expected a title)");
  in.rest_of_line();  // title
  const std::size_t mode_pos = in.pos();
  const std::string_view mode = in.rest_of_line();
  if (iequals(mode, "BINARY"))
    file.binary = true;
  else if (!iequals(mode, "ASCII"))
    in.fail_at(mode_pos, "expected ASCII or BINARY, found '" + std::string(mode.substr(0, 40)) + "'");
  if (!iequals(in.token(), "DATASET")) in.fail("expected 'DATASET <type>'");
  file.dataset = upper(in.required("the dataset type"));
  if (file.dataset != "UNSTRUCTURED_GRID" && file.dataset != "POLYDATA")
    in.fail("dataset type " + file.dataset + " is not supported (expected UNSTRUCTURED_GRID or POLYDATA)");
  in.end_line();
  const bool poly = file.dataset == "POLYDATA";

  Attribute attribute = Attribute::None;
  std::int64_t attribute_items = 0;
  for (;;) {
    const std::string_view raw = in.token();
    if (raw.empty()) break;
    const std::size_t header = in.pos();
    const std::string keyword = lower(raw);
    if (keyword == "points") {
      read_points(in, file, header);
    } else if (keyword == "cells" && !poly) {
      read_cell_block(in, file, "CELLS", file.cells);
    } else if (poly &&
               (keyword == "polygons" || keyword == "vertices" || keyword == "lines" || keyword == "triangle_strips")) {
      CellBlock& block = keyword == "polygons"   ? file.polygons
                         : keyword == "vertices" ? file.vertices
                         : keyword == "lines"    ? file.lines
                                                 : file.strips;
      read_cell_block(in, file, upper(raw), block);
    } else if (keyword == "cell_types" && !poly) {
      if (file.has_cell_types) in.fail("CELL_TYPES appears twice");
      file.has_cell_types = true;
      file.cell_types_header = header;
      const std::uint64_t n = in.count("the number of cell types");
      in.end_line();
      ValueSource source(in, header, n, kInt32, file.binary, "CELL_TYPES");
      file.cell_types_section = source.section();
      file.cell_types.reserve(n);
      for (std::uint64_t c = 0; c < n; ++c) {
        const int type = source.next_int32();
        if (type < 0 || type > 255)
          throw FormatError(source.where_last() + "cell " + std::to_string(c) + " has the invalid VTK cell type " +
                            std::to_string(type));
        file.cell_types.push_back(std::uint8_t(type));
      }
      source.finish();
    } else if (keyword == "cell_data") {
      if (file.cell_data_count >= 0) in.fail("CELL_DATA appears twice");
      file.cell_data_header = header;
      file.cell_data_count = attribute_items = attribute_count(in, "CELL_DATA");
      attribute = Attribute::Cell;
    } else if (keyword == "point_data") {
      if (file.point_data_count >= 0) in.fail("POINT_DATA appears twice");
      file.point_data_header = header;
      file.point_data_count = attribute_items = attribute_count(in, "POINT_DATA");
      attribute = Attribute::Point;
    } else if (keyword == "scalars" && attribute != Attribute::None) {
      read_scalars(in, file, attribute, attribute_items);
    } else if (keyword == "field") {
      read_field(in, file, attribute, attribute_items);
    } else if (keyword == "metadata") {
      skip_metadata(in);
    } else if (attribute != Attribute::None &&
               (keyword == "vectors" || keyword == "normals" || keyword == "tensors" || keyword == "tensors6" ||
                keyword == "global_ids" || keyword == "pedigree_ids" || keyword == "texture_coordinates" ||
                keyword == "color_scalars" || keyword == "lookup_table")) {
      skip_attribute(in, file, keyword, raw, header, attribute_items);
    } else {
      in.fail("unknown keyword '" + std::string(raw.substr(0, 40)) + "' in a " + file.dataset + " file");
    }
  }
  check_consistency(in, file);
  return file;
}

const char* cell_type_name(std::int64_t type) {
  switch (type) {
    case 1: return "vertex";
    case 2: return "poly-vertex";
    case 3: return "line";
    case 4: return "poly-line";
    case 5: return "triangle";
    case 6: return "triangle strip";
    case 7: return "polygon";
    case 8: return "pixel";
    case 9: return "quad";
    case 10: return "tetrahedron";
    case 11: return "voxel";
    case 12: return "hexahedron";
    case 13: return "wedge";
    case 14: return "pyramid";
    case 15: return "pentagonal prism";
    case 16: return "hexagonal prism";
    case 21: return "quadratic edge";
    case 22: return "quadratic triangle";
    case 23: return "quadratic quad";
    case 24: return "quadratic tetrahedron";
    case 25: return "quadratic hexahedron";
    case 42: return "polyhedron";
    default: return "unknown type";
  }
}

// Integer labels from a scalar field, for the items `picks` (all items when `picks` is null).
std::vector<int> to_labels(const Cursor& in, Field& field, const std::vector<std::size_t>* picks) {
  if (field.is_int && !picks) return std::move(field.ints);
  const std::size_t n = picks ? picks->size() : field.values.size();
  std::vector<int> labels;
  labels.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t item = picks ? (*picks)[i] : i;
    const double value = field.value(item);
    if (!(value == std::floor(value)) || value < double(std::numeric_limits<int>::min()) ||
        value > double(std::numeric_limits<int>::max()))
      throw FormatError(where_value(in, field.section, item) + "'" + field.name + "' value " + std::to_string(value) +
                        " of item " + std::to_string(item) + " is not an integer label");
    labels.push_back(int(value));
  }
  return labels;
}

// Field values as doubles, for the items `picks` (all items when `picks` is null).
std::vector<double> to_doubles(Field& field, const std::vector<std::size_t>* picks) {
  if (!field.is_int && !picks) return std::move(field.values);
  const std::size_t n = picks ? picks->size() : (field.is_int ? field.ints.size() : field.values.size());
  std::vector<double> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(field.value(picks ? (*picks)[i] : i));
  return out;
}

bool is_tet_label_name(const std::string& name) {
  return name == "region" || name == "tet_labels" || name == "ref" || name == "medit:ref";
}
bool is_vertex_label_name(const std::string& name) {
  return name == "vertex_label" || name == "vertex_labels" || name == "ref" || name == "medit:ref";
}

// Fans a polygon (p0, pi, pi+1) into triangles.
void fan(const CellBlock& block, std::size_t c, std::vector<std::array<int, 3>>& out) {
  const int* p = block.points(c);
  for (std::int64_t k = 1; k + 1 < block.size(c); ++k) out.push_back({p[0], p[k], p[k + 1]});
}

// ---------------------------------------------------------------------------------------------
// Writing

// Accumulates an ASCII or big-endian binary array and writes it in large chunks.
class ArrayWriter {
 public:
  ArrayWriter(std::ostream& out, bool binary, int per_line) : out_(out), binary_(binary), per_line_(per_line) {}
  ~ArrayWriter() = default;
  void put_double(double value) {
    if (binary_) {
      std::uint64_t bits;
      std::memcpy(&bits, &value, 8);
      if constexpr (kLittleEndianHost) bits = bswap(bits);
      append(&bits, 8);
    } else {
      char text[40];
      const auto result = std::to_chars(text, text + sizeof text, value, std::chars_format::general, 17);
      separator();
      buffer_.append(text, std::size_t(result.ptr - text));
    }
    maybe_flush();
  }
  void put_int(std::int32_t value) {
    if (binary_) {
      std::uint32_t bits;
      std::memcpy(&bits, &value, 4);
      if constexpr (kLittleEndianHost) bits = bswap(bits);
      append(&bits, 4);
    } else {
      char text[16];
      const auto result = std::to_chars(text, text + sizeof text, value);
      separator();
      buffer_.append(text, std::size_t(result.ptr - text));
    }
    maybe_flush();
  }
  /// Ends the array: a newline after the data (VTK readers expect one before the next keyword).
  void finish() {
    buffer_ += '\n';
    out_.write(buffer_.data(), std::streamsize(buffer_.size()));
    buffer_.clear();
    column_ = 0;
  }

 private:
  void append(const void* bytes, std::size_t n) { buffer_.append(static_cast<const char*>(bytes), n); }
  void separator() {
    if (column_ == per_line_) {
      buffer_ += '\n';
      column_ = 0;
    } else if (column_ > 0) {
      buffer_ += ' ';
    }
    ++column_;
  }
  void maybe_flush() {
    if (buffer_.size() >= (1u << 20)) {
      out_.write(buffer_.data(), std::streamsize(buffer_.size()));
      buffer_.clear();
    }
  }
  std::ostream& out_;
  bool binary_;
  int per_line_;
  int column_ = 0;
  std::string buffer_;
};

void write_header(std::ostream& out, const char* title, bool binary, const char* dataset) {
  out << "# vtk DataFile Version 3.0\n"
      << title << '\n'
      << (binary ? "BINARY" : "ASCII") << "\nDATASET " << dataset << '\n';
}

void write_points(std::ostream& out, const std::vector<Eigen::Vector3d>& vertices, bool binary) {
  out << "POINTS " << vertices.size() << " double\n";
  ArrayWriter w(out, binary, 3);
  for (const auto& v : vertices)
    for (int d = 0; d < 3; ++d) w.put_double(v[d]);
  w.finish();
}

template <std::size_t N>
void write_cells(std::ostream& out, const char* keyword, const std::vector<std::array<int, N>>& cells, bool binary) {
  out << keyword << ' ' << cells.size() << ' ' << cells.size() * (N + 1) << '\n';
  ArrayWriter w(out, binary, int(N) + 1);
  for (const auto& cell : cells) {
    w.put_int(int(N));
    for (int v : cell) w.put_int(v);
  }
  w.finish();
}

void write_int_scalars(std::ostream& out, const std::string& name, const std::vector<int>& values, bool binary) {
  out << "SCALARS " << encode_name(name) << " int 1\nLOOKUP_TABLE default\n";
  ArrayWriter w(out, binary, 9);
  for (int v : values) w.put_int(v);
  w.finish();
}

void write_double_scalars(std::ostream& out, const NamedField& field, bool binary) {
  out << "SCALARS " << encode_name(field.name) << " double 1\nLOOKUP_TABLE default\n";
  ArrayWriter w(out, binary, 6);
  for (double v : field.values) w.put_double(v);
  w.finish();
}

void check_sizes_for_writing(const TetMesh& mesh) {
  auto fail = [](const std::string& what) { throw InputError("write_vtk_tet_mesh: " + what); };
  if (!mesh.tet_labels.empty() && mesh.tet_labels.size() != mesh.tets.size())
    fail(std::to_string(mesh.tet_labels.size()) + " tet labels for " + std::to_string(mesh.tets.size()) + " tets");
  if (!mesh.vertex_labels.empty() && mesh.vertex_labels.size() != mesh.vertices.size())
    fail(std::to_string(mesh.vertex_labels.size()) + " vertex labels for " + std::to_string(mesh.vertices.size()) +
         " vertices");
  for (const auto& f : mesh.cell_data)
    if (f.values.size() != mesh.tets.size()) fail("cell field '" + f.name + "' has the wrong size");
  for (const auto& f : mesh.point_data)
    if (f.values.size() != mesh.vertices.size()) fail("point field '" + f.name + "' has the wrong size");
}

}  // namespace

TetMesh read_vtk_tet_mesh(const std::string& bytes, const std::string& name) {
  VtkFile file = parse_vtk(bytes, name);
  Cursor in(bytes, name);
  if (file.dataset != "UNSTRUCTURED_GRID")
    throw FormatError(name + ": is " + file.dataset + " (a surface), not an UNSTRUCTURED_GRID of tetrahedra");
  if (!file.cells.present) throw FormatError(name + ": the file has no CELLS section");
  TetMesh mesh;
  mesh.vertices = std::move(file.points);
  CellBlock& cells = file.cells;
  const std::size_t n = cells.cells();
  std::size_t tet_count = 0;
  for (std::size_t c = 0; c < n; ++c) {
    const int type = file.cell_types[c];
    if (type != 10 && type != 5)
      throw FormatError(where_value(in, file.cell_types_section, c) + "cell " + std::to_string(c) + " is a " +
                        cell_type_name(type) + " (VTK cell type " + std::to_string(type) +
                        "); only tetrahedra (10) and triangles (5) are read");
    if (cells.size(c) != (type == 10 ? 4 : 3))
      throw FormatError(where_value(in, cells.section, cells.value_index(c, 0)) + "cell " + std::to_string(c) +
                        " is a " + cell_type_name(type) + " with " + std::to_string(cells.size(c)) + " points");
    tet_count += type == 10;
  }
  // Mixed grids keep the cell numbers of their tets and triangles to split the cell fields.
  const bool only_tets = tet_count == n;
  std::vector<std::size_t> tet_cells, triangle_cells;
  if (only_tets && cells.quad_storage) {
    mesh.tets = std::move(cells.quads);  // already in place: no copy
  } else {
    mesh.tets.reserve(tet_count);
    for (std::size_t c = 0; c < n; ++c) {
      const int* v = cells.points(c);
      if (file.cell_types[c] == 10) {
        mesh.tets.push_back({v[0], v[1], v[2], v[3]});
        if (!only_tets) tet_cells.push_back(c);
      } else {
        mesh.triangles.push_back({v[0], v[1], v[2]});
        triangle_cells.push_back(c);
      }
    }
  }
  const std::vector<std::size_t>* tet_picks = only_tets ? nullptr : &tet_cells;
  for (Field& field : file.cell_fields) {
    if (is_tet_label_name(field.name) && mesh.tet_labels.empty()) {
      if (!triangle_cells.empty()) mesh.triangle_labels = to_labels(in, field, &triangle_cells);
      mesh.tet_labels = to_labels(in, field, tet_picks);
      continue;
    }
    mesh.cell_data.push_back({field.name, to_doubles(field, tet_picks)});
  }
  for (const Field& field : file.region_names)
    if (field.is_int) mesh.tet_label_names[field.ints[0]] = field.name;
  for (Field& field : file.point_fields) {
    if (is_vertex_label_name(field.name) && mesh.vertex_labels.empty())
      mesh.vertex_labels = to_labels(in, field, nullptr);
    else
      mesh.point_data.push_back({field.name, to_doubles(field, nullptr)});
  }
  return mesh;
}

TriMesh read_vtk_surface(const std::string& bytes, const std::string& name) {
  VtkFile file = parse_vtk(bytes, name);
  Cursor in(bytes, name);
  TriMesh surface;
  surface.vertices = std::move(file.points);
  if (file.dataset == "POLYDATA") {
    const CellBlock& polygons = file.polygons;
    for (std::size_t c = 0; c < polygons.cells(); ++c) {
      if (polygons.size(c) < 3)
        throw FormatError(where_value(in, polygons.section, polygons.value_index(c, 0)) + "polygon " +
                          std::to_string(c) + " has " + std::to_string(polygons.size(c)) + " points");
      fan(polygons, c, surface.triangles);
    }
    const CellBlock& strips = file.strips;
    for (std::size_t c = 0; c < strips.cells(); ++c) {
      const int* s = strips.points(c);
      for (std::int64_t k = 0; k + 2 < strips.size(c); ++k)
        if (k % 2 == 0)
          surface.triangles.push_back({s[k], s[k + 1], s[k + 2]});
        else
          surface.triangles.push_back({s[k + 1], s[k], s[k + 2]});
    }
    return surface;
  }
  const CellBlock& cells = file.cells;
  if (!cells.present) throw FormatError(name + ": the file has no CELLS section");
  for (std::size_t c = 0; c < cells.cells(); ++c) {
    const int type = file.cell_types[c];
    const std::int64_t points = cells.size(c);
    if (type == 1 || type == 2 || type == 3 || type == 4) continue;  // points and lines carry no surface
    if ((type != 5 && type != 7) || points < 3 || (type == 5 && points != 3))
      throw FormatError(where_value(in, file.cell_types_section, c) + "cell " + std::to_string(c) + " is a " +
                        cell_type_name(type) + " (VTK cell type " + std::to_string(type) + ") with " +
                        std::to_string(points) + " points; a surface needs triangles (5) or polygons (7)");
    fan(cells, c, surface.triangles);
  }
  return surface;
}

void write_vtk_tet_mesh(std::ostream& out, const TetMesh& mesh, bool binary) {
  check_sizes_for_writing(mesh);
  write_header(out, "isotet tetrahedral mesh", binary, "UNSTRUCTURED_GRID");
  write_points(out, mesh.vertices, binary);
  write_cells(out, "CELLS", mesh.tets, binary);
  out << "CELL_TYPES " << mesh.tets.size() << '\n';
  {
    ArrayWriter w(out, binary, 20);
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) w.put_int(10);
    w.finish();
  }
  if (!mesh.tet_label_names.empty()) {  // dataset-level field data: one int array per named label
    out << "FIELD region_names " << mesh.tet_label_names.size() << '\n';
    for (const auto& [label, name] : mesh.tet_label_names) {
      out << encode_name(name) << " 1 1 int\n";
      ArrayWriter w(out, binary, 1);
      w.put_int(label);
      w.finish();
    }
  }
  if (!mesh.tet_labels.empty() || !mesh.cell_data.empty()) {
    out << "CELL_DATA " << mesh.tets.size() << '\n';
    if (!mesh.tet_labels.empty()) write_int_scalars(out, "region", mesh.tet_labels, binary);
    for (const NamedField& field : mesh.cell_data) write_double_scalars(out, field, binary);
  }
  if (!mesh.vertex_labels.empty() || !mesh.point_data.empty()) {
    out << "POINT_DATA " << mesh.vertices.size() << '\n';
    if (!mesh.vertex_labels.empty()) write_int_scalars(out, "vertex_label", mesh.vertex_labels, binary);
    for (const NamedField& field : mesh.point_data) write_double_scalars(out, field, binary);
  }
}

void write_vtk_surface(std::ostream& out, const TriMesh& surface, bool binary) {
  write_header(out, "isotet surface", binary, "POLYDATA");
  write_points(out, surface.vertices, binary);
  write_cells(out, "POLYGONS", surface.triangles, binary);
}

void write_vtk_polylines(std::ostream& out, const std::vector<std::vector<Eigen::Vector3d>>& polylines,
                         const std::vector<bool>& closed, const std::vector<Eigen::Vector3d>& markers) {
  if (closed.size() != polylines.size()) throw InputError("polylines: one closed flag per polyline needed");
  std::vector<Eigen::Vector3d> points;
  std::size_t line_size = 0;
  for (const auto& line : polylines) {
    if (line.size() < 2) throw InputError("polylines: a polyline needs at least 2 points");
    points.insert(points.end(), line.begin(), line.end());
  }
  points.insert(points.end(), markers.begin(), markers.end());
  write_header(out, "isotet feature curves", false, "POLYDATA");
  write_points(out, points, false);
  std::vector<int> kind;
  if (!markers.empty()) {
    out << "VERTICES " << markers.size() << ' ' << 2 * markers.size() << '\n';
    const std::size_t first = points.size() - markers.size();
    for (std::size_t i = 0; i < markers.size(); ++i) {
      out << "1 " << first + i << '\n';
      kind.push_back(2);
    }
  }
  if (!polylines.empty()) {
    for (std::size_t c = 0; c < polylines.size(); ++c) line_size += 1 + polylines[c].size() + (closed[c] ? 1 : 0);
    out << "LINES " << polylines.size() << ' ' << line_size << '\n';
    std::size_t first = 0;
    for (std::size_t c = 0; c < polylines.size(); ++c) {
      const std::size_t n = polylines[c].size();
      out << n + (closed[c] ? 1 : 0);
      for (std::size_t i = 0; i < n; ++i) out << ' ' << first + i;
      if (closed[c]) out << ' ' << first;
      out << '\n';
      kind.push_back(closed[c] ? 1 : 0);
      first += n;
    }
  }
  if (!kind.empty()) {
    out << "CELL_DATA " << kind.size() << '\n';
    write_int_scalars(out, "kind", kind, false);
  }
}

}  // namespace isotet::formats
