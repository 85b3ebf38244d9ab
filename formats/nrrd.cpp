// NRRD through teem: read the header alone first (skipData), check sizes against memory and
// the bytes present, then load; convert to a Volume with world geometry.
#include "formats/nrrd.h"

#include <sys/stat.h>
#include <teem/nrrd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "formats/atomic_output.h"
#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet::formats {

namespace {

// Largest ratio of uncompressed to compressed size deflate can reach (about 1032:1).
constexpr double kMaxDeflateRatio = 1100.0;

struct NrrdDeleter {
  void operator()(Nrrd* nrrd) const { nrrdNuke(nrrd); }
};
struct NioDeleter {
  void operator()(NrrdIoState* nio) const { nrrdIoStateNix(nio); }
};
using NrrdPtr = std::unique_ptr<Nrrd, NrrdDeleter>;
using NioPtr = std::unique_ptr<NrrdIoState, NioDeleter>;

// Takes teem's pending biff message and turns it into one readable line. biff stacks one line
// per function, outermost first ("[nrrd] nrrdLoad: trouble reading ..."); the innermost
// (last) line names the actual problem, so that is the one kept, without "[nrrd] func: ".
std::string take_biff_message() {
  char* raw = biffGetDone(NRRD);
  std::string text = raw ? raw : "";
  std::free(raw);
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    // Strip "[nrrd] " and the "function: " that follows it.
    if (line.compare(0, 1, "[") == 0) {
      const auto close = line.find("] ");
      if (close != std::string::npos) line.erase(0, close + 2);
    }
    const auto colon = line.find(": ");
    if (colon != std::string::npos && line.find(' ') > colon) line.erase(0, colon + 2);
    while (!line.empty() && (line.back() == ' ' || line.back() == '\r' || line.back() == '\t')) line.pop_back();
    while (!line.empty() && line.front() == ' ') line.erase(0, 1);
    if (!line.empty()) lines.push_back(line);
  }
  if (lines.empty()) return "not a readable NRRD file";
  std::string message = lines.back();
  // Generic last lines ("trouble", "couldn't read ...") say little; add the line above.
  if (lines.size() >= 2 && message.size() < 24) message = lines[lines.size() - 2] + ": " + message;
  return message;
}

// Reads the header (skip_data) or the whole file into `nrrd`. Returns the filled io state.
NioPtr read_into(Nrrd* nrrd, const InputFile& input, bool skip_data) {
  NioPtr nio(nrrdIoStateNew());
  if (!nio) throw ResourceError(input.name + ": cannot allocate a NRRD reader");
  nrrdIoStateSet(nio.get(), nrrdIoStateSkipData, skip_data ? AIR_TRUE : AIR_FALSE);
  int failed = 0;
  if (input.from_stdin()) {
    FILE* file = fmemopen(const_cast<char*>(input.bytes.data()), input.bytes.size(), "rb");
    if (!file) throw IoError(input.name + ": cannot open the input in memory");
    failed = nrrdRead(nrrd, file, nio.get());
    std::fclose(file);
  } else {
    failed = nrrdLoad(nrrd, input.path.c_str(), nio.get());
  }
  if (failed) throw FormatError(input.name + ": " + take_biff_message());
  return nio;
}

// Offset of the first data byte of an attached NRRD: just after the first empty line.
std::size_t attached_data_offset(const std::string& bytes) {
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) return bytes.size();
    const std::size_t length = end - pos;
    if (length == 0 || (length == 1 && bytes[pos] == '\r')) return end + 1;
    pos = end + 1;
  }
  return bytes.size();
}

std::string size_text(const std::vector<std::size_t>& sizes) {
  std::string text;
  for (std::size_t n = 0; n < sizes.size(); ++n) text += (n ? "x" : "") + std::to_string(sizes[n]);
  return text;
}

bool type_of(int nrrd_type, ScalarType& type) {
  switch (nrrd_type) {
    case nrrdTypeUChar: type = ScalarType::UInt8; return true;
    case nrrdTypeChar: type = ScalarType::Int8; return true;
    case nrrdTypeUShort: type = ScalarType::UInt16; return true;
    case nrrdTypeShort: type = ScalarType::Int16; return true;
    case nrrdTypeUInt: type = ScalarType::UInt32; return true;
    case nrrdTypeInt: type = ScalarType::Int32; return true;
    case nrrdTypeFloat: type = ScalarType::Float32; return true;
    case nrrdTypeDouble: type = ScalarType::Float64; return true;
    default: return false;
  }
}

int nrrd_type_of(ScalarType type) {
  switch (type) {
    case ScalarType::UInt8: return nrrdTypeUChar;
    case ScalarType::Int8: return nrrdTypeChar;
    case ScalarType::UInt16: return nrrdTypeUShort;
    case ScalarType::Int16: return nrrdTypeShort;
    case ScalarType::UInt32: return nrrdTypeUInt;
    case ScalarType::Int32: return nrrdTypeInt;
    case ScalarType::Float32: return nrrdTypeFloat;
    case ScalarType::Float64: return nrrdTypeDouble;
  }
  return nrrdTypeDouble;
}

// assign() from the typed range converts without first zero-filling the (large) vector.
template <typename T>
void copy_values(const void* data, std::size_t count, std::vector<double>& values) {
  const T* typed = static_cast<const T*>(data);
  values.assign(typed, typed + count);
}

// Rounds and clamps to T's range for integer T (NaN -> 0); plain conversion for floats.
template <typename T>
std::vector<T> convert_values(const std::vector<double>& values) {
  std::vector<T> out(values.size());
  for (std::size_t n = 0; n < values.size(); ++n) {
    double v = values[n];
    if constexpr (std::numeric_limits<T>::is_integer) {
      if (std::isnan(v)) v = 0;
      v = std::round(std::clamp(v, double(std::numeric_limits<T>::lowest()), double(std::numeric_limits<T>::max())));
    }
    out[n] = T(v);
  }
  return out;
}

// Checks the declared sizes before teem allocates: memory, then the bytes actually present.
void check_declared_size(const Nrrd* nrrd, const NrrdIoState* nio, const InputFile& input,
                         const std::vector<std::size_t>& sizes, ScalarType type) {
  double elements = 1;
  for (const std::size_t size : sizes) elements *= double(size);
  const double element_bytes = double(nrrdTypeSize[nrrd->type]);
  check_allocation(elements, element_bytes + sizeof(double),
                   input.name + ": a " + size_text(sizes) + " " + scalar_type_name(type) + " volume");
  const double need = elements * element_bytes;
  const NrrdEncoding* encoding = nio->encoding;
  const double skip = nio->byteSkip > 0 ? double(nio->byteSkip) : 0.0;
  double present = -1;
  std::string where = "the file";
  if (nio->dataFNArr->len == 0) {
    const std::size_t offset = attached_data_offset(input.bytes);
    present = double(input.bytes.size() - offset) - skip;
  } else if (nio->dataFNArr->len == 1) {
    // One detached data file: relative names are relative to the header's folder.
    std::string data_path = nio->dataFN[0];
    if (!data_path.empty() && data_path[0] != '/' && nio->path && *nio->path)
      data_path = std::string(nio->path) + "/" + data_path;
    struct stat info {};
    if (stat(data_path.c_str(), &info) == 0 && S_ISREG(info.st_mode)) {
      present = double(info.st_size) - skip;
      where = "data file " + std::string(nio->dataFN[0]);
    }
  }
  if (present < 0 || nio->lineSkip > 0) return;
  auto too_short = [&](const std::string& what) {
    char buffer[512];
    std::snprintf(buffer, sizeof buffer, "%s: truncated: the header declares %s %s samples (%.0f bytes) but %s has %s",
                  input.name.c_str(), size_text(sizes).c_str(), scalar_type_name(type), need, where.c_str(),
                  what.c_str());
    throw FormatError(buffer);
  };
  if (encoding == nrrdEncodingRaw && present < need)
    too_short(std::to_string(std::int64_t(present)) + " data bytes");
  if (encoding == nrrdEncodingAscii && present < elements)
    too_short("only " + std::to_string(std::int64_t(present)) + " characters of text");
  if (encoding == nrrdEncodingGzip && present * kMaxDeflateRatio + 4096.0 < need)
    too_short("only " + std::to_string(std::int64_t(present)) + " bytes of gzip data");
}

}  // namespace

Volume read_nrrd(const InputFile& input) {
  if (input.bytes.empty()) throw FormatError(input.name + ": file is empty");

  // teem also reads PNG, PNM, VTK and plain text; only NRRD is meant here.
  if (input.bytes.compare(0, 7, "NRRD000") != 0 || input.bytes.size() < 8 || input.bytes[7] < '1' ||
      input.bytes[7] > '9')
    throw FormatError(input.name + ": not a NRRD file (it does not start with NRRD000x)");

  // 1. Header only.
  NrrdPtr header(nrrdNew());
  const NioPtr header_nio = read_into(header.get(), input, true);
  const Nrrd* h = header.get();

  // 2. Shape: 3-D, or 4-D with one size-1 axis (dropped).
  std::vector<std::size_t> all_sizes;
  for (unsigned axis = 0; axis < h->dim; ++axis) all_sizes.push_back(h->axis[axis].size);
  for (unsigned axis = 0; axis < h->dim; ++axis) {
    const int kind = h->axis[axis].kind;
    if (h->axis[axis].size > 1 && kind != nrrdKindUnknown && !nrrdKindIsDomain(kind) && kind != nrrdKindList)
      throw FormatError(input.name + ": not a scalar volume: axis " + std::to_string(axis) + " is a '" +
                        airEnumStr(nrrdKind, kind) + "' axis of " + std::to_string(h->axis[axis].size) +
                        " components per sample");
  }
  if (h->dim < 3)
    throw FormatError(input.name + ": is a " + std::to_string(h->dim) + "-D image (sizes " + size_text(all_sizes) +
                      "), not a 3-D volume");
  int dropped = -1;
  if (h->dim == 4) {
    // Prefer dropping a size-1 axis without a space direction (a vector/time placeholder).
    for (int axis = 3; axis >= 0; --axis)
      if (h->axis[axis].size == 1 &&
          (dropped < 0 || (h->spaceDim > 0 && !nrrdSpaceVecExists(h->spaceDim, h->axis[axis].spaceDirection))))
        dropped = axis;
    if (dropped < 0)
      throw FormatError(input.name + ": is a 4-D image (sizes " + size_text(all_sizes) +
                        "); only 3-D scalar volumes are read");
  } else if (h->dim > 4) {
    throw FormatError(input.name + ": is a " + std::to_string(h->dim) + "-D image (sizes " + size_text(all_sizes) +
                      "); only 3-D scalar volumes are read");
  }
  std::vector<unsigned> axes;
  for (unsigned axis = 0; axis < h->dim; ++axis)
    if (int(axis) != dropped) axes.push_back(axis);
  std::vector<std::size_t> sizes;
  for (const unsigned axis : axes) sizes.push_back(h->axis[axis].size);
  for (const std::size_t size : sizes)
    if (size > std::size_t(std::numeric_limits<int>::max()))
      throw FormatError(input.name + ": axis size " + std::to_string(size) + " is too large");

  // 3. Type and declared size.
  ScalarType type{};
  if (!type_of(h->type, type)) {
    const std::string name = h->type == nrrdTypeLLong    ? "int64"
                             : h->type == nrrdTypeULLong ? "uint64"
                             : h->type == nrrdTypeBlock  ? "block"
                                                         : std::to_string(h->type);
    throw FormatError(input.name + ": unsupported sample type '" + name +
                      "' (use uint8, int8, uint16, int16, uint32, int32, float or double)");
  }
  check_declared_size(h, header_nio.get(), input, sizes, type);

  // 4. Geometry.
  Volume volume;
  volume.type = type;
  for (int a = 0; a < 3; ++a) volume.grid.size[a] = int(sizes[std::size_t(a)]);
  if (h->spaceDim > 0) {
    if (h->spaceDim != 3)
      throw FormatError(input.name + ": space dimension is " + std::to_string(h->spaceDim) + ", expected 3");
    for (int a = 0; a < 3; ++a) {
      const double* v = h->axis[axes[std::size_t(a)]].spaceDirection;
      if (!nrrdSpaceVecExists(3, v))
        throw FormatError(input.name + ": axis " + std::to_string(axes[std::size_t(a)]) + " has no space direction");
      const Eigen::Vector3d column(v[0], v[1], v[2]);
      const double norm = column.norm();
      if (!(norm > 0) || !std::isfinite(norm))
        throw FormatError(input.name + ": axis " + std::to_string(axes[std::size_t(a)]) +
                          " has a zero or non-finite space direction");
      volume.grid.spacing[a] = norm;
      volume.grid.directions.col(a) = column / norm;
    }
    for (int c = 0; c < 3; ++c) volume.grid.origin[c] = std::isfinite(h->spaceOrigin[c]) ? h->spaceOrigin[c] : 0.0;
  } else {
    for (int a = 0; a < 3; ++a) {
      const NrrdAxisInfo& info = h->axis[axes[std::size_t(a)]];
      double spacing = std::isfinite(info.spacing) ? info.spacing : 1.0;
      if (spacing == 0)
        throw FormatError(input.name + ": axis " + std::to_string(axes[std::size_t(a)]) + " has spacing 0");
      if (spacing < 0) volume.grid.directions(a, a) = -1;
      volume.grid.spacing[a] = std::abs(spacing);
      // Samples are nodes: the first one sits at "axis mins" when given.
      volume.grid.origin[a] = std::isfinite(info.min) ? info.min : 0.0;
    }
  }
  header.reset();

  // 5. Data.
  NrrdPtr nrrd(nrrdNew());
  read_into(nrrd.get(), input, false);
  if (!nrrd->data || nrrd->type != nrrd_type_of(type) || nrrdElementNumber(nrrd.get()) != volume.grid.sample_count())
    throw FormatError(input.name + ": data changed between reading the header and the samples");
  const std::size_t count = volume.grid.sample_count();
  switch (type) {
    case ScalarType::UInt8: copy_values<std::uint8_t>(nrrd->data, count, volume.values); break;
    case ScalarType::Int8: copy_values<std::int8_t>(nrrd->data, count, volume.values); break;
    case ScalarType::UInt16: copy_values<std::uint16_t>(nrrd->data, count, volume.values); break;
    case ScalarType::Int16: copy_values<std::int16_t>(nrrd->data, count, volume.values); break;
    case ScalarType::UInt32: copy_values<std::uint32_t>(nrrd->data, count, volume.values); break;
    case ScalarType::Int32: copy_values<std::int32_t>(nrrd->data, count, volume.values); break;
    case ScalarType::Float32: copy_values<float>(nrrd->data, count, volume.values); break;
    case ScalarType::Float64: copy_values<double>(nrrd->data, count, volume.values); break;
  }
  return volume;
}

void write_nrrd(const std::string& path, const Volume& volume, bool gzip) {
  const std::string shown = path == "-" ? "stdout" : path;
  const Grid& grid = volume.grid;
  if (volume.values.size() != grid.sample_count() || grid.sample_count() == 0)
    throw InputError(shown + ": cannot write a volume of " + std::to_string(volume.values.size()) +
                     " samples for a " + std::to_string(grid.size[0]) + "x" + std::to_string(grid.size[1]) + "x" +
                     std::to_string(grid.size[2]) + " grid");

  // 1. Samples in the target type.
  std::vector<std::uint8_t> u8; std::vector<std::int8_t> i8; std::vector<std::uint16_t> u16;
  std::vector<std::int16_t> i16; std::vector<std::uint32_t> u32; std::vector<std::int32_t> i32;
  std::vector<float> f32; std::vector<double> f64;
  void* data = nullptr;
  switch (volume.type) {
    case ScalarType::UInt8: u8 = convert_values<std::uint8_t>(volume.values); data = u8.data(); break;
    case ScalarType::Int8: i8 = convert_values<std::int8_t>(volume.values); data = i8.data(); break;
    case ScalarType::UInt16: u16 = convert_values<std::uint16_t>(volume.values); data = u16.data(); break;
    case ScalarType::Int16: i16 = convert_values<std::int16_t>(volume.values); data = i16.data(); break;
    case ScalarType::UInt32: u32 = convert_values<std::uint32_t>(volume.values); data = u32.data(); break;
    case ScalarType::Int32: i32 = convert_values<std::int32_t>(volume.values); data = i32.data(); break;
    case ScalarType::Float32: f32 = convert_values<float>(volume.values); data = f32.data(); break;
    case ScalarType::Float64: data = const_cast<double*>(volume.values.data()); break;
  }

  // 2. Header: 3-D right-handed space, origin and scaled directions.
  struct NixDeleter {
    void operator()(Nrrd* nrrd) const { nrrdNix(nrrd); }  // the data belongs to the vectors above
  };
  std::unique_ptr<Nrrd, NixDeleter> nrrd(nrrdNew());
  auto fail = [&](const std::string& what) { throw IoError(shown + ": " + what + ": " + take_biff_message()); };
  if (nrrdWrap_va(nrrd.get(), data, nrrd_type_of(volume.type), 3, std::size_t(grid.size[0]),
                  std::size_t(grid.size[1]), std::size_t(grid.size[2])))
    fail("cannot describe the volume to teem");
  if (nrrdSpaceSet(nrrd.get(), nrrdSpace3DRightHanded)) fail("cannot set the space");
  const double origin[NRRD_SPACE_DIM_MAX] = {grid.origin[0], grid.origin[1], grid.origin[2]};
  if (nrrdSpaceOriginSet(nrrd.get(), origin)) fail("cannot set the space origin");
  double directions[3][NRRD_SPACE_DIM_MAX] = {};
  const Eigen::Matrix3d index_to_world = grid.index_to_world();
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) directions[a][c] = index_to_world(c, a);
  nrrdAxisInfoSet_va(nrrd.get(), nrrdAxisInfoSpaceDirection, directions[0], directions[1], directions[2]);
  nrrdAxisInfoSet_va(nrrd.get(), nrrdAxisInfoKind, nrrdKindSpace, nrrdKindSpace, nrrdKindSpace);

  // 3. Save to the temp file, then move it into place.
  NioPtr nio(nrrdIoStateNew());
  if (!nio) throw ResourceError(shown + ": cannot allocate a NRRD writer");
  nrrdIoStateEncodingSet(nio.get(), gzip ? nrrdEncodingGzip : nrrdEncodingRaw);
  AtomicOutput out(path);
  if (nrrdSave(out.temp_path(".nrrd").c_str(), nrrd.get(), nio.get())) fail("write failed");
  out.commit();
}

}  // namespace isotet::formats
